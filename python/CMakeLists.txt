# The Python module `isotet` (issue 21): the package python/isotet/ (pure Python: argument
# handling, result objects) around the pybind11 extension _isotet (python/isotet_module.cpp).
# Built into ${CMAKE_BINARY_DIR}/python/isotet/, so PYTHONPATH=build/python imports it from the
# build tree; `cmake --install` puts it in ISOTET_PYTHON_INSTALL_DIR under the prefix.

# The extension is a shared object, so the static library it links needs position-independent
# code. -fno-semantic-interposition keeps GCC's inlining across the library's own functions as
# with the default -fPIE (a static library has no interposition anyway).
set_target_properties(isotet_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(isotet_core PRIVATE -fno-semantic-interposition)
endif()

# NO_EXTRAS: no link-time optimisation of the module (it only wraps the library; LTO cost ~1 min of CPU per build).
pybind11_add_module(_isotet MODULE NO_EXTRAS ${CMAKE_CURRENT_SOURCE_DIR}/isotet_module.cpp)
target_link_libraries(_isotet PRIVATE isotet_core)
isotet_target_warnings(_isotet)
set(ISOTET_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/isotet)
set_target_properties(_isotet PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${ISOTET_PYTHON_PACKAGE_DIR})
add_custom_command(OUTPUT ${ISOTET_PYTHON_PACKAGE_DIR}/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/isotet/__init__.py
          ${ISOTET_PYTHON_PACKAGE_DIR}/__init__.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/isotet/__init__.py)
add_custom_target(isotet_python ALL DEPENDS _isotet ${ISOTET_PYTHON_PACKAGE_DIR}/__init__.py)

# Debian's interpreters look in <prefix>/lib/python3.X/dist-packages (/usr/local: pip's and
# cmake --install's place); other systems in site-packages.
if(EXISTS /usr/lib/python3/dist-packages)
  set(isotet_site dist-packages)
else()
  set(isotet_site site-packages)
endif()
set(ISOTET_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/${isotet_site}" CACHE STRING
    "Where `cmake --install` puts the Python package isotet, relative to the prefix")
install(TARGETS _isotet LIBRARY DESTINATION ${ISOTET_PYTHON_INSTALL_DIR}/isotet COMPONENT python)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/isotet/__init__.py DESTINATION ${ISOTET_PYTHON_INSTALL_DIR}/isotet
        COMPONENT python)

# pytest on tests/python with the built package first on the path (python3-pytest, -numpy, -meshio).
if(ISOTET_BUILD_TESTS)
  add_test(NAME python:pytest
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(python:pytest PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;OMP_NUM_THREADS=1;ISOTET_QUALITY_REPORT=$<TARGET_FILE:quality-report>"
    TIMEOUT 300)
endif()
