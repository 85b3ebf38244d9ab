# compress on a small sphere (tests/cli/compress/: SDM 25³ voxel 0.5, radius 4; BCC candidate h 1,
# written by `bench_compress --write tests/cli/compress`), plus the bad inputs of issue 6.
set(_compress_data ${ISOTET_CLI_SCRIPTS}/compress)
set(_compress_out ${CMAKE_CURRENT_BINARY_DIR}/cli_compress)
file(MAKE_DIRECTORY ${_compress_out})
set(_compress_expect ${CMAKE_COMMAND} -P ${_compress_data}/expect.cmake)
# Every mesh compress writes is read back and measured: the candidate's 5664 tets (compress moves
# vertices, never changes the connectivity), none inverted, a closed boundary, MiDA >= 30 (the
# quality-report gate) and |phi| at the boundary below 0.1 voxel by the report's own B-spline.
set(_compress_check_cmd "-DCHECK=$<TARGET_FILE:quality-report>;-q;--json;--min-dihedral;30;--sdm;${_compress_data}/sphere_sdm.nrrd;@FILE@")
set(_compress_check_re "-DCHECK_STDOUT=\"n_tets\":5664,\"n_inverted\":0,.*\"boundary_closed_manifold\":true,.*\"phi_max_voxels\":(0\\.0[0-9]*|[0-9.]+e-[0-9]+),")

# Boundary on the surface (≤ 0.1 voxel max, ≤ 0.02 mean), MiDA ≥ 30° on this sphere.
add_test(NAME compress_sphere_reig
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:compress>;${_compress_data}/sphere_candidate.vtk;--sdm;${_compress_data}/sphere_sdm.nrrd;-o;${_compress_out}/sphere_eig.vtk"
          -DEXIT=0 "-DSTDERR=MiDA [3-9][0-9]\\.[0-9]+ deg, MaDA 1[0-4][0-9]\\.[0-9]+ deg, max \\|phi\\| 0\\.0[0-9]+ voxel, mean 0\\.0[01][0-9]+ voxel"
          -DOUTPUT=${_compress_out}/sphere_eig.vtk "${_compress_check_cmd}" "${_compress_check_re}" -P ${_compress_data}/expect.cmake)
# Step 4 (worst-tet smoothing) runs by default and reports its figures; --no-worst-smoothing skips it.
add_test(NAME compress_worst_smoothing_default
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:compress>;${_compress_data}/sphere_candidate.vtk;--sdm;${_compress_data}/sphere_sdm.nrrd;-o;${_compress_out}/sphere_smoothed.vtk"
          -DEXIT=0 "-DSTDERR=worst-tet smoothing: [0-9]+ moves in [0-9]+ sweeps, [1-9][0-9]* joint rounds \\([0-9]+ of [0-9]+ clusters kept\\); MaAR [0-9.]+ -> [0-9.]+"
          -DOUTPUT=${_compress_out}/sphere_smoothed.vtk "${_compress_check_cmd}" "${_compress_check_re}" -P ${_compress_data}/expect.cmake)
add_test(NAME compress_no_worst_smoothing
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:compress>;${_compress_data}/sphere_candidate.vtk;--sdm;${_compress_data}/sphere_sdm.nrrd;--no-worst-smoothing;-o;${_compress_out}/sphere_unsmoothed.vtk"
          -DEXIT=0 "-DSTDERR=relaxation 1: " "-DSTDERR_NOT=worst-tet smoothing"
          -DOUTPUT=${_compress_out}/sphere_unsmoothed.vtk "${_compress_check_cmd}" "${_compress_check_re}" -P ${_compress_data}/expect.cmake)
# --no-precondition: L-BFGS' scalar start; on this sphere its sliding solve takes more iterations
# to a higher F (measured 80 against 21) — the flag reaches the solver.
add_test(NAME compress_no_precondition
  COMMAND sh -c "c='$<TARGET_FILE:compress>'; d='${_compress_data}'; \
    a=$(\"$c\" \"$d/sphere_candidate.vtk\" --sdm \"$d/sphere_sdm.nrrd\" -o '${_compress_out}/pre.vtk' 2>&1 | sed -n 's/.*sliding: \\([0-9]*\\) iterations.*/\\1/p'); \
    b=$(\"$c\" \"$d/sphere_candidate.vtk\" --sdm \"$d/sphere_sdm.nrrd\" --no-precondition -o '${_compress_out}/plain.vtk' 2>&1 | sed -n 's/.*sliding: \\([0-9]*\\) iterations.*/\\1/p'); \
    echo \"sliding iterations: $a preconditioned, $b plain\"; test -n \"$a\" && test -n \"$b\" && test \"$a\" -lt \"$b\"")
# --joint-rounds 0: the one-vertex sweeps only, which run first either way; on this sphere the
# joint rounds then reach a higher MiDA (measured 42.67 against 42.29 deg) — the option reaches
# the smoothing, and each step keeps every bound, so with them it is never lower.
add_test(NAME compress_joint_rounds
  COMMAND sh -c "c='$<TARGET_FILE:compress>'; d='${_compress_data}'; \
    a=$(\"$c\" \"$d/sphere_candidate.vtk\" --sdm \"$d/sphere_sdm.nrrd\" -o '${_compress_out}/joint.vtk' 2>&1 | sed -n 's/.*worst-tet smoothing: .*MiDA [0-9.]* -> \\([0-9.]*\\) deg.*/\\1/p'); \
    b=$(\"$c\" \"$d/sphere_candidate.vtk\" --sdm \"$d/sphere_sdm.nrrd\" --joint-rounds 0 -o '${_compress_out}/nojoint.vtk' 2>&1 | grep '0 joint rounds' | sed -n 's/.*worst-tet smoothing: .*MiDA [0-9.]* -> \\([0-9.]*\\) deg.*/\\1/p'); \
    echo \"MiDA: $a with joint rounds, $b without\"; test -n \"$a\" && test -n \"$b\" && awk -v a=\"$a\" -v b=\"$b\" 'BEGIN { exit !(a > b) }'")
# The pipeline form: candidate on stdin, mesh on stdout (binary VTK), r_log.
add_test(NAME compress_sphere_rlog_stdin_stdout
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:compress>;--sdm;${_compress_data}/sphere_sdm.nrrd;--measure;log"
          -DSTDIN=${_compress_data}/sphere_candidate.vtk -DEXIT=0 "-DSTDERR=MiDA [3-9][0-9]\\.[0-9]+ deg"
          -DSTDOUT_FILE=${_compress_out}/stdout_rlog.vtk "${_compress_check_cmd}" "${_compress_check_re}" -P ${_compress_data}/expect.cmake)
# The issue's pipeline with the real candidate generator (uniform refinement: this sphere is only
# 8 voxels in radius, too small for the default coarse lattice).
if(TARGET candidate-bcc)
  add_test(NAME compress_pipeline_candidate_bcc
    COMMAND ${CMAKE_COMMAND} "-DCOMMAND=sh;-c;'$<TARGET_FILE:candidate-bcc>' -q --uniform --levels 1 '${_compress_data}/sphere_sdm.nrrd' | '$<TARGET_FILE:compress>' --sdm '${_compress_data}/sphere_sdm.nrrd' -o '${_compress_out}/pipeline.vtk'"
            -DEXIT=0 "-DSTDERR=MiDA [3-9][0-9]\\.[0-9]+ deg, MaDA 1[0-4][0-9]\\.[0-9]+ deg, max \\|phi\\| 0\\.0[0-9]+ voxel"
            -DOUTPUT=${_compress_out}/pipeline.vtk
            "-DCHECK=$<TARGET_FILE:quality-report>;-q;--json;--min-dihedral;30;@FILE@"
            "-DCHECK_STDOUT=\"n_inverted\":0,.*\"boundary_closed_manifold\":true," -P ${_compress_data}/expect.cmake)
  set_tests_properties(compress_pipeline_candidate_bcc PROPERTIES LABELS smoke)
endif()
add_test(NAME compress_help_has_example COMMAND compress --help)
set_tests_properties(compress_help_has_example PROPERTIES PASS_REGULAR_EXPRESSION "candidate-bcc d.nrrd \\| compress --sdm d.nrrd -o final.vtk")

# Bad input: one line, exit 1 (a usage error: 105), no output file.
add_test(NAME compress_gamma_zero
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:compress>;${_compress_data}/sphere_candidate.vtk;--sdm;${_compress_data}/sphere_sdm.nrrd;--gamma;0;-o;${_compress_out}/bad_gamma.vtk"
          -DEXIT=105 "-DSTDERR=^compress: --gamma: must be > 0 \\(got 0\\) \\(see --help\\)\n$" -DOUTPUT=${_compress_out}/bad_gamma.vtk -DOUTPUT_ABSENT=1
          -P ${_compress_data}/expect.cmake)
add_test(NAME compress_inverted_input
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:compress>;${_compress_data}/inverted.vtk;--sdm;${_compress_data}/sphere_sdm.nrrd;-o;${_compress_out}/bad_inverted.vtk"
          -DEXIT=1 "-DSTDERR=^compress: [^\n]*inverted.vtk: tet 1 is inverted or degenerate \\(signed volume -0.333333\\); compress needs a positively oriented mesh\n$"
          -DOUTPUT=${_compress_out}/bad_inverted.vtk -DOUTPUT_ABSENT=1 -P ${_compress_data}/expect.cmake)
add_test(NAME compress_sdm_not_covering
  COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:compress>;${_compress_data}/sphere_candidate.vtk;--sdm;${_compress_data}/sphere_sdm_half.nrrd;-o;${_compress_out}/bad_cover.vtk"
          -DEXIT=1 "-DSTDERR=^compress: [^\n]*sphere_sdm_half.nrrd: the SDM does not cover the mesh: boundary vertex [0-9]+ at [^\n]+\n$"
          -DOUTPUT=${_compress_out}/bad_cover.vtk -DOUTPUT_ABSENT=1 -P ${_compress_data}/expect.cmake)
set_tests_properties(compress_sphere_reig compress_sphere_rlog_stdin_stdout compress_help_has_example compress_gamma_zero
  compress_inverted_input compress_sdm_not_covering PROPERTIES LABELS smoke)
