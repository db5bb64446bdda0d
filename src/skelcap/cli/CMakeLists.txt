# The skelcap executable: main.cc plus one cmd_<name>.cc per subcommand.
file(GLOB SKELCAP_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cc)
add_executable(skelcap main.cc ${SKELCAP_CLI_COMMANDS})
set(SKELCAP_CLI_LIBS "")
foreach(stage IN LISTS SKELCAP_STAGES)
  if(TARGET skelcap_${stage})
    list(APPEND SKELCAP_CLI_LIBS skelcap_${stage})
  endif()
endforeach()
target_link_libraries(skelcap PRIVATE skelcap_build_flags ${SKELCAP_CLI_LIBS} CLI11::CLI11
                      nlohmann_json::nlohmann_json)
set_target_properties(skelcap PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
if(SKELCAP_BUILD_TESTS)
  # `skelcap bench --smoke`: the experiment machinery (cmd_bench.cc) end to end on a few frames:
  # synth captures, track runs, evaluation, tables; fails when any run or evaluation fails.
  add_test(NAME cli/bench_smoke_test
           COMMAND skelcap bench --smoke --fresh --jobs 1 --cache ${CMAKE_BINARY_DIR}/test_tmp/bench_smoke
                   --out ${CMAKE_BINARY_DIR}/test_tmp/bench_smoke/experiments.md)
  set_tests_properties(cli/bench_smoke_test PROPERTIES TIMEOUT 300)
  # A second cache whose captures/ links to the smoke test's finds them current (the stamps are
  # free of the cache's path), and --track-option reaches every track run (its stamp holds the
  # command line) and the tables' header.
  set(_bto ${CMAKE_BINARY_DIR}/test_tmp/bench_track_option)
  add_test(NAME cli/bench_track_option_test
           COMMAND sh -c "rm -rf ${_bto} && mkdir -p ${_bto}/smoke \
                          && ln -s ${CMAKE_BINARY_DIR}/test_tmp/bench_smoke/smoke/captures ${_bto}/smoke/captures \
                          && $<TARGET_FILE:skelcap> bench --smoke --jobs 1 --cache ${_bto} --out ${_bto}/e.md \
                             --track-option tracker.prediction=constant_velocity > ${_bto}/log.txt 2>&1 \
                          && grep -q 'capture cached' ${_bto}/log.txt && ! grep -q 'bench: capture' ${_bto}/log.txt \
                          && grep -q -- '--tracker.prediction constant_velocity' ${_bto}/smoke/runs/walk/bench_stamp.txt \
                          && grep -q 'not the defaults' ${_bto}/e.md")
  set_tests_properties(cli/bench_smoke_test PROPERTIES FIXTURES_SETUP bench_smoke_captures)
  set_tests_properties(cli/bench_track_option_test PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED bench_smoke_captures)
  add_test(NAME cli/bench_bad_track_option_test
           COMMAND skelcap bench --smoke --jobs 1 --cache ${CMAKE_BINARY_DIR}/test_tmp/bench_bad_option
                   --track-option tracker_prediction)
  set_tests_properties(cli/bench_bad_track_option_test PROPERTIES
                       PASS_REGULAR_EXPRESSION "--track-option must be section.key=value")
endif()
# `skelcap hull` end to end (hull_cli_test.cc runs the skelcap binary).
skelcap_add_test(cli hull_cli_test DEPS skelcap_hull skelcap_viewer TIMEOUT 300)
if(TARGET cli_hull_cli_test)
  target_compile_definitions(cli_hull_cli_test PRIVATE SKELCAP_CLI_BINARY="$<TARGET_FILE:skelcap>")
  add_dependencies(cli_hull_cli_test skelcap)
endif()
