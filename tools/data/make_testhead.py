#!/usr/bin/env python3
"""tools/data/make_testhead.py — heads of the kinds users bring, made from an ICT-FaceKit head.

usage: make_testhead.py KIND SOURCE.obj[.gz] VERTEX_INDICES.json OUT.obj TRUTH.json
           [--name NAME] [--scale S] [--yaw DEG] [--pitch DEG] [--shape DELTA.obj[:W] ...]
           [--neutral NEUTRAL.obj] [--points68 POINTS.json]

KIND:
  bust      the head's skin and eyeballs (what a scanner sees: no lashes, lacrimal
            fluid or mouth interior) with a torso and shoulders joined below the neck
            (the neck's open boundary carried out to a chest 40 cm across and 50 cm down,
            closed at the bottom): the mesh's extent is the shoulders', not the head's.
  sculpted  a modelled head and neck: the skin alone with the eye sockets cut away
            behind the lids, so the eye openings are holes into the skull.
  sculpted-bust  both: the sculpted head on the bust's shoulders.
  head      the head as it is, every part (for turned or scaled copies).
Every kind is written without texture coordinates or materials, in the source's units
times S, turned by YAW degrees about the vertical axis through the head's centre (towards
+x) and then pitched by PITCH degrees about the horizontal one (the face up).

--shape DELTA.obj[:W] adds W (default 1) times DELTA - NEUTRAL vertex by vertex (ICT
expression shapes share the generic head's topology; --neutral names the generic neutral
they are deltas of): eyeBlink_L and _R close the eyes, mouthSmile_L and _R smile.

TRUTH.json gets the head's true points in OUT's coordinates, in the form of
ict-random/landmarks_truth.json: the mean of the model's landmark vertices 36-41 and
42-47 (eye centres; iBUG order, VERTEX_INDICES.json's idx_to_landmark_verts), 48 and 54
(mouth corners), 30 (nose tip), and iod, the distance between the eye centres. They are
the source's own landmark vertices, moved with the mesh (expression, scale and pose).
--points68 writes all 68 of them so moved (iBUG order) to POINTS.json: {"points68": [[x, y, z], ...]}.
Standard library only (gzip, json, math).
"""
import gzip
import json
import math
import sys


def read_obj(path):
    opener = gzip.open if path.endswith(".gz") else open
    verts, faces, mats, mat = [], [], [], None
    with opener(path, "rt") as f:
        for line in f:
            if line.startswith("v "):
                verts.append([float(t) for t in line.split()[1:4]])
            elif line.startswith("usemtl"):
                mat = line.split()[1]
            elif line.startswith("f "):
                faces.append([int(t.split("/")[0]) - 1 for t in line.split()[1:]])
                mats.append(mat)
    return verts, faces, mats


def boundary_loops(faces):
    count = {}
    for f in faces:
        for a, b in zip(f, f[1:] + f[:1]):
            e = (min(a, b), max(a, b))
            count[e] = count.get(e, 0) + 1
    nxt = {}
    for f in faces:
        for a, b in zip(f, f[1:] + f[:1]):
            if count[(min(a, b), max(a, b))] == 1:
                nxt[a] = b
    loops, seen = [], set()
    for s in nxt:
        if s in seen:
            continue
        loop, v = [], s
        while v not in seen:
            seen.add(v)
            loop.append(v)
            v = nxt[v]
        loops.append(loop)
    return loops


SKIN = ("M_Face", "M_BackHead")


def add_torso(verts, faces, skin_faces):
    """Carries the neck's boundary loop out to shoulders and a chest, closed below."""
    loops = boundary_loops(skin_faces)
    neck = min(loops, key=lambda L: sum(verts[i][1] for i in L) / len(L))
    n = len(neck)
    cx = sum(verts[i][0] for i in neck) / n
    cz = sum(verts[i][2] for i in neck) / n
    ylow = min(verts[i][1] for i in neck)
    width, depth = 20.0, 11.0     # the chest's half-width and half-depth, cm
    rings = []
    # shoulders: out from the neck over 0 < t <= 1 while dropping 5 cm, then the chest
    # straight down to 50 cm below the neck
    steps = [(k / 8.0, None) for k in range(1, 9)] + [(1.0, d) for d in (6, 12, 20, 30, 40, 50)]
    for t, down in steps:
        s = 0.5 - 0.5 * math.cos(math.pi * t)
        ring = []
        for i in neck:
            x, y, z = verts[i]
            phi = math.atan2(x - cx, z - cz)
            tx, tz = cx + width * math.sin(phi), cz - 1.0 + depth * math.cos(phi)
            ty = ylow - 5.0 * t if down is None else ylow - 5.0 - down
            yy = y + s * (ty - y) if down is None else ty
            ring.append(len(verts))
            verts.append([x + s * (tx - x), yy, z + s * (tz - z)])
        rings.append(ring)
    # the loop runs as the skin's boundary: faces of the torso wind the other way round
    prev = neck
    for ring in rings:
        for k in range(n):
            a, b = prev[k], prev[(k + 1) % n]
            c, d = ring[(k + 1) % n], ring[k]
            faces.append([b, a, d])
            faces.append([b, d, c])
        prev = ring
    bottom = len(verts)
    verts.append([cx, ylow - 55.0, cz - 1.0])
    for k in range(n):
        faces.append([prev[(k + 1) % n], prev[k], bottom])


def main(argv):
    args, opts, shapes = [], {"--name": None, "--scale": "1", "--yaw": "0", "--pitch": "0", "--neutral": None,
                             "--points68": None}, []
    i = 1
    while i < len(argv):
        a = argv[i]
        if a in opts and i + 1 < len(argv):
            opts[a] = argv[i + 1]
            i += 2
        elif a == "--shape" and i + 1 < len(argv):
            shapes.append(argv[i + 1])
            i += 2
        elif a.startswith("--"):
            sys.exit(__doc__)
        else:
            args.append(a)
            i += 1
    if len(args) != 5 or args[0] not in ("bust", "sculpted", "sculpted-bust", "head"):
        sys.exit(__doc__)
    kind, src, idx_path, out, truth_path = args
    scale, yaw, pitch = float(opts["--scale"]), float(opts["--yaw"]), float(opts["--pitch"])
    name = opts["--name"] or out.rsplit("/", 1)[-1].split(".")[0]
    verts, faces, mats = read_obj(src)
    with open(idx_path) as f:
        idx = json.load(f)["idx_to_landmark_verts"]
    if len(idx) != 68 or max(idx) >= len(verts):
        sys.exit("%s: idx_to_landmark_verts must hold 68 vertex indices of %s" % (idx_path, src))
    if shapes:
        if not opts["--neutral"]:
            sys.exit("make_testhead.py: --shape needs --neutral")
        nv = read_obj(opts["--neutral"])[0]
        for sh in shapes:
            path, w = (sh.rsplit(":", 1) + ["1"])[:2] if ":" in sh else (sh, "1")
            sv = read_obj(path)[0]
            if len(sv) != len(verts) or len(nv) != len(verts):
                sys.exit("%s: %d vertices, the head has %d" % (path, len(sv), len(verts)))
            for v, s, n in zip(verts, sv, nv):
                for k in range(3):
                    v[k] += float(w) * (s[k] - n[k])
    skin = [f for f, m in zip(faces, mats) if m in SKIN]
    if kind == "head":
        keep = faces
    elif kind == "bust":
        eyes = ("M_ScleraLeft", "M_IrisLeft", "M_ScleraRight", "M_IrisRight")
        keep = [f for f, m in zip(faces, mats) if m in SKIN or m in eyes]
    else:
        # no eyeballs, lacrimal fluid, lashes, teeth or tongue; the skin of the eye
        # sockets behind the lids cut away: inside each eyeball's box and behind its front
        boxes = []
        for side in ("Left", "Right"):
            vs = {i for f, m in zip(faces, mats) if m == "M_Sclera" + side for i in f}
            lo = [min(verts[i][k] for i in vs) for k in range(3)]
            hi = [max(verts[i][k] for i in vs) for k in range(3)]
            boxes.append((lo, hi))

        def in_socket(f):
            for lo, hi in boxes:
                front = hi[2] - 0.25 * (hi[2] - lo[2])
                if all(lo[0] <= verts[i][0] <= hi[0] and lo[1] <= verts[i][1] <= hi[1] and verts[i][2] < front
                       for i in f):
                    return True
            return False

        keep = [f for f in skin if not in_socket(f)]
    if kind.endswith("bust"):
        add_torso(verts, keep, skin)
    # the head's centre: the mean of the skin's vertices before the torso
    hv = sorted({i for f in skin for i in f})
    c = [sum(verts[i][k] for i in hv) / len(hv) for k in range(3)]
    a, b = math.radians(yaw), math.radians(pitch)

    def move(p):
        x, y, z = (p[k] - c[k] for k in range(3))
        x, z = math.cos(a) * x + math.sin(a) * z, -math.sin(a) * x + math.cos(a) * z
        y, z = math.cos(b) * y - math.sin(b) * z, math.sin(b) * y + math.cos(b) * z
        return [scale * (x + c[0]), scale * (y + c[1]), scale * (z + c[2])]

    groups = {"right_eye": range(36, 42), "left_eye": range(42, 48), "right_mouth": [48], "left_mouth": [54],
              "nose_tip": [30]}
    truth = {}
    for key, g in groups.items():
        p = [sum(verts[idx[j]][k] for j in g) / len(g) for k in range(3)]
        truth[key] = move(p)
    truth["iod"] = math.dist(truth["right_eye"], truth["left_eye"])
    if opts["--points68"]:
        with open(opts["--points68"], "w") as f:
            json.dump({"_how": "make_testhead.py %s: the source's 68 landmark vertices (iBUG order) moved with the mesh"
                               % kind, "points68": [move(verts[j]) for j in idx]}, f)
            f.write("\n")
    used = sorted({i for f in keep for i in f})
    renum = {v: k + 1 for k, v in enumerate(used)}
    with open(out, "w") as f:
        f.write("# %s made by tools/data/make_testhead.py from %s (ICT-FaceKit, MIT licence)\n" % (kind, src))
        f.write("# scale %g, yaw %g, pitch %g, shapes %s\n" % (scale, yaw, pitch, " ".join(shapes) or "none"))
        for v in used:
            f.write("v %.6g %.6g %.6g\n" % tuple(move(verts[v])))
        for fc in keep:
            f.write("f " + " ".join(str(renum[v]) for v in fc) + "\n")
    with open(truth_path, "w") as f:
        json.dump({"_how": "make_testhead.py %s: the source's landmark vertices (eye centre = mean of 36-41 / "
                           "42-47, mouth corners 48 / 54, nose tip 30) moved with the mesh" % kind,
                   "truth": {name: truth}}, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main(sys.argv)
