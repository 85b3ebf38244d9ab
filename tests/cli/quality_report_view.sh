#!/bin/sh
# quality-report --view: a valid PNG (signature, IHDR size, same bytes on one thread) and SVG are written; a bad extension, a bad
# --view-plane or two meshes fail with exit 1, one stderr line and no file (or temp file) left behind.
# Usage: quality_report_view.sh QUALITY_REPORT MESH OTHER_MESH
set -u
tool=$1
mesh=$2
other=$3
abs() { case $1 in /*) echo "$1" ;; *) echo "$(pwd)/$1" ;; esac; }  # the error cases run in their own folder
tool=$(abs "$tool")
mesh=$(abs "$mesh")
other=$(abs "$other")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
status=0
fail() { echo "FAIL: $*"; status=1; }

"$tool" -q --view "$tmp/cut.png" --view-size 400x300 --view-plane y:0.6 "$mesh" >"$tmp/report.txt" 2>"$tmp/err"
[ $? -eq 0 ] || fail "png: exit status $(cat "$tmp/err")"
grep -q "^MiDA" "$tmp/report.txt" || fail "png: no report on stdout"
sig=$(od -An -tx1 -N8 "$tmp/cut.png" | tr -d ' \n')
[ "$sig" = "89504e470d0a1a0a" ] || fail "png signature $sig"
ihdr=$(od -An -tx1 -j12 -N12 "$tmp/cut.png" | tr -d ' \n')
# "IHDR", width 400 (0x190), height 300 (0x12c), big-endian.
[ "$ihdr" = "49484452000001900000012c" ] || fail "IHDR size $ihdr"
OMP_NUM_THREADS=1 "$tool" -q --view "$tmp/again.png" --view-size 400x300 --view-plane y:0.6 "$mesh" >/dev/null 2>&1
cmp -s "$tmp/cut.png" "$tmp/again.png" || fail "png differs between runs (1 thread against default)"

"$tool" -q --view "$tmp/cut.svg" --view-plane -z "$mesh" >/dev/null 2>"$tmp/err" || fail "svg: $(cat "$tmp/err")"
head -c 5 "$tmp/cut.svg" | grep -q '<?xml' || fail "svg header"
tail -n 1 "$tmp/cut.svg" | grep -q '</svg>' || fail "svg not closed"
polygons=$(grep -c '<polygon' "$tmp/cut.svg")
[ "$polygons" -gt 10 ] || fail "svg has $polygons polygons"

check_error() {  # check_error NAME EXPECTED_MESSAGE ARGS...: exit 1, exactly that one line, no output file
  name=$1
  expected=$2
  shift 2
  mkdir "$tmp/$name"
  (cd "$tmp/$name" && "$tool" -q "$@" >stdout 2>stderr; echo $? >code)
  code=$(cat "$tmp/$name/code")
  [ "$code" -eq 1 ] || fail "$name: exit $code, expected 1"
  [ "$(wc -l <"$tmp/$name/stderr")" -eq 1 ] || fail "$name: stderr is not one line: $(cat "$tmp/$name/stderr")"
  [ "$(cat "$tmp/$name/stderr")" = "$expected" ] || fail "$name: message '$(cat "$tmp/$name/stderr")'"
  [ -s "$tmp/$name/stdout" ] && fail "$name: wrote to stdout"
  left=$(ls -A "$tmp/$name" | grep -v '^stdout$\|^stderr$\|^code$')
  [ -z "$left" ] || fail "$name: left $left"
  echo "$name: $(cat "$tmp/$name/stderr")"
}
check_error extension "quality-report: cut.jpg: --view writes a .png or .svg picture (by the file's extension)" \
  --view cut.jpg "$mesh"
check_error plane "quality-report: --view-plane: expected x, y or z, optionally with a leading - and :FRACTION in [0, 1] (e.g. -y:0.4), got 'w:2'" \
  --view cut.png --view-plane w:2 "$mesh"
check_error size "quality-report: --view-size: expected WIDTHxHEIGHT, each 64..8192 pixels (e.g. 1200x900), got '12x9'" \
  --view cut.png --view-size 12x9 "$mesh"
check_error two_meshes "quality-report: --view takes exactly one mesh" --view cut.png "$mesh" "$other"
[ "$status" -eq 0 ] && echo "view OK ($polygons SVG polygons)"
exit "$status"
