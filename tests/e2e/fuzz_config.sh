# Mutated inputs: an experiment file, a trajectory CSV and a human replay CSV, each
# mutated (deletions, duplications, type swaps, truncations, random bytes) from a fixed
# seed. Every case must end with exit status 0 or 2 within 10 s (never a crash, an
# internal error or a hang), and a case that fails with 2 must have written nothing.
source "$(dirname "$0")/lib/common.bash" "$@"
PY=/usr/bin/python3
[ -x "$PY" ] || { echo "skipped: no $PY"; exit 0; }

cases=$TMP/cases
mkdir -p "$cases"
# A valid 3-step experiment with a trajectory and a replay of 4 rows each.
"$PY" - "$cases" "$SRC" <<'PY'
import os, random, sys

out, src = sys.argv[1], sys.argv[2]
rng = random.Random(20240611)

traj = "t,x,y,z,roll,pitch,yaw\n" + "".join(
    f"{t},{0.95 + 0.001 * t},0,0.84,0,0,0\n" for t in range(4))
replay = "t,hx,hy,hz\n" + "".join(f"{t},{0.001 * t},0,0\n" for t in range(4))
config = f"""robot:
  urdf: {src}/data/fetch.urdf
  base_model: differential_drive
  initial: {{heading: 0.0, base: [0.0, 0.0], joints: [0, 0.3, 0, 0.7, 0, -1.0, 0]}}
simulation:
  steps: 3
  tau: 0.1
  unreachable_steps: 2
controller:
  horizon: 5
  Q: [1, 1, 1, 2, 2, 2]
  R: 1
controllers:
  bhu: {{kind: ua_dare, belief: model}}
  box: {{kind: ua_mpc_box, margin: 0.02}}
baseline: box
human:
  process: random_walk
  mu: [0.005, 0, 0]
  stddev: [0.014, 0.025, 0.010]
  scale: 2
  replay: REPLAY
trajectories:
  A: TRAJ
trajectory: A
seed: 7
trials: 2
sweep:
  human.scale: [1, 4]
output:
  per_step: true
  trials: true
"""

TOKENS = ["", "-", "1e999", ".nan", "\"5\"", "!foo", "[", "]", "{", "}", ",", ":", "---", "\t",
          "\ufeff", "\u200b", "\x00", "\xff", "null", "~", "*a", "&a", "0x10", "1.5", "-0", "abc",
          "9" * 30, "[1, 2]", "{a: 1}", "'", "#", "\\", "\r"]

def mutate(text):
    lines = text.split("\n")
    for _ in range(rng.randint(1, 3)):
        op = rng.choice(["del_line", "dup_line", "swap_lines", "truncate", "bytes",
                         "token", "del_chars", "type_swap"])
        if op == "del_line" and len(lines) > 1:
            del lines[rng.randrange(len(lines))]
        elif op == "dup_line":
            i = rng.randrange(len(lines))
            lines.insert(i, lines[i])
        elif op == "swap_lines" and len(lines) > 1:
            i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "truncate":
            joined = "\n".join(lines)
            lines = joined[: rng.randrange(len(joined) + 1)].split("\n")
        elif op == "bytes":
            joined = "\n".join(lines)
            i = rng.randrange(len(joined) + 1)
            # printable, control, non-ASCII and raw bytes that are not UTF-8
            junk = "".join(chr(rng.choice([rng.randrange(1, 256), 0xDC80 + rng.randrange(128)]))
                           for _ in range(rng.randint(1, 4)))
            lines = (joined[:i] + junk + joined[i:]).split("\n")
        elif op == "token":
            i = rng.randrange(len(lines))
            line = lines[i]
            k = rng.randrange(len(line) + 1)
            lines[i] = line[:k] + rng.choice(TOKENS) + line[k:]
        elif op == "del_chars":
            i = rng.randrange(len(lines))
            line = lines[i]
            if line:
                a = rng.randrange(len(line))
                lines[i] = line[:a] + line[a + rng.randint(1, 5):]
        elif op == "type_swap":
            # a value replaced by one of another type
            i = rng.randrange(len(lines))
            line = lines[i]
            sep = ":" if ":" in line else ","
            if sep in line:
                parts = line.split(sep)
                parts[rng.randrange(len(parts))] = " " + rng.choice(
                    ["[1, 2, 3]", "{x: 1}", "true", "\"text\"", "-1", "0", "1e308", "null", "x"])
                lines[i] = sep.join(parts)
    return "\n".join(lines)

def write(path, text):
    # UTF-8; U+DC80..U+DCFF (surrogateescape) stand for the raw bytes 0x80..0xFF
    with open(path, "wb") as f:
        f.write(text.encode("utf-8", "surrogateescape"))

n = 0
def case(kind, cfg, tr, rp):
    global n
    d = os.path.join(out, f"{n:03d}")
    os.makedirs(d)
    write(os.path.join(d, "traj.csv"), tr)
    write(os.path.join(d, "replay.csv"), rp)
    write(os.path.join(d, "exp.yaml"), cfg.replace("TRAJ", "traj.csv").replace("REPLAY", "replay.csv"))
    with open(os.path.join(d, "kind"), "w") as f:
        f.write(kind)
    n += 1

case("valid", config, traj, replay)
for _ in range(180):
    case("config", mutate(config), traj, replay)
for _ in range(70):
    case("csv", config, mutate(traj), replay)
for _ in range(70):
    case("csv", config, traj, mutate(replay))
PY

# status of one command, bounded in time; 124 is the timeout's
run_case() {
  local status=0
  timeout 10 "$@" >"$TMP/stdout" 2>"$TMP/stderr" </dev/null || status=$?
  echo "$status"
}

count=0 ok=0
for d in "$cases"/*/; do
  d=${d%/}
  kind=$(cat "$d/kind")
  cwd=$d/cwd
  mkdir -p "$cwd"
  count=$((count + 1))
  status=$(cd "$cwd" && run_case "$UAMPC" validate "$d/exp.yaml")
  case $status in
    0) ;;
    2) [ ! -s "$TMP/stdout" ] || fail "$d: validate exited 2 but printed to stdout" ;;
    *) fail "$d: validate exited $status: $(head -c 300 "$TMP/stderr")"; continue ;;
  esac
  [ -z "$(ls -A "$cwd")" ] || fail "$d: validate wrote into the current directory"
  if [ "$kind" = valid ] && [ "$status" -ne 0 ]; then
    fail "$d: the unmutated config does not validate: $(cat "$TMP/stderr")"
  fi
  [ "$status" -eq 0 ] || continue
  ok=$((ok + 1))
  status=$(cd "$cwd" && run_case "$UAMPC" run "$d/exp.yaml" --out "$d/out" --quiet)
  case $status in
    0) [ -d "$d/out" ] || fail "$d: run exited 0 without writing $d/out" ;;
    2) [ ! -e "$d/out" ] || fail "$d: run exited 2 but wrote $d/out" ;;
    *) fail "$d: run exited $status: $(head -c 300 "$TMP/stderr")" ;;
  esac
  [ -z "$(ls -A "$cwd")" ] || fail "$d: run wrote into the current directory"
  rm -rf "$d/out"
done
[ "$count" -ge 300 ] || fail "only $count cases were generated"
[ "$ok" -ge 1 ] || fail "no case validated: the base config is broken"
echo "$count cases, $ok validated"
finish
