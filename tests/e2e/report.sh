# scripts/report.py on real `uampc run` outputs: the sections and figures of one run and of
# two side by side, the config differences, the trials it traces (and only their per-step
# files read), the plant's measures and diagnostics, the same bytes twice, and clear
# failures. tests/e2e/report_browser.sh opens the reports in Chromium.
source "$(dirname "$0")/lib/common.bash" "$@"
REPORT=$SRC/scripts/report.py
PY=python3
[ -x /usr/bin/python3 ] && PY=/usr/bin/python3

# meta NAME FILE: the content of <meta name="NAME" content="...">.
meta() { sed -n "s/.*<meta name=\"$1\" content=\"\([^\"]*\)\".*/\1/p" "$2"; }
has_figures() {
  local file=$1
  shift
  local names
  names=" $(meta uampc-report-figures "$file") "
  for f in "$@"; do
    [[ "$names" == *" $f "* ]] || fail "$file: figure $f missing (has$names)"
  done
}

# Table I on a 2 x 2 grid, 50 short trials per point (enough for the one-draw figures),
# per-step and per-trial output.
small=(--set 'sweep={trajectory: [A, B], human.scale: [1, 2]}'
       --set output.per_step=true --set output.trials=true --trials 50 --quiet)
a=$TMP/a
"$UAMPC" run "$SRC/configs/table1.yaml" "${small[@]}" --out "$a" >/dev/null || fail "run a failed"
out=$("$PY" "$REPORT" "$a") || fail "report.py failed on $a"
[ "$out" = "$a.html" ] || fail "report.py printed '$out', wanted the default $a.html"
html=$a.html
[ -s "$html" ] || fail "no $html"
# The Fig. 3 point of each trajectory (A and B at Q = 10000, q = 1: points 0 and 2) at trial 0,
# and the costliest trial.
has_figures "$html" compared table1 one_draw distributions trace-p000-t00000 trace-p002-t00000
[ "$(meta uampc-report-figures "$html" | wc -w)" -eq 7 ] || fail "7 figures wanted: $(meta uampc-report-figures "$html")"
for section in experiment table baseline paper one-draw distributions traces measures; do
  grep -q "<section id=\"$section\">" "$html" || fail "no section $section"
done
grep -q '<section id="differences">' "$html" && fail "a config difference section for one run"
grep -q 'table class="sortable" id="r0-table"' "$html" || fail "no sortable table"
# Every row of table.csv, every manifest key, the resolved config, comparison.md.
[ "$(sed -n '/id="r0-table"/,/<\/tbody>/p' "$html" | grep -c '^<tr><td')" -eq 4 ] || fail "the key table has not 4 rows"
# Every mean and paired difference with its interval: 4 rows x (2 controllers + 1 compared).
[ "$(sed -n '/id="r0-table"/,/<\/tbody>/p' "$html" | grep -o '<span class="ci">\[[-0-9.e+]*, [-0-9.e+]*\]</span>' | wc -l)" -eq 12 ] ||
  fail "the key table lacks intervals"
for key in format uampc command argv seed_rule grid_points controllers baseline wall_seconds reference; do
  grep -q "<tr><th>$key</th>" "$html" || fail "manifest key $key not shown"
done
grep -q 'resolved config (' "$html" || fail "no resolved config"
grep -qF "<tr><th>argv</th><td><code>$UAMPC run $SRC/configs/table1.yaml --set &#x27;sweep={trajectory: [A, B], human.scale: [1, 2]}&#x27; --set" "$html" ||
  fail "argv not shown as a command line"
# Keys a later manifest may add are shown as they are, nested maps as tables, long ones folded.
cp "$a/manifest.yaml" "$TMP/manifest.yaml"
{
  echo "host: build-host-17"
  echo "inputs: {config: {path: table1.yaml, sha256: 0123abcd}}"
  echo "outputs:"
  for i in $(seq 1 20); do echo "  f$i.csv: digest$i"; done
} >>"$a/manifest.yaml"
"$PY" "$REPORT" "$a" --trace 0:0 --out "$TMP/ext.html" >/dev/null || fail "report.py failed on an extended manifest"
grep -q '<tr><th>host</th><td><code>build-host-17</code>' "$TMP/ext.html" || fail "manifest key host not shown"
grep -q '<tr><th>sha256</th><td><code>0123abcd</code>' "$TMP/ext.html" || fail "a nested manifest map not shown"
grep -q '<tr><th>outputs</th><td><details><summary>20 entries</summary>.*<th>f20.csv</th><td><code>digest20' \
  "$TMP/ext.html" || fail "a long manifest map not folded with all its entries"
cp "$TMP/manifest.yaml" "$a/manifest.yaml"
grep -q 'claim' "$html" || fail "comparison.md not shown"
# Self-contained: no file or address fetched, no external script or style.
grep -Eiq '<(script|img|link|iframe)[^>]* (src|href)=' "$html" && fail "an external resource in $html"
grep -Eo '(src|href)="[^"#][^"]*"' "$html" | grep -v '^href="#' && fail "a link out of $html"
# --trace chooses the trials; one without its files is refused before anything is written.
"$PY" "$REPORT" "$a" --trace 3:7 --out "$TMP/t.html" >/dev/null || fail "--trace 3:7 failed"
has_figures "$TMP/t.html" trace-p003-t00007
[ "$(meta uampc-report-traces "$TMP/t.html" | wc -w)" -eq 3 ] || fail "--trace 3:7 traced more than its files"
expect_error 2 "--trace 4:0: $a has grid points 0..3" "$PY" "$REPORT" "$a" --trace 4:0 --out "$TMP/x.html"
expect_error 2 "point003_trial00050_bhu.csv: no such file" "$PY" "$REPORT" "$a" --trace 3:50 --out "$TMP/x.html"
expect_error 2 "expected POINT:TRIAL" "$PY" "$REPORT" "$a" --trace 3 --out "$TMP/x.html"
[ -e "$TMP/x.html" ] && fail "a refused report was written"

# The traced files are named, and no other per-step file is read: replace every other one
# with garbage and the report is the same, byte for byte.
traced=$(meta uampc-report-traces "$html")
[ "$(wc -w <<<"$traced")" -eq 9 ] || fail "3 trials x 3 files traced wanted: $traced"
cp "$html" "$TMP/first.html"
n=0
for f in "$a"/steps/*.csv; do
  rel=steps/$(basename "$f")
  [[ " $traced " == *" $rel "* ]] && continue
  echo "not,a,step,file" >"$f"
  n=$((n + 1))
done
[ "$n" -eq $((4 * 50 * 3 - 9)) ] || fail "corrupted $n per-step files"
"$PY" "$REPORT" "$a" >/dev/null || fail "report.py read a per-step file it does not trace"
cmp -s "$html" "$TMP/first.html" || fail "the report changed when untraced per-step files did"
# A traced file that is broken is an error naming it.
first=$(awk '{print $1}' <<<"$traced")
cp "$a/$first" "$TMP/keep.csv"
echo "t,x" >"$a/$first"
expect_error 1 "$first:1: missing column(s)" "$PY" "$REPORT" "$a"
cp "$TMP/keep.csv" "$a/$first"

# Two runs: the same grid under the physical limits with the constrained MPC.
b=$TMP/b
"$UAMPC" run "$SRC/configs/table1_limits.yaml" "${small[@]}" --out "$b" >/dev/null || fail "run b failed"
"$PY" "$REPORT" "paper=$a" "limits=$b" --out "$TMP/two.html" >/dev/null || fail "two-run report failed"
two=$TMP/two.html
grep -q '<section id="differences">' "$two" || fail "no config difference section"
diff_table=$(sed -n '/id="config-diff"/,/<\/table>/p' "$two")
grep -q '<td class="key">robot.limits</td><td>ignore</td><td>enforce</td>' <<<"$diff_table" ||
  fail "robot.limits not among the differences"
grep -q '<td class="key">controllers.bhu.kind</td><td>ua_dare</td><td>ua_mpc_box</td>' <<<"$diff_table" ||
  fail "the controllers' kind not among the differences"
grep -q '<td class="key">seed</td>' <<<"$diff_table" && fail "seed listed as a difference"
has_figures "$two" runs compared table1 one_draw distributions
[ "$(meta uampc-report-figures "$two" | tr ' ' '\n' | grep -c '^compared$')" -eq 2 ] || fail "not one compared figure per run"
grep -q '<h3>paper</h3>' "$two" && grep -q '<h3>limits</h3>' "$two" || fail "the runs' labels not shown"
expect_error 2 "--out FILE is needed for several runs" "$PY" "$REPORT" "$a" "$b"
expect_error 2 "label(s) x given twice" "$PY" "$REPORT" "x=$a" "x=$b" --out "$TMP/x.html"
expect_error 2 "inside the output directory" "$PY" "$REPORT" "$a" --out "$a/report.html"
expect_error 2 "$TMP/none: no such directory" "$PY" "$REPORT" "$TMP/none"

# A run without per-step or per-trial output, and a malformed table.
c=$TMP/c
"$UAMPC" run "$SRC/configs/table1.yaml" --set output.per_step=false --out "$c" --quiet >/dev/null || fail "run c failed"
"$PY" "$REPORT" "$c" >/dev/null || fail "report.py failed without per-step files"
grep -q 'the run wrote no per-step files (output.per_step: false)' "$c.html" || fail "no note on the missing traces"
grep -q 'no trials.csv (output.trials: false)' "$c.html" || fail "no note on the missing trials"
has_figures "$c.html" compared table1
sed -i '1s/,nbhu,/,nbhu_cost,/' "$c/table.csv"
expect_error 1 "table.csv:1: no mean-cost column for controller(s) nbhu" "$PY" "$REPORT" "$c"

# The MuJoCo plant with the spring coupling: its measures and per-step diagnostics.
m=$TMP/m
"$UAMPC" run "$SRC/configs/physics.yaml" --set 'sweep={human.scale: [1, 2]}' \
  --set output.per_step=true --set output.trials=true --trials 3 --out "$m" --quiet >/dev/null || fail "mujoco run failed"
"$PY" "$REPORT" "$m" >/dev/null || fail "report.py failed on the MuJoCo run"
has_figures "$m.html" measures trace-p000-t00000
for x in interaction_rms human_work torque_rms; do
  grep -q "BHU $x" "$m.html" || fail "measure $x not in the measures table"
done
grep -q 'diagnostics: servo_torque, servo_error, force_ratio, interaction_x' "$m.html" ||
  fail "the plant's diagnostics not traced"
finish
