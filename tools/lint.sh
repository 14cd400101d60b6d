#!/usr/bin/env bash
# clang-format check and clang-tidy (.clang-tidy) over the project's sources.
# Needs a configured build folder (compile_commands.json); default ./build.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${1:-build}"
files=$(git ls-files '*.cpp' '*.h' | grep -E '^(sim|scenes|agent|eval|pictures|experiments|python|tools|tests)/')
echo "clang-format:"
clang-format --dry-run --Werror $files && echo "  clean"
echo "clang-tidy:"
srcs=$(git ls-files '*.cpp' | grep -E '^(sim|scenes|agent|eval|pictures|experiments|tools)/' | grep -v '^agent/dat/')
out=$(clang-tidy -p "$BUILD" --quiet $srcs 2>/dev/null | grep -E "warning:|error:" || true)
if [ -n "$out" ]; then echo "$out"; exit 1; fi
echo "  clean"
