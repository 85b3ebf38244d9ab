# Issue 21: command lines that behave alike (usage errors, unknown options, -q, --help formats,
# -o checked first, progress), compressed surfaces, fast refusals with the estimate, and the
# README's examples run as written. Scripts: tests/cli/cli_*.sh, readme_examples.sh.
set(_cli_out ${CMAKE_CURRENT_BINARY_DIR}/cli_behaviour)
set(_cli_tools $<TARGET_FILE_DIR:tetmesh>)
set(_cli_samples ${PROJECT_SOURCE_DIR}/samples)
add_test(NAME cli:usage COMMAND bash ${ISOTET_CLI_SCRIPTS}/cli_usage.sh ${_cli_tools} ${_cli_samples} ${_cli_out}/usage)
add_test(NAME cli:gzip_surfaces
  COMMAND bash ${ISOTET_CLI_SCRIPTS}/cli_gzip_surfaces.sh ${_cli_tools} ${_cli_samples} ${_cli_out}/gzip)
add_test(NAME cli:estimate COMMAND bash ${ISOTET_CLI_SCRIPTS}/cli_estimate.sh ${_cli_tools} ${_cli_samples} ${_cli_out}/estimate)
set_tests_properties(cli:usage cli:gzip_surfaces cli:estimate PROPERTIES TIMEOUT 300 LABELS smoke)
# The README's examples mesh the dragon and brain samples and compress a 256-cell dragon
# candidate: about a minute of CPU, so `long` (run it with ctest -L long).
add_test(NAME cli:readme_examples
  COMMAND bash ${ISOTET_CLI_SCRIPTS}/readme_examples.sh ${PROJECT_SOURCE_DIR}/README.md ${_cli_tools} ${_cli_samples}
          ${_cli_out}/readme)
set_tests_properties(cli:readme_examples PROPERTIES TIMEOUT 1200 LABELS long)
