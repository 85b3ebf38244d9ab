#!/usr/bin/env bash
# tetmesh --labels end to end (issue 18): a small NRRD label volume (two touching boxes and a third
# label on top, written here) becomes one mesh whose regions come out in every writer (VTK
# CELL_DATA region, msh physical groups "region_L", Medit refs); quality-report --by-region gives
# one closed region per label; --names, the interface triangles and the per-region surfaces
# (regions_check.py: against the tets; meshio reads the named groups); the bytes do not depend on
# the thread count; an absent label or a bad name table is one line naming it, exit 1, no output
# file; --help carries the example.
# usage: tetmesh_labels.sh TOOLS_DIR WORKDIR
T=$1 WORK=$2
. "$(dirname "$0")/hardening_lib.sh"
fresh_dir "$WORK"
cd "$WORK" || exit 1
python3 - <<'PY'
n = 24
data = bytearray(n * n * n)
for k in range(n):
    for j in range(n):
        for i in range(n):
            label = 0
            if 4 <= i < 20 and 4 <= j < 20 and 4 <= k < 12:
                label = 1 if i < 12 else 2
            elif 4 <= i < 20 and 4 <= j < 20 and 12 <= k < 18:
                label = 5
            data[i + n * (j + n * k)] = label
with open("labels.nrrd", "wb") as f:
    f.write(b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 24 24 24\nspacings: 1 1 1\nencoding: raw\n\n")
    f.write(bytes(data))
PY
OMP_NUM_THREADS=2 "$T/tetmesh" -q labels.nrrd --labels all --tets 6000 -o two.vtk 2> stderr; rc=$?
[ "$rc" -eq 0 ] && [ -s two.vtk ] && ok "--labels all: exit 0" || fail "--labels all: exit $rc: $(cat stderr)"
grep -aq '^SCALARS region int' two.vtk && ok "VTK CELL_DATA region" || fail "no region scalars in the VTK"
if [ "${3:-}" = determinism ]; then  # tetmesh_labels:determinism (release_only): only this check
  OMP_NUM_THREADS=1 "$T/tetmesh" -q labels.nrrd --labels all --tets 6000 -o one.vtk 2> stderr
  cmp -s one.vtk two.vtk && ok "1 and 2 threads: same bytes" || fail "1 and 2 threads differ"
  finish
  exit
fi
"$T/quality-report" two.vtk --by-region > table 2> stderr; rc=$?
rows=$(grep -cE '^ +[125] +[0-9]+ +[0-9.]+ +[0-9.]+ +[0-9.e+]+ +yes ' table)
[ "$rc" -eq 0 ] && [ "$rows" -eq 3 ] && ok "--by-region: 3 closed regions" || fail "--by-region: exit $rc, $rows closed rows: $(cat table stderr)"
"$T/mesh-convert" two.vtk -o two.msh 2> stderr && grep -aq '"region_5"' two.msh && grep -aq '"region_1"' two.msh \
  && ok "msh physical groups" || fail "msh: no region_ physical names: $(cat stderr)"
# Region outputs: --names, the interface triangles (checked against the tets by regions_check.py,
# through our .msh reader and the .mesh writer), one closed surface per region.
printf '# organs\n1 liver\n2,spleen\n    7   255 0 0 1 1 1    "absent one"\n' > names.txt
"$T/tetmesh" -q labels.nrrd --labels all --tets 6000 --names names.txt -o regions.msh --surface regions.off 2> stderr; rc=$?
[ "$rc" -eq 0 ] && [ "$(wc -l < stderr)" -eq 1 ] && grep -q '^tetmesh: names.txt: warning: 1 named label not meshed: 7 (absent one)$' stderr \
  && ok "--names: a warning line for the name of a label not meshed" || fail "--names: exit $rc: $(cat stderr)"
for group in '3 1 "liver"' '3 2 "spleen"' '3 5 "region_5"' '2 12 "interface_1_2"' '2 15 "interface_1_5"' '2 25 "interface_2_5"' \
             '2 1 "boundary_1"' '2 5 "boundary_5"'; do
  grep -aqx "$group" regions.msh && ok "msh physical group $group" || fail "msh: no physical name line '$group'"
done
"$T/mesh-convert" regions.msh -o regions.mesh 2> stderr && python3 "$(dirname "$0")/regions_check.py" regions.mesh 10 \
  1=regions_label_1.off 2=regions_label_2.off 5=regions_label_5.off > check 2>&1 && cat check \
  || fail "regions_check: $(cat stderr check)"
[ ! -e regions.off ] && ok "--surface regions.off: one file per region, no regions.off" || fail "regions.off written"
"$T/mesh-convert" regions.msh -o regions.vtk 2> stderr && grep -aq '^FIELD region_names 2$' regions.vtk \
  && "$T/quality-report" regions.vtk --by-region > table 2>&1 && [ "$(grep -cE '^ +[125] +[0-9]+ .* yes ' table)" -eq 3 ] \
  && ok "VTK: FIELD region_names, tets only (--by-region: 3 closed regions)" || fail "VTK names: $(cat stderr table)"
if /usr/bin/python3 -c 'import meshio' 2> /dev/null; then
  "$T/quality-report" -q regions.msh --annotate annotated.msh > /dev/null 2>&1 || fail "quality-report --annotate annotated.msh"
  /usr/bin/python3 - > check 2> check_err <<'PY' && ok "meshio: $(cat check)" || fail "meshio: $(cat check check_err)"
import meshio
m = meshio.read("regions.msh")
f = {k: [int(x) for x in v] for k, v in m.field_data.items()}
assert f["liver"] == [1, 3] and f["spleen"] == [2, 3] and f["region_5"] == [5, 3], f
assert f["interface_1_2"] == [12, 2] and f["boundary_5"] == [5, 2], f
tets = sum(len(b.data) for b in m.cells if b.type == "tetra")
tris = sum(len(b.data) for b in m.cells if b.type == "triangle")
v = meshio.read("regions.vtk")
assert [int(x) for x in v.field_data["liver"]] == [1] and len(v.cells_dict["tetra"]) == tets, v.field_data
a = meshio.read("annotated.msh")  # cell fields on the tets, NaN on the triangles
assert sum(len(b.data) for b in a.cells if b.type == "triangle") == tris and a.cell_data, list(a.cell_data)
print(f"msh physical names as field_data, {tets} tets and {tris} triangles; the VTK names; an annotated .msh")
PY
fi
printf '1 liver\nspleen 2\n' > bad_names.txt
"$T/tetmesh" labels.nrrd --labels all --names bad_names.txt -o bad.msh 2> stderr; rc=$?
[ "$rc" -eq 1 ] && [ "$(wc -l < stderr)" -eq 1 ] && grep -q "bad_names.txt:2: the label of 'spleen 2' is not an integer" stderr \
  && ! grep -q 'sdm' stderr && [ ! -e bad.msh ] && ok "bad name table: $(cat stderr)" || fail "bad name table: exit $rc: $(cat stderr)"
python3 -c "
import struct
n = 8
d = bytearray(2 * n ** 3)
for k in range(n):
    for j in range(n):
        for i in range(n):
            struct.pack_into('<H', d, 2 * (i + n * (j + n * k)), 30000 if min(i, j, k) >= 2 and max(i, j, k) < 6 else 0)
open('big.nrrd', 'wb').write(b'NRRD0004\\ntype: uint16\\ndimension: 3\\nsizes: 8 8 8\\nendian: little\\nencoding: raw\\n\\n' + bytes(d))"
"$T/tetmesh" -q big.nrrd --labels all -o big.msh 2> stderr; rc=$?
[ "$rc" -eq 1 ] && [ "$(wc -l < stderr)" -eq 1 ] && grep -q '^tetmesh: big.nrrd: interface markers: label 30000 is too large' stderr \
  && [ ! -e big.msh ] && ok "label 30000: markers beyond 32 bits refused up front" || fail "label 30000: exit $rc: $(cat stderr)"
"$T/tetmesh" labels.nrrd --labels all --surface - -o dash.msh 2> stderr; rc=$?
[ "$rc" -eq 1 ] && grep -q -- '--surface needs a surface file name' stderr && [ ! -e dash.msh ] \
  && ok "--surface - with --labels: refused before the work" || fail "--surface -: exit $rc: $(cat stderr)"
"$T/tetmesh" -q labels.nrrd --labels 1,5 --merge 2:1 --tets 4000 -o merged.vtk --surface merged.glb 2> stderr; rc=$?
python3 - > check 2>&1 <<'PY' && ok "$(cat check)" || fail "glb: $(cat check)"
import json, struct
data = open("merged.glb", "rb").read()
length, kind = struct.unpack_from("<II", data, 12)
doc = json.loads(data[20:20 + length])
names = [n["name"] for n in doc["nodes"]]
assert names == ["region_1", "region_5"], names
print(f"--surface merged.glb: one node per region {names}")
PY
"$T/quality-report" merged.vtk --by-region > table 2>&1
rows=$(grep -cE '^ +[15] +[0-9]+ .* yes ' table)
[ "$rc" -eq 0 ] && [ "$rows" -eq 2 ] && ! grep -qE '^ +2 +[0-9]' table && ok "--merge 2:1: regions 1 and 5" \
  || fail "--merge: exit $rc: $(cat table stderr)"
"$T/tetmesh" labels.nrrd --labels 1,7 -o absent.vtk 2> stderr; rc=$?
[ "$rc" -eq 1 ] && [ "$(wc -l < stderr)" -eq 1 ] && grep -q 'label 7 is not in the volume' stderr && [ ! -e absent.vtk ] \
  && ok "absent label: $(cat stderr)" || fail "absent label: exit $rc: $(cat stderr)"
"$T/tetmesh" --help > help 2>&1
grep -q -- '--labels all' help && ok "--help shows a --labels example" || fail "--help has no --labels example"
finish
