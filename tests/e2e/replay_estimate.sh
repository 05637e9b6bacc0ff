# A replayed human reproduces the generator's run exactly; `uampc estimate` recovers mu
# and Sigma of a long generated human within sampling error.
source "$(dirname "$0")/lib/common.bash" "$@"
cfg=$(small_config)

"$UAMPC" run "$cfg" --set output.per_step=true --out "$TMP/gen" --quiet >/dev/null
human=$TMP/gen/steps/point000_trial00000_human.csv
[ -f "$human" ] || fail "no human file written beside the per-step files"
head -n 1 "$human" | grep -qx 't,hx,hy,hz' || fail "human file header"
"$UAMPC" run "$cfg" --set "human.replay=$human" --out "$TMP/replay" --quiet >/dev/null
gen=$(sed -n 2p "$TMP/gen/table.csv" | cut -d, -f5,6)
rep=$(sed -n 2p "$TMP/replay/table.csv" | cut -d, -f5,6)
[ "$gen" = "$rep" ] || fail "replay costs $rep differ from the generator's $gen"

# A long human path with known mu and Sigma, made independently of uampc's sampler.
/usr/bin/python3 - "$TMP" <<'PY'
import sys, numpy as np
out = sys.argv[1]
rng = np.random.default_rng(5)
n = 40000
mu = np.array([0.005, -0.002, 0.001])
L = np.array([[0.02, 0, 0], [0.005, 0.01, 0], [0.0, -0.004, 0.015]])
w = mu + rng.standard_normal((n, 3)) @ L.T
t = np.arange(n + 1)
nominal = np.zeros((n + 1, 6))
nominal[:, 0] = 0.01 * t
nominal[:, 2] = 0.8
for name, h in (("rw", np.vstack([np.zeros(3), np.cumsum(w, axis=0)])),
                ("off", np.vstack([w[:1], w]))):
    held = nominal.copy()
    held[:, :3] += h
    for fname, arr in ((f"{out}/nominal_{name}.csv", nominal), (f"{out}/held_{name}.csv", held)):
        with open(fname, "w") as f:
            f.write("t,x,y,z,roll,pitch,yaw\n")
            for i, row in enumerate(arr):
                f.write(f"{i}," + ",".join(repr(float(v)) for v in row) + "\n")
    # sample moments of what the estimator should see, and their standard errors
    x = np.diff(h, axis=0) if name == "rw" else h
    np.savetxt(f"{out}/truth_{name}.txt", np.concatenate([mu, (L @ L.T).ravel()]))
PY
for name in rw off; do
  process=random_walk
  [ $name = off ] && process=offset
  "$UAMPC" estimate --nominal "$TMP/nominal_$name.csv" --human "$TMP/held_$name.csv" --process $process \
    --output "$TMP/est_$name.yaml" || fail "estimate ($process) failed"
  /usr/bin/python3 - "$TMP/est_$name.yaml" "$TMP/truth_$name.txt" $process <<'PY' || fail "estimate ($process) off"
import sys, numpy as np, re
text = open(sys.argv[1]).read()
truth = np.loadtxt(sys.argv[2])
nums = lambda key: np.array([float(v) for v in re.findall(r"[-+0-9.eE]+", text.split(key + ":")[1].split("\n" if key == "mu" else "#")[0])])
mu = nums("mu")[:3]
cov = nums("covariance")[:9]
mu_t, cov_t = truth[:3], truth[3:].reshape(3, 3)
n = 40000
se_mu = np.sqrt(np.diag(cov_t) / n)
# se of a covariance entry: sqrt((S_ii S_jj + S_ij^2) / n) for Gaussian data
se_cov = np.sqrt((np.outer(np.diag(cov_t), np.diag(cov_t)) + cov_t ** 2) / n)
ok = np.all(np.abs(mu - mu_t) < 4 * se_mu) and np.all(np.abs(cov.reshape(3, 3) - cov_t) < 4 * se_cov)
print(sys.argv[3], "mu", mu, "truth", mu_t, "ok" if ok else "FAILED")
sys.exit(0 if ok else 1)
PY
done
# The output is a `human:` section: appended to a config without one, it is that config's
# human model, to the last digit.
grep -vx 'human:' "$cfg" | grep -v '^  mu:\|^  stddev:' >"$TMP/cfg/pasted.yaml"
grep -q '^human:\|^  mu:' "$TMP/cfg/pasted.yaml" && fail "the config to paste into still has a human section"
cat "$TMP/est_rw.yaml" >>"$TMP/cfg/pasted.yaml"
"$UAMPC" validate "$TMP/cfg/pasted.yaml" >"$TMP/pasted.txt" 2>&1 || fail "a config with the estimate appended: $(cat "$TMP/pasted.txt")"
grep -q "^  mu: \[$(sed -n 's/^  mu: \[\(.*\)\]$/\1/p' "$TMP/est_rw.yaml")\]" "$TMP/pasted.txt" ||
  fail "validate does not show the estimated mu: $(grep 'mu:' "$TMP/pasted.txt") against $(grep 'mu:' "$TMP/est_rw.yaml")"

# Finite values whose offsets, increments or moments overflow: exit 2 naming the file and
# the row, and no fragment written (a `-nan` in it would only fail later, in the config).
printf 't,x,y,z,roll,pitch,yaw\n0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n2,0,0,0,0,0,0\n' >"$TMP/flat.csv"
printf 't,x,y,z,roll,pitch,yaw\n0,0,0,0,0,0,0\n1,1e308,0,0,0,0,0\n2,-1e308,0,0,0,0,0\n' >"$TMP/swing.csv"
printf 't,x,y,z,roll,pitch,yaw\n0,1e308,0,0,0,0,0\n1,-1e308,0,0,0,0,0\n2,0,0,0,0,0,0\n' >"$TMP/far.csv"
expect_error 2 "$TMP/swing.csv:4 (t = 2, nominal $TMP/flat.csv:4): the increment of the human offset overflows" \
  "$UAMPC" estimate --nominal "$TMP/flat.csv" --human "$TMP/swing.csv" --output "$TMP/never.yaml"
expect_error 2 "$TMP/far.csv:3 (t = 1, nominal $TMP/swing.csv:3): the human offset D'(r~ - r) overflows" \
  "$UAMPC" estimate --nominal "$TMP/swing.csv" --human "$TMP/far.csv" --process offset --output "$TMP/never.yaml"
printf 't,x,y,z,roll,pitch,yaw\n0,1e308,0,0,0,0,0\n1,1e308,0,0,0,0,0\n2,0,0,0,0,0,0\n' >"$TMP/high.csv"
expect_error 2 "$TMP/high.csv:3 (t = 1, nominal $TMP/flat.csv:3): the sum of the samples for mu overflows" \
  "$UAMPC" estimate --nominal "$TMP/flat.csv" --human "$TMP/high.csv" --process offset --output "$TMP/never.yaml"
printf 't,x,y,z,roll,pitch,yaw\n0,1e300,0,0,0,0,0\n1,-1e300,0,0,0,0,0\n2,0,0,0,0,0,0\n' >"$TMP/wide.csv"
expect_error 2 "$TMP/wide.csv:2 (t = 0, nominal $TMP/flat.csv:2): the covariance of the samples overflows" \
  "$UAMPC" estimate --nominal "$TMP/flat.csv" --human "$TMP/wide.csv" --process offset
[ -e "$TMP/never.yaml" ] && fail "estimate wrote $TMP/never.yaml from an overflowing input"
finish
