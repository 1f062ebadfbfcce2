#!/usr/bin/python3
"""Measures AU control-point displacements of the facespline mask from the ICT-FaceKit
expression shapes and writes the default AU table (data/share/default.fau).

Run by hand (Debian's python3 + python3-numpy):
    /usr/bin/python3 tools/data/measure_ict_au.py ../shared/data/ict > data/share/default.fau

Method. The ICT neutral face gives the face frame of fsp_facs_frame (eye centres = mean of
the Multi-PIE landmarks 36-41 / 42-47, mouth corners = 48 / 54; x along the eye line, y the
mesh's up orthogonalised to it, unit = eye distance: frame_y). Every
skin vertex of the face (ICT vertices 0..9408) is given mask parameters (u, w) the way a
pinned fit places them: w from the cylindrical angle about the vertical axis, u from the
height, both linear so that the eyes land on (u, w) = (4, 5) / (4, 8) and the mouth
corners on row u = 7. An AU's displacement field is expression minus neutral, in frame
units and axes. Its control-point displacements are the least-squares solution of
    sum_v | sum_(r,c) N_r(u_v) M_c(w_v) D_rc - d_v |^2  +  lambda |D|^2
over the control points of the AU's region only (all others fixed at zero): the surface
displacement of the posed mask then best reproduces the ICT motion. Left and right halves
are measured separately and averaged with the mirror image of the other side, so the
table is exactly mirror-symmetric. AUs without an ICT shape are set by hand (marked
"by experience", as in Hoch et al.)."""
import json
import sys

import numpy as np

ROWS, COLS = 13, 16
SMOOTH, RIDGE = 0.05, 0.02
KU = [0, 0, 0, 0] + list(range(1, 10)) + [10, 10, 10, 10]
KW = [0, 0, 0, 0] + list(range(1, 13)) + [13, 13, 13, 13]


def basis(knots, n, t):
    """All n cubic B-spline basis values at t (Cox-de Boor), right end closed."""
    k = 4
    tmax = knots[-1]
    t = min(max(t, 0.0), tmax)
    b = np.zeros(len(knots) - 1)
    for i in range(len(knots) - 1):
        if knots[i] <= t < knots[i + 1] or (t == tmax and knots[i] < t == knots[i + 1]):
            b[i] = 1.0
    for d in range(2, k + 1):
        nb = np.zeros(len(knots) - d)
        for i in range(len(knots) - d):
            a = 0.0
            if knots[i + d - 1] > knots[i]:
                a += (t - knots[i]) / (knots[i + d - 1] - knots[i]) * b[i]
            if knots[i + d] > knots[i + 1]:
                a += (knots[i + d] - t) / (knots[i + d] - knots[i + 1]) * b[i + 1]
            nb[i] = a
        b = nb
    return b[:n]


def frame_y(x, eye_mouth, up):
    """The face frame's y, as fsp_frame_from_points_up (src/landmark.c) makes it: the up
    (the mesh's y, as a grid's) orthogonalised to the unit eye line x; where the four
    points' y (eye midpoint minus mouth midpoint, orthogonalised) is more than 45 degrees
    from it, turned towards theirs, and theirs from 75 degrees on."""
    y4 = eye_mouth - eye_mouth.dot(x) * x
    y4 /= np.linalg.norm(y4)
    a = up - up.dot(x) * x
    n = np.linalg.norm(a)
    if not (n > 1e-9 * np.linalg.norm(up)) or not np.isfinite(n):
        return y4
    a /= n
    c = float(np.clip(a.dot(y4), -1.0, 1.0))
    phi = np.arccos(c)
    full, none = np.radians(45.0), np.radians(75.0)
    if phi >= none:
        return y4
    if phi <= full:
        return a
    turn = phi * (phi - full) / (none - full)
    b = y4 - c * a
    return np.cos(turn) * a + np.sin(turn) * b / np.linalg.norm(b)


def load(path):
    v = []
    with open(path) as f:
        for line in f:
            if line.startswith('v '):
                v.append([float(x) for x in line.split()[1:4]])
    return np.array(v)


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else '../shared/data/ict'
    neutral = load(root + '/generic_neutral_mesh.obj')
    lm = json.load(open(root + '/vertex_indices.json'))['idx_to_landmark_verts']
    L = neutral[lm]
    reye, leye = L[36:42].mean(0), L[42:48].mean(0)
    rmou, lmou = L[48], L[54]
    origin = (reye + leye + rmou + lmou) / 4
    x = leye - reye
    unit = np.linalg.norm(x)
    x /= unit
    y = frame_y(x, (reye + leye) / 2 - (rmou + lmou) / 2, np.array([0.0, 1.0, 0.0]))
    z = np.cross(x, y)
    R = np.stack([x, y, z])          # world -> frame axes

    face = neutral[:9409]
    loc = (face - origin) @ R.T / unit
    # parameters: w from the angle about a vertical axis 1.2 units behind the origin
    axis_z = -1.2
    theta = np.arctan2(loc[:, 0], loc[:, 2] - axis_z)
    eye_loc = (np.stack([reye, leye, rmou, lmou]) - origin) @ R.T / unit
    th_eye = np.arctan2(eye_loc[1, 0], eye_loc[1, 2] - axis_z)
    th_mouth = np.arctan2(eye_loc[3, 0], eye_loc[3, 2] - axis_z)
    ye, ym = eye_loc[0, 1], eye_loc[2, 1]
    u = 4 + 3 * (ye - loc[:, 1]) / (ye - ym)
    # the pinned fit's bilinear warp: eyes at w = 5 / 8 on row u = 4, mouth corners at
    # w = 5 / 8 on row u = 7; the angular scale is interpolated between (held outside)
    s = np.clip((u - 4) / 3, 0, 1)
    w = 6.5 + 1.5 * theta / (th_eye + s * (th_mouth - th_eye))
    front = (np.abs(theta) < np.radians(100)) & (u >= 0) & (u <= 10) & (w >= 0) & (w <= 13)
    idx = np.nonzero(front)[0]
    Bu = np.array([basis(KU, ROWS, t) for t in u[idx]])
    Bw = np.array([basis(KW, COLS, t) for t in w[idx]])
    sys.stderr.write('frame: unit %.4f cm, eye-mouth height %.4f units, %d skin vertices\n'
                     % (unit, ye - ym, len(idx)))
    stats = []

    def measure(files, rows, cols):
        """Least-squares cp displacements (frame units) over region rows x cols."""
        d = np.zeros((len(idx), 3))
        for f in files:
            e = load(root + '/' + f)[:9409]
            d += ((e - face) @ R.T / unit)[idx]
        cps = [(r, c) for r in rows for c in cols]
        A = np.stack([Bu[:, r] * Bw[:, c] for r, c in cps], axis=1)
        # Regularised: a small ridge term and a smoothness term (differences of neighbouring
        # control points of the region), both relative to the mean diagonal of A^T A; they
        # stop the ringing an exact fit of a sharp field gives.
        AtA = A.T @ A
        scale = np.mean(np.diag(AtA))
        pos = {rc: i for i, rc in enumerate(cps)}
        G = []
        for (r, c), i in pos.items():
            for nb in ((r + 1, c), (r, c + 1)):
                if nb in pos:
                    g = np.zeros(len(cps))
                    g[i], g[pos[nb]] = 1.0, -1.0
                    G.append(g)
        G = np.array(G) if G else np.zeros((0, len(cps)))
        M = AtA + SMOOTH * scale * (G.T @ G) + RIDGE * scale * np.eye(len(cps))
        D = np.linalg.solve(M, A.T @ d)
        resid = d - A @ D
        stats.append((files, np.sqrt((d ** 2).sum(1).mean()), np.sqrt((resid ** 2).sum(1).mean()),
                      np.abs(d).max()))
        return {rc: D[i] for i, rc in enumerate(cps)}

    def mirror(m):
        return {(r, COLS - 1 - c): np.array([-v[0], v[1], v[2]]) for (r, c), v in m.items()}

    def symmetric_pair(stem, rows, lcols):
        rcols = [COLS - 1 - c for c in lcols]
        left = measure([stem + '_L.obj'], rows, lcols)
        right = measure([stem + '_R.obj'], rows, rcols)
        lsym = {k: (left[k] + mirror(right)[k]) / 2 for k in left}
        return lsym, mirror(lsym)

    def symmetric_bilateral(files, rows, cols):
        m = measure(files, rows, cols)
        mm = mirror(m)
        return {k: (m[k] + mm[k]) / 2 for k in m}

    aus = []   # (id, name, {(r,c): d}, note)
    au1 = symmetric_bilateral(['browInnerUp_L.obj', 'browInnerUp_R.obj'], range(1, 5), range(5, 11))
    aus.append(('1', 'inner_brow_raiser', au1, 'measured: browInnerUp_L + _R; rows 1-4, cols 5-10'))
    l, r = symmetric_pair('browOuterUp', range(1, 5), range(9, 14))
    aus.append(('2L', 'outer_brow_raiser', l, 'measured: browOuterUp_L (mirror-averaged); rows 1-4, cols 9-13'))
    aus.append(('2R', 'outer_brow_raiser', r, 'mirror of 2L'))
    l, r = symmetric_pair('browDown', range(1, 5), range(8, 13))
    aus.append(('4L', 'brow_lowerer', l, 'measured: browDown_L (mirror-averaged); rows 1-4, cols 8-12'))
    aus.append(('4R', 'brow_lowerer', r, 'mirror of 4L'))

    def hand(entries):
        return {(r, c): np.array(d, dtype=float) for (r, c), d in entries.items()}

    # AU5 upper lid raiser: the rim above the eye goes up, the brow row a little.
    l = hand({(4, 8): (0.0, 0.035, 0.005), (4, 9): (0.0, 0.05, 0.008), (4, 10): (0.0, 0.035, 0.005),
              (5, 9): (0.0, 0.02, 0.0)})
    aus.append(('5L', 'upper_lid_raiser', l, 'by experience; rows 4-5, cols 8-10'))
    aus.append(('5R', 'upper_lid_raiser', mirror(l), 'mirror of 5L'))
    l, r = symmetric_pair('cheekSquint', range(5, 8), range(9, 13))
    aus.append(('6L', 'cheek_raiser', l, 'measured: cheekSquint_L (mirror-averaged); rows 5-7, cols 9-12'))
    aus.append(('6R', 'cheek_raiser', r, 'mirror of 6L'))
    # AU7 lid tightener: the lower rim rises and tightens towards the eye centre.
    l = hand({(6, 8): (0.01, 0.03, 0.0), (6, 9): (0.0, 0.04, 0.005), (6, 10): (-0.01, 0.03, 0.0),
              (5, 10): (-0.01, 0.0, 0.0), (5, 8): (0.008, 0.0, 0.0)})
    aus.append(('7L', 'lid_tightener', l, 'by experience; rows 5-6, cols 8-10'))
    aus.append(('7R', 'lid_tightener', mirror(l), 'mirror of 7L'))
    # AU9 nose wrinkler: the side of the nose and the nostril wing pull up; the inner brow
    # end comes down a little.
    l = hand({(6, 8): (0.0, 0.04, 0.01), (7, 8): (0.005, 0.05, 0.0), (7, 9): (0.0, 0.03, 0.0),
              (4, 8): (0.0, -0.02, 0.0)})
    aus.append(('9L', 'nose_wrinkler', l, 'by experience; rows 4-7, cols 8-9'))
    aus.append(('9R', 'nose_wrinkler', mirror(l), 'mirror of 9L'))
    # AU10 upper lip raiser: the upper lip beside the philtrum rises.
    l = hand({(7, 8): (0.0, 0.05, 0.01), (7, 9): (0.0, 0.035, 0.005), (8, 8): (0.0, 0.04, 0.01)})
    aus.append(('10L', 'upper_lip_raiser', l, 'by experience; rows 7-8, cols 8-9'))
    aus.append(('10R', 'upper_lip_raiser', mirror(l), 'mirror of 10L'))
    l, r = symmetric_pair('mouthSmile', range(7, 11), range(9, 13))
    aus.append(('12L', 'lip_corner_puller', l, 'measured: mouthSmile_L (mirror-averaged); rows 7-10, cols 9-12'))
    aus.append(('12R', 'lip_corner_puller', r, 'mirror of 12L'))
    l, r = symmetric_pair('mouthFrown', range(8, 11), range(9, 13))
    aus.append(('15L', 'lip_corner_depressor', l, 'measured: mouthFrown_L (mirror-averaged); rows 8-10, cols 9-12'))
    aus.append(('15R', 'lip_corner_depressor', r, 'mirror of 15L'))
    # AU17 chin raiser: the chin boss pushes up and out, lifting the lower lip.
    au17 = hand({(10, 7): (0.0, 0.04, 0.03), (10, 8): (0.0, 0.04, 0.03), (11, 7): (0.0, 0.05, 0.02),
                 (11, 8): (0.0, 0.05, 0.02), (10, 6): (0.0, 0.025, 0.015), (10, 9): (0.0, 0.025, 0.015),
                 (9, 7): (0.0, 0.03, 0.02), (9, 8): (0.0, 0.03, 0.02)})
    aus.append(('17', 'chin_raiser', au17, 'by experience; rows 9-11, cols 6-9'))
    # AU20 lip stretcher: the corners go out sideways and a little down.
    l = hand({(8, 9): (0.07, -0.01, -0.01), (8, 10): (0.04, -0.005, -0.005), (9, 9): (0.04, -0.01, 0.0),
              (7, 9): (0.03, 0.0, 0.0)})
    aus.append(('20L', 'lip_stretcher', l, 'by experience; rows 7-9, cols 9-10'))
    aus.append(('20R', 'lip_stretcher', mirror(l), 'mirror of 20L'))
    # AU23 lip tightener: the lips narrow (corners in) and thin (lip rows towards the mouth).
    au23 = hand({(8, 6): (0.03, 0.0, 0.005), (8, 9): (-0.03, 0.0, 0.005), (7, 7): (0.0, -0.01, 0.005),
                 (7, 8): (0.0, -0.01, 0.005), (9, 7): (0.0, 0.01, 0.005), (9, 8): (0.0, 0.01, 0.005)})
    aus.append(('23', 'lip_tightener', au23, 'by experience; rows 7-9, cols 6-9'))
    # AU25 lips part: upper lip up a little, lower lip down.
    au25 = hand({(7, 7): (0.0, 0.015, 0.0), (7, 8): (0.0, 0.015, 0.0), (9, 7): (0.0, -0.04, 0.0),
                 (9, 8): (0.0, -0.04, 0.0), (9, 6): (0.0, -0.02, 0.0), (9, 9): (0.0, -0.02, 0.0)})
    aus.append(('25', 'lips_part', au25, 'by experience; rows 7-9, cols 6-9'))
    au26 = symmetric_bilateral(['jawOpen.obj'], range(8, 13), range(2, 14))
    aus.append(('26', 'jaw_drop', au26, 'measured: jawOpen; rows 8-12, cols 2-13'))
    l, r = symmetric_pair('eyeBlink', range(4, 7), range(8, 11))
    # The lid travel is too local for the 13 x 16 net: the least-squares field moves the
    # upper lid landmark (Multi-PIE 44) a third as far as ICT does. Keep its shape and scale
    # it so that the surface at that landmark travels as far as in ICT.
    v44 = lm[44]
    k44 = int(np.nonzero(idx == v44)[0][0])
    surf = sum(Bu[k44, rr] * Bw[k44, cc] * dv for (rr, cc), dv in l.items())
    lid = ((load(root + '/eyeBlink_L.obj')[v44] - neutral[v44]) @ R.T / unit)
    scale = np.linalg.norm(lid) / np.linalg.norm(surf)
    sys.stderr.write('eyeBlink: surface travel at landmark 44 %.4f of ICT %.4f units: scaled by %.3f\n'
                     % (np.linalg.norm(surf), np.linalg.norm(lid), scale))
    l = {k: v * scale for k, v in l.items()}
    r = mirror(l)
    aus.append(('45L', 'blink', l, 'measured: eyeBlink_L (mirror-averaged, scaled x%.2f to the lid travel '
                'at landmark 44); rows 4-6, cols 8-10' % scale))
    aus.append(('45R', 'blink', r, 'mirror of 45L'))

    exprs = [
        ('neutral', []),
        # the paper's four faces use its four AUs only
        ('friendly', [('12', 0.8), ('1', 0.2), ('2', 0.2)]),
        ('angry', [('4', 1.0), ('2', -0.2)]),
        ('sad', [('1', 0.8), ('4', 0.5), ('12', -0.3)]),
        # emotion prototypes (Ekman & Friesen)
        ('happiness', [('6', 1.0), ('12', 1.0)]),
        ('sadness', [('1', 1.0), ('4', 1.0), ('15', 1.0)]),
        ('anger', [('4', 1.0), ('5', 1.0), ('7', 1.0), ('23', 1.0)]),
        ('surprise', [('1', 1.0), ('2', 1.0), ('5', 1.0), ('26', 1.0)]),
        ('fear', [('1', 1.0), ('2', 1.0), ('4', 1.0), ('5', 1.0), ('20', 1.0), ('26', 1.0)]),
        ('disgust', [('9', 1.0), ('15', 1.0)]),
    ]

    out = sys.stdout
    out.write('facespline-au 1\n')
    out.write('# The default AU table of facespline: written by tools/data/measure_ict_au.py.\n')
    out.write('# Displacements in face-frame units (eye distance) at intensity 1; x towards\n')
    out.write('# the subject\'s left, y up, z out of the face. "measured" AUs are least-squares\n')
    out.write('# control-point displacements reproducing the ICT-FaceKit shape (MIT licence);\n')
    out.write('# "by experience" AUs are set by hand, as in Hoch, Fleischmann & Girod 1994.\n')
    fits = {}
    for files, rms, res, mx in stats:
        fits.setdefault(files[0].split('_')[0].split('.')[0], (rms, res))
    for fid, name, m, note in aus:
        out.write('\n# AU%s %s: %s\n' % (fid, name, note))
        if note.startswith('measured: '):
            rms, res = fits[note[len('measured: '):].split('_')[0].split(' ')[0].rstrip(';')]
            out.write('# (ICT field rms %.4f units over the face; the fitted field leaves %.4f%s)\n'
                      % (rms, res, ' before the scaling' if 'scaled' in note else ''))
        out.write('au %s %s\n' % (fid, name))
        for (r, c) in sorted(m):
            d = np.round(m[(r, c)], 4) + 0.0
            out.write('cp %d %d %s %s %s\n' % (r, c, fmt(d[0]), fmt(d[1]), fmt(d[2])))
    for name, uses in exprs:
        out.write('\nexpr %s\n' % name)
        for i, w in uses:
            out.write('use %s %s\n' % (i, fmt(w)))
    for files, rms, res, mx in stats:
        sys.stderr.write('%-40s rms %.4f  residual rms %.4f  max %.4f (units)\n'
                         % ('+'.join(files), rms, res, mx))


def fmt(v):
    s = '%.4f' % v
    if s == '-0.0000':
        s = '0.0000'
    return s


if __name__ == '__main__':
    main()
