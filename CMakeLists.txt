cmake_minimum_required(VERSION 3.22)
project(skelcap VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SKELCAP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SKELCAP_BUILD_BENCHMARKS "Build the Google Benchmark programs" OFF)
option(SKELCAP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SKELCAP_WERROR "Treat warnings as errors" OFF)
option(SKELCAP_FUZZ "Build the libFuzzer programs of fuzz/ (clang; scripts/fuzz.sh)" OFF)

include(cmake/SkelcapHelpers.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d video)
find_package(nlohmann_json REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(TBB REQUIRED)
find_package(PNG REQUIRED)  # synth: fast PNG writer (fixed row filter)
# io: the mask reader's whole-buffer inflate (io/mask_file.h); Debian/Ubuntu
# package libdeflate-dev.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
# CGAL and Ceres are found by the stages that use them (hull, medial, fit) so
# that their heavy headers stay in few translation units.
find_package(CGAL REQUIRED)
find_package(Ceres REQUIRED)

if(SKELCAP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()
if(SKELCAP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# The browser viewer's page (node/npm required): web/CMakeLists.txt.
add_subdirectory(web)

# Stages, bottom to top (see ARCHITECTURE.md). A stage links only stages listed
# before it.
set(SKELCAP_STAGES core io synth silhouette hull medial body fit eval pipeline viewer)
foreach(stage IN LISTS SKELCAP_STAGES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/skelcap/${stage}/CMakeLists.txt)
    add_subdirectory(src/skelcap/${stage})
  endif()
endforeach()
add_subdirectory(src/skelcap/cli)
add_subdirectory(fuzz)  # parser fuzz targets; their replay tests (fuzz/README.md)
