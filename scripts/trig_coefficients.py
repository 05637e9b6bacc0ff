#!/usr/bin/env python3
"""Derives the constants of src/robot/trig.hpp in 60-digit arithmetic and prints them as
`name = hex, hex, ...` lines, one per constant of the header.

  /usr/bin/python3 scripts/trig_coefficients.py            # print
  /usr/bin/python3 scripts/trig_coefficients.py --check src/robot/trig.hpp

--check exits 1 unless every printed hex literal appears in the header, in order,
under the header's name for it (tests/e2e/trig_constants.sh runs it).
"""
import re
import sys

import mpmath as mp

mp.mp.dps = 60


def hexd(v):
    """Round-to-nearest double of an mpf, as a C hex literal."""
    return float(v).hex().replace("0x1.0000000000000p", "0x1.0p")


def leading_bits(v, bits):
    """v truncated to its leading `bits` significant bits (v > 0)."""
    e = int(mp.floor(mp.log(v, 2)))
    scale = mp.mpf(2) ** (bits - 1 - e)
    return mp.floor(v * scale) / scale


def constants():
    pio2 = mp.pi / 2
    hi = leading_bits(pio2, 33)
    mid = leading_bits(pio2 - hi, 33)
    lo = pio2 - hi - mid
    pio2_double = mp.mpf(float(pio2))
    out = [
        ("kTwoOverPi", [hexd(1 / pio2)]),
        ("kPio2Hi", [hexd(hi)]),
        ("kPio2Mid", [hexd(mid)]),
        ("kPio2Lo", [hexd(lo)]),
        ("kPio2", [hexd(pio2)]),
        ("kPio2Rest", [hexd(pio2 - pio2_double)]),
        ("k3Pio4", [hexd(3 * mp.pi / 4)]),
        ("k3Pio4Rest", [hexd(3 * mp.pi / 4 - mp.mpf(float(3 * mp.pi / 4)))]),
        ("kSin", [hexd(mp.mpf((-1) ** n) / mp.factorial(2 * n + 1)) for n in range(1, 9)]),
        ("kCos", [hexd(mp.mpf((-1) ** n) / mp.factorial(2 * n)) for n in range(1, 9)]),
    ]
    a = mp.sqrt(2) - 1  # tan(pi/8)

    def g(w):  # (atan(sqrt w) - sqrt w) / w^1.5, analytic at 0
        if w == 0:
            return mp.mpf(-1) / 3
        u = mp.sqrt(w)
        return (mp.atan(u) - u) / (w * u)

    poly = mp.chebyfit(g, [0, a * a], 11)  # highest degree first
    out.append(("kTanPi8", [hexd(a)]))
    out.append(("kAtan", [hexd(c) for c in reversed(poly)]))
    return out


def normalise(literal):
    return float.fromhex(literal).hex()


def check(header_path):
    text = open(header_path).read()
    ok = True
    for name, values in constants():
        m = re.search(r"inline constexpr double " + name + r"(?:\[\d+\])?\s*=\s*\{?([^;}]*)", text)
        if not m:
            print(f"{header_path}: no constant {name}")
            ok = False
            continue
        found = [normalise(v) for v in re.findall(r"-?0x[0-9a-fA-F.]+p[-+]?\d+", m.group(1))]
        wanted = [normalise(v) for v in values]
        if found != wanted:
            print(f"{header_path}: {name} is {found}, derived {wanted}")
            ok = False
    return ok


def main(argv):
    if len(argv) == 3 and argv[1] == "--check":
        if not check(argv[2]):
            return 1
        print(f"{argv[2]}: all constants match their derivation")
        return 0
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    for name, values in constants():
        print(f"{name} = {', '.join(values)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
