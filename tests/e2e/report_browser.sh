# The reports of scripts/report.py in a real browser, Debian's headless Chromium
# (scripts/report_browser.py): a small run's report and a two-run comparison render with
# no console error and no request, every figure drawn, a screenshot that is not blank, and
# a sortable column that sorts on a click; the checker itself fails pages that break each
# of these. Skipped (exit 77, SKIP_RETURN_CODE in CMakeLists.txt) only without chromium.
source "$(dirname "$0")/lib/common.bash" "$@"
PY=python3
[ -x /usr/bin/python3 ] && PY=/usr/bin/python3
if ! command -v chromium >/dev/null 2>&1; then
  echo "SKIP: no chromium (Debian's package chromium; scripts/setup.sh installs it)"
  exit 77
fi
REPORT=$SRC/scripts/report.py
BROWSER=$SRC/scripts/report_browser.py

small=(--set 'sweep={trajectory: [A, B], human.scale: [1, 2]}'
       --set output.per_step=true --set output.trials=true --trials 50 --quiet)
"$UAMPC" run "$SRC/configs/table1.yaml" "${small[@]}" --out "$TMP/a" >/dev/null || fail "run a failed"
"$UAMPC" run "$SRC/configs/table1_limits.yaml" "${small[@]}" --out "$TMP/b" >/dev/null || fail "run b failed"
"$PY" "$REPORT" "$TMP/a" --out "$TMP/one.html" >/dev/null || fail "report of one run failed"
"$PY" "$REPORT" "paper=$TMP/a" "limits=$TMP/b" --out "$TMP/two.html" >/dev/null || fail "report of two runs failed"

# check REPORT FIGURES: the checker passes the page and took a screenshot.
check() {
  local out status=0
  out=$("$PY" "$BROWSER" "$1" --check --expect-figures "$2" --screenshot "$TMP/shot.png" 2>&1) || status=$?
  [ "$status" -eq 0 ] || fail "browser check of $1 (exit $status): $out"
  [ -s "$TMP/shot.png" ] || fail "no screenshot of $1"
  rm -f "$TMP/shot.png"
}
check "$TMP/one.html" compared,table1,one_draw,distributions,trace-p000-t00000,trace-p002-t00000
check "$TMP/two.html" runs,compared,table1,one_draw,distributions,trace-p000-t00000

# refused REPORT 'text': the checker fails the page, saying why.
refused() {
  local out status=0
  out=$("$PY" "$BROWSER" "$1" --check 2>&1) || status=$?
  [ "$status" -eq 1 ] || fail "the browser check passed a broken page $1 (exit $status)"
  [[ "$out" == *"$2"* ]] || fail "the check of $1 does not say '$2': $out"
}
one=$TMP/one.html
# The sorting script gone: the column does not sort.
sed 's/th.addEventListener(.click.*$//' "$one" >"$TMP/nosort.html"
refused "$TMP/nosort.html" "did not sort ascending"
# Numbers sorted as text (136557 before 17657).
sed 's/return isNaN(x) ? \[1, t\] : \[0, x\];/return [1, t];/' "$one" >"$TMP/textsort.html"
cmp -s "$one" "$TMP/textsort.html" && fail "the sort key of the page's script is no longer where this test edits it"
refused "$TMP/textsort.html" "did not sort ascending"
# A script that throws, and an image fetched from elsewhere.
sed 's|<body>|<body><script>throw new Error("boom")</script>|' "$one" >"$TMP/throws.html"
refused "$TMP/throws.html" "boom"
sed 's|<body>|<body><img src="file:///nonexistent/x.png">|' "$one" >"$TMP/fetches.html"
refused "$TMP/fetches.html" "network request: file:///nonexistent/x.png"
# A figure that draws nothing, and a blank page.
sed 's|<figure class="fig" data-figure="table1"><svg|<figure class="fig" data-figure="table1"><svg style="display:none"|' \
  "$one" >"$TMP/hidden.html"
refused "$TMP/hidden.html" "figure table1 not drawn"
printf '<!DOCTYPE html><html><body></body></html>\n' >"$TMP/blank.html"
refused "$TMP/blank.html" "the screenshot looks blank"
finish
