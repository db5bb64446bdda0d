# Fuzz targets of every parser (docs/ROBUSTNESS.md, scripts/fuzz.sh).
#
# Always: each target x_fuzz.cc is linked with replay_main.cc into
# fuzz_<x>_replay, and the CTest test fuzz/<x> replays the seed corpus
# (fuzz/corpus/<x>/) and the kept findings (fuzz/regressions/<x>/) through it,
# so that CI runs them with any compiler.
# With SKELCAP_FUZZ=ON (clang, see scripts/fuzz.sh): each target is also a
# libFuzzer program build/fuzz/<x>_fuzz. SKELCAP_FUZZ_FLAGS (the sanitizer and
# coverage flags) go on the fuzz programs and on the libraries holding the
# parsers (core, io, body); the stages linked only for the option checks of
# the track config (silhouette, hull, medial, fit: CGAL and Ceres) are built
# with the plain CMAKE_CXX_FLAGS, which keeps their clang build short.

set(SKELCAP_FUZZ_TARGETS
    bvh calib_easymocap calib_toml calib_xml joint_table model_toml track_config medial_ply)

function(skelcap_fuzz_deps target out)
  if(target STREQUAL "model_toml")
    set(${out} skelcap_body PARENT_SCOPE)
  elseif(target STREQUAL "track_config")
    # The config parser and TrackOptions::Check without the tracking loop;
    # the stages below hold the sub-options' Check().
    set(${out} ${PROJECT_SOURCE_DIR}/src/skelcap/pipeline/track_config.cc
        ${PROJECT_SOURCE_DIR}/src/skelcap/pipeline/track_options.cc
        ${PROJECT_SOURCE_DIR}/src/skelcap/pipeline/shoulder_width.cc
        skelcap_fit skelcap_medial skelcap_hull skelcap_silhouette skelcap_body skelcap_io skelcap_core
        tomlplusplus::tomlplusplus PARENT_SCOPE)
  elseif(target STREQUAL "medial_ply")
    # Only the PLY reader of the medial stage: no CGAL to build for it.
    set(${out} ${PROJECT_SOURCE_DIR}/src/skelcap/medial/medial_ply.cc skelcap_io PARENT_SCOPE)
  else()
    set(${out} skelcap_io PARENT_SCOPE)
  endif()
endfunction()

set(SKELCAP_FUZZ_FLAGS "" CACHE STRING
    "Compile flags of the fuzz programs and the parser libraries (scripts/fuzz.sh)")
if(SKELCAP_FUZZ)
  separate_arguments(fuzz_flags UNIX_COMMAND "${SKELCAP_FUZZ_FLAGS}")
  foreach(lib skelcap_core skelcap_io skelcap_body)
    target_compile_options(${lib} PRIVATE ${fuzz_flags})
  endforeach()
endif()

foreach(t IN LISTS SKELCAP_FUZZ_TARGETS)
  skelcap_fuzz_deps(${t} deps)
  set(srcs "")
  set(libs "")
  foreach(d IN LISTS deps)
    if(d MATCHES "\\.cc$")
      list(APPEND srcs ${d})
    else()
      list(APPEND libs ${d})
    endif()
  endforeach()
  if(SKELCAP_FUZZ)
    add_executable(${t}_fuzz ${t}_fuzz.cc ${srcs})
    target_link_libraries(${t}_fuzz PRIVATE skelcap_build_flags ${libs})
    target_compile_options(${t}_fuzz PRIVATE ${fuzz_flags})
    target_link_options(${t}_fuzz PRIVATE -fsanitize=fuzzer)
    target_include_directories(${t}_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
  elseif(SKELCAP_BUILD_TESTS)
    add_executable(fuzz_${t}_replay ${t}_fuzz.cc replay_main.cc ${srcs})
    target_link_libraries(fuzz_${t}_replay PRIVATE skelcap_build_flags ${libs})
    target_include_directories(fuzz_${t}_replay PRIVATE ${PROJECT_SOURCE_DIR})
    set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
      list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    endif()
    add_test(NAME fuzz/${t} COMMAND fuzz_${t}_replay ${inputs})
    set_tests_properties(fuzz/${t} PROPERTIES TIMEOUT 120)
  endif()
endforeach()

# scripts/asan-subset.sh builds the test programs of its subset through this
# one target: `cmake --build --target a b c` with Makefiles builds a, b and c
# one after the other (one compile at a time for one-file tests), a target
# depending on all of them builds them -j in parallel.
set(SKELCAP_TARGET_GROUP "" CACHE STRING
    "Targets built by the target skelcap_target_group (scripts/asan-subset.sh)")
if(SKELCAP_TARGET_GROUP)
  add_custom_target(skelcap_target_group)
  add_dependencies(skelcap_target_group ${SKELCAP_TARGET_GROUP})
endif()
