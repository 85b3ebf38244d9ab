# Replay of the fuzz corpus in the ordinary test build (included from tests/cli/hardening.cmake):
# tests/fuzz/fuzz_vtk.cpp + replay_main.cpp -> fuzz_replay_vtk, run by ctest on
# tests/fuzz/corpus/fuzz_vtk/ (seeds and committed regression inputs). Under -DISOTET_SANITIZE=ON
# this re-checks every past finding with ASan/UBSan without needing clang or libFuzzer. Each
# input has 20 s (replay_main.cpp's alarm; a hang names its file), the whole corpus 120 s.
file(GLOB ISOTET_FUZZ_REPLAY_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_*.cpp)
foreach(src ${ISOTET_FUZZ_REPLAY_SOURCES})
  get_filename_component(stem ${src} NAME_WE)
  string(REPLACE "fuzz_" "fuzz_replay_" replay ${stem})
  add_executable(${replay} ${src} ${PROJECT_SOURCE_DIR}/tests/fuzz/replay_main.cpp)
  target_link_libraries(${replay} PRIVATE isotet_formats)
  isotet_target_warnings(${replay})
  add_test(NAME fuzz_corpus:${stem} COMMAND ${replay} ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/${stem})
  set_tests_properties(fuzz_corpus:${stem} PROPERTIES TIMEOUT 120 LABELS fuzz
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/fuzz/lsan.supp:print_suppressions=0;ISOTET_REPLAY_TIMEOUT=20")
endforeach()
# fuzz_cli runs the tools' mains in-process on copies of small samples.
target_link_libraries(fuzz_replay_cli PRIVATE isotet_tools)
target_compile_definitions(fuzz_replay_cli PRIVATE ISOTET_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
