#!/usr/bin/env bash
# ASan + UBSan subset of the test suite (docs/ROBUSTNESS.md, "Sanitizers"):
# builds build-asan/ (-DSKELCAP_SANITIZE=ON) with only the tests of the stages
# below and the fuzz replays of their parsers, and runs them; any sanitizer
# report fails. Called by .ci/run after the README's command (2).
#
#   scripts/asan-subset.sh [BUILD_DIR]   (default build-asan)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-asan}
# No CGAL or Ceres in this subset: the stages that need them (hull, medial,
# fit, pipeline) take ~2 min CPU and up to 1.9 GB per TU under ASan, which
# the CI's time budget on 2 cores does not allow (docs/ROBUSTNESS.md).
asan_tests='^(core|io|body|eval)/|^fuzz/(bvh|calib_easymocap|calib_toml|calib_xml|joint_table|model_toml|medial_ply)$'
start=$(date +%s)
echo "asan-subset: $asan_tests"
cmake -S . -B "$build" -DSKELCAP_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
# CTest name stage/x_test -> target stage_x_test; fuzz/x -> fuzz_x_replay.
mapfile -t targets < <(ctest --test-dir "$build" -N -R "$asan_tests" |
  sed -n 's/^ *Test *#[0-9]*: *//p' |
  sed -e 's#^fuzz/\(.*\)$#fuzz_\1_replay#' -e 's#/#_#')
if [ ${#targets[@]} -eq 0 ]; then
  echo "asan-subset: no test matches" >&2
  exit 1
fi
echo "asan-subset: ${#targets[@]} test programs"
# One target depending on all of them (fuzz/CMakeLists.txt), so that make
# builds them two at a time rather than one after the other.
group=$(IFS=';'; echo "${targets[*]}")
cmake -S . -B "$build" -DSKELCAP_TARGET_GROUP="$group" >/dev/null
cmake --build "$build" -j2 --target skelcap_target_group
built=$(date +%s)
echo "asan-subset: built in $((built - start)) s"
# Any ASan or UBSan report stops the program with a non-zero status, so the
# test fails: UBSan is compiled with -fno-sanitize-recover, ASan aborts on
# its first report, and leaks are reported at exit.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1 \
UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$build" -R "$asan_tests" --output-on-failure -j2
echo "asan-subset: tests ran in $(( $(date +%s) - built )) s, finished in $(( $(date +%s) - start )) s"
