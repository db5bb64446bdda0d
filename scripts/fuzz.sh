#!/usr/bin/env bash
# Runs every libFuzzer target of fuzz/ for a bounded time (docs/ROBUSTNESS.md).
#
#   scripts/fuzz.sh [-t SECONDS] [-j JOBS] [TARGET ...]
#
# Builds build-fuzz/ with clang (-fsanitize=fuzzer-no-link,address,undefined
# on the fuzz programs and the parser libraries core, io, body, -fsanitize=fuzzer
# on the programs; the stages track_config links only for its option checks are
# built -O0 without instrumentation, fuzz/CMakeLists.txt), then runs each target
# (default: all of fuzz/CMakeLists.txt) for SECONDS (default 60) on a working
# corpus seeded from fuzz/corpus/<target>/. Prints runs and time per target.
# Crashing inputs are copied to fuzz/regressions/<target>/: fix the parser,
# keep the input there (the CTest test fuzz/<target> replays it) and commit.
# Needs clang and libclang-rt (Debian: clang, libclang-rt-*-dev or llvm's).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=60
jobs=2
while getopts "t:j:" opt; do
  case $opt in
    t) seconds=$OPTARG ;;
    j) jobs=$OPTARG ;;
    *) echo "usage: $0 [-t SECONDS] [-j JOBS] [TARGET ...]" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  read -r -a targets <<<"$(sed -n '/^set(SKELCAP_FUZZ_TARGETS/,/)/p' fuzz/CMakeLists.txt |
    tr -d '()' | sed 's/set SKELCAP_FUZZ_TARGETS//' | tr '\n' ' ')"
fi
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found" >&2; exit 1; }

build=build-fuzz
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -g -O1"
# Build type None: no -O3 from Release; the instrumented targets get -O1 from
# SKELCAP_FUZZ_FLAGS, the others -O0.
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS="-O0" -DSKELCAP_FUZZ_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DSKELCAP_FUZZ=ON -DSKELCAP_BUILD_TESTS=OFF >/dev/null
cmake --build "$build" -j"$jobs" --target "${targets[@]/%/_fuzz}"

status=0
printf '%-16s %12s %8s %s\n' target runs seconds result
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"
  artifacts="$build/artifacts/$t/"
  rm -rf "$artifacts"
  mkdir -p "$corpus" "$artifacts"
  cp -n fuzz/corpus/"$t"/* "$corpus"/ 2>/dev/null || true
  log="$build/$t.log"
  set +e
  ASAN_OPTIONS=detect_leaks=0 "$build/fuzz/${t}_fuzz" -max_total_time="$seconds" -rss_limit_mb=4096 \
    -timeout=10 -artifact_prefix="$artifacts" -print_final_stats=1 "$corpus" >"$log" 2>&1
  rc=$?
  set -e
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  took=$(grep -o 'Done [0-9]* runs in [0-9]* second' "$log" | grep -o 'in [0-9]*' | grep -o '[0-9]*' || echo "$seconds")
  result=ok
  if [ $rc -ne 0 ]; then
    result="FAILED (log $log)"
    status=1
    mkdir -p fuzz/regressions/"$t"
    for f in "$artifacts"/crash-* "$artifacts"/leak-* "$artifacts"/timeout-* "$artifacts"/oom-*; do
      [ -e "$f" ] && cp "$f" fuzz/regressions/"$t"/ && result="$result; kept fuzz/regressions/$t/$(basename "$f")"
    done
  fi
  printf '%-16s %12s %8s %s\n' "$t" "$runs" "$took" "$result"
done
exit $status
