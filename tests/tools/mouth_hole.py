#!/usr/bin/env python3
"""tests/tools/mouth_hole.py — whether a rendered face's mouth opening is a hole, by the head's
true lip points carried onto the drawn surface, measured independently of facerender's
camera and closest-point code.

usage: mouth_hole.py MASK.fsm POSED.fsm FIT.json POINTS68.json SIZE HOLES.txt SOLID.txt

MASK.fsm is `fit`'s mask, POSED.fsm the same mask posed (`facerender pose`), FIT.json its
`fit --json` (the head frame), POINTS68.json the head's 68 landmark points in the mesh's
coordinates (tools/data/make_testhead.py --points68). HOLES.txt and SOLID.txt are
`pngpix IMAGE.png 0 0 SIZE SIZE 0` of the posed face drawn SIZE x SIZE on a white
background with its holes and with --no-holes: the pixels that are not white.

Each lip point (48-59 the outer outline, 60-67 the inner one) is put at its closest point
of the mask's base surface (tests/tools/mouth_trim.py: its own Cox-de Boor evaluation), then
at the same (u, w) on the posed surface, and projected by the renderer's camera as
src/render/camera.c defines it (framed on the unposed mask: its eye line at (u, w) = (4, 5)
and (4, 8), its vertical from the top and bottom rows of control points, the box of a
41 x 53 lattice of its surface with a 4 % margin; the front view, a 20 degree field of
view from radius / sin(10 degrees) x 1.02 away), written again here from that definition.
Prints one line:

    opening N hole H solid S lips L

N the pixels inside the inner lips' projected outline shrunk to 60 % about its centroid
(the middle of the opening, clear of the lips' edge and of the trim's small differences
from the true lips), H of them background in HOLES, S of them drawn in SOLID (the surface
is there: the hole is the trim's doing, not a projection off the face), L of the 12 outer
lip points that fall on a drawn pixel of HOLES (the lips stay). Standard library only.
Exit 1 on a file that does not read.
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mouth_trim  # noqa: E402  (its B-spline evaluation and closest points)


def sub(a, b):
    return [a[k] - b[k] for k in range(3)]


def dot(a, b):
    return sum(a[k] * b[k] for k in range(3))


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def unit(a):
    n = math.sqrt(dot(a, a))
    return [v / n for v in a]


def camera(cp, size):
    """The front view's projection of camera.c (fsp_camera_frame_mask and the matrices)."""
    x = unit(sub(mouth_trim.surface(cp, 4.0, 8.0), mouth_trim.surface(cp, 4.0, 5.0)))
    top = [sum(cp[0][c][k] for c in range(16)) / 16 for k in range(3)]
    bottom = [sum(cp[12][c][k] for c in range(16)) / 16 for k in range(3)]
    y = sub(top, bottom)
    t = dot(y, x)
    y = unit([y[k] - t * x[k] for k in range(3)])
    z = cross(x, y)
    lo, hi = [math.inf] * 3, [-math.inf] * 3
    for r in range(41):
        for c in range(53):
            p = mouth_trim.surface(cp, 10.0 * r / 40, 13.0 * c / 52)
            lp = [dot(p, x), dot(p, y), dot(p, z)]
            lo = [min(lo[k], lp[k]) for k in range(3)]
            hi = [max(hi[k], lp[k]) for k in range(3)]
    pad = [0.04 * (hi[k] - lo[k]) for k in range(3)]
    lo = [lo[k] - pad[k] for k in range(3)]
    hi = [hi[k] + pad[k] for k in range(3)]
    mid = [0.5 * (lo[k] + hi[k]) for k in range(3)]
    target = [mid[0] * x[k] + mid[1] * y[k] + mid[2] * z[k] for k in range(3)]
    radius = math.sqrt(sum((0.5 * (hi[k] - lo[k])) ** 2 for k in range(3)))
    half = math.radians(10.0)
    eye = [target[k] + radius / math.sin(half) * 1.02 * z[k] for k in range(3)]
    right = unit(cross(y, z))
    up = unit(cross(z, right))
    s = 1.0 / math.tan(half)

    def project(p):
        e = sub(p, eye)
        ex, ey, ez = dot(e, right), dot(e, up), dot(e, z)
        # GL's viewport: x from -1 (left) to 1; the image's top row first (camera.c flips y)
        return (s * ex / -ez + 1) * 0.5 * size, (-s * ey / -ez + 1) * 0.5 * size

    return project


def read_pixels(path):
    with open(path) as f:
        return {(int(t[0]), int(t[1])) for t in (line.split() for line in f) if len(t) == 5}


def main(argv):
    if len(argv) != 8:
        sys.exit(__doc__)
    try:
        cp, _ = mouth_trim.read_mask(argv[1])
        posed, _ = mouth_trim.read_mask(argv[2])
        fr = json.load(open(argv[3]))["frame"]
        pts = json.load(open(argv[4]))["points68"]
        size = int(argv[5])
        holes, solid = read_pixels(argv[6]), read_pixels(argv[7])
    except (OSError, ValueError, KeyError, IndexError) as e:
        print("mouth_hole.py: %s" % e, file=sys.stderr)
        return 1
    if any(c is None for m in (cp, posed) for row in m for c in row) or len(pts) != 68 or size < 16:
        print("mouth_hole.py: a control point missing, not 68 points or too small an image", file=sys.stderr)
        return 1
    lattice = []
    for i in range(61):
        for j in range(91):
            u, w = 4 + 0.1 * i, 2 + 0.1 * j
            lattice.append((u, w, mouth_trim.surface(cp, u, w)))
    project = camera(cp, size)
    px = {}
    for n in range(48, 68):
        d = sub(pts[n], fr["origin"])
        q = [dot(d, fr[a]) for a in ("x", "y", "z")]
        u, w = mouth_trim.closest(cp, lattice, q)
        px[n] = project(mouth_trim.surface(posed, u, w))
    inner = [px[n] for n in range(60, 68)]
    cx = sum(p[0] for p in inner) / 8
    cy = sum(p[1] for p in inner) / 8
    core = [(cx + 0.6 * (p[0] - cx), cy + 0.6 * (p[1] - cy)) for p in inner]
    opening = [(i, j) for i in range(size) for j in range(size)
               if mouth_trim.inside(core, i + 0.5, j + 0.5)]
    hole = sum(p not in holes for p in opening)
    drawn = sum(p in solid for p in opening)
    lips = sum((int(px[n][0]), int(px[n][1])) in holes for n in range(48, 60))
    print("opening %d hole %d solid %d lips %d" % (len(opening), hole, drawn, lips))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
