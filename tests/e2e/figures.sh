# scripts/figures.py on real `uampc run` outputs: Fig. 3 per trajectory, Table I beside the
# paper's, Monte Carlo distributions; valid PNG files; clear failures on missing inputs.
source "$(dirname "$0")/lib/common.bash" "$@"
FIG=$SRC/scripts/figures.py
# Debian's python3 has python3-matplotlib; the script also finds it from another python3.
PY=python3
[ -x /usr/bin/python3 ] && PY=/usr/bin/python3

# expect_png FILE: exists, nonzero size, starts with the 8-byte PNG signature.
expect_png() {
  if [ ! -s "$1" ]; then
    fail "missing or empty: $1"
    return
  fi
  local sig
  sig=$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')
  [ "$sig" = "89504e470d0a1a0a" ] || fail "not a PNG (signature $sig): $1"
}

# expect_listed OUTPUT FILE...: the script printed each file it wrote, and nothing else.
expect_listed() {
  local out=$1
  shift
  for f in "$@"; do
    grep -qxF "$f" <<<"$out" || fail "figures.py did not list $f: $out"
  done
  [ "$(grep -c . <<<"$out")" -eq $# ] || fail "figures.py listed $(grep -c . <<<"$out") files, wanted $#: $out"
}

# Table I, one trial per grid point, with per-step output.
out=$TMP/out
"$UAMPC" run "$SRC/configs/table1.yaml" --set output.per_step=true --out "$out" --quiet >/dev/null
[ -f "$out/table.csv" ] && [ -f "$out/comparison.csv" ] || fail "uampc run wrote no table.csv / comparison.csv"
listed=$("$PY" "$FIG" "$out") || fail "figures.py failed on $out"
expected=("$out/fig3_A.png" "$out/fig3_B.png" "$out/fig3_C.png" "$out/table1.png")
expect_listed "$listed" "${expected[@]}"
for f in "${expected[@]}"; do expect_png "$f"; done
[ ! -e "$out/distributions.png" ] || fail "distributions.png without trials.csv"

# --out elsewhere, paper values from --reference instead of comparison.csv.
listed=$("$PY" "$FIG" "$out" --reference "$SRC/data/paper/table1.csv" --out "$TMP/png" --figures table1) ||
  fail "figures.py --reference --out failed"
expect_listed "$listed" "$TMP/png/table1.png"
expect_png "$TMP/png/table1.png"

# Monte Carlo: per-trial output gives the distributions, the CIs give error bars.
mc=$TMP/mc
"$UAMPC" run "$SRC/configs/table1.yaml" --trials 8 --set output.trials=true --set output.per_step=true \
  --out "$mc" --quiet >/dev/null
[ "$(wc -l <"$mc/trials.csv")" -eq $((18 * 8 + 1)) ] || fail "trials.csv should have 144 rows"
listed=$("$PY" "$FIG" "$mc" --tau 0.1) || fail "figures.py failed on the Monte Carlo run"
expected=("$mc/fig3_A.png" "$mc/fig3_B.png" "$mc/fig3_C.png" "$mc/table1.png" "$mc/distributions.png")
expect_listed "$listed" "${expected[@]}"
for f in "${expected[@]}"; do expect_png "$f"; done
# The figures drawn into an output directory are its own: a new run replaces them with it.
"$UAMPC" run "$SRC/configs/table1.yaml" --out "$mc" --quiet >/dev/null || fail "a run into a drawn output failed"
ls "$mc"/*.png >/dev/null 2>&1 && fail "the figures of the previous run stayed: $(ls "$mc")"

# Three controllers, baseline nbhu, compared bhu and wrong (a bhu that believes the wrong
# human): a _c suffix on ratio, diff, diff_sd, ... since two are compared with the baseline.
three=$TMP/three
"$UAMPC" run "$SRC/configs/table1.yaml" --trials 3 --set output.trials=true --set output.per_step=true \
  --set 'sweep={trajectory: [A, B], human.scale: [1, 2]}' \
  --set 'controllers={bhu: {kind: ua_dare}, nbhu: {kind: ua_dare, belief: none}, wrong: {kind: ua_dare, belief: {mu: [0, 0, -0.004], stddev: [0.01, 0.01, 0.01]}}}' \
  --set baseline=nbhu --out "$three" --quiet >/dev/null || fail "three-controller run failed"
grep -qx 'controllers: \[bhu, nbhu, wrong\]' "$three/manifest.yaml" || fail "manifest.yaml does not list wrong"
head -1 "$three/table.csv" | grep -q '^trajectory,Q,q,trials,bhu,nbhu,wrong,ratio_bhu,diff_bhu,ratio_wrong,diff_wrong,' ||
  fail "table.csv columns not rewritten: $(head -1 "$three/table.csv")"
listed=$("$PY" "$FIG" "$three") || fail "figures.py failed on three controllers"
expected=("$three/fig3_A.png" "$three/fig3_B.png" "$three/table1.png" "$three/distributions.png")
expect_listed "$listed" "${expected[@]}"
for f in "${expected[@]}"; do expect_png "$f"; done

# A listed controller without its column or its step file: exit 1, naming file and controller.
cp "$three/manifest.yaml" "$TMP/manifest.yaml"
sed -i 's/^controllers: .*/controllers: [bhu, nbhu, wrong, ghost]/' "$three/manifest.yaml"
expect_error 1 "table.csv:1: no mean-cost column for controller(s) ghost" "$PY" "$FIG" "$three"
cp "$TMP/manifest.yaml" "$three/manifest.yaml"
cp "$three/trials.csv" "$TMP/trials.csv"
sed -i '1s/,wrong,/,wrong_cost,/' "$three/trials.csv"
expect_error 1 "trials.csv:1: no cost column for controller(s) wrong" "$PY" "$FIG" "$three" --figures distributions
cp "$TMP/trials.csv" "$three/trials.csv"
rm "$three/steps/point000_trial00000_wrong.csv"
expect_error 1 "$three/steps/point000_trial00000_wrong.csv: no such file; controller(s) wrong" \
  "$PY" "$FIG" "$three" --out "$TMP/three_png"
[ ! -e "$TMP/three_png" ] || fail "a failed run created its --out directory"

# Without per-step output Fig. 3 cannot be drawn: exit 2, naming the file and the key.
rm -rf "$out/steps" "$out"/*.png
expect_error 2 "output.per_step" "$PY" "$FIG" "$out"
expect_error 2 "point000_trial00000_bhu.csv" "$PY" "$FIG" "$out"
ls "$out"/*.png >/dev/null 2>&1 && fail "a failed run left PNG files behind"
# ... the other figures still can be asked for; a manifest without `controllers:` (older
# outputs) means bhu and nbhu with baseline nbhu.
sed -i '/^controllers:/d; /^baseline:/d' "$out/manifest.yaml"
listed=$("$PY" "$FIG" "$out" --figures table1) || fail "--figures table1 failed without steps"
expect_listed "$listed" "$out/table1.png"
expect_png "$out/table1.png"
expect_error 2 "output.trials" "$PY" "$FIG" "$out" --figures distributions

# Other missing inputs.
expect_error 2 "no such directory" "$PY" "$FIG" "$TMP/nowhere"
mkdir -p "$TMP/empty"
expect_error 2 "table.csv" "$PY" "$FIG" "$TMP/empty"
expect_error 2 "no such file" "$PY" "$FIG" "$mc" --reference "$TMP/none.csv"
expect_error 2 "unknown figure" "$PY" "$FIG" "$mc" --figures fig4

finish
