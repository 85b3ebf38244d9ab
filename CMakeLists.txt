cmake_minimum_required(VERSION 3.20)
project(isotet VERSION 0.1.0 LANGUAGES CXX)

# isotet: quality tetrahedral meshes from binary volumes and surfaces.
# Layers (an arrow may only point down): tools -> formats -> lib (stages, numerics, core types).

string(COMPARE EQUAL "${CMAKE_SOURCE_DIR}" "${PROJECT_SOURCE_DIR}" ISOTET_TOPLEVEL)
option(ISOTET_BUILD_TESTS "Build the doctest suite and the CLI tests" ${ISOTET_TOPLEVEL})
option(ISOTET_BUILD_BENCH "Build the benchmarks in bench/" ${ISOTET_TOPLEVEL})
option(ISOTET_WITH_TETGEN "Build the TetGen adapter (links the AGPL-3+ TetGen library)" OFF)
option(ISOTET_WARNINGS_AS_ERRORS "Treat compiler warnings in isotet code as errors" OFF)
option(ISOTET_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(ISOTET_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (needs clang; implies sanitizers)" OFF)
# Python module (python/): on when pybind11 (pybind11-dev) and the Python 3 headers (python3-dev)
# are found. Never in the sanitizer/fuzzer build: an ASan extension cannot load into a plain python3.
# The Debian interpreter is preferred (python3-numpy, -pytest, -meshio live there); -DPython_EXECUTABLE= to choose.
if(NOT ISOTET_SANITIZE AND NOT ISOTET_BUILD_FUZZERS)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    find_package(pybind11 CONFIG QUIET)
  endif()
endif()
if(Python_FOUND AND pybind11_FOUND)
  option(ISOTET_BUILD_PYTHON "Build the Python module isotet (python/)" ON)
else()
  option(ISOTET_BUILD_PYTHON "Build the Python module isotet (python/)" OFF)
endif()
if(ISOTET_SANITIZE OR ISOTET_BUILD_FUZZERS)
  message(STATUS "isotet: Python module off in the sanitizer build")
  set(ISOTET_BUILD_PYTHON OFF)
elseif(ISOTET_BUILD_PYTHON AND NOT (Python_FOUND AND pybind11_FOUND))
  message(FATAL_ERROR "ISOTET_BUILD_PYTHON needs pybind11-dev and python3-dev")
elseif(NOT ISOTET_BUILD_PYTHON)
  message(STATUS "isotet: Python module off (needs pybind11-dev and python3-dev)")
endif()
set(ISOTET_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the shared test data (dragon, brain, CT); tests that need it skip loudly if absent")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(cmake/deps.cmake)
if(ISOTET_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ISOTET_BUILD_FUZZERS needs clang (configure with CXX=clang++)")
  endif()
  # Every object gets the sanitizers. Coverage instrumentation (fuzzer-no-link), which guides the
  # fuzzers, goes only where their inputs are parsed: formats/, tools/ and the targets
  # (isotet_fuzz_coverage below). Not into lib/ numerics or the unit tests: there it stopped clang
  # from inlining Eigen and made the sanitizer test run 3-4x slower, for no useful feedback.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
function(isotet_fuzz_coverage target)
  if(ISOTET_BUILD_FUZZERS)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()
include(cmake/isotet_helpers.cmake)

# --- core library: core types, numerics and stages (never prints, never exits) ---
file(GLOB_RECURSE ISOTET_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lib/*.cpp)
list(FILTER ISOTET_LIB_SOURCES EXCLUDE REGEX "tetgen_adapter\\.cpp$")
add_library(isotet_core ${ISOTET_LIB_SOURCES})
target_include_directories(isotet_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(isotet_core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
isotet_target_warnings(isotet_core)
# Most library files parse Eigen and the same standard headers: once, as a precompiled header.
target_precompile_headers(isotet_core PRIVATE <Eigen/Core> <Eigen/Dense> <algorithm> <array> <cmath>
  <cstddef> <cstdint> <limits> <string> <vector>)

# --- formats: one reader/writer pair per format, the registry, atomic output ---
file(GLOB ISOTET_FORMAT_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/formats/*.cpp)
add_library(isotet_formats ${ISOTET_FORMAT_SOURCES})
target_link_libraries(isotet_formats PUBLIC isotet_core
  PRIVATE isotet::teem isotet::nifti isotet::openmesh isotet::tinygltf ZLIB::ZLIB)
isotet_target_warnings(isotet_formats)
isotet_fuzz_coverage(isotet_formats)

# --- TetGen (AGPL-3+): one adapter file, only with ISOTET_WITH_TETGEN ---
if(ISOTET_WITH_TETGEN)
  add_library(isotet_tetgen ${PROJECT_SOURCE_DIR}/lib/pipeline/tetgen_adapter.cpp)
  target_link_libraries(isotet_tetgen PUBLIC isotet_core PRIVATE isotet::tetgen)
  target_compile_definitions(isotet_tetgen PUBLIC ISOTET_WITH_TETGEN=1)
  isotet_target_warnings(isotet_tetgen)
endif()

# --- tools: one thin main per command; tools/foo_bar.cpp -> foo-bar ---
add_library(isotet_tool_main STATIC ${PROJECT_SOURCE_DIR}/tools/tool_main.cpp)
isotet_thin_main_flags(${PROJECT_SOURCE_DIR}/tools/tool_main.cpp)
target_link_libraries(isotet_tool_main PUBLIC isotet_formats CLI11::CLI11)
isotet_target_warnings(isotet_tool_main)
# Every tool file parses CLI11 (header-only, most of a tool's compile time): once per target.
target_precompile_headers(isotet_tool_main PRIVATE <CLI/CLI.hpp>)
isotet_fuzz_coverage(isotet_tool_main)
file(GLOB ISOTET_TOOL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/*.cpp)
list(FILTER ISOTET_TOOL_SOURCES EXCLUDE REGEX "tool_main\\.cpp$")
foreach(src ${ISOTET_TOOL_SOURCES})
  isotet_add_tool(${src})
endforeach()
if(TARGET isotet_tools)
  isotet_fuzz_coverage(isotet_tools)
endif()

if(ISOTET_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ISOTET_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(ISOTET_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(ISOTET_BUILD_PYTHON)
  add_subdirectory(python)
endif()
