# quality-report --view: cut-away pictures (PNG, SVG) of a bundled mesh, and its usage errors (exit 1,
# one stderr line, no file left behind).
add_test(NAME quality_report_view COMMAND sh ${ISOTET_CLI_SCRIPTS}/quality_report_view.sh
  $<TARGET_FILE:quality-report> ${PROJECT_SOURCE_DIR}/samples/meshes/bcc_block.vtk ${PROJECT_SOURCE_DIR}/samples/meshes/cube6.vtk)
set_tests_properties(quality_report_view PROPERTIES PASS_REGULAR_EXPRESSION "view OK \\([0-9]+ SVG polygons\\)")
