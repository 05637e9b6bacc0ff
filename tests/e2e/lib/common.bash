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

# check_estimate MSG BYTES SCALE: MSG is uampc's refusal of a run over the limits, which
# states its estimated size ("... files of about X GB"); that size must be SCALE times
# BYTES (the files of the same run at fewer trials) within 15%.
check_estimate() {
  local msg=$1 bytes=$2 scale=$3 gb
  gb=$(sed -n 's/.* files of about \([0-9.e+-]*\) GB.*/\1/p' <<<"$msg")
  if [ -z "$gb" ]; then
    fail "no size estimate in: $msg"
  else
    awk -v gb="$gb" -v a="$bytes" -v k="$scale" 'BEGIN { r = gb * 1e9 / (k * a); exit !(r > 0.85 && r < 1.15) }' ||
      fail "estimated $gb GB, against $scale times the $bytes bytes measured"
  fi
}

finish() {
  if [ "$FAILS" -ne 0 ]; then
    echo "$FAILS check(s) failed" >&2
    exit 1
  fi
  echo "all checks passed"
}
