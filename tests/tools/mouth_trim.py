#!/usr/bin/env python3
"""tests/tools/mouth_trim.py — where a head's lip points lie against a fitted mask's mouth trim,
measured independently of facerender's own closest-point code.

usage: mouth_trim.py [--areas] MASK.fsm FIT.json POINTS68.json

MASK.fsm is `fit`'s mask, FIT.json its `fit --json` (for the head frame that takes the mesh's
coordinates to the mask's), POINTS68.json the head's 68 landmark points in the mesh's
coordinates (tools/data/make_testhead.py --points68). Each lip point (48-59 the outer outline,
60-67 the inner one) is carried into the head frame, put at its closest point of the mask's
base surface (the bicubic B-spline of its 13 x 16 control points, evaluated here by Cox-de
Boor: a lattice a tenth of a knot span apart, then two finer ones round the best), and
tested against the trim named "mouth" (even-odd rule). One line a point:

    INDEX inside|outside DISTANCE

DISTANCE the (u, w) distance from the point to the trim's outline, in knot spans. --areas
adds a last line "areas OPENING SKIN CUT": the area (in square knot spans) of the opening,
the octagon of the inner lip points 60-67 so placed, then the shares of it the trim leaves
as skin (the opening outside the trim) and the trim cuts beyond it (the trim outside the
opening, over its area), on a lattice a hundredth of a span apart. Standard library only.
Exit 1 on a file that does not read.
"""
import json
import math
import sys

KU = [0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 10, 10, 10]
KW = [0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 13, 13, 13]


def basis(knots, n, t):
    """The n cubic B-spline basis values at t (Cox-de Boor; t at the end in the last span)."""
    m = len(knots) - 1
    b = [0.0] * m
    for i in range(m):
        if knots[i] <= t < knots[i + 1] or (t == knots[-1] and knots[i] < t == knots[i + 1]):
            b[i] = 1.0
    for p in range(1, 4):
        for i in range(m - p):
            v = 0.0
            if knots[i + p] > knots[i]:
                v += (t - knots[i]) / (knots[i + p] - knots[i]) * b[i]
            if knots[i + p + 1] > knots[i + 1]:
                v += (knots[i + p + 1] - t) / (knots[i + p + 1] - knots[i + 1]) * b[i + 1]
            b[i] = v
    return b[:n]


def read_mask(path):
    cp = [[None] * 16 for _ in range(13)]
    trims, cur, left = {}, None, 0
    with open(path) as f:
        for line in f:
            t = line.split("#")[0].split()
            if not t:
                continue
            if left:
                cur.append((float(t[0]), float(t[1])))
                left -= 1
            elif t[0] == "cp":
                cp[int(t[1])][int(t[2])] = [float(v) for v in t[3:6]]
            elif t[0] == "trim":
                cur, left = [], int(t[2])
                trims[t[1]] = cur
    return cp, trims


def surface(cp, u, w):
    bu, bw = basis(KU, 13, u), basis(KW, 16, w)
    p = [0.0, 0.0, 0.0]
    for r in range(13):
        if bu[r]:
            for c in range(16):
                if bw[c]:
                    for k in range(3):
                        p[k] += bu[r] * bw[c] * cp[r][c][k]
    return p


def closest(cp, lattice, q):
    best = min(lattice, key=lambda e: sum((e[2][k] - q[k]) ** 2 for k in range(3)))
    u, w = best[0], best[1]
    for step in (0.02, 0.004, 0.0008):
        cand = []
        for i in range(-5, 6):
            for j in range(-5, 6):
                uu = min(10.0, max(0.0, u + i * step))
                ww = min(13.0, max(0.0, w + j * step))
                p = surface(cp, uu, ww)
                cand.append((sum((p[k] - q[k]) ** 2 for k in range(3)), uu, ww))
        _, u, w = min(cand)
    return u, w


def inside(poly, u, w):
    r = False
    j = len(poly) - 1
    for i in range(len(poly)):
        (ui, wi), (uj, wj) = poly[i], poly[j]
        if (wi > w) != (wj > w) and u < (uj - ui) * (w - wi) / (wj - wi) + ui:
            r = not r
        j = i
    return r


def edge_distance(poly, u, w):
    best = math.inf
    for i in range(len(poly)):
        (au, aw), (bu, bw) = poly[i], poly[(i + 1) % len(poly)]
        du, dw = bu - au, bw - aw
        t = ((u - au) * du + (w - aw) * dw) / (du * du + dw * dw) if du or dw else 0.0
        t = min(1.0, max(0.0, t))
        best = min(best, math.hypot(au + t * du - u, aw + t * dw - w))
    return best


def areas(trim, opening):
    us = [p[0] for p in trim + opening]
    ws = [p[1] for p in trim + opening]
    n_open = n_skin = n_cut = 0
    for i in range(int(min(us) * 100) - 1, int(max(us) * 100) + 2):
        for j in range(int(min(ws) * 100) - 1, int(max(ws) * 100) + 2):
            u, w = i / 100.0, j / 100.0
            a, b = inside(opening, u, w), inside(trim, u, w)
            n_open += a
            n_skin += a and not b
            n_cut += b and not a
    return n_open / 1e4, n_skin / max(n_open, 1), n_cut / max(n_open, 1)


def main(argv):
    want_areas = len(argv) > 1 and argv[1] == "--areas"
    if want_areas:
        argv = argv[:1] + argv[2:]
    if len(argv) != 4:
        sys.exit(__doc__)
    try:
        cp, trims = read_mask(argv[1])
        fr = json.load(open(argv[2]))["frame"]
        pts = json.load(open(argv[3]))["points68"]
    except (OSError, ValueError, KeyError, IndexError) as e:
        print("mouth_trim.py: %s" % e, file=sys.stderr)
        return 1
    if "mouth" not in trims or any(c is None for row in cp for c in row) or len(pts) != 68:
        print("mouth_trim.py: no mouth trim, a control point missing or not 68 points", file=sys.stderr)
        return 1
    lattice = []
    for i in range(61):
        for j in range(91):
            u, w = 4 + 0.1 * i, 2 + 0.1 * j
            lattice.append((u, w, surface(cp, u, w)))
    poly = trims["mouth"]
    opening = []
    for n in range(48, 68):
        d = [pts[n][k] - fr["origin"][k] for k in range(3)]
        q = [sum(d[k] * fr[a][k] for k in range(3)) for a in ("x", "y", "z")]
        u, w = closest(cp, lattice, q)
        if n >= 60:
            opening.append((u, w))
        print("%d %s %.4f" % (n, "inside" if inside(poly, u, w) else "outside", edge_distance(poly, u, w)))
    if want_areas:
        print("areas %.4f %.3f %.3f" % areas(poly, opening))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
