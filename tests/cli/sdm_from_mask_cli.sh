#!/bin/sh
# sdm-from-mask on small NRRD masks: a good run keeps the grid; bad input exits 1 with exactly one
# stderr line starting with the tool and file name, nothing on stdout, no output file left behind.
# Usage: sdm_from_mask_cli.sh SDM_FROM_MASK
set -u
tool=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
status=0

# A 6x6x5 uint8 mask, spacing 1 1 2, origin (1,2,3), with a 3x3x2 block of 1 and one voxel of 7.
{
  printf 'NRRD0004\ntype: uchar\ndimension: 3\nsizes: 6 6 5\nspace: right-anterior-superior\n'
  printf 'space directions: (1,0,0) (0,1,0) (0,0,2)\nspace origin: (1,2,3)\nencoding: ascii\n\n'
  for k in 0 1 2 3 4; do for j in 0 1 2 3 4 5; do for i in 0 1 2 3 4 5; do
    v=0
    if [ $i -ge 1 ] && [ $i -le 3 ] && [ $j -ge 1 ] && [ $j -le 3 ] && [ $k -ge 1 ] && [ $k -le 2 ]; then v=1; fi
    if [ $i -eq 5 ] && [ $j -eq 5 ] && [ $k -eq 4 ]; then v=7; fi
    printf '%s ' $v
  done; done; done
  printf '\n'
} >"$tmp/mask.nrrd"

expect_header() {  # expect_header NAME FILE
  header=$(sed -n '1,/^$/p' "$2")
  for line in '^sizes: 6 6 5$' '^space directions: (1,0,0) (0,1,0) (0,0,2)$' '^space origin: (1,2,3)$' '^type: float$'; do
    if ! printf '%s\n' "$header" | grep -q "$line"; then echo "FAIL $1: no $line"; status=1; fi
  done
}

"$tool" -q "$tmp/mask.nrrd" --label 1 -o "$tmp/sdm.nrrd" || { echo "FAIL label run"; status=1; }
expect_header label "$tmp/sdm.nrrd"
"$tool" -q "$tmp/mask.nrrd" --raw > "$tmp/raw.nrrd" || { echo "FAIL raw to stdout"; status=1; }
expect_header raw_stdout "$tmp/raw.nrrd"
"$tool" -q "$tmp/mask.nrrd" --threshold 0.5 --knot-spacing 1 --alpha 0.5 --band 2 -o "$tmp/t.nrrd" || { echo "FAIL threshold run"; status=1; }
expect_header threshold "$tmp/t.nrrd"

# The body, not only the header: a voxelised sphere (r = 5.5 voxels, centre off the grid, 18^3)
# against the exact |x - c| - r at the voxel centres within the band |phi| <= 3 voxels. The claim
# is 0.5 voxel max (lib/sdm/sdm_from_mask.h; measured 0.27 here); --raw (Φ_zc ± h/2) is within 1
# (0.93). Each option changes the map by >= 0.05 voxel (--knot-spacing 1: 0.29, --alpha 1: 0.26,
# --band 2: 0.38) and stays within 1 voxel (0.31, 0.31, 0.44).
checker="python3 $(dirname "$0")/sdm_check.py"
ball="8.5 8.3 8.7 5.5"
# shellcheck disable=SC2086
$checker make-sphere-mask "$tmp/ball.nrrd" 18 $ball || status=1
"$tool" -q "$tmp/ball.nrrd" -o "$tmp/ball_sdm.nrrd" || { echo "FAIL ball run"; status=1; }
# shellcheck disable=SC2086
$checker mask-sphere "$tmp/ball_sdm.nrrd" $ball --tol 0.5 --band 3 || { echo "FAIL ball: not within 0.5 voxel of the exact sphere"; status=1; }
"$tool" -q "$tmp/ball.nrrd" --raw -o "$tmp/ball_raw.nrrd" || { echo "FAIL ball --raw run"; status=1; }
# shellcheck disable=SC2086
$checker mask-sphere "$tmp/ball_raw.nrrd" $ball --tol 1.0 --band 3 || { echo "FAIL ball --raw: not within 1 voxel"; status=1; }
for option in "--knot-spacing 1" "--alpha 1" "--band 2"; do
  # shellcheck disable=SC2086
  "$tool" -q "$tmp/ball.nrrd" $option -o "$tmp/ball_opt.nrrd" || { echo "FAIL ball $option run"; status=1; }
  $checker differ "$tmp/ball_sdm.nrrd" "$tmp/ball_opt.nrrd" --min 0.05 || { echo "FAIL $option did not change the output"; status=1; }
  # shellcheck disable=SC2086
  $checker mask-sphere "$tmp/ball_opt.nrrd" $ball --tol 1.0 --band 3 || { echo "FAIL ball $option: not within 1 voxel"; status=1; }
done

check() {  # check NAME EXPECTED_PREFIX INPUT ARGS...
  name=$1
  prefix=$2
  shift 2
  mkdir -p "$tmp/out"
  "$tool" -q "$@" -o "$tmp/out/out.nrrd" >"$tmp/stdout" 2>"$tmp/stderr"
  code=$?
  lines=$(wc -l <"$tmp/stderr")
  if [ "$code" -ne 1 ]; then echo "FAIL $name: exit $code, expected 1"; status=1; fi
  if [ "$lines" -ne 1 ]; then echo "FAIL $name: $lines stderr lines, expected 1"; status=1; fi
  if ! grep -q "^$prefix" "$tmp/stderr"; then echo "FAIL $name: message does not start with '$prefix'"; status=1; fi
  if [ -s "$tmp/stdout" ]; then echo "FAIL $name: wrote to stdout"; status=1; fi
  if [ -n "$(ls -A "$tmp/out")" ]; then echo "FAIL $name: left $(ls -A "$tmp/out")"; status=1; fi
  echo "$name: $(cat "$tmp/stderr")"
  rm -rf "$tmp/out"
}

echo hello >"$tmp/text.txt"
check not_a_volume "sdm-from-mask: $tmp/text.txt: " "$tmp/text.txt"
printf 'NRRD0004\ntype: uchar\ndimension: 2\nsizes: 2 2\nencoding: ascii\n\n1 0 0 0\n' >"$tmp/flat2.nrrd"
check two_d "sdm-from-mask: $tmp/flat2.nrrd: .*2-D" "$tmp/flat2.nrrd"
printf 'NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 1\nencoding: ascii\n\n1 0 0 0\n' >"$tmp/flat3.nrrd"
check one_slice "sdm-from-mask: $tmp/flat3.nrrd: a 2-D image" "$tmp/flat3.nrrd"
printf 'NRRD0004\ntype: block\nblock size: 2\ndimension: 3\nsizes: 2 2 2\nendian: little\nencoding: raw\n\n0123456789abcdef' >"$tmp/block.nrrd"
check unsupported_type "sdm-from-mask: $tmp/block.nrrd: unsupported" "$tmp/block.nrrd"
check label_absent "sdm-from-mask: $tmp/mask.nrrd: label 5 is absent (values present: 0, 1, 7)" "$tmp/mask.nrrd" --label 5
check empty "sdm-from-mask: $tmp/mask.nrrd: empty mask" "$tmp/mask.nrrd" --threshold 100
check full "sdm-from-mask: $tmp/mask.nrrd: full mask" "$tmp/mask.nrrd" --threshold -1
exit $status
