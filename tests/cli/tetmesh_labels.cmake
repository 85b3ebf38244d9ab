# tetmesh --labels (issue 18): regions in every writer, --by-region, determinism, bad input.
add_test(NAME tetmesh_labels:cli
  COMMAND bash ${ISOTET_CLI_SCRIPTS}/tetmesh_labels.sh $<TARGET_FILE_DIR:tetmesh> ${CMAKE_CURRENT_BINARY_DIR}/cli_tetmesh_labels)
# The same first mesh at 1 thread, byte for byte (its own test: release_only in tests/CMakeLists.txt).
add_test(NAME tetmesh_labels:determinism
  COMMAND bash ${ISOTET_CLI_SCRIPTS}/tetmesh_labels.sh $<TARGET_FILE_DIR:tetmesh> ${CMAKE_CURRENT_BINARY_DIR}/cli_tetmesh_labels_determinism determinism)
set_tests_properties(tetmesh_labels:cli tetmesh_labels:determinism PROPERTIES TIMEOUT 300)
