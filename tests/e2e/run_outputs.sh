# uampc run end to end: table shape, reproducible bytes, thread independence, certainty
# equivalence, per-step and trial outputs.
source "$(dirname "$0")/lib/common.bash" "$@"
cfg=$(small_config)

"$UAMPC" run "$cfg" --set 'sweep={trajectory: [A, B], controller.Q: [10000, 5000]}' --out "$TMP/a" --quiet >/dev/null
table=$TMP/a/table.csv
[ -f "$table" ] || fail "no table.csv"
header=$(head -n 1 "$table")
[[ "$header" == trajectory,Q,q,trials,bhu,nbhu,ratio,diff,* ]] || fail "table header: $header"
[ "$(wc -l <"$table")" -eq 5 ] || fail "table should have 4 rows: $(cat "$table")"
[ "$(sed -n 2p "$table" | cut -d, -f1-3)" = "A,10000,1" ] || fail "first row labels: $(sed -n 2p "$table")"
[ "$(sed -n 3p "$table" | cut -d, -f1-3)" = "A,5000,1" ] || fail "grid order (first axis outermost)"
[ -f "$TMP/a/manifest.yaml" ] || fail "no manifest"
grep -q "git_revision" "$TMP/a/manifest.yaml" || fail "manifest lacks git_revision"
grep -q "seed: 7" "$TMP/a/manifest.yaml" || fail "manifest lacks the seed"
# ratio = nbhu / bhu, bhu < nbhu for the paper's human
awk -F, 'NR>1 { r = $6 / $5; if ((r - $7) > 1e-12 * r || ($7 - r) > 1e-12 * r) exit 1 }' "$table" || fail "ratio column"

# Same config and seed: the same bytes, on any thread count.
"$UAMPC" run "$cfg" --set 'sweep={trajectory: [A, B], controller.Q: [10000, 5000]}' --out "$TMP/b" --threads 1 --quiet >/dev/null
cmp -s "$table" "$TMP/b/table.csv" || fail "threads 1 vs default differ"
"$UAMPC" run "$cfg" --set 'sweep={trajectory: [A, B], controller.Q: [10000, 5000]}' --out "$TMP/c" --threads 2 --quiet >/dev/null
cmp -s "$table" "$TMP/c/table.csv" || fail "threads 2 vs default differ"
# A different seed gives a different table.
"$UAMPC" run "$cfg" --set seed=8 --out "$TMP/d" --quiet >/dev/null
[ "$(sed -n 2p "$TMP/d/table.csv" | cut -d, -f5)" != "$(sed -n 2p "$table" | cut -d, -f5)" ] || fail "seed has no effect"

# Certainty equivalence: with mu = 0 BHU and N-BHU are the same controller, for any Sigma.
"$UAMPC" run "$cfg" --set 'human.mu=[0, 0, 0]' --set human.scale=4 --out "$TMP/mu0" --quiet >/dev/null
awk -F, 'NR>1 && $5 != $6 { exit 1 }' "$TMP/mu0/table.csv" || fail "mu = 0: bhu != nbhu: $(cat "$TMP/mu0/table.csv")"

# Monte Carlo: trials, per-trial output, per-step output.
"$UAMPC" run "$cfg" --trials 70 --set output.trials=true --set 'simulation.steps=50' \
  --set 'trajectories={A: '"$TMP"'/A50.csv}' --out "$TMP/mc" --quiet >/dev/null 2>"$TMP/mc.err" &&
  fail "a 401-row trajectory with steps 50 must be refused" || true
head -n 52 "$SRC/data/trajectories/A.csv" >"$TMP/A50.csv"
"$UAMPC" run "$cfg" --trials 70 --set output.trials=true --set simulation.steps=50 \
  --set "trajectories={A: $TMP/A50.csv}" --out "$TMP/mc" --quiet >/dev/null
[ "$(wc -l <"$TMP/mc/trials.csv")" -eq 71 ] || fail "trials.csv should have 70 rows"
[ "$(sed -n 2p "$TMP/mc/table.csv" | cut -d, -f4)" = 70 ] || fail "trials column"
mean=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "bhu") c = i; next } { s += $c } END { printf "%.6f", s / (NR-1) }' "$TMP/mc/trials.csv")
table_mean=$(awk -F, 'NR==2 { printf "%.6f", $5 }' "$TMP/mc/table.csv")
[ "$mean" = "$table_mean" ] || fail "mean of trials.csv ($mean) != table bhu ($table_mean)"
"$UAMPC" run "$cfg" --trials 70 --set output.trials=true --set simulation.steps=50 \
  --set "trajectories={A: $TMP/A50.csv}" --out "$TMP/mc1" --threads 1 --quiet >/dev/null
cmp -s "$TMP/mc/table.csv" "$TMP/mc1/table.csv" || fail "Monte Carlo table differs with 1 thread"
cmp -s "$TMP/mc/trials.csv" "$TMP/mc1/trials.csv" || fail "trials.csv differs with 1 thread"

"$UAMPC" run "$cfg" --set output.per_step=true --out "$TMP/steps" --quiet >/dev/null
f=$TMP/steps/steps/point000_trial00000_bhu.csv
[ -f "$f" ] || fail "no per-step file $f"
[ "$(wc -l <"$f")" -eq 401 ] || fail "per-step file should have 400 rows"
head -n 1 "$f" | grep -q '^t,x,y,z,roll,pitch,yaw,.*,stage_cost,cumulative_cost$' || fail "per-step header"
last=$(tail -n 1 "$f" | awk -F, '{ print $NF }')
total=$(sed -n 2p "$TMP/steps/table.csv" | cut -d, -f5)
[ "$last" = "$total" ] || fail "cumulative cost $last != table total $total"
# no temporary files left behind
[ -z "$(find "$TMP" -name '.*.tmp.*')" ] || fail "temporary files left: $(find "$TMP" -name '.*.tmp.*')"
finish
