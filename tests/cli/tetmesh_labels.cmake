# tetmesh --labels (issue 18): regions in every writer, --by-region, determinism, bad input.
add_test(NAME tetmesh_labels:cli
  COMMAND bash ${ISOTET_CLI_SCRIPTS}/tetmesh_labels.sh $<TARGET_FILE_DIR:tetmesh> ${CMAKE_CURRENT_BINARY_DIR}/cli_tetmesh_labels)
set_tests_properties(tetmesh_labels:cli PROPERTIES TIMEOUT 300)
