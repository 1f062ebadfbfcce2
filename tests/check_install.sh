#!/bin/sh
# tests/check_install.sh MAKE — installs into a temporary DESTDIR, builds the examples
# against the installed headers, library and pkg-config file, and runs them: fit_synth,
# and engine on a mask the installed facerender fits to its synthetic face, plain and refined.
make=${1:-make}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
$make -s install PREFIX=/usr DESTDIR="$T" >/dev/null || { echo "install failed"; exit 1; }
for f in usr/lib/libfacespline.a usr/include/facespline.h usr/bin/facerender \
         usr/share/man/man1/facerender.1 usr/lib/pkgconfig/facespline.pc; do
  [ -f "$T/$f" ] || { echo "install: $f is missing"; exit 1; }
done
flags=$(PKG_CONFIG_SYSROOT_DIR="$T" PKG_CONFIG_LIBDIR="$T/usr/lib/pkgconfig" pkg-config --cflags --libs facespline) \
  || { echo "install: pkg-config cannot read facespline.pc"; exit 1; }
cc -std=c99 -Wall -Werror examples/fit_synth.c $flags -o "$T/fit_synth" || { echo "install: the example does not build"; exit 1; }
out=$("$T/fit_synth") || { echo "install: the example failed"; exit 1; }
echo "install: $out"
echo "$out" | grep -q '^40000 samples' || exit 1
cc -std=c99 -Wall -Werror examples/engine.c $flags -o "$T/engine" || { echo "install: examples/engine.c does not build"; exit 1; }
"$T/usr/bin/facerender" synth -o "$T/face.fsg" >/dev/null &&
  "$T/usr/bin/facerender" fit "$T/face.fsg" -o "$T/face.fsm" >/dev/null || { echo "install: facerender cannot make a mask"; exit 1; }
# The installed facerender registers a pinned fit to its built-in template, run far from
# the tree (cwd /), and that template is the tree's data/share/ict.fst (the same mask).
"$T/usr/bin/facerender" synth -o "$T/pts.fsg" --rows 120 --cols 130 --landmarks "$T/pts.fsl" >/dev/null &&
  (cd / && "$T/usr/bin/facerender" fit "$T/pts.fsg" --landmarks "$T/pts.fsl" -o "$T/reg.fsm" --json) >"$T/reg.json" &&
  grep -q '"param": "registered", "template": "built-in"' "$T/reg.json" ||
  { echo "install: the installed facerender does not register to its built-in template"; exit 1; }
"$T/usr/bin/facerender" fit "$T/pts.fsg" --landmarks "$T/pts.fsl" -o "$T/named.fsm" --template data/share/ict.fst >/dev/null &&
  cmp -s "$T/reg.fsm" "$T/named.fsm" || { echo "install: the built-in template is not data/share/ict.fst"; exit 1; }
echo "install: fit --landmarks registered to the built-in template, as to data/share/ict.fst"
out=$("$T/engine" "$T/face.fsm" "$T/usr/share/facespline/default.fau") || { echo "install: the engine example failed"; exit 1; }
echo "install: $out"
echo "$out" | grep -q '^engine: 300 frames of 4819 vertices (61 x 79), 9360 triangles' || exit 1
# The same engine on a refined mask (overlays over mouth and eyes): the same buffers, the
# overlays riding in fsp_tess_run.
"$T/usr/bin/facerender" fit "$T/face.fsg" --refine mouth,eyes -o "$T/refined.fsm" >/dev/null &&
  grep -q '^overlay' "$T/refined.fsm" || { echo "install: facerender cannot make a refined mask"; exit 1; }
out=$("$T/engine" "$T/refined.fsm" "$T/usr/share/facespline/default.fau") || { echo "install: the engine example failed on a refined mask"; exit 1; }
echo "install: refined: $out"
echo "$out" | grep -q '^engine: 300 frames of 4819 vertices (61 x 79), 9360 triangles' || exit 1
