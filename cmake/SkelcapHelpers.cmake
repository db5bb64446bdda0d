# Shared build settings and helpers for the stage libraries.

set(SKELCAP_DATA_DIR "${PROJECT_SOURCE_DIR}/data" CACHE PATH
    "Bundled assets (MakeHuman body, CMU motions, real capture)")

add_library(skelcap_build_flags INTERFACE)
target_compile_options(skelcap_build_flags INTERFACE -Wall -Wextra -Wpedantic)
if(SKELCAP_WERROR)
  target_compile_options(skelcap_build_flags INTERFACE -Werror)
endif()
if(SKELCAP_SANITIZE)
  target_compile_options(skelcap_build_flags INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(skelcap_build_flags INTERFACE -fsanitize=address,undefined)
endif()
target_compile_definitions(skelcap_build_flags INTERFACE
  SKELCAP_DEFAULT_DATA_DIR="${SKELCAP_DATA_DIR}")
target_include_directories(skelcap_build_flags INTERFACE ${PROJECT_SOURCE_DIR}/src)

# skelcap_add_library(<stage> SOURCES a.cc b.cc DEPS skelcap_core Eigen3::Eigen ...)
# Creates the static library skelcap_<stage>.
function(skelcap_add_library stage)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(skelcap_${stage} STATIC ${ARG_SOURCES})
  target_link_libraries(skelcap_${stage} PUBLIC skelcap_build_flags ${ARG_DEPS}
                        PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(skelcap_${stage} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# skelcap_add_test(<stage> <name> [SOURCES ...] DEPS ...)
# Builds <name>.cc (plus SOURCES) into a GoogleTest binary registered in CTest
# as <stage>/<name>. Tests run with the source tree's data/ available through
# SKELCAP_TEST_DATA_DIR.
function(skelcap_add_test stage name)
  if(NOT SKELCAP_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS" ${ARGN})
  set(target ${stage}_${name})
  add_executable(${target} ${name}.cc ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE skelcap_build_flags ${ARG_DEPS}
                        GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE
    SKELCAP_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    SKELCAP_TEST_TMP_DIR="${CMAKE_BINARY_DIR}/test_tmp")
  add_test(NAME ${stage}/${name} COMMAND ${target})
  if(ARG_TIMEOUT)
    set_tests_properties(${stage}/${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  else()
    set_tests_properties(${stage}/${name} PROPERTIES TIMEOUT 600)
  endif()
endfunction()

# skelcap_add_benchmark(<stage> <name> DEPS ...): a Google Benchmark program
# built when SKELCAP_BUILD_BENCHMARKS is ON, at build/bench/<name>.
function(skelcap_add_benchmark stage name)
  if(NOT SKELCAP_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${name}.cc ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE skelcap_build_flags ${ARG_DEPS}
                        benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE
    SKELCAP_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endfunction()

# skelcap_add_stage(<stage> DEPS <public deps> [PRIVATE_DEPS ...] [TEST_DEPS ...])
# The standard stage folder: every *.cc that is not *_test.cc, *_benchmark.cc
# or *_fuzz.cc goes into the library skelcap_<stage>; every x_test.cc becomes
# the CTest test <stage>/x_test linked with the library (and TEST_DEPS); every
# x_benchmark.cc a benchmark program build/bench/x_benchmark.
function(skelcap_add_stage stage)
  cmake_parse_arguments(ARG "" "" "DEPS;PRIVATE_DEPS;TEST_DEPS" ${ARGN})
  file(GLOB all_cc CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  set(lib_cc "")
  set(test_cc "")
  set(bench_cc "")
  foreach(f IN LISTS all_cc)
    get_filename_component(n ${f} NAME_WE)
    if(n MATCHES "_test$")
      list(APPEND test_cc ${n})
    elseif(n MATCHES "_benchmark$")
      list(APPEND bench_cc ${n})
    elseif(n MATCHES "_fuzz$")
      # fuzz targets are built by fuzz/CMakeLists.txt
    else()
      list(APPEND lib_cc ${f})
    endif()
  endforeach()
  if(NOT lib_cc)
    # A stage folder whose first sources are still being written.
    message(STATUS "skelcap: stage '${stage}' has no sources yet; skipped")
    return()
  endif()
  skelcap_add_library(${stage} SOURCES ${lib_cc} DEPS ${ARG_DEPS} PRIVATE_DEPS ${ARG_PRIVATE_DEPS})
  foreach(t IN LISTS test_cc)
    skelcap_add_test(${stage} ${t} DEPS skelcap_${stage} ${ARG_TEST_DEPS})
  endforeach()
  foreach(b IN LISTS bench_cc)
    skelcap_add_benchmark(${stage} ${b} DEPS skelcap_${stage} ${ARG_TEST_DEPS})
  endforeach()
endfunction()
