#!/bin/sh
# tools/data/ict_landmarks.sh MESH.obj vertex_indices.json GRID.fsg [IMPORT_REPORT] — the
# four characteristic points of an ICT-FaceKit mesh as a facespline-landmarks file
# (stdout) on GRID, the grid `facerender import MESH` made of it. With IMPORT_REPORT (what
# that import printed: its "head frame: axis through (...) up (...), face toward (...)"
# line) the grid is the head scanner's, in that frame; without it, the grid is the one
# `import --axis 0 0` makes (about the mesh's y axis, x = z = 0).
# Eye centres are the means of the 68-point landmarks 36-41 and 42-47 (the subject's right
# and left eye), the mouth corners landmarks 48 and 54 (idx_to_landmark_verts); a point's
# grid row and column are its height and its angle atan2(x, z) on the grid's cylinder.
# The ICT eye-centre landmarks lie a few mm behind the cornea: on the cylinder that changes
# the angle and height by little.
set -e
[ $# -eq 3 ] || [ $# -eq 4 ] || { echo "usage: $0 MESH.obj vertex_indices.json GRID.fsg [IMPORT_REPORT]" >&2; exit 2; }
frame="0 0 0 0 1 0 0 0 1" head=0
if [ $# -eq 4 ]; then
  frame=$(sed -n 's/.*head frame: axis through (\([^)]*\)) up (\([^)]*\)), face toward (\([^)]*\)).*/\1 \2 \3/p' "$4" | tr -d ,)
  [ -n "$frame" ] || { echo "$4: no 'head frame:' line of facerender import" >&2; exit 1; }
  head=1
fi
idx=$(tr -d '\n' <"$2" | sed -n 's/.*"idx_to_landmark_verts": *\[\([^]]*\)\].*/\1/p')
[ -n "$idx" ] || { echo "$2: no idx_to_landmark_verts" >&2; exit 1; }
awk -v idx="$idx" -v grid="$3" -v frame="$frame" -v head="$head" '
BEGIN {
    n = split(idx, L, /[ ,]+/); k = 0
    for (i = 1; i <= n; i++) if (L[i] != "") lm[k++] = L[i] + 0
    if (k != 68) { print "expected 68 landmark vertices, got " k > "/dev/stderr"; exit 1 }
    while ((getline line < grid) > 0) {
        split(line, f, " ")
        if (f[1] == "cylinder") { y0 = f[2]; dy = f[3]; th0 = f[4]; dth = f[5]; have = 1; break }
    }
    if (!have) { print grid ": no cylinder line" > "/dev/stderr"; exit 1 }
    pi = atan2(0, -1)
    split(frame, F, " ")
    for (k = 0; k < 3; k++) { o[k] = F[k + 1]; ey[k] = F[k + 4]; ez[k] = F[k + 7] }
    ex[0] = ey[1] * ez[2] - ey[2] * ez[1]; ex[1] = ey[2] * ez[0] - ey[0] * ez[2]; ex[2] = ey[0] * ez[1] - ey[1] * ez[0]
}
$1 == "v" { vx[nv] = $2; vy[nv] = $3; vz[nv] = $4; nv++ }
function point(name, a, b,   i, x, y, z, m, th, lx, ly, lz) {
    x = y = z = 0; m = b - a + 1
    for (i = a; i <= b; i++) { x += vx[lm[i]]; y += vy[lm[i]]; z += vz[lm[i]] }
    x /= m; y /= m; z /= m
    x -= o[0]; y -= o[1]; z -= o[2]
    lx = x * ex[0] + y * ex[1] + z * ex[2]; ly = x * ey[0] + y * ey[1] + z * ey[2]; lz = x * ez[0] + y * ez[1] + z * ez[2]
    x = lx; y = ly; z = lz
    th = atan2(x, z) - th0
    if (head) { while (th < -pi) th += 2 * pi; while (th >= pi) th -= 2 * pi }
    else { while (th < 0) th += 2 * pi; while (th >= 2 * pi) th -= 2 * pi }
    printf "%s %.6f %.6f\n", name, (y - y0) / dy, th / dth
}
END {
    if (nv <= 9408) { print "the mesh has " nv " vertices, not an ICT-FaceKit head" > "/dev/stderr"; exit 1 }
    print "facespline-landmarks 1"
    print "# from the ICT-FaceKit 68-point landmarks by tools/data/ict_landmarks.sh"
    point("right_eye", 36, 41); point("left_eye", 42, 47)
    point("right_mouth", 48, 48); point("left_mouth", 54, 54)
}' "$1"
