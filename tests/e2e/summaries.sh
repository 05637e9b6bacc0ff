# The experiment summaries (scripts/pose_summary.py, scripts/risk_summary.py) on synthetic
# outputs with known answers: pooled intervals over grid points treat the trial indices
# as clusters, since every index replays one human draw at every point.
source "$(dirname "$0")/lib/common.bash" "$@"
PY=/usr/bin/python3

# Two grid points whose trials repeat exactly (a perfectly correlated pair of points). The
# pooled interval of a mean must then be the interval of one point's trials, not one that
# is sqrt(2) narrower as if the 2 x 40 trials were independent.
out=$TMP/pose
mkdir -p "$out"
printf 'controllers: [bhu_pred, bhu_manip]\nbaseline: bhu_manip\n' >"$out/manifest.yaml"
{
  echo "point,trajectory,Q,q,trial,bhu_pred,bhu_manip,diff"
  for p in 0 1; do
    for t in $(seq 0 39); do
      a=$((1000 + (t * 37) % 101))
      b=$((1000 + (t * 53) % 97))
      echo "$p,A,$((10000 / (p + 1))),1,$t,$a,$b,$((b - a))"
    done
  done
} >"$out/trials.csv"
sum=$("$PY" "$SRC/scripts/pose_summary.py" "$out" 2>&1) || fail "pose_summary.py failed: $sum"
pooled=$(grep '^| bhu_pred vs bhu_manip |' <<<"$sum" | head -n 1 | awk -F'|' '{ print $5 }')
point0=$(grep '^| A Q=10000 q=1 |' <<<"$sum" | awk -F'|' '{ print $6 }')
[ -n "$pooled" ] && [ "$pooled" = "$point0" ] ||
  fail "pooled mean difference interval '$pooled' is not one point's '$point0' for repeated trials"
# The pooled win fraction's interval is as wide as one point's t interval over 40 values.
wins=$(grep '^| bhu_pred vs bhu_manip |' <<<"$sum" | head -n 1 | awk -F'|' '{ print $3 }')
# one_point_ci TIE: the t interval of the win indicator over point 0's 40 trials (a tie
# counting TIE).
one_point_ci() {
  "$PY" - "$out/trials.csv" "$1" <<'PY'
import csv, math, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if r["point"] == "0"]
tie = float(sys.argv[2])
w = [1.0 if float(r["bhu_pred"]) < float(r["bhu_manip"]) else tie if r["bhu_pred"] == r["bhu_manip"] else 0.0
     for r in rows]
n = len(w); m = sum(w) / n
sd = math.sqrt(sum((x - m) ** 2 for x in w) / (n - 1))
z = 1.959963984540054
t = z + (z ** 3 + z) / 4 / (n - 1) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / 96 / (n - 1) ** 2
print(f"{m:.3f} [{m - t * sd / math.sqrt(n):.3f}, {m + t * sd / math.sqrt(n):.3f}]")
PY
}
want=$(one_point_ci 0)
[ "$(echo $wins)" = "$want" ] || fail "pooled win fraction '$wins', one point's t interval gives '$want'"

# risk_summary.py: the same construction over q = 1 and 2 (both Q, one trajectory); by q,
# the win fraction against nbhu is the count of wins, and its interval a cluster t
# interval (ties count one half); a trial flagged unreachable is counted.
out=$TMP/risk
mkdir -p "$out"
printf 'controllers: [nbhu, bhu]\nbaseline: nbhu\n' >"$out/manifest.yaml"
printf 'trajectory,Q,q,trials\nA,10000,1,40\nA,5000,1,40\nA,10000,2,40\nA,5000,2,40\n' >"$out/table.csv"
{
  echo "point,trajectory,Q,q,trial,nbhu,bhu,diff_bhu,nbhu_unreachable,bhu_unreachable"
  for p in 0 1 2 3; do
    for t in $(seq 0 39); do
      a=$((1000 + (t * 37) % 101))
      b=$((1000 + (t * 53) % 97))
      u=$([ "$t" -eq 3 ] && echo 1 || echo 0)
      echo "$p,A,x,x,$t,$b,$a,$((b - a)),0,$u"
    done
  done
} >"$out/trials.csv"
sum=$("$PY" "$SRC/scripts/risk_summary.py" "$out" 2>&1) || fail "risk_summary.py failed: $sum"
out=$TMP/pose  # the same trials, ties counting one half as risk_summary counts them
want=$(one_point_ci 0.5)
row=$(grep '^| 1 | bhu |' <<<"$sum") || fail "no by-q row for bhu at q = 1: $sum"
wins=$(awk -F'|' '{ print $5 }' <<<"$row")
[ "$(echo $wins)" = "$want" ] || fail "risk_summary win fraction '$wins', one point's t interval gives '$want'"
[ "$(awk -F'|' '{ print $6 }' <<<"$row" | tr -d ' ')" = "0.025" ] || fail "unreachable fraction: $row"
expect_error 2 "not found" "$PY" "$SRC/scripts/risk_summary.py" "$TMP/nowhere"
finish
