#!/usr/bin/env bash
# Runs every shell example of README.md's tool section as written (issue 21 item 5): the ```sh
# block after the line naming this script, line by line, in a scratch folder that looks like the
# repository root (samples/ linked), with the built tools first on the PATH. A line passes on exit
# 0 (quality-report's gate line: 0 or 2, a verdict). Every line must run: an example whose input
# does not exist fails here.
# usage: readme_examples.sh README TOOLS_DIR SAMPLES_DIR WORKDIR
README=$1 T=$2 S=$3 WORK=$4
. "$(dirname "$0")/hardening_lib.sh"
fresh_dir "$WORK"
cd "$WORK" || exit 1
ln -s "$S" samples
export PATH="$T:$PATH"
awk '/readme_examples.sh/ { armed = 1 } armed && /^```sh$/ { inside = 1; next } inside && /^```$/ { exit } inside' "$README" \
  | grep -v '^#' | grep -v '^$' > examples.sh
count=$(wc -l < examples.sh)
[ "$count" -ge 10 ] || fail "found only $count example lines in $README"
n=0
while IFS= read -r line; do
  n=$((n + 1))
  bash -c "$line" > "out_$n" 2> "err_$n" < /dev/null; rc=$?
  if [ "$rc" -eq 0 ] || { [ "$rc" -eq 2 ] && [[ $line == *--min-dihedral* ]]; }; then
    ok "[$n] exit $rc: $line"
  else
    fail "[$n] exit $rc: $line: $(tail -c 300 "err_$n")"
  fi
done < examples.sh
finish
