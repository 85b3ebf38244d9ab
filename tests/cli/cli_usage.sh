#!/usr/bin/env bash
# The command lines behave alike (issue 21 item 5): every check runs a real tool on samples/ and
# compares its exit status and its one stderr line with what the rule says.
# usage: cli_usage.sh TOOLS_DIR SAMPLES_DIR WORKDIR
T=$1 S=$2 WORK=$3
. "$(dirname "$0")/hardening_lib.sh"
fresh_dir "$WORK"
cd "$WORK" || exit 1
# expect LABEL EXIT REGEX CMD...: exit status EXIT, stderr one line matching REGEX (extended).
expect() {
  local label=$1 want=$2 regex=$3
  shift 3
  "$@" > stdout 2> stderr < /dev/null
  local rc=$?
  if [ "$rc" -ne "$want" ]; then fail "$label: exit $rc, expected $want: $(head -c 300 stderr)"; return; fi
  if [ "$(wc -l < stderr)" -ne 1 ]; then fail "$label: not one stderr line: $(head -c 300 stderr)"; return; fi
  if ! grep -Eq -- "$regex" stderr; then fail "$label: stderr '$(cat stderr)' does not match '$regex'"; return; fi
  if grep -Eq '[0-9]{12,}\.' stderr || grep -Eq '[0-9]{20,}' stderr; then fail "$label: a huge number: $(cat stderr)"; return; fi
  ok "$label: $(cat stderr)"
}
DRAGON=$S/dragon/dragon_vrip_res4.ply SDM=$S/meshes/small_box_sdm.nrrd CUBE=$S/meshes/cube6.vtk
# Negative and absurd integers: usage errors (105) at parse time, the same range in every tool.
expect "tetmesh --tets -5" 105 '^tetmesh: --tets: must be an integer from 0 to [0-9]+ \(got -5\)' "$T/tetmesh" "$DRAGON" --tets -5
levels='--levels: must be an integer from 0 to 10 \(got -1\)'
expect "tetmesh --levels -1" 105 "^tetmesh: $levels" "$T/tetmesh" "$SDM" --levels -1
expect "candidate-bcc --levels -1" 105 "^candidate-bcc: $levels" "$T/candidate-bcc" "$SDM" --levels -1
res='--resolution: must be an integer from 8 to 4096 \(got 5000\)'
expect "tetmesh --resolution 5000" 105 "^tetmesh: $res" "$T/tetmesh" "$DRAGON" --resolution 5000
expect "sdm-from-mesh --resolution 5000" 105 "^sdm-from-mesh: $res" "$T/sdm-from-mesh" "$DRAGON" --resolution 5000
pad='--padding: must be an integer from 0 to 1024 \(got -3\)'
expect "sdm-from-mesh --padding -3" 105 "^sdm-from-mesh: $pad" "$T/sdm-from-mesh" "$DRAGON" --padding -3
expect "sdm-from-shape --padding -3" 105 "^sdm-from-shape: $pad" "$T/sdm-from-shape" sphere --padding -3
expect "candidate-bcc --cells 0" 105 '^candidate-bcc: --cells: must be an integer from 1 to 4096 \(got 0\)' "$T/candidate-bcc" "$SDM" --cells 0
expect "compress --iterations -1" 105 '^compress: --iterations: must be an integer' "$T/compress" "$CUBE" --sdm "$SDM" --iterations -1
# Validation failures of a value: usage codes, not 1; messages in words.
expect "quality-report --bins 0" 105 '^quality-report: --bins: must be an integer from 1 to 1800 \(got 0\)' "$T/quality-report" "$CUBE" --bins 0
expect "tetmesh --measure eigen" 105 '^tetmesh: --measure: eigen not in \{eig,log,tr\}' "$T/tetmesh" "$SDM" --measure eigen
expect "compress --measure eigen" 105 '^compress: --measure: eigen not in \{eig,log,tr\}' "$T/compress" "$CUBE" --sdm "$SDM" --measure eigen
expect "sdm-from-shape tours" 105 '^sdm-from-shape: shape: tours not in' "$T/sdm-from-shape" tours
expect "sdm-from-shape --voxel 0" 105 '^sdm-from-shape: --voxel: must be > 0 \(got 0\)' "$T/sdm-from-shape" sphere --voxel 0
expect "tetmesh --gamma -1" 105 '^tetmesh: --gamma: must be > 0 \(got -1\)' "$T/tetmesh" "$SDM" --gamma -1
expect "tetmesh --format xyz" 105 '^tetmesh: --format: xyz not in' "$T/tetmesh" "$SDM" --format xyz
# File problems are exit 1.
expect "tetmesh missing input" 1 '^tetmesh: input: missing.ply: no such file$' "$T/tetmesh" missing.ply
expect "compress missing --sdm" 1 '^compress: --sdm: missing.nrrd: no such file$' "$T/compress" "$CUBE" --sdm missing.nrrd
# Unknown options: reported as such (109) with the nearest known one.
expect "quality-report --min-dihedal" 109 '^quality-report: unknown option --min-dihedal \(did you mean --min-dihedral\?\)' \
  "$T/quality-report" "$CUBE" --min-dihedal 10
expect "tetmesh --tet" 109 '^tetmesh: unknown option --tet \(did you mean --tets\?\)' "$T/tetmesh" "$SDM" --tet 10
expect "sdm-from-shape --zzzzzzzz" 109 '^sdm-from-shape: unknown option --zzzzzzzz \(see --help\)$' "$T/sdm-from-shape" sphere --zzzzzzzz
# A negative number is a value, not an option.
"$T/sdm-from-mask" -q "$S/ct/example_ct_crop.nii.gz" --threshold -500 --raw -o ct.nrrd 2> stderr \
  && ok "--threshold -500 is a value" || fail "--threshold -500: $(cat stderr)"
# A value that starts with '-' belongs to its option ("--view-plane -z" is a plane, not an option).
"$T/quality-report" -q "$CUBE" --view v.png --view-plane -z --view-size 96x72 > /dev/null 2> stderr \
  && [ -s v.png ] && ok "--view-plane -z is a value" || fail "--view-plane -z: $(cat stderr)"
# -o into a folder that does not exist: exit 1 before any work (well under a second).
start=$(now)
expect "tetmesh -o /nonexistent/dir/x.vtk" 1 '^tetmesh: --output: /nonexistent/dir/x.vtk: cannot write: folder /nonexistent/dir does not exist$' \
  "$T/tetmesh" "$DRAGON" --tets 50000 -o /nonexistent/dir/x.vtk
ms=$(elapsed_ms "$start" "$(now)")
[ "$ms" -lt 2000 ] && ok "refused in ${ms} ms" || fail "-o check took ${ms} ms"
expect "sdm-from-shape -o /nonexistent/dir/x.nrrd" 1 'folder /nonexistent/dir does not exist$' "$T/sdm-from-shape" sphere -o /nonexistent/dir/x.nrrd
# quality-report's --plot error blames --plot.
expect "quality-report two meshes --plot" 1 '^quality-report: --plot takes exactly one mesh \(2 given\)$' \
  "$T/quality-report" "$CUBE" "$S/tetgen/cube.1.node" --plot h.svg
# .vtu is write-only, and says so.
"$T/mesh-convert" -q "$CUBE" -o cube.vtu || fail "mesh-convert to .vtu"
expect "quality-report x.vtu" 1 'cube.vtu: .vtu is write-only' "$T/quality-report" cube.vtu
# --help lists every tet output format (from the registry) in every tool that writes tet meshes.
for tool in tetmesh candidate-bcc compress mesh-convert; do
  "$T/$tool" --help > help.txt 2>&1
  for f in vtk vtk-ascii mesh tetgen msh msh-ascii vtu; do
    grep -q -- "[ (]$f[,;) ]" help.txt || fail "$tool --help does not list $f"
  done
done
"$T/quality-report" --help | grep -q 'Gmsh .msh' && "$T/quality-report" --help | grep -q '.vtu is write-only' \
  && ok "quality-report --help names .msh and .vtu" || fail "quality-report --help lacks .msh or .vtu"
# tetmesh reads -; -q is quiet (nothing on stderr); the table only with --report.
"$T/tetmesh" - -q < "$SDM" > out.vtk 2> stderr
[ $? -eq 0 ] && head -c 26 out.vtk | grep -q '# vtk DataFile' && [ ! -s stderr ] \
  && ok "tetmesh - -q: a mesh on stdout, nothing on stderr" || fail "tetmesh - -q: $(head -c 300 stderr)"
"$T/tetmesh" - -q --report < "$SDM" > out.vtk 2> stderr
grep -q 'inverted tets' stderr && grep -q '<stdin>' stderr && ok "tetmesh -q --report prints the table" \
  || fail "tetmesh -q --report: $(head -c 300 stderr)"
# Progress: sdm-from-mesh's bvh stage reaches 100 %; compress has no per-iteration lines without --verbose.
"$T/sdm-from-mesh" "$DRAGON" --resolution 16 -o d.nrrd 2> stderr
grep -q 'sdm-from-mesh: bvh 100%' stderr && ok "bvh reaches 100%" || fail "bvh progress: $(cat stderr)"
C=$(dirname "$0")/compress
"$T/compress" "$C/sphere_candidate.vtk" --sdm "$C/sphere_sdm.nrrd" --iterations 20 -o c.vtk 2> stderr
if grep -q 'iteration [0-9]' stderr || ! grep -q 'compress: compress 100%' stderr; then
  fail "compress default output: $(head -c 400 stderr)"
else
  ok "compress: $(wc -l < stderr) lines, no per-iteration ones"
fi
"$T/compress" "$C/sphere_candidate.vtk" --sdm "$C/sphere_sdm.nrrd" --iterations 20 --verbose -o c.vtk 2> stderr
grep -q 'iteration [0-9]' stderr && ok "compress --verbose logs iterations" || fail "compress --verbose: $(head -c 400 stderr)"
finish
