#!/usr/bin/env bash
# Fails when a tracked C++ file (*.cc, *.h) is not laid out as the root .clang-format says, and
# names each such file with the command that fixes it. Run as the CTest `check_format` (label
# lint), so the test job checks it; by hand: bash scripts/check_format.sh [REPO_ROOT].
#
# Needs git (the tracked files) and clang-format, Debian 12's clang-format 14 (scripts/setup.sh
# installs it; another major version may lay some lines out differently). CLANG_FORMAT names
# another binary. Without either tool, or outside a git checkout, it skips: exit status 77.
set -euo pipefail
cd "${1:-$(dirname "$0")/..}"

clang_format="${CLANG_FORMAT:-clang-format}"
if ! command -v "$clang_format" >/dev/null 2>&1; then
  echo "check_format: $clang_format not found; skipped" >&2
  exit 77
fi
if ! command -v git >/dev/null 2>&1 || ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "check_format: not a git checkout; skipped" >&2
  exit 77
fi

mapfile -d '' files < <(git ls-files -z -- '*.cc' '*.h')
unformatted=0
for f in "${files[@]}"; do
  [[ -f $f ]] || continue  # deleted in the work tree, not yet in the index
  if ! "$clang_format" --style=file --dry-run --Werror "$f" >/dev/null 2>&1; then
    echo "not formatted: $f (clang-format -i $f)"
    unformatted=$((unformatted + 1))
  fi
done
if ((unformatted)); then
  echo "check_format: $unformatted of ${#files[@]} files differ from .clang-format"
  exit 1
fi
echo "check_format: ${#files[@]} files formatted"
