# candidate-bcc on small SDMs written here at configure time as ASCII NRRD: a cube given by its
# exact L∞ distance (integer samples), the same with a NaN, and one with nothing inside.
set(CB $<TARGET_FILE:candidate-bcc>)
set(CB_DIR ${CMAKE_CURRENT_BINARY_DIR}/candidate_bcc)
file(MAKE_DIRECTORY ${CB_DIR})

# Writes a 16^3 NRRD: value(i,j,k) = max(|i-7|,|j-7|,|k-7|) - 4 (+ `shift`), sample `nan_at` → nan.
function(candidate_bcc_write_cube path shift nan_at)
  set(body "")
  set(n 0)
  foreach(k RANGE 15)
    math(EXPR dk "${k} - 7")
    if(dk LESS 0)
      math(EXPR dk "-(${dk})")
    endif()
    foreach(j RANGE 15)
      math(EXPR dj "${j} - 7")
      if(dj LESS 0)
        math(EXPR dj "-(${dj})")
      endif()
      set(row "")
      foreach(i RANGE 15)
        math(EXPR di "${i} - 7")
        if(di LESS 0)
          math(EXPR di "-(${di})")
        endif()
        set(m ${di})
        if(dj GREATER m)
          set(m ${dj})
        endif()
        if(dk GREATER m)
          set(m ${dk})
        endif()
        math(EXPR v "${m} - 4 + ${shift}")
        if(n EQUAL nan_at)
          set(v "nan")
        endif()
        string(APPEND row "${v} ")
        math(EXPR n "${n} + 1")
      endforeach()
      string(APPEND body "${row}\n")
    endforeach()
  endforeach()
  file(WRITE ${path} "NRRD0004\ntype: float\ndimension: 3\nsizes: 16 16 16\nspace dimension: 3\n"
       "space directions: (0.5,0,0) (0,0.5,0) (0,0,0.5)\nspace origin: (-3.5,-3.5,-3.5)\nencoding: ascii\n\n${body}")
endfunction()

if(NOT EXISTS ${CB_DIR}/cube.nrrd)
  candidate_bcc_write_cube(${CB_DIR}/cube.nrrd 0 -1)
  candidate_bcc_write_cube(${CB_DIR}/cube_nan.nrrd 0 1000)
  candidate_bcc_write_cube(${CB_DIR}/empty.nrrd 5 -1)
endif()

# A candidate to a file: counts on stderr, a VTK file written.
add_test(NAME candidate_bcc_cube COMMAND sh -c
  "rm -f '${CB_DIR}/cube.vtk'; '${CB}' '${CB_DIR}/cube.nrrd' -o '${CB_DIR}/cube.vtk' --cells 6 --levels 2 --curvature 0.2 2>&1; echo \"[exit $?]\"; head -c 22 '${CB_DIR}/cube.vtk'")
set_tests_properties(candidate_bcc_cube PROPERTIES PASS_REGULAR_EXPRESSION
  "candidate-bcc: [0-9]+ vertices, [0-9]+ tets \\([0-9]+ red, [0-9]+ green\\).*\\[exit 0\\]\n# vtk DataFile Version")

# --no-outside-refinement is accepted and builds once (no "outside refinement" log line).
add_test(NAME candidate_bcc_no_outside_refinement COMMAND sh -c
  "'${CB}' '${CB_DIR}/cube.nrrd' -o '${CB_DIR}/cube_once.vtk' --cells 6 --levels 2 --curvature 0.2 --no-outside-refinement 2>&1; echo \"[exit $?]\"")
set_tests_properties(candidate_bcc_no_outside_refinement PROPERTIES PASS_REGULAR_EXPRESSION "tets \\([0-9]+ red.*\\[exit 0\\]"
  FAIL_REGULAR_EXPRESSION "outside refinement:")

# No -o: binary VTK on stdout (so it pipes into compress); -q: nothing on stderr.
add_test(NAME candidate_bcc_stdout COMMAND sh -c
  "'${CB}' -q '${CB_DIR}/cube.nrrd' --levels 1 --uniform 2>'${CB_DIR}/stdout.err' | head -c 22; echo; cat '${CB_DIR}/stdout.err'; echo \"[stderr $(wc -c < '${CB_DIR}/stdout.err')]\"")
set_tests_properties(candidate_bcc_stdout PROPERTIES PASS_REGULAR_EXPRESSION "^# vtk DataFile Version\n\\[stderr 0\\]")

# --spacing and --cells exclude each other (CLI11 usage error, non-zero exit).
add_test(NAME candidate_bcc_spacing_and_cells COMMAND sh -c
  "'${CB}' '${CB_DIR}/cube.nrrd' --spacing 1 --cells 4 -o '${CB_DIR}/x.vtk' 2>&1; echo \"[exit $?]\"")
set_tests_properties(candidate_bcc_spacing_and_cells PROPERTIES PASS_REGULAR_EXPRESSION "excludes" FAIL_REGULAR_EXPRESSION "\\[exit 0\\]")

# Bad input: one line, exit 1, no output file.
foreach(bad empty nan memory)
  set(input ${CB_DIR}/cube.nrrd)
  set(env "")
  set(args "")
  if(bad STREQUAL "empty")
    set(input ${CB_DIR}/empty.nrrd)
    set(expect "^candidate-bcc: [^\n]*empty\\.nrrd: the SDM has no negative sample, so nothing is inside\n\\[exit 1\\]\n$")
  elseif(bad STREQUAL "nan")
    set(input ${CB_DIR}/cube_nan.nrrd)
    set(expect "^candidate-bcc: [^\n]*cube_nan\\.nrrd: [^\n]*(NaN|nan)[^\n]*\n\\[exit 1\\]\n$")
  else()
    set(env "ISOTET_MEMORY_LIMIT=1M")
    set(args "--spacing 0.005")
    set(expect "^candidate-bcc: [^\n]*cube\\.nrrd: the BCC lattice at spacing 0\\.005 [^\n]* would need [^\n]*GiB, more than the [^\n]* allowed\n\\[exit 1\\]\n$")
  endif()
  add_test(NAME candidate_bcc_bad_${bad} COMMAND sh -c
    "rm -f '${CB_DIR}/bad.vtk'; ${env} '${CB}' -q '${input}' ${args} -o '${CB_DIR}/bad.vtk' 2>&1; echo \"[exit $?]\"; test -e '${CB_DIR}/bad.vtk' && echo LEFTOVER")
  set_tests_properties(candidate_bcc_bad_${bad} PROPERTIES PASS_REGULAR_EXPRESSION "${expect}" FAIL_REGULAR_EXPRESSION "LEFTOVER")
endforeach()

# --max-error (issue 20): with --spacing a usage error; not positive → a one-line error.
add_test(NAME candidate_bcc_max_error_with_spacing COMMAND sh -c
  "'$<TARGET_FILE:candidate-bcc>' '${PROJECT_SOURCE_DIR}/samples/meshes/small_box_sdm.nrrd' --max-error 0.01 --spacing 1 -q 2>&1 >/dev/null; echo \"[exit $?]\"")
set_tests_properties(candidate_bcc_max_error_with_spacing PROPERTIES PASS_REGULAR_EXPRESSION
  "^candidate-bcc: --spacing excludes --max-error[^\n]*\n\\[exit 1[0-2][0-9]\\]\n$")
add_test(NAME candidate_bcc_max_error_voxels_bad COMMAND sh -c
  "'$<TARGET_FILE:candidate-bcc>' '${PROJECT_SOURCE_DIR}/samples/meshes/small_box_sdm.nrrd' --max-error-voxels -2 -q 2>&1 >/dev/null; echo \"[exit $?]\"")
set_tests_properties(candidate_bcc_max_error_voxels_bad PROPERTIES PASS_REGULAR_EXPRESSION
  "^candidate-bcc: --max-error-voxels: must be a finite number > 0, got -2 \\(see --help\\)\n\\[exit 105\\]\n$")
