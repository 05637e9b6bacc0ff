# Every CSV a run writes parses as RFC 4180 with Python's csv module: table.csv,
# trials.csv, comparison.csv, the per-step files, and the same files merged from shards,
# with labels that need quoting (a list-valued sweep axis, of one value since a comparison
# with the published table allows no other axis to vary; a trajectory named with a comma,
# a double quote and a line break). Every row has as many fields as its header, header
# names are unique, and a field is empty only where docs/outputs.md says a cell is blank.
source "$(dirname "$0")/lib/common.bash" "$@"
cfg=$(small_config)
head -n 42 "$SRC/data/trajectories/A.csv" >"$TMP/A40.csv"
head -n 42 "$SRC/data/trajectories/C.csv" >"$TMP/C40.csv"
# YAML double-quoted: the name is  x,"y"<newline>z
hostile='"x,\"y\"\nz"'
common=(--set simulation.steps=40
  --set "trajectories={A: $TMP/A40.csv, $hostile: $TMP/C40.csv}"
  --set "sweep={trajectory: [A, $hostile], human.mu: [[0.005, 0, 0.002]]}"
  --set output.trials=true --set output.per_step=true
  --set "output.reference=$SRC/data/paper/table1.csv")

# One trial per point (standard deviations undefined: blank cells), and three.
"$UAMPC" run "$cfg" "${common[@]}" --set trials=1 --out "$TMP/one" --quiet >/dev/null || fail "run with 1 trial"
"$UAMPC" run "$cfg" "${common[@]}" --set trials=3 --out "$TMP/three" --quiet >/dev/null || fail "run with 3 trials"
# Three controllers (suffixed paired columns), in two shards merged.
three=(--set 'controllers={bhu: {kind: ua_dare}, nbhu: {kind: ua_dare, belief: none}, box: {kind: ua_mpc_box}}'
  --set baseline=nbhu)
for i in 1 2; do
  "$UAMPC" run "$cfg" "${common[@]}" "${three[@]}" --set trials=3 --shard "$i/2" --out "$TMP/merged" --quiet \
    >/dev/null || fail "shard $i/2"
done
# The shards' per-step files, as they wrote them (the merge keeps steps/).
cp -r "$TMP/merged/steps" "$TMP/shard-steps" || fail "the shards wrote no steps/"
"$UAMPC" merge "$TMP/merged" >/dev/null || fail "merge"

dirs=("$TMP/one" "$TMP/three" "$TMP/merged" "$TMP/shard-steps")
python3 - "${dirs[@]}" <<'PY' || fail "the CSV files do not parse as their headers say"
import csv, pathlib, sys

HOSTILE = 'x,"y"\nz'
problems = []

def blank_allowed(name, column, row):
    """Blank cells documented in docs/outputs.md."""
    one_trial = row.get("trials") == "1"
    if name == "table.csv":
        if column.endswith(("_median_ci95_lo", "_median_ci95_hi")):
            return int(row["trials"]) < 6
        return one_trial and column.endswith(("_sd", "_se", "_ci95_lo", "_ci95_hi"))
    if name == "comparison_figures.csv":
        # group cells are blank where a figure is pooled, `paper` where the published table
        # has no value, `ours` where the figure is undefined (a slope without spread in q)
        if column in ("controller", "trajectory", "Q", "q", "paper"):
            return True
        return column == "ours" and row["figure"] == "q_slope"
    if name == "comparison.csv":
        if column.startswith("gap_ci95_"):
            return one_trial
        # the published columns, for a grid point the published table does not hold
        return column.startswith("paper_") and row["trajectory"] not in ("A", "B", "C")
    return False

counts = {}
for out in map(pathlib.Path, sys.argv[1:]):
    files = sorted(out.rglob("*.csv"))
    for path in files:
        name = path.name if path.parent == out and out.name != "shard-steps" else "steps"
        counts[name] = counts.get(name, 0) + 1
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f, strict=True))
        if not rows:
            problems.append(f"{path}: empty")
            continue
        header, body = rows[0], rows[1:]
        if len(set(header)) != len(header):
            problems.append(f"{path}: repeated header names {header}")
        if not body:
            problems.append(f"{path}: no rows")
        for n, cells in enumerate(body, 2):
            if len(cells) != len(header):
                problems.append(f"{path}: row {n} has {len(cells)} fields, the header {len(header)}: {cells}")
                continue
            row = dict(zip(header, cells))
            for column, cell in row.items():
                if cell == "" and not blank_allowed(path.name, column, row):
                    problems.append(f"{path}: row {n}: {column} is empty")
        # The labels read back as written.
        if path.parent == out and "trajectory" in header and path.name != "comparison_figures.csv":
            got = sorted({r[header.index("trajectory")] for r in body if len(r) == len(header)})
            if got != sorted(["A", HOSTILE]):
                problems.append(f"{path}: trajectory labels {got}")
        if path.parent == out and "human.mu" in header:
            got = sorted({r[header.index("human.mu")] for r in body if len(r) == len(header)})
            if got != ["[0.005, 0, 0.002]"]:
                problems.append(f"{path}: mu labels {got}")
    names = {p.name for p in files}
    if out.name == "shard-steps":
        if len(files) < 2:
            problems.append(f"{out}: no per-step files")
        continue
    for want in ("table.csv", "trials.csv", "comparison.csv"):
        if want not in names:
            problems.append(f"{out}: no {want}")
    if out.name != "merged" and not any(p.parent.name == "steps" for p in files):
        problems.append(f"{out}: no per-step files")

for p in problems[:20]:
    print(p, file=sys.stderr)
print("parsed:", ", ".join(f"{v} {k}" for k, v in sorted(counts.items())))
sys.exit(1 if problems else 0)
PY
finish
