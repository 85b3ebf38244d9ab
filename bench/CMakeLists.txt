# Benchmarks print figures; they are not tests. bench/foo.cpp -> bench_foo.
file(GLOB ISOTET_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER ISOTET_BENCH_SOURCES EXCLUDE REGEX "/cgal_mesh3\\.cpp$")  # a library, below
foreach(src ${ISOTET_BENCH_SOURCES})
  get_filename_component(stem ${src} NAME_WE)
  add_executable(bench_${stem} ${src})
  target_link_libraries(bench_${stem} PRIVATE isotet_formats)
  target_compile_definitions(bench_${stem} PRIVATE ISOTET_SHARED_DATA_DIR="${ISOTET_SHARED_DATA}"
                                                  ISOTET_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
  isotet_target_warnings(bench_${stem})
endforeach()

# OpenVDB (libopenvdb-dev), optional: the side-by-side peer of bench_sdm_from_mesh. Found by header
# and library (Debian's FindOpenVDB.cmake hard-fails without the Boost iostreams CMake files);
# without it the bench builds and prints isotet figures alone.
if(TARGET bench_sdm_from_mesh)
  find_path(ISOTET_OPENVDB_INCLUDE openvdb/openvdb.h)
  find_library(ISOTET_OPENVDB_LIBRARY openvdb)
  find_library(ISOTET_TBB_LIBRARY tbb)
  if(ISOTET_OPENVDB_INCLUDE AND ISOTET_OPENVDB_LIBRARY AND ISOTET_TBB_LIBRARY)
    target_include_directories(bench_sdm_from_mesh SYSTEM PRIVATE ${ISOTET_OPENVDB_INCLUDE})
    target_link_libraries(bench_sdm_from_mesh PRIVATE ${ISOTET_OPENVDB_LIBRARY} ${ISOTET_TBB_LIBRARY})
    target_compile_definitions(bench_sdm_from_mesh PRIVATE ISOTET_HAVE_OPENVDB=1)
    message(STATUS "bench_sdm_from_mesh: with OpenVDB (${ISOTET_OPENVDB_LIBRARY})")
  endif()
endif()

# bench_paper's TetGen rows (AGPL-3+ adapter, only with ISOTET_WITH_TETGEN).
if(TARGET bench_paper AND TARGET isotet_tetgen)
  target_link_libraries(bench_paper PRIVATE isotet_tetgen)
endif()

# CGAL Mesh_3 (libcgal-dev 5.x, header-only; GMP/MPFR), optional: the side-by-side peer of
# bench_cgal_peer, bench_paper, bench_features, bench_labels and bench_fidelity (issues 6, 7, 17, 18, 20). Its one heavy translation unit, cgal_mesh3.cpp,
# is a static library linked by each; without CGAL they build and print isotet (and TetGen) rows.
# Opt-in (`./run bench` turns it on): that one file takes minutes and ~4 GB to compile, which the
# test and demo builds should not pay on a machine that happens to have libcgal-dev.
option(ISOTET_WITH_CGAL_BENCH "Build the CGAL Mesh_3 peer into bench_cgal_peer and bench_paper" OFF)
if(ISOTET_WITH_CGAL_BENCH)
  find_package(CGAL 5 QUIET)
endif()
if(ISOTET_WITH_CGAL_BENCH AND CGAL_FOUND)
  add_library(isotet_cgal_bench STATIC ${CMAKE_CURRENT_SOURCE_DIR}/cgal_mesh3.cpp)
  target_link_libraries(isotet_cgal_bench PUBLIC isotet_core PRIVATE CGAL::CGAL)
  target_compile_definitions(isotet_cgal_bench PUBLIC ISOTET_HAVE_CGAL=1)
  isotet_target_warnings(isotet_cgal_bench)
  foreach(b bench_cgal_peer bench_paper bench_features bench_labels bench_fidelity)
    if(TARGET ${b})
      target_link_libraries(${b} PRIVATE isotet_cgal_bench)
    endif()
  endforeach()
  message(STATUS "bench_cgal_peer, bench_paper, bench_features, bench_labels: with CGAL ${CGAL_VERSION}")
else()
  message(STATUS "bench_cgal_peer, bench_paper, bench_features, bench_labels: without CGAL (-DISOTET_WITH_CGAL_BENCH=ON with libcgal-dev for the CGAL Mesh_3 rows)")
endif()
