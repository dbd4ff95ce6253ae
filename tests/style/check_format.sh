#!/usr/bin/env bash
# Every C++ source of metrobot is formatted as .clang-format says (CTest:
# Style.ClangFormat). Prints the files that differ and how to fix them.
# Usage: check_format.sh SOURCE_DIR
set -uo pipefail
src=${1:-$(dirname "$0")/../..}
cd "$src" || exit 2
if ! command -v clang-format >/dev/null; then
  echo "clang-format is not installed (scripts/setup.sh installs it)"; exit 1
fi
# The check must be able to fail: a misformatted snippet is reported.
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cp .clang-format "$tmp/"
printf 'int  f( int a ){return a;}\n' >"$tmp/bad.cpp"
if (cd "$tmp" && clang-format --dry-run --Werror bad.cpp 2>/dev/null); then
  echo "clang-format did not flag a misformatted file: the check is broken"; exit 1
fi
mapfile -t files < <(find src tests apps bench examples -type f \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' \) \
                       -not -path '*/build/*' | sort)
bad=()
for f in "${files[@]}"; do
  clang-format --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
echo "${#files[@]} files checked, ${#bad[@]} not formatted"
if [ ${#bad[@]} -gt 0 ]; then
  printf '  %s\n' "${bad[@]}"
  echo "fix: clang-format -i ${bad[*]}"
  exit 1
fi
