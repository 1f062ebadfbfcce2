#!/usr/bin/python3
"""bench/compare_scipy.py — the fit against scipy and numpy, in one run, on the same data.

Writes the synthetic face (200 x 200) and the same grid with 10 % of the samples missing
as grid files, times `fitbench --grid` on them (separable path, general path, general
path with missing samples; the fit's default smoothing, --smooth auto, unless --smooth
says otherwise), times scipy's LSQBivariateSpline (one call per coordinate x y z s t,
the same knots and parameters) and numpy least-squares solutions, checks that all agree
to 1e-9, and prints the ratios. Then it samples an exact 13 x 16 bicubic B-spline surface
(a random net) on a 200 x 200 grid, fits it with `facerender fit --param equidistant`
and no other option, and prints how far the fitted control points are from the net and
from LSQBivariateSpline's (relative to the largest control point).

Times are CPU time by default (the process's, which counts every thread numpy's BLAS
starts, and fitbench's thread CPU time), so that other jobs on a shared machine do not
charge their time to the longer cases; --clock wall measures elapsed time for both.

Needs Debian's python3-numpy and python3-scipy; not part of `make check`.
Usage: bench/compare_scipy.py [--build DIR] [--repeats N] [--scipy-repeats M] [--clock cpu|wall]
                              [--smooth auto|none|LAMBDA]
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.interpolate import BSpline, LSQBivariateSpline

KU = np.r_[[0.0] * 4, np.arange(1, 10), [10.0] * 4]
KW = np.r_[[0.0] * 4, np.arange(1, 13), [13.0] * 4]


def read_grid(path):
    with open(path) as f:
        lines = [l.split('#')[0].strip() for l in f]
    lines = [l for l in lines if l]
    assert lines[0] == 'facespline-grid 1'
    i = 1
    rows = cols = None
    while not (lines[i][0].isdigit() or lines[i][0] in '-.n'):
        k = lines[i].split()
        if k[0] == 'size':
            rows, cols = int(k[1]), int(k[2])
        i += 1
    xyz = np.full((rows * cols, 3), np.nan)
    for n, l in enumerate(lines[i:i + rows * cols]):
        if l != 'nan':
            xyz[n] = [float(v) for v in l.split()[:3]]
    return rows, cols, xyz


def write_grid(path, rows, cols, xyz):
    with open(path, 'w') as f:
        f.write('facespline-grid 1\nsize %d %d\n' % (rows, cols))
        for p in xyz:
            f.write('nan\n' if np.isnan(p[0]) else '%r %r %r\n' % tuple(p))


def read_mask(path):
    cp = np.zeros((13, 16, 5))
    with open(path) as f:
        for l in f:
            k = l.split()
            if k and k[0] == 'cp':
                cp[int(k[1]), int(k[2])] = [float(v) for v in k[3:8]]
    return cp


CLOCK = time.process_time


def median_time(fn, repeats):
    ts = []
    for _ in range(repeats):
        t = CLOCK()
        out = fn()
        ts.append(CLOCK() - t)
    return 1e3 * statistics.median(ts), out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--build', default='build')
    ap.add_argument('--repeats', type=int, default=51)
    ap.add_argument('--scipy-repeats', type=int, default=5)
    ap.add_argument('--clock', choices=['cpu', 'wall'], default='cpu')
    ap.add_argument('--smooth', default='auto', help="fitbench's --smooth (default auto, the fit's default)")
    a = ap.parse_args()
    global CLOCK
    CLOCK = time.process_time if a.clock == 'cpu' else time.perf_counter
    fr = os.path.join(a.build, 'facerender')
    fb = os.path.join(a.build, 'fitbench')
    tmp = tempfile.mkdtemp(prefix='fsp-scipy-')
    face = os.path.join(tmp, 'face.fsg')
    subprocess.run([fr, 'synth', '--rows', '200', '--cols', '200', '-o', face], check=True)
    rows, cols, xyz = read_grid(face)
    rng = np.random.default_rng(12345)
    holed = xyz.copy()
    holed[rng.random(rows * cols) < 0.1] = np.nan
    face_missing = os.path.join(tmp, 'face_missing.fsg')
    write_grid(face_missing, rows, cols, holed)

    g, h = np.meshgrid(np.arange(rows), np.arange(cols), indexing='ij')
    u = (10.0 * g / (rows - 1)).ravel()
    w = (13.0 * h / (cols - 1)).ravel()
    st = np.c_[(h / (cols - 1)).ravel(), (g / (rows - 1)).ravel()]
    Bu = BSpline.design_matrix(10.0 * np.arange(rows) / (rows - 1), KU, 3).toarray()
    Bw = BSpline.design_matrix(13.0 * np.arange(cols) / (cols - 1), KW, 3).toarray()

    cases = [('separable', face, 'separable', xyz), ('general', face, 'general', xyz),
             ('general_missing10', face_missing, 'general', holed)]
    print('case,points,fitbench_ms,scipy_lsqbivariate_ms,numpy_kron_structured_ms,'
          'numpy_kron_lstsq_ms,ratio_scipy,ratio_numpy_structured,ratio_numpy_lstsq,'
          'max_diff_scipy,max_diff_numpy')
    ok = True
    rows_out = []
    for name, grid, path, pts in cases:
        csv = os.path.join(tmp, name + '.csv')
        out = os.path.join(tmp, name + '.fsm')
        # the same clock as the Python timings
        subprocess.run([fb, '--grid', grid, '--path', path, '--smooth', a.smooth, '--repeats', str(a.repeats),
                        '--clock', a.clock, '--mask-out', out, '--csv', csv], check=True)
        with open(csv) as f:
            hdr, row = f.read().split('\n')[:2]
        rec = dict(zip(hdr.split(','), row.split(',')))
        ours = float(rec['median_ms'])
        cp = read_mask(out)
        valid = ~np.isnan(pts[:, 0])
        data = np.c_[pts, st]

        def scipy_fit():
            return np.stack([LSQBivariateSpline(u[valid], w[valid], data[valid, k], KU[4:-4], KW[4:-4],
                                                kx=3, ky=3, bbox=[0, 10, 0, 13]).get_coeffs().reshape(13, 16)
                             for k in range(5)], axis=-1)
        sp_ms, sp_cp = median_time(scipy_fit, a.scipy_repeats)

        def numpy_structured():
            D = data.reshape(rows, cols, 5).transpose(2, 0, 1)
            X = np.linalg.solve(Bu.T @ Bu, Bu.T @ D @ Bw)
            return np.linalg.solve(Bw.T @ Bw, X.transpose(0, 2, 1)).transpose(2, 1, 0)
        if valid.all():
            nk_ms, nk_cp = median_time(numpy_structured, a.repeats)
        else:
            nk_ms, nk_cp = float('nan'), None

        def numpy_lstsq():
            A = np.einsum('ga,hb->ghab', Bu, Bw).reshape(rows * cols, 13 * 16)[valid]
            return np.linalg.lstsq(A, data[valid], rcond=None)[0].reshape(13, 16, 5)
        nl_ms, nl_cp = median_time(numpy_lstsq, max(3, a.scipy_repeats))

        d_sp = np.abs(cp - sp_cp).max()
        d_np = max(np.abs(cp - nl_cp).max(), np.abs(cp - nk_cp).max() if nk_cp is not None else 0.0)
        ok = ok and d_sp <= 1e-9 and d_np <= 1e-9
        r = (name, int(rec['points']), ours, sp_ms, nk_ms, nl_ms, sp_ms / ours, nk_ms / ours, nl_ms / ours,
             d_sp, d_np)
        rows_out.append(r)
        print('%s,%d,%.4f,%.2f,%.4f,%.2f,%.0f,%.1f,%.0f,%.2g,%.2g' % r)
    print()
    sep, gen = rows_out[0], rows_out[1]
    print('target separable >= 500x LSQBivariateSpline: %.0fx %s' % (sep[6], 'met' if sep[6] >= 500 else 'NOT met'))
    print('target separable >= 3x numpy Kronecker (structured): %.1fx %s' % (sep[7], 'met' if sep[7] >= 3 else 'NOT met'))
    print('target general >= 50x LSQBivariateSpline: %.0fx %s' % (gen[6], 'met' if gen[6] >= 50 else 'NOT met'))
    print('target general_missing10 >= 50x LSQBivariateSpline: %.0fx %s' % (rows_out[2][6], 'met' if rows_out[2][6] >= 50 else 'NOT met'))
    print('agreement to 1e-9 (all control points, x y z s t): %s' % ('yes' if ok else 'NO'))

    # An exact bicubic surface: a random net (x y z in [-1, 1]; s t the Greville abscissae
    # over the domain, which reproduce the grid's texture coordinates exactly), sampled at
    # the equidistant parameters, fitted by `facerender fit` with its defaults.
    gu = np.array([KU[i + 1:i + 4].mean() for i in range(13)])
    gw = np.array([KW[i + 1:i + 4].mean() for i in range(16)])
    truth = np.zeros((13, 16, 5))
    truth[..., :3] = np.random.default_rng(2024).uniform(-1, 1, (13, 16, 3))
    truth[..., 3] = (gw / 13.0)[None, :]
    truth[..., 4] = (gu / 10.0)[:, None]
    exact = np.einsum('ga,abk,hb->ghk', Bu, truth[..., :3], Bw).reshape(rows * cols, 3)
    exact_grid = os.path.join(tmp, 'exact.fsg')
    exact_mask = os.path.join(tmp, 'exact.fsm')
    write_grid(exact_grid, rows, cols, exact)
    fit = subprocess.run([fr, 'fit', exact_grid, '-o', exact_mask, '--param', 'equidistant', '--json'],
                         check=True, capture_output=True, text=True).stdout
    cp = read_mask(exact_mask)
    rec = np.abs(cp - truth).max()
    data = np.c_[exact, st]
    sp_cp = np.stack([LSQBivariateSpline(u, w, data[:, k], KU[4:-4], KW[4:-4], kx=3, ky=3,
                                         bbox=[0, 10, 0, 13]).get_coeffs().reshape(13, 16)
                      for k in range(5)], axis=-1)
    agree = np.abs(cp - sp_cp).max() / np.abs(sp_cp).max()
    print()
    print('exact surface, facerender fit --param equidistant (defaults): %s' %
          fit.split('"path": ')[1].split(', "rms"')[0] if '"path": ' in fit else fit.strip())
    print('target exact surface recovery <= 1e-8 (max |cp - net|, x y z s t): %.2g %s' %
          (rec, 'met' if rec <= 1e-8 else 'NOT met'))
    print('target scipy agreement <= 1e-8 (max |cp - LSQBivariateSpline| / max |cp|): %.2g %s' %
          (agree, 'met' if agree <= 1e-8 else 'NOT met'))
    ok = ok and rec <= 1e-8 and agree <= 1e-8
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
