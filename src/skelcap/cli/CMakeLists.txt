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
endif()
# `skelcap hull` end to end (hull_cli_test.cc runs the skelcap binary).
skelcap_add_test(cli hull_cli_test DEPS skelcap_hull skelcap_viewer TIMEOUT 300)
if(TARGET cli_hull_cli_test)
  target_compile_definitions(cli_hull_cli_test PRIVATE SKELCAP_CLI_BINARY="$<TARGET_FILE:skelcap>")
  add_dependencies(cli_hull_cli_test skelcap)
endif()
