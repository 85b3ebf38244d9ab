#!/usr/bin/env bash
# Determinism: the same command gives byte-identical output files across two runs with
# OMP_NUM_THREADS=2 and a run with OMP_NUM_THREADS=1.
# usage: hardening_determinism.sh WORKDIR 'COMMAND using $OUT' ['COMMAND using $OUT' ...]
#   Each COMMAND is run by sh with $OUT set to a fresh folder for its outputs (files it writes
#   there, and its stdout saved as $OUT/stdout); $IN is the folder of this script's inputs:
#   grid.vtk (16^3 Kuhn cubes, 24576 tets) and mask.nrrd (24^3 labels: ball 1, box 2).
WORK=$1; shift
. "$(dirname "$0")/hardening_lib.sh"
fresh_dir "$WORK"
export IN="$WORK/in"
mkdir -p "$IN"
python3 "$(dirname "$0")/hardening_make.py" bigmesh 16 "$IN/grid.vtk" || exit 1
python3 "$(dirname "$0")/hardening_make.py" mask 24 "$IN/mask.nrrd" || exit 1
n=0
for command in "$@"; do
  n=$((n + 1))
  for run in a b c; do
    threads=2; [ "$run" = c ] && threads=1
    export OUT="$WORK/$n$run"
    mkdir -p "$OUT"
    if ! OMP_NUM_THREADS=$threads sh -c "$command" > "$OUT/stdout" 2> "$WORK/stderr"; then
      fail "$command (run $run): exit $?: $(head -c 300 "$WORK/stderr")"; continue 2
    fi
  done
  files=$(cd "$WORK/${n}a" && ls)
  for f in $files; do
    cmp -s "$WORK/${n}a/$f" "$WORK/${n}b/$f" || fail "$command: $f differs between two runs"
    cmp -s "$WORK/${n}a/$f" "$WORK/${n}c/$f" || fail "$command: $f differs between 2 threads and 1 thread"
  done
  [ "$files" = "$(cd "$WORK/${n}b" && ls)" ] && [ "$files" = "$(cd "$WORK/${n}c" && ls)" ] \
    || fail "$command: different file sets"
  ok "deterministic: $command ($(echo $files | wc -w) files, $(cat "$WORK/${n}a"/* | wc -c) bytes)"
done
finish
