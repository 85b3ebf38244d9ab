# Feature curves on the command line (issue 17): tetmesh, sdm-from-mesh and sdm-from-mask write the
# detected curves as VTK polylines; --no-features is the path without features byte for byte; bad
# angles are usage errors, a bad curves file name exit 1 with no output.
set(_ft_out ${CMAKE_CURRENT_BINARY_DIR}/cli_features)
file(MAKE_DIRECTORY ${_ft_out})
set(_ft_sharp ${PROJECT_SOURCE_DIR}/samples/sharp)
set(_ft_expect ${CMAKE_COMMAND} -P ${ISOTET_CLI_SCRIPTS}/compress/expect.cmake)

# The cube: 12 curves between 8 corners, logged and written (8 VERTICES, 12 two-point LINES).
add_test(NAME features_tetmesh_cube
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:tetmesh>;${_ft_sharp}/cube.obj;--tets;2000;--sharp;--report;-o;${_ft_out}/cube.vtk;--features;${_ft_out}/cube_curves.vtk"
          -DEXIT=0 "-DSTDERR=tetmesh: features: 12 curves, 8 corners \\(12 sharp, 0 hole-rim, 0 non-manifold edges\\).*tetmesh: features: 8 corner, [0-9]+ curve and [0-9]+ patch vertices constrained, 6 regions.*inverted tets +0\n"
          -DOUTPUT=${_ft_out}/cube_curves.vtk ${_ft_expect})
set_tests_properties(features_tetmesh_cube PROPERTIES FIXTURES_SETUP features_cube)
add_test(NAME features_tetmesh_cube_curves_file COMMAND ${CMAKE_COMMAND} -E cat ${_ft_out}/cube_curves.vtk)
set_tests_properties(features_tetmesh_cube_curves_file PROPERTIES FIXTURES_REQUIRED features_cube PASS_REGULAR_EXPRESSION
  "^# vtk DataFile Version 3.0\nisotet feature curves\nASCII\nDATASET POLYDATA\nPOINTS 32 double\n.*VERTICES 8 16\n.*LINES 12 36\n(2 [0-9]+ [0-9]+\n)+CELL_DATA 20\nSCALARS kind int 1\n")
# Without --sharp the features are detected, not used: the same bytes as --no-features and as a cube
# whose edges are not sharp enough to be features (--feature-angle 179); --sharp's mesh differs.
add_test(NAME features_tetmesh_no_features_same_mesh COMMAND sh -c
  "'$<TARGET_FILE:tetmesh>' -q '${_ft_sharp}/cube.obj' --tets 2000 --no-features -o '${_ft_out}/cube_nof.vtk' 2>/dev/null && '$<TARGET_FILE:tetmesh>' -q '${_ft_sharp}/cube.obj' --tets 2000 --feature-angle 179 -o '${_ft_out}/cube_179.vtk' 2>/dev/null && '$<TARGET_FILE:tetmesh>' -q '${_ft_sharp}/cube.obj' --tets 2000 -o '${_ft_out}/cube_default.vtk' 2>/dev/null && cmp '${_ft_out}/cube_179.vtk' '${_ft_out}/cube_nof.vtk' && cmp '${_ft_out}/cube_default.vtk' '${_ft_out}/cube_nof.vtk' && echo same && ! cmp -s '${_ft_out}/cube.vtk' '${_ft_out}/cube_nof.vtk' && echo differs")
set_tests_properties(features_tetmesh_no_features_same_mesh PROPERTIES FIXTURES_REQUIRED features_cube PASS_REGULAR_EXPRESSION "^same\ndiffers\n$")

# sdm-from-mesh: the cylinder's two cap rims are closed polylines (kind 1), no corner; the cube at
# --feature-angle 91 has none (its edges are 90 degrees).
add_test(NAME features_sdm_from_mesh_cylinder COMMAND sh -c
  "rm -f '${_ft_out}/cyl.vtk'; '$<TARGET_FILE:sdm-from-mesh>' '${_ft_sharp}/cylinder.obj' --resolution 24 -o '${_ft_out}/cyl.nrrd' --features '${_ft_out}/cyl.vtk' && grep -v '^[-0-9]' '${_ft_out}/cyl.vtk' && sed -n '$p' '${_ft_out}/cyl.vtk'")
set_tests_properties(features_sdm_from_mesh_cylinder PROPERTIES PASS_REGULAR_EXPRESSION
  "sdm-from-mesh: 2 feature curves, 0 corners\n.*DATASET POLYDATA\nPOINTS [0-9]+ double\nLINES 2 [0-9]+\nCELL_DATA 2\nSCALARS kind int 1\nLOOKUP_TABLE default\n1 1\n$")
add_test(NAME features_sdm_from_mesh_angle COMMAND sh -c
  "'$<TARGET_FILE:sdm-from-mesh>' '${_ft_sharp}/cube.obj' --resolution 16 -o '${_ft_out}/cube91.nrrd' --features '${_ft_out}/cube91.vtk' --feature-angle 91 && grep -c LINES '${_ft_out}/cube91.vtk'; echo \"[exit $?]\"")
set_tests_properties(features_sdm_from_mesh_angle PROPERTIES PASS_REGULAR_EXPRESSION "0 feature curves, 0 corners\n0\n\\[exit 1\\]")

# sdm-from-mask: a ball of radius 5 voxels centred 2 voxels inside the face i = 0 of a 16³ mask is
# cut by that face: one closed rim, no corner.
add_test(NAME features_sdm_from_mask_cut_ball COMMAND sh -c
  "rm -f '${_ft_out}/ball.vtk'; python3 -c \"import sys; sys.stdout.buffer.write(b'NRRD0004\\\\ntype: uint8\\\\ndimension: 3\\\\nsizes: 16 16 16\\\\nencoding: raw\\\\n\\\\n' + bytes(int((i-2)**2+(j-8)**2+(k-8)**2 <= 25) for k in range(16) for j in range(16) for i in range(16)))\" > '${_ft_out}/ball.nrrd' && '$<TARGET_FILE:sdm-from-mask>' '${_ft_out}/ball.nrrd' -o '${_ft_out}/ball_sdm.nrrd' --features '${_ft_out}/ball.vtk' && grep -v '^[-0-9]' '${_ft_out}/ball.vtk' && sed -n '$p' '${_ft_out}/ball.vtk'")
set_tests_properties(features_sdm_from_mask_cut_ball PROPERTIES PASS_REGULAR_EXPRESSION
  "sdm-from-mask: 1 feature curves, 0 corners\n.*POINTS [0-9]+ double\nLINES 1 [0-9]+\nCELL_DATA 1\n.*\n1\n$")

# Bad input: an angle outside (0, 180) or not a number is a usage error (CLI11's 105), --no-features
# with --features one too (108); a curves file that is not .vtk is exit 1, one line, no mesh written.
foreach(angle 0 180 -3 200 nan abc)
  add_test(NAME features_bad_angle_${angle}
    COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:tetmesh>;${_ft_sharp}/cube.obj;--feature-angle;${angle};-o;${_ft_out}/bad_${angle}.vtk"
            -DEXIT=105 "-DSTDERR=--feature-angle: .*(must be in \\(0, 180\\) degrees|not a number)"
            -DOUTPUT=${_ft_out}/bad_${angle}.vtk -DOUTPUT_ABSENT=1 ${_ft_expect})
  set_tests_properties(features_bad_angle_${angle} PROPERTIES LABELS smoke)
endforeach()
add_test(NAME features_bad_angle_sdm_from_mesh
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:sdm-from-mesh>;${_ft_sharp}/cube.obj;--feature-angle;180;-o;${_ft_out}/bad.nrrd"
          -DEXIT=105 -DOUTPUT=${_ft_out}/bad.nrrd -DOUTPUT_ABSENT=1 ${_ft_expect})
add_test(NAME features_no_features_excludes
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:tetmesh>;${_ft_sharp}/cube.obj;--no-features;--features;${_ft_out}/x.vtk;-o;${_ft_out}/bad_ex.vtk"
          -DEXIT=108 -DOUTPUT=${_ft_out}/bad_ex.vtk -DOUTPUT_ABSENT=1 ${_ft_expect})
add_test(NAME features_file_not_vtk
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:tetmesh>;${_ft_sharp}/cube.obj;--features;${_ft_out}/curves.ply;-o;${_ft_out}/bad_ply.vtk"
          -DEXIT=1 "-DSTDERR=^tetmesh: [^\n]*curves.ply: --features writes VTK polylines: use a .vtk name\n$"
          -DOUTPUT=${_ft_out}/bad_ply.vtk -DOUTPUT_ABSENT=1 ${_ft_expect})
add_test(NAME features_file_and_output_stdout
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:sdm-from-mesh>;${_ft_sharp}/cube.obj;--features;-"
          -DEXIT=1 "-DSTDERR=^sdm-from-mesh: --features -: stdout already carries the main output\n$" ${_ft_expect})
set_tests_properties(features_bad_angle_sdm_from_mesh features_no_features_excludes features_file_not_vtk
  features_file_and_output_stdout PROPERTIES LABELS smoke)
