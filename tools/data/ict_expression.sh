#!/bin/sh
# tools/data/ict_expression.sh IDENTITY.obj NEUTRAL.obj SHAPE.obj — an ICT-FaceKit
# expression carried by another identity (stdout): IDENTITY + (SHAPE - NEUTRAL), vertex by
# vertex (the model is linear; all three share the ICT topology). Lines other than `v` are
# IDENTITY's.
set -e
[ $# -eq 3 ] || { echo "usage: $0 IDENTITY.obj NEUTRAL.obj SHAPE.obj" >&2; exit 2; }
awk -v neutral="$2" -v shape="$3" '
BEGIN {
    while ((getline l < neutral) > 0) { split(l, f, " "); if (f[1] == "v") { nx[n] = f[2]; ny[n] = f[3]; nz[n] = f[4]; n++ } }
    while ((getline l < shape) > 0) { split(l, f, " "); if (f[1] == "v") { sx[m] = f[2]; sy[m] = f[3]; sz[m] = f[4]; m++ } }
    if (n != m) { print neutral " and " shape ": different vertex counts" > "/dev/stderr"; exit 1 }
}
$1 == "v" {
    if (k >= n) { print "the identity has more vertices than " neutral > "/dev/stderr"; exit 1 }
    printf "v %.9g %.9g %.9g\n", $2 + sx[k] - nx[k], $3 + sy[k] - ny[k], $4 + sz[k] - nz[k]; k++; next
}
{ print }' "$1"
