#!/usr/bin/env bash
# Rewrites the golden copies of Table I (data/expected/table1.csv, and table1_limits.csv
# under the physical limits) from fresh runs. Run it
# only when a change of the model is meant to change the numbers, and say why in the commit.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
uampc=${UAMPC:-$root/build/uampc}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$root/data/expected"
for name in table1 table1_limits; do
  "$uampc" run "$root/configs/$name.yaml" --out "$tmp/$name" --quiet >/dev/null
  cp "$tmp/$name/table.csv" "$root/data/expected/$name.csv"
  echo "wrote data/expected/$name.csv"
done
