# tetmesh end to end on the bundled samples, the .msh/.vtu registry entries and .msh round trips.
set(_tm_out ${CMAKE_CURRENT_BINARY_DIR}/cli_tetmesh)
file(MAKE_DIRECTORY ${_tm_out})
set(_tm_samples ${PROJECT_SOURCE_DIR}/samples)
set(_tm_expect ${CMAKE_COMMAND} -P ${ISOTET_CLI_SCRIPTS}/compress/expect.cmake)
# Round trip helper (written here so the test lives in this one file): A -> C1 directly and
# A -> B -> C2 through the format under test, with mesh-convert; C1 and C2 must be equal bytes.
set(_tm_roundtrip ${_tm_out}/roundtrip.cmake)
file(WRITE ${_tm_roundtrip} [=[
foreach(step "${A};${C}.direct.${EXT};${EXT}" "${A};${B};${FORMAT}" "${B};${C}.via.${EXT};${EXT}")
  list(GET step 0 from)
  list(GET step 1 to)
  list(GET step 2 format)
  execute_process(COMMAND ${CONVERT} ${from} -o ${to} --format ${format} RESULT_VARIABLE status ERROR_VARIABLE err)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "mesh-convert ${from} -o ${to}: status ${status}: ${err}")
  endif()
endforeach()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${C}.direct.${EXT} ${C}.via.${EXT} RESULT_VARIABLE diff)
if(NOT diff EQUAL 0)
  message(FATAL_ERROR "${A}: converted directly and through ${B} differ")
endif()
]=])

# Surface → .msh (Gmsh 4.1 binary) with the boundary as glTF; the table ends stderr.
add_test(NAME tetmesh_dragon_msh
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:tetmesh>;${_tm_samples}/dragon/dragon_vrip_res4.ply;--tets;15000;--report;-o;${_tm_out}/dragon.msh;--surface;${_tm_out}/dragon.glb"
          -DEXIT=0 "-DSTDERR=tetmesh: candidate: [0-9]+ tets[^\n]*\n.*inverted tets +0\n.*closed 2-manifold +yes\n"
          -DOUTPUT=${_tm_out}/dragon.msh ${_tm_expect})
set_tests_properties(tetmesh_dragon_msh PROPERTIES FIXTURES_SETUP tetmesh_dragon)
add_test(NAME tetmesh_dragon_msh_reads_back COMMAND quality-report ${_tm_out}/dragon.msh)
set_tests_properties(tetmesh_dragon_msh_reads_back PROPERTIES FIXTURES_REQUIRED tetmesh_dragon
  PASS_REGULAR_EXPRESSION "tets +1[0-9][0-9][0-9][0-9]")
add_test(NAME tetmesh_dragon_glb_written
  COMMAND ${CMAKE_COMMAND} -E cat ${_tm_out}/dragon.glb)
set_tests_properties(tetmesh_dragon_glb_written PROPERTIES FIXTURES_REQUIRED tetmesh_dragon PASS_REGULAR_EXPRESSION "^glTF")
# .msh round trips: binary and ASCII (17 digits) are exact, so going through .msh loses nothing VTK keeps.
add_test(NAME tetmesh_msh_binary_roundtrip
  COMMAND ${CMAKE_COMMAND} -DCONVERT=$<TARGET_FILE:mesh-convert> -DA=${_tm_out}/dragon.msh -DB=${_tm_out}/rt.msh
          -DFORMAT=msh -DC=${_tm_out}/rt -DEXT=vtk -P ${_tm_roundtrip})
set_tests_properties(tetmesh_msh_binary_roundtrip PROPERTIES FIXTURES_REQUIRED tetmesh_dragon)
add_test(NAME tetmesh_msh_ascii_roundtrip
  COMMAND ${CMAKE_COMMAND} -DCONVERT=$<TARGET_FILE:mesh-convert> -DA=${_tm_samples}/meshes/bcc_block.vtk
          -DB=${_tm_out}/bcc.msh -DFORMAT=msh-ascii -DC=${_tm_out}/bcc -DEXT=vtk -P ${_tm_roundtrip})
add_test(NAME tetmesh_msh_binary_roundtrip_labels
  COMMAND ${CMAKE_COMMAND} -DCONVERT=$<TARGET_FILE:mesh-convert> -DA=${_tm_samples}/meshes/cube6.mesh
          -DB=${_tm_out}/cube6.msh -DFORMAT=msh -DC=${_tm_out}/cube6 -DEXT=vtk -P ${_tm_roundtrip})

# Mask (NIfTI uint8) → .vtu on the brain sample; label map style options are accepted.
add_test(NAME tetmesh_brain_vtu
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:tetmesh>;${_tm_samples}/brain/mni152_brain_mask_2mm.nii.gz;--label;1;--tets;8000;--measure;log;--report;-o;${_tm_out}/brain.vtu"
          -DEXIT=0 "-DSTDERR=tetmesh: mask input: [0-9]+ tets.*inverted tets +0\n" -DOUTPUT=${_tm_out}/brain.vtu
          "-DCHECK=python3;${ISOTET_CLI_SCRIPTS}/vtu_check.py;@FILE@"
          "-DCHECK_STDOUT=[0-9]+ points, [0-9]+ tets, 0 inverted, volume [0-9.e+]+" ${_tm_expect})
add_test(NAME tetmesh_brain_vtu_is_xml COMMAND ${CMAKE_COMMAND} -E cat ${_tm_out}/brain.vtu)
set_tests_properties(tetmesh_brain_vtu PROPERTIES FIXTURES_SETUP tetmesh_brain)
set_tests_properties(tetmesh_brain_vtu_is_xml PROPERTIES FIXTURES_REQUIRED tetmesh_brain
  PASS_REGULAR_EXPRESSION "<VTKFile type=\"UnstructuredGrid\"")

# SDM (NRRD float) → stdout (binary VTK): -q prints nothing; -q --report only the table (from its
# first row to its last, nothing else). The stdout mesh is parsed and measured: a closed boundary, no
# inverted tet, the tet count the table printed, and a volume in [1/100, 1/8]: its boundary vertices lie
# on the zero level inside the box [1/4, 3/4]^3 (compress slides them off the box's corners, which
# no feature keeps on an SDM input: 0.0647).
add_test(NAME tetmesh_sdm_stdout_quiet
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:tetmesh>;${_tm_samples}/meshes/small_box_sdm.nrrd;-q"
          -DEXIT=0 "-DSTDERR=^$" ${_tm_expect})
add_test(NAME tetmesh_sdm_stdout_quiet_report
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:tetmesh>;${_tm_samples}/meshes/small_box_sdm.nrrd;-q;--report"
          -DEXIT=0 "-DSTDERR=^file +[^\n]*small_box_sdm\\.nrrd\nvertices +15\ntets +24\ninverted tets +0\nMiDA \\(deg\\) +[0-9.]+\n([ A-Za-z|][^\n]*\n)*closed 2-manifold +yes\n([ A-Za-z|][^\n]*\n)*min dihedral \\[170,180\\] +0\n$"
          -DSTDOUT_FILE=${_tm_out}/stdout_box.vtk
          "-DCHECK=$<TARGET_FILE:quality-report>;-q;--json;@FILE@"
          "-DCHECK_STDOUT=\"n_tets\":24,\"n_inverted\":0,.*\"boundary_closed_manifold\":true,.*\"volume\":(0\\.(0[1-9]|1[01])[0-9]*|0\\.12[0-4][0-9]*|0\\.125|0\\.1250*),"
          ${_tm_expect})
add_test(NAME tetmesh_help_has_example COMMAND tetmesh --help)
set_tests_properties(tetmesh_help_has_example PROPERTIES
  PASS_REGULAR_EXPRESSION "tetmesh samples/dragon/dragon_vrip_res4.ply --tets 50000 -o dragon.msh --surface dragon.glb")

# Bad input: one line on stderr, exit 1, no output file.
add_test(NAME tetmesh_label_on_surface
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:tetmesh>;${_tm_samples}/dragon/dragon_vrip_res4.ply;--label;1;-o;${_tm_out}/bad1.vtk"
          -DEXIT=1 "-DSTDERR=^tetmesh: [^\n]*dragon_vrip_res4.ply: --label, --threshold and --largest-component apply to volume inputs, not to a surface\n$"
          -DOUTPUT=${_tm_out}/bad1.vtk -DOUTPUT_ABSENT=1 ${_tm_expect})
add_test(NAME tetmesh_absent_label
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:tetmesh>;${_tm_samples}/brain/mni152_brain_mask_2mm.nii.gz;--label;7;-o;${_tm_out}/bad2.vtk"
          -DEXIT=1 "-DSTDERR=^tetmesh: [^\n]*mni152_brain_mask_2mm.nii.gz[^\n]*\n$"
          -DOUTPUT=${_tm_out}/bad2.vtk -DOUTPUT_ABSENT=1 ${_tm_expect})
add_test(NAME tetmesh_largest_component_on_sdm
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:tetmesh>;${_tm_samples}/meshes/small_box_sdm.nrrd;--largest-component;-o;${_tm_out}/bad4.vtk"
          -DEXIT=1 "-DSTDERR=^tetmesh: [^\n]*small_box_sdm.nrrd: --largest-component applies to a mask [^\n]*, not to an SDM\n$"
          -DOUTPUT=${_tm_out}/bad4.vtk -DOUTPUT_ABSENT=1 ${_tm_expect})
add_test(NAME tetmesh_unknown_output_format
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:tetmesh>;${_tm_samples}/meshes/small_box_sdm.nrrd;-o;${_tm_out}/bad3.xyz"
          -DEXIT=1 "-DSTDERR=^tetmesh: [^\n]*bad3.xyz: cannot tell the mesh format from the extension 'xyz' \\(use .vtk, .mesh, .msh, .vtu, .node/.ele or --format\\)\n$"
          -DOUTPUT=${_tm_out}/bad3.xyz -DOUTPUT_ABSENT=1 ${_tm_expect})
set_tests_properties(tetmesh_sdm_stdout_quiet tetmesh_sdm_stdout_quiet_report tetmesh_help_has_example tetmesh_label_on_surface tetmesh_largest_component_on_sdm tetmesh_msh_ascii_roundtrip
  tetmesh_unknown_output_format PROPERTIES LABELS smoke)

# --max-error (issue 20): not positive, not finite or with --spacing/--tets → a one-line usage
# error naming the option (exit 105, a value out of range), no output file.
foreach(bad "0" "-1" "nan" "inf")
  add_test(NAME tetmesh_max_error_bad_${bad} COMMAND sh -c
    "'$<TARGET_FILE:tetmesh>' '${_tm_samples}/meshes/small_box_sdm.nrrd' --max-error ${bad} -o '${_tm_out}/bad_e.vtk' 2>&1; echo \"[exit $?]\"; test -e '${_tm_out}/bad_e.vtk' && echo LEFT")
  set_tests_properties(tetmesh_max_error_bad_${bad} PROPERTIES PASS_REGULAR_EXPRESSION
    "^tetmesh: --max-error: must be a finite number > 0, got ${bad} \\(see --help\\)\n\\[exit 105\\]\n$")
endforeach()
add_test(NAME tetmesh_max_error_with_spacing COMMAND sh -c
  "'$<TARGET_FILE:tetmesh>' '${_tm_samples}/meshes/small_box_sdm.nrrd' --max-error 0.01 --spacing 1 -o '${_tm_out}/bad_e.vtk' 2>&1; echo \"[exit $?]\"")
set_tests_properties(tetmesh_max_error_with_spacing PROPERTIES PASS_REGULAR_EXPRESSION
  "^tetmesh: --spacing excludes --max-error[^\n]*\n\\[exit 1[0-2][0-9]\\]\n$")
add_test(NAME tetmesh_max_error_with_tets COMMAND sh -c
  "'$<TARGET_FILE:tetmesh>' '${_tm_samples}/meshes/small_box_sdm.nrrd' --max-error-voxels 0.5 --tets 1000 -o '${_tm_out}/bad_e.vtk' 2>&1; echo \"[exit $?]\"")
set_tests_properties(tetmesh_max_error_with_tets PROPERTIES PASS_REGULAR_EXPRESSION
  "^tetmesh: --tets excludes --max-error-voxels[^\n]*\n\\[exit 1[0-2][0-9]\\]\n$")
