#!/usr/bin/env bash
# Fails when any tracked C++ file differs from .clang-format (clang-format 14).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' '*.h' '*.cc')
if ((${#files[@]} == 0)); then exit 0; fi
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
if ! clang-format --dry-run -Werror "${files[@]}" 2>"$log"; then
  head -n 40 "$log" >&2
  echo "check-format: files above differ from .clang-format; run scripts/format.sh" >&2
  exit 1
fi
echo "check-format: ${#files[@]} files clean"
