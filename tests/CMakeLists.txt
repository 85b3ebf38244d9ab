# Unit tests mirror lib/ and formats/; tests/cli/ drives the real tools on samples/.
include(doctest)

file(GLOB_RECURSE ISOTET_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/lib/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/formats/*.cpp)
# ISOTET_TESTS: a regex to build only some test files while iterating (OpenVDB's OPENVDB_TESTS).
set(ISOTET_TESTS "" CACHE STRING "Regex of test source names to build (empty: all)")
if(ISOTET_TESTS)
  list(FILTER ISOTET_TEST_SOURCES INCLUDE REGEX "${ISOTET_TESTS}")
endif()
add_executable(isotet_tests main.cpp ${ISOTET_TEST_SOURCES})
target_link_libraries(isotet_tests PRIVATE isotet_formats doctest::doctest)
if(ISOTET_WITH_TETGEN)
  target_link_libraries(isotet_tests PRIVATE isotet_tetgen)
endif()
target_compile_definitions(isotet_tests PRIVATE
  ISOTET_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples"
  ISOTET_SHARED_DATA_DIR="${ISOTET_SHARED_DATA}")
target_include_directories(isotet_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Every test file parses doctest and Eigen: once, as a precompiled header (about 1 s less per file).
# main.cpp defines DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN before its include, so it stays out.
target_precompile_headers(isotet_tests PRIVATE <doctest/doctest.h> <Eigen/Dense> <Eigen/Geometry>
  <algorithm> <cmath> <functional> <map> <random> <sstream> <string> <vector>)
set_source_files_properties(main.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
if(ISOTET_SANITIZE)
  target_compile_definitions(isotet_tests PRIVATE ISOTET_SANITIZER_BUILD)
endif()
isotet_target_warnings(isotet_tests)
# A test that needs ../shared/data and finds it absent prints "isotet-test-skipped: ..."
# (tests/test_support.h): ctest counts it as skipped, so a fresh clone passes with a visible list.
doctest_discover_tests(isotet_tests PROPERTIES SKIP_REGULAR_EXPRESSION "isotet-test-skipped")
# Without TetGen its tests are not compiled; one doctest case stands in with doctest::skip()
# (tetgen_adapter_test.cpp), which doctest does not list, so ctest runs it by name and shows it
# as Skipped (the summary "test cases: 0 | ..." of a run whose only match was skipped).
if(NOT ISOTET_WITH_TETGEN)
  add_test(NAME "tetgen_adapter: skipped (ISOTET_WITH_TETGEN=OFF)" COMMAND isotet_tests "--test-case=tetgen_adapter: skipped*")
  set_tests_properties("tetgen_adapter: skipped (ISOTET_WITH_TETGEN=OFF)" PROPERTIES
    SKIP_REGULAR_EXPRESSION "test cases: 0 \\| 0 passed \\| 0 failed \\| [1-9]")
endif()

# CLI tests: one tests/cli/<tool>.cmake per tool, each a list of add_test calls.
set(ISOTET_CLI_SCRIPTS ${CMAKE_CURRENT_SOURCE_DIR}/cli)
file(GLOB ISOTET_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cmake)
foreach(cli_test ${ISOTET_CLI_TESTS})
  include(${cli_test})
endforeach()

# `heavy`: whole pipelines on real data, > 1 min each under the sanitizers. ./run leaves them out
# of the sanitizer run only (their code runs there on small inputs: the tetmesh_pipeline unit
# tests, the tetmesh CLI tests, fuzz_corpus:fuzz_cli); the Release run keeps them. The
# tests that need their outputs (FIXTURES_REQUIRED) get the label too, or ctest would add the
# heavy set-up back.
set(heavy_fixtures)
foreach(heavy_test tetmesh_dragon_msh tetmesh_brain_vtu)
  if(TEST ${heavy_test})
    set_property(TEST ${heavy_test} APPEND PROPERTY LABELS heavy)
    get_property(setup TEST ${heavy_test} PROPERTY FIXTURES_SETUP)
    list(APPEND heavy_fixtures ${setup})
  endif()
endforeach()
# `release_only`: checks the sanitizers add nothing to (signals timed against a write; byte
# equality of several whole runs; the compress tool's options on the sphere), whose code the
# sanitizer run covers in other tests (hardening:huge_headers, the mesh-convert and
# features_tetmesh_* tests, compress_sphere_rlog_stdin_stdout and compress_pipeline_candidate_bcc). ./run leaves them out
# of the sanitizer run only; under ASan they took 27 s and 26 s (the labels one about 10 s).
foreach(release_only_test hardening:output_safety features_tetmesh_no_features_same_mesh tetmesh_labels:determinism
                          compress_sphere_reig compress_worst_smoothing_default compress_no_worst_smoothing)
  if(TEST ${release_only_test})
    set_property(TEST ${release_only_test} APPEND PROPERTY LABELS release_only)
  endif()
endforeach()
# The long tests start first: ctest orders by COST, taken from the last run's times when there is
# one; a fresh clone (CI) has none, and a long test left for last ran alone on one of the two cores
# (tetmesh_labels:cli, 33 s under ASan, at the end of the sanitizer run). Seconds under ASan.
foreach(entry tetmesh_labels:cli=33 cli:usage=13 sdm_from_mask_cli=9 compress_sphere_rlog_stdin_stdout=8
              cli:gzip_surfaces=7 hardening:output_safety=7 hardening:tools=5 hardening:huge_headers=5
              hardening:determinism:tetmesh=5 hardening:determinism:candidate-bcc=5 tetmesh_brain_vtu=5)
  string(REPLACE "=" ";" entry "${entry}")
  list(GET entry 0 cost_test)
  list(GET entry 1 cost_seconds)
  if(TEST ${cost_test})
    set_property(TEST ${cost_test} PROPERTY COST ${cost_seconds})
  endif()
endforeach()
get_property(all_tests DIRECTORY PROPERTY TESTS)
foreach(test_name ${all_tests})
  get_property(required TEST ${test_name} PROPERTY FIXTURES_REQUIRED)
  foreach(fixture ${required})
    if(fixture IN_LIST heavy_fixtures)
      set_property(TEST ${test_name} APPEND PROPERTY LABELS heavy)
    endif()
  endforeach()
endforeach()

# Layering (docs/architecture.md): no include points up, stages do not include one another.
# The self-test makes small trees with each kind of upward include and requires the check to fail.
# suite:test_titles: no doctest title holds what doctest_discover_tests cuts a ctest name at.
add_test(NAME layering:includes COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layers.py ${PROJECT_SOURCE_DIR})
add_test(NAME layering:self_test COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layers.py --self-test)
add_test(NAME suite:test_titles COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/suite/check_test_titles.py ${PROJECT_SOURCE_DIR})
add_test(NAME suite:test_titles_self_test COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/suite/check_test_titles.py --self-test)
set_tests_properties(layering:includes layering:self_test suite:test_titles suite:test_titles_self_test PROPERTIES LABELS smoke)
