#!/bin/sh
# Regenerates the README pictures in docs/images from the demo meshes (samples/demo.sh):
# cut-away views (quality-report --view) and min-dihedral histograms (quality-report --plot), and
# the multi-label picture (five organs of samples/ct/example_seg.nii.gz, coloured by region).
#   docs/images/make_images.sh BUILD_DIR [DEMO_OUT_DIR]
# DEMO_OUT_DIR holding dragon.vtk and brain.msh from an earlier demo run is reused, else the demo runs.
set -eu
BUILD=${1:?usage: docs/images/make_images.sh BUILD_DIR [DEMO_OUT_DIR]}
BUILD=$(cd "$BUILD" && pwd)
HERE=$(cd "$(dirname "$0")" && pwd)
OUT=${2:-${TMPDIR:-/tmp}/isotet-demo}
T="$BUILD/tools"
[ -x "$T/quality-report" ] || T="$BUILD"
if [ ! -f "$OUT/dragon.vtk" ] || [ ! -f "$OUT/brain.msh" ]; then
  sh "$HERE/../../samples/demo.sh" "$BUILD" "$OUT"
fi
cd "$OUT"  # short file names in the pictures' titles
"$T/quality-report" -q dragon.vtk --view "$HERE/dragon_cutaway.png" --view-plane -z --view-size 800x600 \
  --plot "$HERE/dragon_histogram.svg" >/dev/null
"$T/quality-report" -q brain.msh --view "$HERE/brain_cutaway.png" --view-plane x --view-up z --view-size 800x600 \
  --plot "$HERE/brain_histogram.svg" >/dev/null
SAMPLES="$HERE/../../samples"
"$T/tetmesh" -q "$SAMPLES/ct/example_seg.nii.gz" --labels 1,2,3,5,6 --tets 30000 -o organs.vtk
"$T/quality-report" -q organs.vtk --view "$HERE/organs_cutaway.png" --view-by region --view-plane z --view-size 800x600 \
  >/dev/null
ls -l "$HERE"
