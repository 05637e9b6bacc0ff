# `uampc --version` names the revision that was built, with "-dirty" for uncommitted
# changes to tracked files, and the manifest carries the same revision.
source "$(dirname "$0")/lib/common.bash" "$@"

if ! git -C "$SRC" rev-parse HEAD >/dev/null 2>&1; then
  echo "skipped: $SRC is not a git checkout"
  finish
fi
rev=$(git -C "$SRC" rev-parse --short=12 HEAD)
git -C "$SRC" diff-index --quiet HEAD -- || rev="$rev-dirty"

out=$("$UAMPC" --version)
[[ "$out" == "uampc "*" ($rev)" ]] || fail "--version says '$out', the checkout is at $rev (rebuild after committing)"

cfg=$(small_config)
"$UAMPC" run "$cfg" --set 'sweep={trajectory: [A]}' --out "$TMP/o" --quiet >/dev/null ||
  fail "small run failed"
grep -q "git_revision: $rev\$" "$TMP/o/manifest.yaml" || fail "manifest revision is not $rev: $(grep git_revision "$TMP/o/manifest.yaml")"

finish
