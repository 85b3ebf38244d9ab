# sdm-from-shape and sdm-from-mesh end to end: headers of the NRRD files they write (geometry that
# overlays the input), stdout, and the bad-input contract (exit 1, one line, no output file).
# The header is compared as text (sed up to the first empty line); the body is read back by
# sdm_check.py and compared with the exact field: 1e-6 world units, float32 rounding of values < 2.
set(SDM_CHECK "python3 ${ISOTET_CLI_SCRIPTS}/sdm_check.py")
set(SDM_SHAPE $<TARGET_FILE:sdm-from-shape>)
set(SDM_MESH $<TARGET_FILE:sdm-from-mesh>)
set(SDM_OUT ${CMAKE_CURRENT_BINARY_DIR}/sdm_tools)
file(MAKE_DIRECTORY ${SDM_OUT})

# The paper's torus: 2.8 x 2.8 x 0.8 box at 0.02 + 16 voxels of padding = 173 x 173 x 73 samples.
add_test(NAME sdm_from_shape_torus COMMAND sh -c
  "rm -f '${SDM_OUT}/torus.nrrd'; '${SDM_SHAPE}' -q torus --major 1 --minor 0.4 --voxel 0.02 -o '${SDM_OUT}/torus.nrrd' && test -s '${SDM_OUT}/torus.nrrd' && sed -n '1,/^$/p' '${SDM_OUT}/torus.nrrd' && ${SDM_CHECK} exact '${SDM_OUT}/torus.nrrd' torus 1 0.4 --tol 1e-6 --stride 3; echo \"[exit $?]\"")
set_tests_properties(sdm_from_shape_torus PROPERTIES PASS_REGULAR_EXPRESSION
  "^NRRD000[45]\n.*type: float\ndimension: 3\n.*sizes: 173 173 73\nspace directions: \\(0\\.02,0,0\\) \\(0,0\\.02,0\\) \\(0,0,0\\.02\\)\n.*space origin: \\(-1\\.72,-1\\.72,-0\\.(72|71999)[0-9]*\\)\n.*max \\|phi - exact torus\\| = [^\n]*\n\\[exit 0\\]")

# No -o: NRRD on stdout; box with a centre, 1 voxel of padding: 11 x 9 x 7 samples.
add_test(NAME sdm_from_shape_box_stdout COMMAND sh -c
  "'${SDM_SHAPE}' -q box --size 2 1.5 1 --centre 1 2 3 --voxel 0.25 --padding 1 > '${SDM_OUT}/box.nrrd' && sed -n '1,/^$/p' '${SDM_OUT}/box.nrrd' && ${SDM_CHECK} exact '${SDM_OUT}/box.nrrd' box 0 1.25 2.5 2 2.75 3.5 --tol 1e-6; echo \"[exit $?]\"")
set_tests_properties(sdm_from_shape_box_stdout PROPERTIES PASS_REGULAR_EXPRESSION
  "^NRRD000[45]\n.*sizes: 11 9 7\n.*space origin: \\(-0\\.25,(1|0\\.99[0-9]*),2\\.25\\)\n.*max \\|phi - exact box\\| = [^\n]*\n\\[exit 0\\]")

# The bundled dragon (res4, 11102 triangles, not watertight) at 64 cells on its longest axis.
add_test(NAME sdm_from_mesh_dragon_res4 COMMAND sh -c
  "rm -f '${SDM_OUT}/dragon.nrrd'; '${SDM_MESH}' -q '${PROJECT_SOURCE_DIR}/samples/dragon/dragon_vrip_res4.ply' --resolution 64 --padding 5 -o '${SDM_OUT}/dragon.nrrd' && sed -n '1,/^$/p' '${SDM_OUT}/dragon.nrrd'; echo \"[exit $?]\"")
set_tests_properties(sdm_from_mesh_dragon_res4 PROPERTIES PASS_REGULAR_EXPRESSION
  "^NRRD000[45]\n.*type: float\n.*sizes: 75 57 40\n.*\\[exit 0\\]")

# The box surface [-0.5, 1.5]^3 (12 triangles): distances exact within the band (4 voxels = 0.4).
add_test(NAME sdm_from_mesh_box_exact COMMAND sh -c
  "rm -f '${SDM_OUT}/cube2.nrrd'; '${SDM_MESH}' -q '${PROJECT_SOURCE_DIR}/samples/meshes/cube2_surface.vtk' --voxel 0.1 --padding 12 -o '${SDM_OUT}/cube2.nrrd' && ${SDM_CHECK} exact '${SDM_OUT}/cube2.nrrd' box -0.5 -0.5 -0.5 1.5 1.5 1.5 --tol 1e-6 --band 0.4; echo \"[exit $?]\"")
set_tests_properties(sdm_from_mesh_box_exact PROPERTIES PASS_REGULAR_EXPRESSION "max \\|phi - exact box\\| = [^\n]*\n\\[exit 0\\]")

add_test(NAME sdm_tools_bad_input COMMAND sh ${ISOTET_CLI_SCRIPTS}/sdm_tools_bad_input.sh ${SDM_MESH} ${SDM_SHAPE})
