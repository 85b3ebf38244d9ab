# libFuzzer targets, one per reader: tests/fuzz/fuzz_vtk.cpp -> fuzz_vtk; fuzz_cli drives every
# tool's command line in-process. Run with ./run fuzz.
file(GLOB ISOTET_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${ISOTET_FUZZ_SOURCES})
  get_filename_component(stem ${src} NAME_WE)
  add_executable(${stem} ${src})
  target_link_libraries(${stem} PRIVATE isotet_formats)
  target_link_options(${stem} PRIVATE -fsanitize=fuzzer)
  isotet_target_warnings(${stem})
  isotet_fuzz_coverage(${stem})
endforeach()
target_link_libraries(fuzz_cli PRIVATE isotet_tools)
target_compile_definitions(fuzz_cli PRIVATE ISOTET_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
