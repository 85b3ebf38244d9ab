#!/usr/bin/env bash
# tetmesh --labels end to end (issue 18): a small NRRD label volume (two touching boxes and a third
# label on top, written here) becomes one mesh whose regions come out in every writer (VTK
# CELL_DATA region, msh physical groups "region_L", Medit refs); quality-report --by-region gives
# one closed region per label; the bytes do not depend on the thread count; an absent label is
# one line naming it, exit 1, no output file; --help carries the example.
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
"$T/tetmesh" -q labels.nrrd --labels 1,5 --merge 2:1 --tets 4000 -o merged.vtk 2> stderr; rc=$?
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
