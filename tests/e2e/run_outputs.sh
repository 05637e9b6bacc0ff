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
# The parts of the cost: the table's means are the means of trials.csv's columns (to
# 1e-12 relative: Welford folded in blocks against a plain sum), paired ones included.
/usr/bin/python3 - "$TMP/mc/table.csv" "$TMP/mc/trials.csv" <<'PY' || fail "part means of table.csv and trials.csv disagree"
import csv, math, sys
table = list(csv.DictReader(open(sys.argv[1], newline="")))
trials = list(csv.DictReader(open(sys.argv[2], newline="")))
assert len(table) == 1 and len(trials) == 70, (len(table), len(trials))
row = table[0]
def mean(values):
    values = list(values)
    return math.fsum(values) / len(values)
checked = 0
for part in ("tracking", "effort", "max_position_error", "rms_position_error", "rms_orientation_error"):
    for c in ("bhu", "nbhu"):
        want = mean(float(t[f"{c}_{part}"]) for t in trials)
        got = float(row[f"{c}_{part}_mean"])
        assert math.isclose(got, want, rel_tol=1e-12), (c, part, got, want)
        lo, hi = float(row[f"{c}_{part}_median_ci95_lo"]), float(row[f"{c}_{part}_median_ci95_hi"])
        assert lo <= float(row[f"{c}_{part}_median"]) <= hi, (c, part, lo, hi)
        checked += 1
    if part in ("tracking", "effort"):
        want = mean(float(t[f"nbhu_{part}"]) - float(t[f"bhu_{part}"]) for t in trials)
        got = float(row[f"diff_{part}_mean"])
        assert math.isclose(got, want, rel_tol=1e-12), (part, got, want)
        checked += 1
    else:
        assert f"diff_{part}_mean" not in row, part
# tracking + effort is the cost
for c in ("bhu", "nbhu"):
    assert math.isclose(float(row[f"{c}_tracking_mean"]) + float(row[f"{c}_effort_mean"]), float(row[c]), rel_tol=1e-12)
assert checked == 12, checked
PY
cmp -s "$TMP/mc/table.csv" "$TMP/mc1/table.csv" || fail "Monte Carlo table differs with 1 thread"
cmp -s "$TMP/mc/trials.csv" "$TMP/mc1/trials.csv" || fail "trials.csv differs with 1 thread"

"$UAMPC" run "$cfg" --set output.per_step=true --out "$TMP/steps" --quiet >/dev/null
f=$TMP/steps/steps/point000_trial00000_bhu.csv
[ -f "$f" ] || fail "no per-step file $f"
[ "$(wc -l <"$f")" -eq 401 ] || fail "per-step file should have 400 rows"
head -n 1 "$f" | grep -q '^t,x,y,z,roll,pitch,yaw,.*,stage_cost,cumulative_cost,stage_tracking,stage_effort$' ||
  fail "per-step header"
# Per step, tracking + effort is the stage cost; over the run, they are the table's parts.
awk -F, -v table="$(sed -n 2p "$TMP/steps/table.csv")" -v header="$(head -n 1 "$TMP/steps/table.csv")" '
  BEGIN { n = split(header, h, ","); split(table, v, ",")
          for (i = 1; i <= n; i++) { if (h[i] == "bhu_tracking_mean") tm = v[i]; if (h[i] == "bhu_effort_mean") em = v[i] } }
  NR > 1 { d = $(NF-1) + $NF - $(NF-3); if (d > 1e-9 * $(NF-3) || -d > 1e-9 * $(NF-3)) bad = 1; t += $(NF-1); e += $NF }
  END { if (bad || tm == "" || (t - tm) > 1e-9 * tm || (tm - t) > 1e-9 * tm || (e - em) > 1e-9 * em || (em - e) > 1e-9 * em) exit 1 }
' "$f" || fail "per-step stage_tracking/stage_effort disagree with stage_cost or the table"
last=$(tail -n 1 "$f" | awk -F, '{ print $(NF-2) }')  # cumulative_cost
total=$(sed -n 2p "$TMP/steps/table.csv" | cut -d, -f5)
[ "$last" = "$total" ] || fail "cumulative cost $last != table total $total"
# The output-size estimate behind the limits (docs/outputs.md) against the files a run
# writes: 40000 trials of this config are refused (more than 100 000 files) with their
# estimated size, which must be 40000 times one trial's per-step files within 15%.
actual=$(cat "$TMP/steps/steps/"*.csv | wc -c)
msg=$("$UAMPC" run "$cfg" --set output.per_step=true --trials 40000 --out "$TMP/never" --quiet 2>&1 >/dev/null || true)
check_estimate "$msg" "$actual" 40000
[ ! -e "$TMP/never" ] || fail "output written for a refused run"

# no temporary files left behind
[ -z "$(find "$TMP" -name '.*.tmp.*')" ] || fail "temporary files left: $(find "$TMP" -name '.*.tmp.*')"
finish
