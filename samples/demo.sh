#!/bin/sh
# The demo behind `./run demo`: meshes the bundled dragon surface and brain mask end to end and
# prints their quality side by side. Reads only samples/ (no shared data needed).
#   samples/demo.sh BUILD_DIR [OUT_DIR]
set -eu
BUILD=${1:?usage: samples/demo.sh BUILD_DIR [OUT_DIR]}
HERE=$(cd "$(dirname "$0")" && pwd)
OUT=${2:-${TMPDIR:-/tmp}/isotet-demo}
mkdir -p "$OUT"
T="$BUILD/tools"
[ -x "$T/tetmesh" ] || T="$BUILD"
start=$(date +%s)

echo "== dragon (Stanford dragon res4 PLY, surface -> SDM -> BCC candidate -> compress)"
"$T/tetmesh" "$HERE/dragon/dragon_vrip_res4.ply" --tets 60000 -o "$OUT/dragon.vtk" --surface "$OUT/dragon.glb"

echo "== brain (MNI152 brain mask, 2 mm: mask -> SDM -> BCC candidate -> compress)"
"$T/tetmesh" "$HERE/brain/mni152_brain_mask_2mm.nii.gz" --tets 20000 -o "$OUT/brain.msh" --surface "$OUT/brain.glb"

echo "== side by side"
"$T/quality-report" "$OUT/dragon.vtk" "$OUT/brain.msh"
echo "demo: meshes, boundaries (.glb) in $OUT; $(( $(date +%s) - start )) s"
