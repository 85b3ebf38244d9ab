#!/usr/bin/env bash
# Output safety of mesh-convert (registry writers: temp file beside the target + rename):
#  - `mesh-convert big.vtk | head -c 100`: the closed pipe is one error line and exit 1
#    (documented: a broken stdout is an error), no crash/signal death, no staged temp file;
#  - SIGINT/SIGTERM at many moments during a large write: exit 130/143 (or 0 if it finished
#    first), no ".out.tmp-*" left, and out.* is always the old or the complete new file;
#  - while a conversion runs the existing output is never truncated (polled);
#  - a failing conversion leaves an existing output untouched.
# usage: hardening_output.sh MESH_CONVERT WORKDIR
CONVERT=$1 WORK=$2
. "$(dirname "$0")/hardening_lib.sh"
fresh_dir "$WORK"
cd "$WORK"
python3 "$(dirname "$0")/hardening_make.py" bigmesh 28 big.vtk || exit 1
python3 "$(dirname "$0")/hardening_make.py" bigmesh 1 small.vtk || exit 1

# --- SIGPIPE: | head -c 100 ----------------------------------------------------------------
for fmt in vtk vtk-ascii mesh; do
  "$CONVERT" -q big.vtk --format "$fmt" 2> stderr | head -c 100 > head.out
  rc=${PIPESTATUS[0]}
  if [ "$rc" -ne 1 ]; then fail "| head ($fmt): exit $rc, expected 1: $(head -c 300 stderr)"
  elif [ "$(wc -l < stderr)" -ne 1 ] || ! grep -q "broken pipe" stderr; then fail "| head ($fmt): stderr: $(cat stderr)"
  elif [ "$(wc -c < head.out)" -ne 100 ]; then fail "| head ($fmt): got $(wc -c < head.out) bytes"
  else ok "mesh-convert --format $fmt | head -c 100: exit 1, '$(cat stderr)'"; fi
done
"$CONVERT" -q --boundary big.vtk --format ply 2> stderr | head -c 100 > /dev/null
rc=${PIPESTATUS[0]}
[ "$rc" -eq 1 ] && [ "$(wc -l < stderr)" -eq 1 ] && ok "--boundary --format ply | head: exit 1, '$(cat stderr)'" \
  || fail "--boundary ply | head: exit $rc: $(head -c 300 stderr)"
[ -z "$(temp_files .)" ] || fail "stdout staging left: $(temp_files .)"

# --- SIGINT / SIGTERM during a write ---------------------------------------------------------
for ext in vtk mesh node; do
  "$CONVERT" -q small.vtk -o "out.$ext" || { fail "small conversion to .$ext"; continue; }
  old=$(cat out.* | md5sum)
  "$CONVERT" -q big.vtk -o "new.$ext" || { fail "big conversion to .$ext"; continue; }
  new=$(cat new.* | md5sum)
  rm -f new.*
  start=$(now); "$CONVERT" -q big.vtk -o "timing.$ext"; full=$(elapsed_ms "$start" "$(now)"); rm -f timing.*
  # check_run SIGNAL EXPECTED WHEN: one interrupted conversion and what it must leave behind.
  check_run() {
    local signal=$1 expected=$2 when=$3 rc now_sum
    wait "$pid"; rc=$?
    now_sum=$(cat out.* | md5sum)
    if [ "$rc" -ne 0 ] && [ "$rc" -ne "$expected" ]; then
      fail "SIG$signal $when (.$ext): exit $rc, expected $expected (or 0 if finished): $(head -c 300 stderr)"
    elif [ "$rc" -eq 0 ] && [ "$now_sum" != "$new" ]; then fail "SIG$signal $when (.$ext): exit 0 but out.$ext is not the new file"
    elif [ "$now_sum" != "$old" ] && [ "$now_sum" != "$new" ]; then fail "SIG$signal $when (.$ext): out.$ext is partial"
    elif [ -n "$(temp_files .)" ]; then fail "SIG$signal $when (.$ext): left $(temp_files .)"
    fi
    last_rc=$rc
    # Back to the old output for the next round.
    [ "$now_sum" = "$new" ] && { rm -f out.*; "$CONVERT" -q small.vtk -o "out.$ext"; }
  }
  timed=0 during=0 seen=0
  for signal in INT TERM; do
    [ "$signal" = INT ] && expected=130 || expected=143
    # At fractions of the measured write time: the signal lands anywhere from the read to after
    # the rename. The status is the tool's own (wait on its pid): 130/143, or 0 if it finished.
    for fraction in 5 15 30 45 60 75 90; do
      delay=$(awk -v f="$fraction" -v t="$full" 'BEGIN { printf "%.3f", f * t / 100000 }')
      "$CONVERT" -q big.vtk -o "out.$ext" 2> stderr &
      pid=$!
      sleep "$delay"
      kill -s "$signal" "$pid" 2> /dev/null
      check_run "$signal" "$expected" "at ${delay}s"
      [ "$last_rc" -eq "$expected" ] && timed=$((timed + 1))
    done
    # Signalled while its temp file is open, so the signal surely lands during the write itself
    # whatever the load does to sleep's timing (a count over the timed runs alone failed CI at 7
    # of 14). The tool is frozen (SIGSTOP, state T in /proc) while the shell looks for the file,
    # so it cannot finish between the look and the signal; the signal waits for SIGCONT.
    for round in 1 2 3; do
      "$CONVERT" -q big.vtk -o "out.$ext" 2> stderr &
      pid=$!
      while kill -s STOP "$pid" 2> /dev/null; do
        state=
        while [ -r "/proc/$pid/stat" ]; do
          read -r stat < "/proc/$pid/stat" || break
          state=${stat##*) }; state=${state%% *}
          [ "$state" = T ] || [ "$state" = Z ] && break
        done
        open_temps=(.out*.tmp-*)
        if [ "$state" = T ] && [ -e "${open_temps[0]}" ]; then
          seen=$((seen + 1)); kill -s "$signal" "$pid"; kill -s CONT "$pid"; break
        fi
        kill -s CONT "$pid" 2> /dev/null
      done
      check_run "$signal" "$expected" "with its temp file open"
      [ "$last_rc" -eq "$expected" ] && during=$((during + 1))
    done
  done
  [ "$seen" -eq 6 ] || fail "SIGINT/SIGTERM (.$ext): the temp file was caught open in only $seen of 6 runs"
  [ "$during" -eq 6 ] || fail "SIGINT/SIGTERM (.$ext): only $during of 6 runs signalled during the write exited 130/143"
  ok "SIGINT/SIGTERM during a ${full} ms write of .$ext: $during of 6 runs signalled with the temp file open and $timed of 14 timed runs exited 130/143; output old or complete, exit 0 only with the new one, no temp file"
  rm -f out.*
done

# --- the existing output is never truncated while a new one is written -----------------------
"$CONVERT" -q small.vtk -o watched.vtk
old=$(md5sum < watched.vtk)
"$CONVERT" -q big.vtk -o expected.vtk; new=$(md5sum < expected.vtk); rm expected.vtk
"$CONVERT" -q big.vtk --format vtk-ascii -o watched.vtk.ascii &
pid_ascii=$!
"$CONVERT" -q big.vtk -o watched.vtk &
pid=$!
polls=0 bad=0
while kill -0 "$pid" 2> /dev/null; do
  sum=$(md5sum < watched.vtk)
  [ "$sum" = "$old" ] || [ "$sum" = "$new" ] || bad=$((bad + 1))
  polls=$((polls + 1))
done
wait "$pid"; rc=$?; wait "$pid_ascii"
sum=$(md5sum < watched.vtk)
[ "$rc" -eq 0 ] && [ "$sum" = "$new" ] && [ "$bad" -eq 0 ] && [ "$polls" -ge 3 ] \
  && ok "existing output polled $polls times during the write: always old or complete" \
  || fail "watched output: exit $rc, $bad of $polls polls saw a partial file (at least 3 polls needed)"

# --- a failing conversion keeps the existing output ----------------------------------------
printf '# vtk DataFile Version 3.0\nbad\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n0 0 0\n' > bad.vtk
before=$(md5sum < watched.vtk)
"$CONVERT" -q bad.vtk -o watched.vtk 2> stderr; rc=$?
[ "$rc" -eq 1 ] && [ "$(md5sum < watched.vtk)" = "$before" ] && [ -z "$(temp_files .)" ] \
  && ok "failed conversion (exit 1: $(cat stderr)) left the existing output unchanged" \
  || fail "failed conversion: exit $rc, output changed or temp left"
finish
