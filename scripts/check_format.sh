#!/usr/bin/env bash
# Every tracked C++ file as .clang-format formats it (Debian's clang-format 14, which
# .ci/run installs); names each file that differs and exits 1. `clang-format -i FILE`
# formats one. Another clang-format version may wrap a few lines differently: CI's decides.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cf=${CLANG_FORMAT:-clang-format}
command -v "$cf" > /dev/null || { echo "check_format: $cf not found (apt-get install clang-format)"; exit 1; }
bad=0
while IFS= read -r f; do
  "$cf" --dry-run -Werror "$f" > /dev/null 2>&1 || { echo "not formatted: $f"; bad=1; }
done < <(git ls-files '*.cpp' '*.hpp')
[[ $bad == 0 ]] && echo "check_format: every tracked C++ file is formatted ($("$cf" --version))"
exit $bad
