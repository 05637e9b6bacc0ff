#!/usr/bin/env bash
# Mutation pass: does the test suite notice when the code is wrong?
#
# Each mutant (tests/mutants.txt: a file, a text that occurs exactly once in it, its
# replacement, and a CTest regex of the tests that cover that file) is applied in turn to a
# scratch copy of the source tree, which is rebuilt incrementally and tested with that
# regex. A mutant is
#   killed        when a test fails,
#   survived      when every selected test passes (a gap in the tests, or an equivalent
#                 mutant that cannot change behaviour),
#   build-failed  when it does not compile (not a kill: counted apart),
#   bad           when its text does not occur exactly once in the file.
# The file is restored after each mutant. The caller's checkout is only read: the copy
# (the tracked and untracked, not ignored, files as they are in the working tree) and its
# build live in the scratch directory, kept between runs so that a second run rebuilds only
# what changed.
#
# Usage: scripts/mutation.sh [--list FILE] [--only N[,N...]] [--dir DIR] [--no-baseline]
#   --list FILE    the mutants (default: tests/mutants.txt of this checkout)
#   --only N,...   run only these mutants (numbers as printed in the summary, from 1)
#   --dir DIR      scratch directory (default: $UAMPC_MUTATION_DIR, or
#                  ${TMPDIR:-/tmp}/uampc-mutation-$UID); must lie outside any git checkout
#   --no-baseline  skip the check that the unmutated copy passes the selected tests
# Environment: UAMPC_MUTATION_JOBS (build and ctest parallelism, default 2),
#   UAMPC_MUTATION_TIMEOUT (seconds per test, default 300).
# Prints one line per mutant and a summary table with the kill rate; the table is also
# written to DIR/results.tsv and each mutant's build and test log to DIR/logs/.
# Exit status: 0 when no mutant survived, 1 when one did, 2 on a usage or setup error.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
list=$root/tests/mutants.txt
only=
dir=${UAMPC_MUTATION_DIR:-${TMPDIR:-/tmp}/uampc-mutation-$(id -u)}
baseline=1
jobs=${UAMPC_MUTATION_JOBS:-2}
timeout=${UAMPC_MUTATION_TIMEOUT:-300}

die() {
  echo "mutation.sh: $*" >&2
  exit 2
}

while [ $# -gt 0 ]; do
  case $1 in
    --list) list=$(realpath "${2:?--list needs a file}"); shift 2 ;;
    --only) only=${2:?--only needs mutant numbers}; shift 2 ;;
    --dir) dir=${2:?--dir needs a directory}; shift 2 ;;
    --no-baseline) baseline=0; shift ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
[ -f "$list" ] || die "no mutant list at $list"
[[ "$only" =~ ^([0-9]+(,[0-9]+)*)?$ ]] || die "--only takes numbers separated by commas, got '$only'"
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
case "$dir/" in "$root"/*) die "the scratch directory $dir lies inside the checkout $root" ;; esac
if git -C "$dir" rev-parse --git-dir >/dev/null 2>&1; then
  die "the scratch directory $dir lies inside a git checkout; choose another with --dir"
fi
tree=$dir/tree
build=$dir/build
mkdir -p "$tree" "$dir/logs"

# The mutants as records: file, tests, from, to (one per line, tab-separated fields).
parse_list() {
  python3 - "$1" <<'PY'
import sys
blocks, cur = [], {}
for n, raw in enumerate(open(sys.argv[1], encoding="utf-8"), 1):
    line = raw.rstrip("\n")
    if line.startswith("#"):
        continue
    if not line.strip():
        if cur:
            blocks.append(cur)
        cur = {}
        continue
    key, sep, value = line.partition(":")
    if not sep or key not in ("file", "tests", "from", "to") or key in cur:
        sys.exit(f"{sys.argv[1]}:{n}: expected one 'file:', 'tests:', 'from:' or 'to:' line, got: {line}")
    cur[key] = value.strip()
if cur:
    blocks.append(cur)
for b in blocks:
    missing = [k for k in ("file", "tests", "from", "to") if k not in b]
    if missing:
        sys.exit(f"{sys.argv[1]}: a mutant of {b.get('file', '?')} lacks {', '.join(missing)}")
    if any("\t" in v for v in b.values()):
        sys.exit(f"{sys.argv[1]}: a mutant of {b['file']} holds a tab")
    print("\t".join(b[k] for k in ("file", "tests", "from", "to")))
PY
}
mapfile -t mutants < <(parse_list "$list") || die "cannot read $list"
[ "${#mutants[@]}" -gt 0 ] || die "no mutants in $list"

# 1. The scratch copy: files that differ are copied (a fresh mtime, so that the build sees
# them), files that are gone are removed.
echo "syncing $root into $tree"
(cd "$root" && git ls-files -z --cached --others --exclude-standard) |
  python3 -c '
import filecmp, os, shutil, sys
root, tree = sys.argv[1], sys.argv[2]
files = {f for f in sys.stdin.read().split("\0") if f and os.path.isfile(os.path.join(root, f))}
copied = 0
for f in sorted(files):
    src, dst = os.path.join(root, f), os.path.join(tree, f)
    if os.path.isfile(dst) and filecmp.cmp(src, dst, shallow=False):
        continue
    os.makedirs(os.path.dirname(dst), exist_ok=True)
    shutil.copyfile(src, dst)
    shutil.copymode(src, dst)
    copied += 1
removed = 0
for base, dirs, names in os.walk(tree):
    for n in names:
        rel = os.path.relpath(os.path.join(base, n), tree)
        if rel not in files:
            os.remove(os.path.join(base, n))
            removed += 1
print(f"  {copied} file(s) copied, {removed} removed")
' "$root" "$tree"

nice -n 5 cmake -S "$tree" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DUAMPC_BUILD_BENCH=OFF >"$dir/logs/configure.log" 2>&1 ||
  die "configuring the copy failed: $dir/logs/configure.log"

# The build targets a regex needs: uampc and every test executable it names.
targets_for() {
  local regex=$1 t=(uampc) src name
  for src in "$tree"/tests/test_*.cpp; do
    name=$(basename "$src" .cpp)
    if printf '%s:\n' "$name" | grep -qE "$regex"; then t+=("$name"); fi
  done
  echo "${t[@]}"
}

build_targets() {  # targets... ; log on stdout
  # shellcheck disable=SC2068
  nice -n 5 cmake --build "$build" -j "$jobs" --target $@ 2>&1
}

run_tests() {  # regex ; log on stdout, status of ctest
  nice -n 5 ctest --test-dir "$build" -j "$jobs" --timeout "$timeout" -R "$1" --output-on-failure 2>&1
}

# 2. The unmutated copy must pass what the mutants select, or a kill means nothing.
selected() {
  local i=0 m
  for m in "${mutants[@]}"; do
    i=$((i + 1))
    if [ -z "$only" ] || [[ ",$only," == *",$i,"* ]]; then echo "$i"; fi
  done
}
mapfile -t chosen < <(selected)
[ "${#chosen[@]}" -gt 0 ] || die "--only $only selects no mutant (the list has ${#mutants[@]})"
if [ "$baseline" -eq 1 ]; then
  union=
  for i in "${chosen[@]}"; do
    IFS=$'\t' read -r _ tests _ _ <<<"${mutants[$((i - 1))]}"
    union+="${union:+|}$tests"
  done
  echo "baseline: building and testing the unmutated copy"
  # shellcheck disable=SC2046
  build_targets $(targets_for "$union") >"$dir/logs/baseline.log" || die "the unmutated copy does not build: $dir/logs/baseline.log"
  run_tests "$union" >>"$dir/logs/baseline.log" || die "the unmutated copy fails its tests: $dir/logs/baseline.log"
fi

# 3. The mutants.
current=
restore() {
  if [ -n "$current" ]; then
    cp "$dir/original" "$tree/$current"  # a fresh mtime: the next build recompiles it
    current=
  fi
}
trap 'restore' EXIT
trap 'restore; exit 130' INT TERM

results=$dir/results.tsv
printf 'n\tfile\tmutation\tresult\tkilled by\n' >"$results"
for i in "${chosen[@]}"; do
  IFS=$'\t' read -r file tests from to <<<"${mutants[$((i - 1))]}"
  log=$dir/logs/mutant-$i.log
  start=$SECONDS
  result= by=
  if [ ! -f "$tree/$file" ]; then
    result=bad by="no file $file"
  else
    cp "$tree/$file" "$dir/original"
    if python3 - "$tree/$file" "$from" "$to" <<'PY'
import sys
path, old, new = sys.argv[1:]
text = open(path, encoding="utf-8").read()
if text.count(old) != 1:
    sys.exit(1)
open(path, "w", encoding="utf-8").write(text.replace(old, new))
PY
    then
      current=$file
      # shellcheck disable=SC2046
      if ! build_targets $(targets_for "$tests") >"$log"; then
        result=build-failed
      elif run_tests "$tests" >>"$log"; then
        result=survived
        if grep -q "No tests were found" "$log"; then result=bad by="the regex selects no test"; fi
      else
        result=killed
        # The failing tests, from ctest's closing list ("  12 - name (Failed)").
        by=$(sed -n '/The following tests FAILED/,$p' "$log" | sed -n 's/^[[:space:]]*[0-9]* - \(.*\) (.*)$/\1/p' |
          head -n 3 | paste -sd ';' -)
        [ -n "$by" ] || by="(see $log)"
      fi
      restore
    else
      result=bad by="the text does not occur exactly once"
    fi
  fi
  printf '%s\t%s\t%s -> %s\t%s\t%s\n' "$i" "$file" "$from" "$to" "$result" "$by" >>"$results"
  printf '[%2d/%d] %-12s %s (%ds)\n' "$i" "${#mutants[@]}" "$result" "$file" $((SECONDS - start))
done

# 4. Summary.
echo
python3 - "$results" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1], encoding="utf-8"), delimiter="\t", quoting=csv.QUOTE_NONE))
def short(s, n):
    return s if len(s) <= n else s[: n - 3] + "..."
print(f"{'n':>3}  {'file':<34} {'result':<12} {'mutation / killed by'}")
for r in rows:
    print(f"{r['n']:>3}  {r['file']:<34} {r['result']:<12} {short(r['mutation'], 110)}")
    if r["killed by"]:
        print(f"{'':>3}  {'':<34} {'':<12} by {short(r['killed by'], 110)}")
count = {k: sum(r["result"] == k for r in rows) for k in ("killed", "survived", "build-failed", "bad")}
scored = count["killed"] + count["survived"]
rate = f"{100.0 * count['killed'] / scored:.1f}%" if scored else "n/a"
print(f"\n{count['killed']} killed, {count['survived']} survived, {count['build-failed']} failed to build, "
      f"{count['bad']} bad; kill rate {count['killed']}/{scored} = {rate} (build failures not counted)")
PY
echo "results: $results, logs: $dir/logs/"
! grep -q $'\tsurvived\t' "$results"
