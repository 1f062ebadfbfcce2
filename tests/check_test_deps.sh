#!/bin/sh
# tests/check_test_deps.sh MAKE — each test links what it uses: the tests of the core build
# without the renderer's -dev packages (OSMesa, OpenEXR, libpng, zlib). A dry run with
# those packages' flags replaced by markers must not mention them for these tests.
make=${1:-make}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
st=0 n=0
for t in test_bspline test_solve test_mask test_tess test_fit test_facs test_anim test_text; do
  [ -f "tests/$t.c" ] || continue
  n=$((n + 1))
  out=$($make -s -n -B B="$T" PKG_CONFIG=NO_PKG_CONFIG OSMESA_LIBS=-lNO_OSMESA EXR_LIBS=-lNO_EXR \
        PNG_LIBS=-lNO_PNG ZLIB_LIBS=-lNO_ZLIB QHULL_LIBS=-lNO_QHULL "$T/$t" 2>&1) ||
    { echo "$t: make -n failed"; echo "$out"; st=1; continue; }
  bad=$(echo "$out" | grep -oE 'NO_[A-Z]+ --[a-z]+ [A-Za-z]+|-lNO_[A-Z]+' | grep -v 'cmocka' | sort -u | tr '\n' ' ')
  [ -n "$bad" ] && { echo "$t needs the renderer's packages: $bad"; st=1; }
done
[ $st -eq 0 ] && echo "test deps: $n tests of the core build without OSMesa, OpenEXR, libpng, zlib, qhull"
exit $st
