# The command line reads numbers with the config files' grammar (decimal, finite, no
# underflow), and every command-line error has the shape of every other error:
# `uampc: error: ...`, exit status 2, nothing run.
source "$(dirname "$0")/lib/common.bash" "$@"
cfg=$(small_config)
joints=0,0,0.6,0,-1.5,0,0.9,0
range="a nonzero number must have a magnitude between 2.2250738585072014e-308 and 1.7976931348623157e308"

# Integers: no hexadecimal, octal, exponent or fraction (CLI11 alone read 0x10 as 16, 010 as 8).
expect_error 2 "uampc: error: --trials must be a decimal integer, got '0x10'" "$UAMPC" run "$cfg" --trials 0x10 --out "$TMP/o1" --quiet
expect_error 2 "uampc: error: --threads must be a decimal integer, got '0x2'" "$UAMPC" run "$cfg" --threads 0x2 --out "$TMP/o1" --quiet
expect_error 2 "uampc: error: --trials must be a decimal integer, got '1e1'" "$UAMPC" run "$cfg" --trials 1e1 --out "$TMP/o1" --quiet
expect_error 2 "uampc: error: --trials must be a decimal integer, got 'abc'" "$UAMPC" run "$cfg" --trials abc --out "$TMP/o1" --quiet
[ -e "$TMP/o1" ] && fail "a refused command line wrote its output directory"
# 010 is ten, as in a config file, not eight.
"$UAMPC" run "$cfg" --trials 010 --threads 1 --set 'sweep={trajectory: [A]}'  \
  --out "$TMP/o2" --quiet >/dev/null || fail "--trials 010 refused"
[ "$(sed -n 2p "$TMP/o2/table.csv" | cut -d, -f4)" = 10 ] || fail "--trials 010 did not run 10 trials: $(head -2 "$TMP/o2/table.csv")"

# Reals: decimal and finite; a literal that underflows to 0 or a subnormal is refused.
expect_error 2 "uampc: error: --track-width must be a decimal number, got '0x1p-2'" "$UAMPC" kinematics --joints $joints --track-width 0x1p-2
expect_error 2 "uampc: error: --track-width must be a finite number, got 'inf'" "$UAMPC" kinematics --joints $joints --track-width inf
expect_error 2 "uampc: error: --track-width must be a number, got '1e-400': $range (it would be read as 0)" \
  "$UAMPC" kinematics --joints $joints --track-width 1e-400
expect_error 2 "uampc: error: --joints value 3 is 4.9e-324: $range (it would be read as 5e-324)" \
  "$UAMPC" kinematics --joints 0,0,4.9e-324,0,-1.5,0,0.9,0
expect_error 2 "uampc: error: --base value 1 is 1e-400: $range (it would be read as 0)" \
  "$UAMPC" kinematics --joints $joints --base 1e-400,0
"$UAMPC" kinematics --joints $joints --track-width 0.4 >/dev/null || fail "--track-width 0.4 refused"
"$UAMPC" kinematics --joints 0e-400,0,0.6,0,-1.5,0,0.9,0 >/dev/null || fail "a zero written as 0e-400 refused"
# Values given with --set are config values: the same rule, naming the key.
expect_error 2 "human.scale must be a number >= 0 (q, multiplies the covariance), got 1e-400: $range" \
  "$UAMPC" validate "$cfg" --set human.scale=1e-400

# CLI11's own errors, in the same shape.
expect_error 2 "uampc: error: --nominal is required" "$UAMPC" estimate --human "$TMP/h.csv"
expect_error 2 "uampc: error: The following argument was not expected: --bogus" "$UAMPC" validate "$cfg" --bogus
expect_error 2 "uampc: error: --process: " "$UAMPC" estimate --nominal a.csv --human b.csv --process brownian
expect_error 2 "uampc: error: A subcommand is required" "$UAMPC"
expect_error 2 "uampc: error: --trials: 1 required INT missing" "$UAMPC" run "$cfg" --trials
# And every message is one line that starts so (no bare CLI11 text before or after it).
for args in "run $cfg --trials 0x10 --out $TMP/o3 --quiet" "estimate --human x" "validate $cfg --bogus" "kinematics --joints 1,2"; do
  out=$("$UAMPC" $args 2>&1) && fail "uampc $args succeeded"
  [ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] && [[ "$out" == "uampc: error: "* ]] ||
    fail "uampc $args: not one 'uampc: error:' line: $out"
done
finish
