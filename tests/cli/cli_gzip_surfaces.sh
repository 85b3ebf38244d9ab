#!/usr/bin/env bash
# Compressed surfaces (issue 21 item 2): .ply.gz/.stl.gz/.obj.gz/.off.gz and a gzip stream on stdin
# read exactly as the plain files (same mesh, byte for byte after conversion); a truncated .gz is one
# line naming the file; a gzip bomb (8 GiB of zeros behind a PLY header) is refused by the memory
# limit within seconds; tetmesh on a gzip stdin tells a surface from a NIfTI by the inflated bytes.
# usage: cli_gzip_surfaces.sh TOOLS_DIR SAMPLES_DIR WORKDIR
T=$1 S=$2 WORK=$3
export HERE="$(cd "$(dirname "$0")" && pwd)"
. "$(dirname "$0")/hardening_lib.sh"
fresh_dir "$WORK"
cd "$WORK" || exit 1
MC=$T/mesh-convert
"$MC" -q --surface "$S/dragon/dragon_vrip_res4.ply" -o d.ply || exit 1
cp "$S/dragon/dragon_vrip_res4.ply" d.ply
for f in obj off stl; do "$MC" -q --surface d.ply -o "d.$f" || exit 1; done
for f in ply obj off stl; do
  gzip -c "d.$f" > "d.$f.gz"
  "$MC" -q --surface "d.$f" -o "plain_$f.ply" && "$MC" -q --surface "d.$f.gz" -o "gz_$f.ply" \
    && cmp -s "plain_$f.ply" "gz_$f.ply" && ok ".$f.gz reads as .$f" || fail ".$f.gz differs from .$f"
  "$MC" -q --surface - -o "stdin_$f.ply" < "d.$f.gz" && cmp -s "plain_$f.ply" "stdin_$f.ply" \
    && ok "gzip .$f on stdin reads as .$f" || fail "gzip .$f on stdin: $(head -c 200 stdin_$f.ply)"
done
# The SDM tool too (the same reader): identical SDMs from .ply and .ply.gz.
"$T/sdm-from-mesh" -q d.ply --resolution 16 -o a.nrrd && "$T/sdm-from-mesh" -q d.ply.gz --resolution 16 -o b.nrrd \
  && cmp -s a.nrrd b.nrrd && ok "sdm-from-mesh: same SDM from .ply.gz" || fail "sdm-from-mesh .ply.gz"
# Truncated: one line naming the file, exit 1, no output.
size=$(stat -c %s d.ply.gz)
head -c $((size / 2)) d.ply.gz > cut.ply.gz
"$MC" -q --surface cut.ply.gz -o cut.ply 2> stderr; rc=$?
[ "$rc" -eq 1 ] && [ "$(wc -l < stderr)" -eq 1 ] && grep -q '^mesh-convert: cut.ply.gz: truncated gzip data' stderr && [ ! -e cut.ply ] \
  && ok "truncated: $(cat stderr)" || fail "truncated .ply.gz: exit $rc: $(cat stderr)"
# Corrupt deflate data: one line, exit 1.
python3 -c "import sys; b=bytearray(open('d.ply.gz','rb').read()); b[200:260]=bytes(60); open('bad.ply.gz','wb').write(b)"
"$MC" -q --surface bad.ply.gz -o bad.ply 2> stderr; rc=$?
[ "$rc" -eq 1 ] && [ "$(wc -l < stderr)" -eq 1 ] && grep -q 'bad.ply.gz: ' stderr \
  && ok "corrupt: $(cat stderr)" || fail "corrupt .ply.gz: exit $rc: $(cat stderr)"
# A bomb: a PLY header and 8 GiB of zeros in ~8 MB of gzip members.
python3 - <<'PY'
import importlib.util, os, sys
spec = importlib.util.spec_from_file_location("hm", os.path.join(os.environ["HERE"], "hardening_make.py"))
hm = importlib.util.module_from_spec(spec); spec.loader.exec_module(hm)
header = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
open("bomb.ply.gz", "wb").write(hm.gzip_members(header, 8 << 30))
PY
start=$(now)
ISOTET_MEMORY_LIMIT=64M timeout 60 "$MC" -q --surface bomb.ply.gz -o bomb.ply 2> stderr; rc=$?
ms=$(elapsed_ms "$start" "$(now)")
[ "$rc" -eq 1 ] && [ "$(wc -l < stderr)" -eq 1 ] && grep -q 'bomb.ply.gz: inflating the gzip data would need' stderr && [ "$ms" -lt 20000 ] \
  && ok "bomb refused in ${ms} ms: $(cat stderr)" || fail "bomb: exit $rc in ${ms} ms: $(head -c 300 stderr)"
ISOTET_MEMORY_LIMIT=64M timeout 60 "$MC" -q --surface - -o bomb.ply < bomb.ply.gz 2> stderr; rc=$?
[ "$rc" -eq 1 ] && grep -q '<stdin>: inflating the gzip data would need' stderr \
  && ok "bomb on stdin refused: $(cat stderr)" || fail "bomb on stdin: exit $rc: $(head -c 300 stderr)"
# tetmesh on gzip stdin: a surface and a NIfTI told apart by the inflated bytes (the absurd --tets
# makes each stop at the estimate, which names the SDM it would build: a surface's padded grid or
# the NIfTI's own 91x109x91).
"$T/tetmesh" - --tets 2000000000 < d.ply.gz 2> stderr; rc=$?
[ "$rc" -eq 1 ] && grep -q '<stdin>: this request needs about .* SDM 353x260x177' stderr \
  && ok "tetmesh - (gzip PLY): $(cat stderr)" || fail "tetmesh - gzip PLY: exit $rc: $(cat stderr)"
"$T/tetmesh" - --label 1 --tets 2000000000 < "$S/brain/mni152_brain_mask_2mm.nii.gz" 2> stderr; rc=$?
[ "$rc" -eq 1 ] && grep -q '<stdin>: this request needs about .* SDM 91x109x91' stderr \
  && ok "tetmesh - (gzip NIfTI): $(cat stderr)" || fail "tetmesh - gzip NIfTI: exit $rc: $(cat stderr)"
finish
