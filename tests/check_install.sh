#!/bin/sh
# tests/check_install.sh MAKE — installs into a temporary DESTDIR, builds the example
# against the installed headers, library and pkg-config file, and runs it.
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
