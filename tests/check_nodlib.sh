#!/bin/sh
# tests/check_nodlib.sh "MAKE" BUILD — a facerender built without dlib (make DLIB=no, as on
# a machine without libdlib-dev) keeps the geometric detector and says so: in --help, in
# landmarks --json, and by refusing --detector dlib.
make=${1:-make} B=${2:-build}/nodlib
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
$make -s B="$B" DLIB=no "$B/facerender" >"$T/log" 2>&1 || { cat "$T/log"; echo "no-dlib build failed"; exit 1; }
FR=$B/facerender st=0
nm "$FR" | grep -q 'tool_dlib_open' && { echo "no-dlib build links the dlib wrapper"; st=1; }
"$FR" landmarks --help | grep -q 'this build has no dlib' || { echo "no-dlib --help does not say so"; st=1; }
"$FR" synth -o "$T/face.fsg" >/dev/null || st=1
"$FR" landmarks "$T/face.fsg" --json >"$T/j" || { echo "no-dlib landmarks failed"; st=1; }
grep -q '"detector": "geometric"' "$T/j" && grep -q '"note": "this build has no dlib"' "$T/j" ||
  { echo "no-dlib landmarks --json does not name the geometric detector"; st=1; }
"$FR" landmarks "$T/face.fsg" --detector dlib >/dev/null 2>"$T/e" && st=1
grep -q 'built without dlib' "$T/e" || { echo "no-dlib --detector dlib is not refused"; st=1; }
[ $st -eq 0 ] && echo "no-dlib build: the geometric detector, said so in --help and --json"
exit $st
