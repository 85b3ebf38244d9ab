#!/bin/sh
# The paper's torus (example 1) with the single-purpose tools as a pipe:
#   samples/torus.sh BUILD_DIR [OUT_DIR]
# sdm-from-shape writes the exact SDM (major radius 1, tube radius 0.4, voxel 0.02); candidate-bcc
# builds the graded BCC candidate; compress pulls its boundary onto the surface; quality-report
# prints the table. --padding 16: the candidate reaches about one finest edge beyond the surface,
# compress needs the SDM (and its B-spline support) to cover it, with room to spare. The same job in one process: tetmesh OUT_DIR/torus.nrrd -o torus.vtk
set -eu
BUILD=${1:?usage: samples/torus.sh BUILD_DIR [OUT_DIR]}
OUT=${2:-${TMPDIR:-/tmp}/isotet-torus}
mkdir -p "$OUT"
T="$BUILD/tools"
[ -x "$T/sdm-from-shape" ] || T="$BUILD"
"$T/sdm-from-shape" torus --major 1 --minor 0.4 --voxel 0.02 --padding 16 -q -o "$OUT/torus.nrrd"
"$T/candidate-bcc" "$OUT/torus.nrrd" -q | "$T/compress" --sdm "$OUT/torus.nrrd" -q -o "$OUT/torus.vtk"
"$T/quality-report" "$OUT/torus.vtk" --sdm "$OUT/torus.nrrd"
