# quality-report on the bundled meshes (samples/meshes, written by samples/meshes/make_meshes.py):
# exact METHOD.md values, stdin, JSON, gates (exit 2), fidelity, outputs and malformed input (exit 1).
set(QR $<TARGET_FILE:quality-report>)
set(QR_RUN ${ISOTET_CLI_SCRIPTS}/quality_report_run.sh)
set(QR_MESHES ${PROJECT_SOURCE_DIR}/samples/meshes)

# Unit cube in 6 Kuhn tets: MiDA 45, MaDA 90, AR sqrt(6), RE sqrt(3)/2 (tests/lib/numerics/tet_measures_test.cpp).
add_test(NAME quality_report_cube6 COMMAND sh ${QR_RUN} ${QR} -q ${QR_MESHES}/cube6.vtk)
set_tests_properties(quality_report_cube6 PROPERTIES PASS_REGULAR_EXPRESSION
  "vertices +8\ntets +6\ninverted tets +0\nMiDA \\(deg\\) +45\\.0000\nMaDA \\(deg\\) +90\\.0000\nMaAR +2\\.4495\nAvAR +2\\.4495\nMaRE +0\\.8660\nAvRE +0\\.8660\nboundary triangles +12\nclosed 2-manifold +yes\nEuler characteristic +2\ncomponents +1\nvolume +1\n.*min dihedral \\[40,50\\) +6\n.*\\[exit 0\\]")

# BCC lattice block: every tet is the METHOD.md BCC tet (MiDA 60, MaDA 90, AR 1.4142, RE 0.6455).
add_test(NAME quality_report_bcc_block COMMAND sh ${QR_RUN} ${QR} -q ${QR_MESHES}/bcc_block.vtk)
set_tests_properties(quality_report_bcc_block PROPERTIES PASS_REGULAR_EXPRESSION
  "vertices +83\ntets +216\ninverted tets +0\nMiDA \\(deg\\) +60\\.0000\nMaDA \\(deg\\) +90\\.0000\nMaAR +1\\.4142\nAvAR +1\\.4142\nMaRE +0\\.6455\nAvRE +0\\.6455\nboundary triangles +144\nclosed 2-manifold +yes\nEuler characteristic +2\ncomponents +1\nvolume +18\n.*min dihedral \\[60,70\\) +216\n.*\\[exit 0\\]")

# Two tets sharing only an edge: 8 boundary triangles, not a manifold.
add_test(NAME quality_report_nonmanifold COMMAND sh ${QR_RUN} ${QR} -q ${QR_MESHES}/two_tets_edge.vtk)
set_tests_properties(quality_report_nonmanifold PROPERTIES PASS_REGULAR_EXPRESSION
  "boundary triangles +8\nclosed 2-manifold +no\n.*\\[exit 0\\]")

# Several meshes: one side-by-side table, a column per mesh (TetGen's .node/.ele included).
add_test(NAME quality_report_side_by_side COMMAND sh ${QR_RUN} ${QR} -q ${QR_MESHES}/cube6.vtk
  ${QR_MESHES}/bcc_block.vtk ${PROJECT_SOURCE_DIR}/samples/tetgen/cube.1.node)
set_tests_properties(quality_report_side_by_side PROPERTIES PASS_REGULAR_EXPRESSION
  "tets +6 +216 +172\n.*MiDA \\(deg\\) +45\\.0000 +60\\.0000 +[0-9]+\\.[0-9][0-9][0-9][0-9]\nMaDA \\(deg\\) +90\\.0000 +90\\.0000 .*closed 2-manifold +yes +yes +yes\n.*\\[exit 0\\]")

# stdin: the format is sniffed from the content.
add_test(NAME quality_report_stdin COMMAND sh -c "cat '${QR_MESHES}/cube6.vtk' | '${QR}' -q -; echo \"[exit $?]\"")
set_tests_properties(quality_report_stdin PROPERTIES PASS_REGULAR_EXPRESSION
  "file +<stdin>\nvertices +8\ntets +6\n.*MiDA \\(deg\\) +45\\.0000\n.*\\[exit 0\\]")

# Medit input, named and on stdin (sniffed from "MeshVersionFormatted"): same values as the VTK file.
add_test(NAME quality_report_medit_stdin COMMAND sh -c "cat '${QR_MESHES}/cube6.mesh' | '${QR}' -q - '${QR_MESHES}/cube6.vtk'; echo \"[exit $?]\"")
set_tests_properties(quality_report_medit_stdin PROPERTIES PASS_REGULAR_EXPRESSION
  "file +<stdin> +[^ ]*cube6\\.vtk\nvertices +8 +8\ntets +6 +6\n.*MiDA \\(deg\\) +45\\.0000 +45\\.0000\nMaDA \\(deg\\) +90\\.0000 +90\\.0000\nMaAR +2\\.4495 +2\\.4495\n.*volume +1 +1\n.*\\[exit 0\\]")

# --json: one object per mesh per line, full precision, the required keys.
add_test(NAME quality_report_json COMMAND sh ${QR_RUN} ${QR} -q --json ${QR_MESHES}/cube6.vtk ${QR_MESHES}/two_tets_edge.vtk)
set_tests_properties(quality_report_json PROPERTIES PASS_REGULAR_EXPRESSION
  "^\\{\"file\":\"[^\"]*cube6\\.vtk\",\"n_vertices\":8,\"n_tets\":6,\"n_inverted\":0,\"MiDA\":45,\"MaDA\":90,\"MaAR\":2\\.44948974278317[0-9]*,\"AvAR\":2\\.44948974278317[0-9]*,\"MaRE\":0\\.866025403784438[0-9]*,\"AvRE\":0\\.866025403784438[0-9]*,\"boundary_triangles\":12,\"boundary_closed_manifold\":true,\"euler\":2,\"components\":1,[^\n]*\"min_dihedral_histogram\":\\[0,0,0,0,6,0,0,0,0,0,0,0,0,0,0,0,0,0\\]\\}\n\\{\"file\":\"[^\"]*two_tets_edge\\.vtk\"[^\n]*\"boundary_closed_manifold\":false[^\n]*\\}\n\\[exit 0\\]")

# Gates: exit 2 with a one-line verdict when violated, 0 when met (60 passes on BCC despite rounding).
add_test(NAME quality_report_gate_min_fails COMMAND sh ${QR_RUN} ${QR} -q --min-dihedral 50 ${QR_MESHES}/cube6.vtk)
set_tests_properties(quality_report_gate_min_fails PROPERTIES PASS_REGULAR_EXPRESSION
  "cube6\\.vtk: gate failed: MiDA 45\\.0000 < 50\\.0000\n.*\\[exit 2\\]")
add_test(NAME quality_report_gate_max_fails COMMAND sh ${QR_RUN} ${QR} -q --json --max-dihedral 89.5 ${QR_MESHES}/bcc_block.vtk)
set_tests_properties(quality_report_gate_max_fails PROPERTIES PASS_REGULAR_EXPRESSION
  "gate failed: MaDA 90\\.0000 > 89\\.5000\n.*\\[exit 2\\]")
add_test(NAME quality_report_gate_passes COMMAND sh ${QR_RUN} ${QR} -q --min-dihedral 60 --max-dihedral 90 ${QR_MESHES}/bcc_block.vtk)
set_tests_properties(quality_report_gate_passes PROPERTIES PASS_REGULAR_EXPRESSION "MiDA \\(deg\\) +60\\.0000\n.*\\[exit 0\\]")

# Fidelity: SDM of the box [1/4,3/4]^3 sampled exactly at the cube's corners (sqrt(3)/4 away);
# reference cube [-1/2,3/2]^3, 9 samples per face (3x3 subdivision centroids): mesh->ref 1/2
# everywhere; ref->mesh largest at the samples nearest the corners, (7a+b+c)/9 = 2/9 in from a
# corner along both face axes: sqrt(1/4 + 2 (1/2 - 2/9)^2) = sqrt(131)/18 = 0.6358624; diagonal 2 sqrt(3).
add_test(NAME quality_report_fidelity COMMAND sh ${QR_RUN} ${QR} -q ${QR_MESHES}/cube6.vtk
  --sdm ${QR_MESHES}/small_box_sdm.nrrd --ref-surface ${QR_MESHES}/cube2_surface.vtk)
set_tests_properties(quality_report_fidelity PROPERTIES PASS_REGULAR_EXPRESSION
  "\\|phi\\| max +0\\.433013\n\\|phi\\| mean +0\\.433013\n\\|phi\\| max \\(voxels\\) +1\\.73205\n\\|phi\\| mean \\(voxels\\) +1\\.73205\nHausdorff +0\\.635862\n  mesh -> ref max +0\\.5\n  mesh -> ref p99\\.9 +0\\.5\n  mesh -> ref mean +0\\.5\n  ref -> mesh max +0\\.635862\n  ref -> mesh p99\\.9 +0\\.635862\n  ref -> mesh mean +0\\.54905\nmean distance +0\\.524525\nreference diagonal +3\\.4641\n.*reference volume +8\nvolume error \\(relative\\) +-0\\.875\nreference components +1\nreference Euler characteristic +2\ntopology kept +yes\n.*\\[exit 0\\]")
add_test(NAME quality_report_fidelity_json COMMAND sh ${QR_RUN} ${QR} -q --json ${QR_MESHES}/cube6.vtk
  --sdm ${QR_MESHES}/small_box_sdm.nrrd --ref-surface ${QR_MESHES}/cube2_surface.vtk)
set_tests_properties(quality_report_fidelity_json PROPERTIES PASS_REGULAR_EXPRESSION
  "\"phi_max\":0\\.433012701892219[0-9]*,\"phi_mean\":0\\.43301270189221[0-9]*,\"phi_max_voxels\":1\\.73205080756887[0-9]*,\"phi_mean_voxels\":1\\.73205080756887[0-9]*,\"hausdorff\":0\\.635862396792199[0-9]*,\"hausdorff_mesh_to_ref\":0\\.5,\"hausdorff_ref_to_mesh\":0\\.635862396792199[0-9]*,\"mean_distance\":0\\.5245251485963[0-9]*,.*\"p999_ref_to_mesh\":0\\.635862396792199[0-9]*,\"reference_diagonal\":3\\.464101615137754[0-9]*,.*\"reference_volume\":8,\"volume_error\":-0\\.875,\"reference_components\":1,\"reference_euler\":2,\"topology_kept\":true\\}\n\\[exit 0\\]")

# --annotate / --plot outputs, and malformed inputs (exit 1, one line naming the file, no output left).
add_test(NAME quality_report_annotate_plot COMMAND sh ${ISOTET_CLI_SCRIPTS}/quality_report_outputs.sh ${QR} ${QR_MESHES}/bcc_block.vtk)
add_test(NAME quality_report_malformed COMMAND sh ${ISOTET_CLI_SCRIPTS}/quality_report_malformed.sh ${QR} ${QR_MESHES})
# Usage errors: two stdins, --plot with two meshes.
add_test(NAME quality_report_usage COMMAND sh ${QR_RUN} ${QR} -q --plot x.svg ${QR_MESHES}/cube6.vtk ${QR_MESHES}/cube6.vtk)
set_tests_properties(quality_report_usage PROPERTIES PASS_REGULAR_EXPRESSION
  "^quality-report: --plot takes exactly one mesh \\(2 given\\)\n\\[exit 1\\]")
# --bins: 5-degree bins.
add_test(NAME quality_report_bins COMMAND sh ${QR_RUN} ${QR} -q --bins 36 ${QR_MESHES}/cube6.vtk)
set_tests_properties(quality_report_bins PROPERTIES PASS_REGULAR_EXPRESSION
  "min dihedral \\[40,45\\) +0\nmin dihedral \\[45,50\\) +6\n.*min dihedral \\[175,180\\] +0\n\\[exit 0\\]")
