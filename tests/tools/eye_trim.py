#!/usr/bin/env python3
"""tests/tools/eye_trim.py — where a head's lid points lie against a fitted mask's eye trims,
measured independently of facerender's own closest-point code (mouth_trim.py's twin, whose
B-spline evaluation and closest point it uses).

usage: eye_trim.py [--areas] MASK.fsm FIT.json POINTS68.json
       eye_trim.py [--areas] MASK.fsm FIT.json MESH.obj[.gz] VERTICES.json

MASK.fsm is `fit`'s mask, FIT.json its `fit --json` (for the head frame that takes the mesh's
coordinates to the mask's). The head's 68 landmark points in the mesh's coordinates come
from POINTS68.json (tools/data/make_testhead.py --points68) or, for a mesh of the ICT-FaceKit
topology, from MESH's vertices at VERTICES.json's idx_to_landmark_verts
(tests/data/ict_landmark_vertices.json). Each lid point (36-41 the right eye, 42-47 the left)
is carried into the head frame, put at its closest point of the mask's base surface, and
tested against its eye's trim ("right_eye", "left_eye"; even-odd rule). One line a point:

    INDEX inside|outside|nohole DISTANCE

DISTANCE the (u, w) distance from the point to the trim's outline, in knot spans (0 with
nohole: the mask has no trim for that eye). --areas adds a line an eye,
"areas EYE OPENING SKIN CUT HOLE": the area (square knot spans) of the opening, the hexagon
of its six lid points so placed; the shares of it the trim leaves as skin and the trim cuts
beyond it (the trim outside the opening, over the opening's area), and the hole's own area
(square knot spans; 0 without a trim). Standard library only. Exit 1 on a file that does not
read.
"""
import gzip
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mouth_trim as mt  # noqa: E402

EYES = (("right_eye", 36), ("left_eye", 42))


def mesh_points(mesh, vertices):
    idx = json.load(open(vertices))["idx_to_landmark_verts"]
    opener = gzip.open if mesh.endswith(".gz") else open
    verts = []
    with opener(mesh, "rt") as f:
        for line in f:
            if line.startswith("v "):
                verts.append([float(t) for t in line.split()[1:4]])
    return [verts[i] for i in idx]


def area(poly):
    """|shoelace| of a polygon in (u, w)."""
    return abs(sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(poly, poly[1:] + poly[:1]))) / 2


def main(argv):
    want_areas = len(argv) > 1 and argv[1] == "--areas"
    if want_areas:
        argv = argv[:1] + argv[2:]
    if len(argv) not in (4, 5):
        sys.exit(__doc__)
    try:
        cp, trims = mt.read_mask(argv[1])
        fr = json.load(open(argv[2]))["frame"]
        pts = json.load(open(argv[3]))["points68"] if len(argv) == 4 else mesh_points(argv[3], argv[4])
    except (OSError, ValueError, KeyError, IndexError) as e:
        print("eye_trim.py: %s" % e, file=sys.stderr)
        return 1
    if any(c is None for row in cp for c in row) or len(pts) != 68:
        print("eye_trim.py: a control point missing or not 68 points", file=sys.stderr)
        return 1
    lattice = []
    for i in range(41):
        for j in range(91):
            u, w = 2 + 0.1 * i, 2 + 0.1 * j
            lattice.append((u, w, mt.surface(cp, u, w)))
    res = []
    for name, first in EYES:
        poly = trims.get(name)
        opening = []
        for n in range(first, first + 6):
            d = [pts[n][k] - fr["origin"][k] for k in range(3)]
            q = [sum(d[k] * fr[a][k] for k in range(3)) for a in ("x", "y", "z")]
            u, w = mt.closest(cp, lattice, q)
            opening.append((u, w))
            if poly is None:
                print("%d nohole 0" % n)
            else:
                print("%d %s %.4f" % (n, "inside" if mt.inside(poly, u, w) else "outside",
                                      mt.edge_distance(poly, u, w)))
        res.append((name, poly, opening))
    if want_areas:
        for name, poly, opening in res:
            if poly is None:
                print("areas %s %.4f 1.000 0.000 0" % (name, area(opening)))
            else:
                a, skin, cut = mt.areas(poly, opening)
                print("areas %s %.4f %.3f %.3f %.4f" % (name, a, skin, cut, area(poly)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
