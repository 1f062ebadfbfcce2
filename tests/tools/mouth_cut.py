#!/usr/bin/env python3
"""tests/tools/mouth_cut.py — where an imported grid's missing samples lie against a head's
true lip points, for the import's cut of what an open mouth shows.

usage: mouth_cut.py GRID.fsg IMPORT.txt POINTS68.json

GRID.fsg is `facerender import`'s grid (facespline-grid 1 with its cylinder line: row g at
height ytop + g dy, column h at angle th0 + h dth about the head frame's axis), IMPORT.txt
what that import printed (its head frame: origin, up and face direction; x = y cross z,
the frame being right-handed), POINTS68.json the head's 68 landmark points in the mesh's
coordinates (tools/data/make_testhead.py --points68). Each point is taken into the head
frame and onto the grid (row from its height, column from its angle atan2(x, z)), so the
lips' outlines are known on the grid without facerender's detector. Prints one line:

    cavity N opening O missing M lips L kept K

N the count import reported ("open mouth: N samples ... left out"; 0 without that line),
O the samples more than a sample inside the inner lips' outline (60-67: the opening), M
of them missing, L the samples on the lips (inside the outer outline 48-59 or within a
sample of it, and farther than a sample from the inner outline), K of them kept.
Standard library only. Exit 1 on a file that does not read.
"""
import json
import math
import re
import sys


def inside(poly, r, c):
    """Even-odd rule, crossings along the column."""
    k = False
    for a in range(len(poly)):
        (r1, c1), (r2, c2) = poly[a], poly[(a + 1) % len(poly)]
        if (c1 > c) != (c2 > c) and r1 + (c - c1) / (c2 - c1) * (r2 - r1) < r:
            k = not k
    return k


def off(poly, r, c):
    """Distance from (r, c) to the outline, in samples."""
    d = math.inf
    for a in range(len(poly)):
        (r1, c1), (r2, c2) = poly[a], poly[(a + 1) % len(poly)]
        n = (r2 - r1) ** 2 + (c2 - c1) ** 2
        t = max(0.0, min(1.0, ((r - r1) * (r2 - r1) + (c - c1) * (c2 - c1)) / n)) if n else 0.0
        d = min(d, math.hypot(r - r1 - t * (r2 - r1), c - c1 - t * (c2 - c1)))
    return d


def main(argv):
    if len(argv) != 4:
        sys.exit(__doc__)
    num = r"(-?[0-9.]+(?:e[-+]?[0-9]+)?)"
    try:
        g = open(argv[1]).read().split("\n")
        if g[0] != "facespline-grid 1" or not g[2].startswith("cylinder "):
            raise ValueError("%s: not a grid with its cylinder" % argv[1])
        rows, cols = map(int, g[1].split()[1:3])
        ytop, dy, th0, dth = map(float, g[2].split()[1:5])
        missing = {(i // cols, i % cols) for i in range(rows * cols) if g[3 + i].split()[0] == "nan"}
        text = open(argv[2]).read()
        m = re.search(r"axis through \(%s, %s, %s\) up \(%s, %s, %s\), face toward \(%s, %s, %s\)"
                      % ((num,) * 9), text)
        if not m:
            raise ValueError("%s: no head frame line" % argv[2])
        pts = json.load(open(argv[3]))["points68"]
        if len(pts) != 68:
            raise ValueError("%s: not 68 points" % argv[3])
    except (OSError, ValueError, KeyError, IndexError) as e:
        print("mouth_cut.py: %s" % e, file=sys.stderr)
        return 1
    v = [float(t) for t in m.groups()]
    o, y, z = v[0:3], v[3:6], v[6:9]
    x = [y[1] * z[2] - y[2] * z[1], y[2] * z[0] - y[0] * z[2], y[0] * z[1] - y[1] * z[0]]

    def on_grid(p):
        d = [p[k] - o[k] for k in range(3)]
        lx, ly, lz = (sum(d[k] * a[k] for k in range(3)) for a in (x, y, z))
        return (ly - ytop) / dy, (math.atan2(lx, lz) - th0) / dth

    lips = [on_grid(p) for p in pts]
    outer, inner = lips[48:60], lips[60:68]
    rs = [p[0] for p in outer]
    cs = [p[1] for p in outer]
    box = [(r, c) for r in range(max(0, int(min(rs)) - 2), min(rows, int(max(rs)) + 3))
           for c in range(max(0, int(min(cs)) - 2), min(cols, int(max(cs)) + 3))]
    opening = [s for s in box if inside(inner, *s) and off(inner, *s) > 1]
    on_lips = [s for s in box if (inside(outer, *s) or off(outer, *s) <= 1)
               and not inside(inner, *s) and off(inner, *s) > 1]
    cm = re.search(r"open mouth: ([0-9]+) samples", text)
    print("cavity %d opening %d missing %d lips %d kept %d"
          % (int(cm.group(1)) if cm else 0, len(opening), sum(s in missing for s in opening),
             len(on_lips), sum(s not in missing for s in on_lips)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
