#!/usr/bin/env bash
# make lint: clang-format (check), clang-tidy (curated .clang-tidy), cppcheck, and the layering
# rule that the pure library does no I/O. `tools/lint.sh --fix BUILD` reformats instead.
set -euo pipefail
cd "$(dirname "$0")/.."
fix=0
all=0
if [[ "${1:-}" == "--fix" ]]; then fix=1; shift; fi
# --all: clang-tidy on every product source; without it only on the sources whose content,
# headers, flags or checks changed since a clean verdict in tools/clang-tidy.cache
# (tools/tidy_cache.py). Either way the new clean verdicts are kept there.
if [[ "${1:-}" == "--all" ]]; then all=1; shift; fi
build=${1:-build}
jobs=$(nproc)

mapfile -t files < <(git ls-files --cached --others --exclude-standard -- '*.cpp' '*.hpp' | sort)
mapfile -t sources < <(printf '%s\n' "${files[@]}" | grep '\.cpp$')
# clang-tidy and cppcheck look at the product (library, HAL, executables); tests get the
# formatter and the compiler's -Werror warnings. clang-tidy costs ~12 s per Eigen-heavy file on
# this 2-core machine, which is what keeps `make test` inside its time budget.
mapfile -t product < <(printf '%s\n' "${sources[@]}" | grep -v '^tests/')
status=0

echo "lint: clang-format on ${#files[@]} files"
if [[ $fix -eq 1 ]]; then
  clang-format -i "${files[@]}"
  exit 0
fi
clang-format --dry-run --Werror "${files[@]}" || status=1

echo "lint: layering (the pure library in include/walker and src/lib does no I/O)"
forbidden='#include <(fstream|iostream|cstdio|stdio\.h|thread|mutex|chrono|condition_variable|unistd\.h|fcntl\.h|termios\.h|sys/[a-z_]+\.h|netinet/[a-z_]+\.h|arpa/[a-z_]+\.h|linux/[a-z_/]+\.h)>|#include "walker/(hal|app)/|spdlog'
if grep -nE "$forbidden" -r include/walker src/lib; then
  echo "lint: the pure library must not include I/O, threads, clocks, hal/ or app/ headers" >&2
  status=1
fi

[[ -f "$build/compile_commands.json" ]] || { echo "lint: $build/compile_commands.json missing (run make configure)" >&2; exit 1; }

echo "lint: cppcheck"
cppcheck --quiet --std=c++20 --language=c++ --enable=warning,performance,portability \
  --error-exitcode=1 --inline-suppr --suppress=missingIncludeSystem \
  --suppress=unmatchedSuppression -j "$jobs" \
  -I include -I hal/include -I src/app/include \
  "${product[@]}" || status=1

mapfile -t tidy < <(printf '%s\n' "${product[@]}" | grep -E '^(src|hal)/')
if [[ $all -eq 1 ]]; then
  todo=("${tidy[@]}")
else
  mapfile -t todo < <(/usr/bin/python3 tools/tidy_cache.py "$build" --stale "${tidy[@]}")
fi
echo "lint: clang-tidy on ${#todo[@]} of ${#tidy[@]} sources (the others: unchanged since a clean verdict)"
# Tidy output is printed only on findings.
: >"$build/clang-tidy.log"
if [[ ${#todo[@]} -gt 0 ]]; then
  printf '%s\n' "${todo[@]}" | xargs -P "$jobs" -n 1 clang-tidy -p "$build" --quiet \
    >>"$build/clang-tidy.log" 2>&1 || true
  if grep -qE 'warning:|error:' "$build/clang-tidy.log"; then
    grep -E 'warning:|error:' "$build/clang-tidy.log" | sort -u >&2
    status=1
  fi
fi
# Clean verdicts are kept (only when everything passed: a finding anywhere records nothing).
if [[ $status -eq 0 && ${#todo[@]} -gt 0 ]]; then
  /usr/bin/python3 tools/tidy_cache.py "$build" --record "${todo[@]}"
  echo "lint: tools/clang-tidy.cache updated (${#todo[@]} sources)"
fi

if [[ $status -eq 0 ]]; then echo "lint: clean"; else echo "lint: FAILED" >&2; fi
exit $status
