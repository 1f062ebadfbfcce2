#!/bin/sh
# tests/check_nodlib.sh "MAKE" BUILD — a facerender built without dlib (make DLIB=no, as on
# a machine without libdlib-dev) keeps the geometric detector and says so: in --help, in
# landmarks --json, and by refusing --detector dlib. The binary is BUILD/nodlib/facerender,
# made of BUILD's objects with detect.c compiled without dlib (the Makefile's rule); that
# `make DLIB=no` itself gives such a build is checked on its commands (make -n): no dlib
# wrapper, no FSP_HAVE_DLIB, no -ldlib.
make=${1:-make} B=${2:-build}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
$make -s B="$B" "$B/nodlib/facerender" >"$T/log" 2>&1 || { cat "$T/log"; echo "no-dlib build failed"; exit 1; }
FR=$B/nodlib/facerender st=0
$make -s -n -B B="$T/dry" DLIB=no "$T/dry/facerender" >"$T/dry.log" 2>&1 || { cat "$T/dry.log"; echo "make -n DLIB=no failed"; st=1; }
grep -q 'tools/features/detect.c' "$T/dry.log" || { echo "make -n DLIB=no does not build detect.c"; st=1; }
grep -E 'dlib_detect|FSP_HAVE_DLIB|-ldlib' "$T/dry.log" | head -n 3 | sed 's/^/  /' | grep . &&
  { echo "make DLIB=no still builds or links dlib"; st=1; }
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
