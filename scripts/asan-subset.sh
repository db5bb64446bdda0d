#!/usr/bin/env bash
# ASan + UBSan subset of the test suite (docs/ROBUSTNESS.md, "Sanitizers"):
# builds build-asan/ (-DSKELCAP_SANITIZE=ON) with only the tests of the stages
# below and the fuzz replays of their parsers, and runs them; any sanitizer
# report fails. Not yet called by .ci/run (see docs/ROBUSTNESS.md).
set -euo pipefail
cd "$(dirname "$0")/.."
asan_tests='^(core|io|body|fit|eval)/|^fuzz/(bvh|calib_easymocap|calib_toml|calib_xml|joint_table|model_toml|medial_ply)$'
start=$(date +%s)
echo "asan-subset: $asan_tests"
cmake -S . -B build-asan -DSKELCAP_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
# CTest name stage/x_test -> target stage_x_test; fuzz/x -> fuzz_x_replay.
mapfile -t targets < <(ctest --test-dir build-asan -N -R "$asan_tests" |
  sed -n 's/^ *Test *#[0-9]*: *//p' |
  sed -e 's#^fuzz/\(.*\)$#fuzz_\1_replay#' -e 's#/#_#')
if [ ${#targets[@]} -eq 0 ]; then
  echo "asan-subset: no test matches" >&2
  exit 1
fi
cmake --build build-asan -j2 --target "${targets[@]}"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan -R "$asan_tests" --output-on-failure -j2
echo "asan-subset: finished in $(( $(date +%s) - start )) s"
