#!/usr/bin/env bash
# The libFuzzer runs of tests/fuzz (docs/fuzzing.md), for `make fuzz` and `make test`.
#
#   tools/fuzz.sh [--short] [--runs N] [--build DIR] [--jobs J] [--summary FILE] [NAME...]
#
# Configures DIR (default build-fuzz) with clang and -DWALKER_FUZZ=ON when it is not, builds the
# fuzzers, and runs each (all, or the NAMEs: witmotion, config, ...) for a counted number of
# executions — never for a time, so that a run does the same work on a busy machine:
#   default  --runs (1,000,000) executions, random seed, growing DIR/corpus/NAME from the
#            committed seeds tests/fuzz/corpus/NAME; summary in DIR/fuzz-summary.txt
#   --short  a few thousand executions each (kShortRuns below), seed 1, from the committed seeds
#            alone (a scratch corpus): the same run every time, ~35 s in all on the project's
#            2-core machine; summary in DIR/fuzz-short-summary.txt
# A crash, leak, sanitizer report or broken invariant fails the script (exit 1) after the other
# fuzzers ran; the input is kept as DIR/artifacts/NAME-crash-* (add it to the corpus with the fix),
# libFuzzer's log as SUMMARY-logs/NAME.log (DIR/fuzz-summary-logs/NAME.log by default).
set -euo pipefail
cd "$(dirname "$0")/.."

short=0
runs=1000000
build=build-fuzz
jobs=$(nproc)
summary=
names=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --short) short=1 ;;
    --runs) runs=$2; shift ;;
    --build) build=$2; shift ;;
    --jobs) jobs=$2; shift ;;
    --summary) summary=$2; shift ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) names+=("$1") ;;
  esac
  shift
done

# Executions of each short run, sized by its speed under ASan + UBSan (docs/fuzzing.md): the
# decoders run ~10⁵ inputs/s, the config loader ~10³ (it reads the whole configuration table).
declare -A kShortRuns=(
  [witmotion]=60000 [slcan]=60000 [wheel_frames]=200000 [speed_datagram]=100000
  [control_request]=20000 [learning]=8000 [fall_model]=3000 [qp_json]=20000 [config]=3000 [mcap]=20000
)

if [[ ${#names[@]} -eq 0 ]]; then
  mapfile -t names < <(ls tests/fuzz/fuzz_*.cpp | sed 's|.*/fuzz_||; s|\.cpp$||')
fi

if [[ ! -f "$build/CMakeCache.txt" ]]; then
  # Build type "Fuzz" has no flags of its own: tests/fuzz/CMakeLists.txt sets them all.
  cmake -S . -B "$build" -G Ninja -DWALKER_FUZZ=ON -DCMAKE_BUILD_TYPE=Fuzz \
    -DCMAKE_CXX_COMPILER=clang++ >/dev/null
fi
cmake --build "$build" -j "$jobs" --target "${names[@]/#/fuzz_}"

if [[ -z $summary ]]; then
  summary=$build/fuzz-summary.txt
  [[ $short -eq 1 ]] && summary=$build/fuzz-short-summary.txt
fi
logs=${summary%.txt}-logs  # beside the summary: two runs at once (--summary) keep theirs apart
mkdir -p "$build/artifacts" "$logs"
{
  echo "# tools/fuzz.sh $([[ $short -eq 1 ]] && echo --short || echo --runs "$runs") on $(uname -n)," \
    "$(nproc) CPUs, $(date -u +%FT%TZ)"
  printf '%-16s %10s %6s %6s %8s %8s  %s\n' fuzzer execs cov ft corpus wall_s result
} >"$summary"

failed=()
for name in "${names[@]}"; do
  seeds=tests/fuzz/corpus/$name
  args=(-print_final_stats=1 -timeout=60 "-artifact_prefix=$build/artifacts/$name-")
  [[ -f tests/fuzz/$name.dict ]] && args+=("-dict=tests/fuzz/$name.dict")
  if [[ $short -eq 1 ]]; then
    n=${kShortRuns[$name]:-10000}
    corpus=$build/short-corpus/$name
    rm -rf "$corpus"
    args+=(-seed=1 "-runs=$n")
  else
    n=$runs
    corpus=$build/corpus/$name
    args+=("-runs=$n")
  fi
  mkdir -p "$corpus"
  log=$logs/$name.log
  start=$(date +%s%N)
  rc=0
  "$build/bin/fuzz_$name" "${args[@]}" "$corpus" "$seeds" >"$log" 2>&1 || rc=$?
  wall_ms=$((($(date +%s%N) - start) / 1000000))
  # libFuzzer's last status line: "#1000000 DONE cov: 224 ft: 765 corp: 73/7646b ...".
  done_line=$(grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -1 || true)
  execs=$(sed -nE 's/^stat::number_of_executed_units: ([0-9]+)/\1/p' "$log" | tail -1)
  cov=$(sed -nE 's/.* cov: ([0-9]+).*/\1/p' <<<"$done_line")
  ft=$(sed -nE 's/.* ft: ([0-9]+).*/\1/p' <<<"$done_line")
  corp=$(sed -nE 's/.* corp: ([0-9]+)\/.*/\1/p' <<<"$done_line")
  result=ok
  if [[ $rc -ne 0 || -z "$done_line" || "${execs:-0}" -lt "$n" ]]; then
    result="FAILED (exit $rc, log $log)"
    failed+=("$name")
  fi
  printf '%-16s %10s %6s %6s %8s %5d.%01d  %s\n' "$name" "${execs:--}" "${cov:--}" "${ft:--}" \
    "${corp:--}" $((wall_ms / 1000)) $((wall_ms % 1000 / 100)) "$result" | tee -a "$summary"
  if [[ $result != ok ]]; then
    grep -E 'ERROR|invariant|runtime error|SUMMARY|Test unit written|terminate called|what\(\)' \
      "$log" | head -20 >&2 || true
  fi
done

echo "fuzz: summary in $summary"
if [[ ${#failed[@]} -gt 0 ]]; then
  echo "fuzz: FAILED: ${failed[*]}" >&2
  exit 1
fi
