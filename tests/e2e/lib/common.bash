# Shared by the end-to-end tests: each is run as `bash test.sh <uampc binary> <source dir>`.
set -euo pipefail
UAMPC=$1
SRC=$2
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
FAILS=0

fail() {
  echo "FAIL: $*" >&2
  FAILS=$((FAILS + 1))
}

# expect_error STATUS 'text the message must contain' command...
expect_error() {
  local want=$1 text=$2
  shift 2
  local out status=0
  out=$("$@" 2>&1) || status=$?
  if [ "$status" -ne "$want" ]; then
    fail "exit status $status (wanted $want) from: $* -> $out"
  elif [[ "$out" != *"$text"* ]]; then
    fail "message of '$*' lacks '$text': $out"
  fi
}

# A small config (3 trajectories available, short runs) written into $TMP/cfg.
small_config() {
  mkdir -p "$TMP/cfg"
  cat >"$TMP/cfg/small.yaml" <<YAML
robot:
  urdf: $SRC/data/fetch.urdf
simulation: {steps: 400, tau: 0.1}
controller: {horizon: 5, Q: 10000, R: 1}
human:
  mu: [0.0052, 0.0047, 0.0021]
  stddev: [0.014, 0.025, 0.010]
trajectories:
  A: $SRC/data/trajectories/A.csv
  B: $SRC/data/trajectories/B.csv
  C: $SRC/data/trajectories/C.csv
trajectory: A
seed: 7
YAML
  echo "$TMP/cfg/small.yaml"
}

finish() {
  if [ "$FAILS" -ne 0 ]; then
    echo "$FAILS check(s) failed" >&2
    exit 1
  fi
  echo "all checks passed"
}
