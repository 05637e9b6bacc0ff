#!/usr/bin/env bash
# Rewrites the golden copy of Table I (data/expected/table1.csv) from a fresh run. Run it
# only when a change of the model is meant to change the numbers, and say why in the commit.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
uampc=${UAMPC:-$root/build/uampc}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$uampc" run "$root/configs/table1.yaml" --out "$tmp" --quiet >/dev/null
mkdir -p "$root/data/expected"
cp "$tmp/table.csv" "$root/data/expected/table1.csv"
echo "wrote data/expected/table1.csv"
