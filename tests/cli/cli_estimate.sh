#!/usr/bin/env bash
# Fail fast (issue 21 item 3): an absurd --tets is refused before any large allocation, in under
# 2 s, with the estimate in its one line; a target the SDM's resolution cannot support says what
# it can. The supported maximum is 12·V/(voxel/2)³ (lib/pipeline/tetmesh_estimate.h): checked
# here against V from an independent computation (python, divergence theorem on the PLY).
# usage: cli_estimate.sh TOOLS_DIR SAMPLES_DIR WORKDIR
T=$1 S=$2 WORK=$3
. "$(dirname "$0")/hardening_lib.sh"
fresh_dir "$WORK"
cd "$WORK" || exit 1
DRAGON=$S/dragon/dragon_vrip_res4.ply
start=$(now)
ISOTET_MEMORY_LIMIT=16G "$T/tetmesh" "$DRAGON" --tets 2000000000 -o x.vtk 2> stderr; rc=$?
ms=$(elapsed_ms "$start" "$(now)")
# 2e9 tets at 800 bytes = 1490 GiB (+ 0.36 GiB of SDM); the SDM at 320 cells: 353x260x177 samples.
[ "$rc" -eq 1 ] && [ "$ms" -lt 2000 ] && [ "$(wc -l < stderr)" -eq 1 ] && [ ! -e x.vtk ] \
  && grep -q 'this request needs about 1490 GiB (about 2e+09 tets at ~800 bytes each, SDM 353x260x177), more than the 16 GiB allowed' stderr \
  && ok "--tets 2e9 refused in ${ms} ms: $(cat stderr)" || fail "--tets 2e9: exit $rc in ${ms} ms: $(cat stderr)"
# A volume: the brain mask's own grid.
ISOTET_MEMORY_LIMIT=16G "$T/tetmesh" "$S/brain/mni152_brain_mask_2mm.nii.gz" --tets 100000000 2> stderr; rc=$?
[ "$rc" -eq 1 ] && grep -q 'needs about 74.5 GiB (about 1e+08 tets .*SDM 91x109x91)' stderr \
  && ok "volume: $(cat stderr)" || fail "volume --tets 1e8: exit $rc: $(cat stderr)"
# --spacing: 12·V/h_f³ with V the box volume of the SDM's inside.
# Resolution: at --resolution 16 the dragon's SDM voxel is extent/16; the maximum 96·V/voxel³.
read -r V EXTENT < <(python3 - "$DRAGON" <<'PY'
import sys
lines = open(sys.argv[1]).read().split("\n")
end = lines.index("end_header")
nv = int([l for l in lines[:end] if l.startswith("element vertex")][0].split()[2])
nf = int([l for l in lines[:end] if l.startswith("element face")][0].split()[2])
pts = [tuple(float(x) for x in lines[end + 1 + i].split()[:3]) for i in range(nv)]
six = 0.0
for line in lines[end + 1 + nv:end + 1 + nv + nf]:
    idx = [int(x) for x in line.split()]
    n, idx = idx[0], idx[1:]
    for k in range(1, n - 1):
        a, b, c = pts[idx[0]], pts[idx[k]], pts[idx[k + 1]]
        six += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])
ext = max(max(p[i] for p in pts) - min(p[i] for p in pts) for i in range(3))
print(abs(six) / 6, ext)
PY
)
expected=$(python3 -c "v=$V; h=$EXTENT/16; m=12*v/(h/2)**3; print('%.0f' % m if m < 1e6 else '%.3g' % m)")
ISOTET_MEMORY_LIMIT=1000G "$T/tetmesh" "$DRAGON" --resolution 16 --tets 1000000 2> stderr; rc=$?
[ "$rc" -eq 1 ] && grep -q -- "--tets 1000000 is more than the SDM at --resolution 16 (voxel [0-9.]*) supports: at most about $expected tets" stderr \
  && ok "resolution limit ($expected expected): $(cat stderr)" || fail "resolution limit, expected $expected: exit $rc: $(cat stderr)"
finish
