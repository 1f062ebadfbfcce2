/* src/landmark_detect.c — automatic characteristic points on a range grid.
 *
 * No metric unit is assumed: every length is a share of the head's own eye distance,
 * written in nominal millimetres against EYE_MM (a nose about 20 "mm" high, an eye socket
 * 30, a lip 8), and the grid's median sample spacing turns each into samples, so the same
 * code serves Fran's 3 x 4 mm samples, a 1 mm head and a head in any other unit.
 *
 * The fields: the surface smoothed by a Gaussian of scale s (missing samples carry no
 * weight), and the height h_s of each sample above it along the surface normal (the
 * normal of the 20 mm surface). h_s > 0 is a convex bump at scale s, h_20 - h_5 < 0 a
 * concave socket between 5 and 20 mm. */
#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "facespline/landmark.h"
#include "solve_int.h"
#include "text_int.h"

/* The height fields' scales in millimetres. */
enum { H5, H12, H20, NH };
static const double h_scale_mm[NH] = { 5.0, 12.0, 20.0 };

/* Doubles per sample of workspace: smoothed xyz + weight (4), blur scratch (4), blur
 * input (4), normal (3), heights (NH), colour luminance and redness (2), sort scratch (1),
 * the despiked points (3). */
#define PER_SAMPLE (4 + 4 + 4 + 3 + NH + 2 + 1 + 3)
#define KMAX 256

typedef struct det {
    const fsp_scan *scan;
    int rows, cols, n, color;
    double unit;     /* metres per scan unit: the head's eye distance over EYE_MM */
    double step_r, step_c; /* median steps between valid neighbours, scan units */
    double sr, sc;   /* metres per sample down the rows and across the columns */
    double *sm, *tmp, *in, *nrm, *h[NH], *lum, *red, *scratch, *base;
} det;

size_t fsp_landmarks_detect_work_size(int rows, int cols)
{
    if (rows < 1 || rows > FSP_SCAN_MAX_ROWS || cols < 1 || cols > FSP_SCAN_MAX_COLS)
        return 0;
    return sizeof(double) * PER_SAMPLE * (size_t)rows * (size_t)cols;
}

/* A sample count from a length in samples, clamped so that no conversion overflows an int
 * (a grid is at most FSP_SCAN_MAX_* samples wide: anything beyond SAMP_MAX is "all of it";
 * NAN counts as the lower end). */
#define SAMP_MAX 1e7
static double samp_clamp(double x)
{
    return !(x > -SAMP_MAX) ? -SAMP_MAX : x > SAMP_MAX ? SAMP_MAX : x;
}
static int ceil_i(double x) { return (int)ceil(samp_clamp(x)); }
static int floor_i(double x) { return (int)floor(samp_clamp(x)); }

/* Samples for a length in millimetres down the rows / across the columns. */
static double mm_r(const det *d, double mm) { return mm * 1e-3 / d->sr; }
static double mm_c(const det *d, double mm) { return mm * 1e-3 / d->sc; }

/* The median distance between valid neighbours along rows (dr = 1) or columns (dc = 1). */
static double median_step(det *d, int dr, int dc)
{
    const fsp_scan *s = d->scan;
    int r, c, m = 0;
    for (r = 0; r + dr < d->rows; r++)
        for (c = 0; c + dc < d->cols; c++) {
            int i = r * d->cols + c, j = (r + dr) * d->cols + c + dc;
            if (s->valid[i] && s->valid[j]) {
                double a = s->xyz[i][0] - s->xyz[j][0], b = s->xyz[i][1] - s->xyz[j][1],
                       e = s->xyz[i][2] - s->xyz[j][2], len = sqrt(a * a + b * b + e * e);
                if (len > 0 && isfinite(len))
                    d->scratch[m++] = len;
            }
        }
    return m ? fspi_select_kth(d->scratch, m, m / 2) : 0.0;
}

/* One pass of a normalised Gaussian (sigma in samples) along rows (step = cols) or columns
 * (step = 1) over 4-channel data. */
static void blur_pass(const det *d, const double *src, double *dst, double sigma, int along_rows)
{
    double g[KMAX + 1];
    int k, K = ceil_i(3.0 * sigma), r, c, len = along_rows ? d->rows : d->cols;
    if (K > KMAX)
        K = KMAX;
    if (sigma < 0.3)
        K = 0;
    for (k = 0; k <= K; k++)
        g[k] = K ? exp(-0.5 * (double)k * (double)k / (sigma * sigma)) : 1.0;
    for (r = 0; r < d->rows; r++)
        for (c = 0; c < d->cols; c++) {
            int pos = along_rows ? r : c, i = r * d->cols + c, ch;
            double acc[4] = { 0, 0, 0, 0 }, norm = 0;
            for (k = -K; k <= K; k++) {
                int q = pos + k, j;
                double wk = g[k < 0 ? -k : k];
                norm += wk;
                if (q < 0 || q >= len)
                    continue;
                j = along_rows ? q * d->cols + c : r * d->cols + q;
                for (ch = 0; ch < 4; ch++)
                    acc[ch] += wk * src[4 * j + ch];
            }
            for (ch = 0; ch < 4; ch++)
                dst[4 * i + ch] = acc[ch] / norm;
        }
}

/* d->sm = the Gaussian of d->in at `mm` millimetres (channel 3 is the weight). */
static void blur(det *d, double mm)
{
    blur_pass(d, d->in, d->tmp, mm_c(d, mm), 0);
    blur_pass(d, d->tmp, d->sm, mm_r(d, mm), 1);
}

static double dist2(const double a[3], const double b[3])
{
    return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
}

/* d->base = each valid point's coordinates, each the median over the valid samples within
 * 4 mm (at least the 3 x 3 neighbours): eyelashes and scanner spikes are a sample or two
 * wide, the features several millimetres. */
static void despike(det *d)
{
    int hr = floor_i(mm_r(d, 4.0) + 0.5), hc = floor_i(mm_c(d, 4.0) + 0.5), r, c, k;
    double v[3][81], cen[3] = { 0, 0, 0 };
    int m0 = 0;
    for (r = 0; r < d->n; r++)
        if (d->scan->valid[r]) {
            for (k = 0; k < 3; k++)
                cen[k] += d->scan->xyz[r][k];
            m0++;
        }
    for (k = 0; k < 3; k++)
        cen[k] /= m0;
    if (hr < 1)
        hr = 1;
    if (hc < 1)
        hc = 1;
    if (hr > 4)
        hr = 4;
    if (hc > 4)
        hc = 4;
    for (r = 0; r < d->rows; r++)
        for (c = 0; c < d->cols; c++) {
            int i = r * d->cols + c, m = 0, a, b;
            if (!d->scan->valid[i])
                continue;
            for (a = r - hr; a <= r + hr; a++)
                for (b = c - hc; b <= c + hc; b++) {
                    int j = a * d->cols + b;
                    if (a < 0 || a >= d->rows || b < 0 || b >= d->cols || !d->scan->valid[j])
                        continue;
                    for (k = 0; k < 3; k++)
                        v[k][m] = d->scan->xyz[j][k];
                    m++;
                }
            for (k = 0; k < 3; k++)
                d->base[3 * i + k] = fspi_select_kth(v[k], m, m / 2);
            /* Only what sticks out by more than 2 mm is a spike; creases (the lip line) stay. */
            if (sqrt(dist2(d->scan->xyz[i], cen)) <= sqrt(dist2(d->base + 3 * i, cen)) + 0.002 / d->unit)
                for (k = 0; k < 3; k++)
                    d->base[3 * i + k] = d->scan->xyz[i][k];
        }
}

/* Loads the valid xyz with weight 1 into d->in. */
static void load_xyz(det *d)
{
    int i, k;
    for (i = 0; i < d->n; i++) {
        int v = d->scan->valid[i] != 0;
        for (k = 0; k < 3; k++)
            d->in[4 * i + k] = v ? d->base[3 * i + k] : 0.0;
        d->in[4 * i + 3] = v;
    }
}

/* The smoothed point at i, when enough data lie near it. */
static int smooth_point(const det *d, int i, double p[3])
{
    double w = d->sm[4 * i + 3];
    if (!(w > 0.2))
        return 0;
    p[0] = d->sm[4 * i] / w;
    p[1] = d->sm[4 * i + 1] / w;
    p[2] = d->sm[4 * i + 2] / w;
    return 1;
}

/* Normals of the smoothed surface in d->sm, oriented away from the data's centroid. */
static void normals(det *d)
{
    double cen[3] = { 0, 0, 0 }, vote = 0;
    int r, c, i, k, m = 0;
    for (i = 0; i < d->n; i++)
        if (d->scan->valid[i]) {
            for (k = 0; k < 3; k++)
                cen[k] += d->base[3 * i + k];
            m++;
        }
    for (k = 0; k < 3; k++)
        cen[k] /= m;
    for (r = 0; r < d->rows; r++)
        for (c = 0; c < d->cols; c++) {
            double a[3], b[3], e[3], f[3], tr[3], tc[3], *nn = d->nrm + 3 * (r * d->cols + c), len;
            int r0 = r > 0 ? r - 1 : r, r1 = r + 1 < d->rows ? r + 1 : r;
            int c0 = c > 0 ? c - 1 : c, c1 = c + 1 < d->cols ? c + 1 : c;
            nn[0] = nn[1] = nn[2] = 0;
            if (!smooth_point(d, r0 * d->cols + c, a) || !smooth_point(d, r1 * d->cols + c, b) ||
                !smooth_point(d, r * d->cols + c0, e) || !smooth_point(d, r * d->cols + c1, f))
                continue;
            for (k = 0; k < 3; k++) {
                tr[k] = b[k] - a[k];
                tc[k] = f[k] - e[k];
            }
            nn[0] = tc[1] * tr[2] - tc[2] * tr[1];
            nn[1] = tc[2] * tr[0] - tc[0] * tr[2];
            nn[2] = tc[0] * tr[1] - tc[1] * tr[0];
            len = sqrt(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]);
            if (!(len > 0)) {
                nn[0] = nn[1] = nn[2] = 0;
                continue;
            }
            for (k = 0; k < 3; k++)
                nn[k] /= len;
            i = r * d->cols + c;
            if (d->scan->valid[i])
                vote += nn[0] * (d->base[3 * i] - cen[0]) + nn[1] * (d->base[3 * i + 1] - cen[1]) +
                        nn[2] * (d->base[3 * i + 2] - cen[2]);
        }
    if (vote < 0)
        for (i = 0; i < 3 * d->n; i++)
            d->nrm[i] = -d->nrm[i];
}

/* d->h[f] = height in metres of each valid sample above the surface smoothed at the
 * field's scale (NAN where it is not defined). */
static void height_field(det *d, int f)
{
    int i;
    blur(d, h_scale_mm[f]);
    for (i = 0; i < d->n; i++) {
        double p[3];
        const double *nn = d->nrm + 3 * i;
        if (!d->scan->valid[i] || !smooth_point(d, i, p) || (nn[0] == 0 && nn[1] == 0 && nn[2] == 0)) {
            d->h[f][i] = NAN;
            continue;
        }
        d->h[f][i] = d->unit * ((d->base[3 * i] - p[0]) * nn[0] + (d->base[3 * i + 1] - p[1]) * nn[1] +
                                (d->base[3 * i + 2] - p[2]) * nn[2]);
    }
}

/* Colour fields smoothed at 2 mm: luminance and redness (r - (g + b) / 2). */
static void color_fields(det *d)
{
    int i;
    for (i = 0; i < d->n; i++) {
        int v = d->scan->valid[i] != 0;
        const float *c = d->scan->rgb[i];
        d->in[4 * i] = v ? 0.30 * c[0] + 0.59 * c[1] + 0.11 * c[2] : 0.0;
        d->in[4 * i + 1] = v ? c[0] - 0.5 * (c[1] + c[2]) : 0.0;
        d->in[4 * i + 2] = 0;
        d->in[4 * i + 3] = v;
    }
    blur(d, 2.0);
    for (i = 0; i < d->n; i++) {
        double w = d->sm[4 * i + 3];
        d->lum[i] = w > 0.2 ? d->sm[4 * i] / w : NAN;
        d->red[i] = w > 0.2 ? d->sm[4 * i + 1] / w : NAN;
    }
}

/* Field value at (r, c), NAN outside the grid. */
static double at(const det *d, const double *f, int r, int c)
{
    if (r < 0 || r >= d->rows || c < 0 || c >= d->cols)
        return NAN;
    return f[r * d->cols + c];
}

/* The vertex of the parabola through (-1, a), (0, b), (1, c), clamped to [-0.5, 0.5]. */
static double parabola(double a, double b, double c)
{
    double den = a - 2 * b + c, t;
    if (!isfinite(den) || fabs(den) < 1e-300)
        return 0;
    t = 0.5 * (a - c) / den;
    return t < -0.5 ? -0.5 : t > 0.5 ? 0.5 : t;
}

/* Sub-sample position of an extremum of f at (r, c). */
static void refine(const det *d, const double *f, int r, int c, double *fr, double *fc)
{
    double v = at(d, f, r, c), a = at(d, f, r - 1, c), b = at(d, f, r + 1, c);
    *fr = r + (isfinite(a) && isfinite(b) ? parabola(a, v, b) : 0);
    a = at(d, f, r, c - 1);
    b = at(d, f, r, c + 1);
    *fc = c + (isfinite(a) && isfinite(b) ? parabola(a, v, b) : 0);
}

/* Clips the rows [*ra, *rb] and columns [*ca, *cb] to the grid. */
static void clip_to_grid(const det *d, int *ra, int *rb, int *ca, int *cb)
{
    if (*ra < 0)
        *ra = 0;
    if (*ca < 0)
        *ca = 0;
    if (*rb > d->rows - 1)
        *rb = d->rows - 1;
    if (*cb > d->cols - 1)
        *cb = d->cols - 1;
}

/* The largest of sign * f over rows [r0, r1] and columns [c0, c1] (clipped to the grid);
 * returns 0 when the window holds no defined value. */
static int window_max(const det *d, const double *f, double sign, double r0, double r1, double c0,
                      double c1, int *br, int *bc, double *best)
{
    int r, c, ra = ceil_i(r0), rb = floor_i(r1), ca = ceil_i(c0), cb = floor_i(c1), found = 0;
    clip_to_grid(d, &ra, &rb, &ca, &cb);
    for (r = ra; r <= rb; r++)
        for (c = ca; c <= cb; c++) {
            double v = sign * f[r * d->cols + c];
            if (isfinite(v) && (!found || v > *best)) {
                *best = v;
                *br = r;
                *bc = c;
                found = 1;
            }
        }
    return found;
}

typedef struct eye_guess {
    double row, col, depth; /* depth of the socket in metres (> 0) */
} eye_guess;

/* The sample spacing in metres near (r, c): the median steps between valid neighbours
 * within 25 mm, so the searches below measure millimetres where the face is, not over the
 * head (a whole-head grid's columns are wider at the back). The median, not the mean: the
 * sides of the nose are steep and their steps long. */
static void local_spacing(det *d, int r, int c)
{
    int hr = ceil_i(mm_r(d, 25)), hc = ceil_i(mm_c(d, 25)), a, b, k, dir;
    for (dir = 0; dir < 2; dir++) {
        int m = 0, step = dir ? 1 : d->cols;
        for (a = r - hr < 0 ? 0 : r - hr; a <= r + hr && a < d->rows; a++)
            for (b = c - hc < 0 ? 0 : c - hc; b <= c + hc && b < d->cols; b++) {
                int i = a * d->cols + b;
                double e = 0;
                if (a < 0 || a + 1 >= d->rows || b < 0 || b + 1 >= d->cols || !d->scan->valid[i] ||
                    !d->scan->valid[i + step])
                    continue;
                for (k = 0; k < 3; k++)
                    e += (d->base[3 * (i + step) + k] - d->base[3 * i + k]) *
                         (d->base[3 * (i + step) + k] - d->base[3 * i + k]);
                if (e > 0)
                    d->scratch[m++] = sqrt(e);
            }
        if (m) {
            double s = d->unit * fspi_select_kth(d->scratch, m, m / 2);
            if (dir)
                d->sc = s;
            else
                d->sr = s;
        }
    }
}

/* The eye on one side (side -1: the subject's right, smaller columns) of a nose at (rn, cn).
 * The inner corner of the eye: the deepest point at 12 mm beside the nasal bridge (3 to 25
 * mm to the side, 22 to 50 mm above the tip) finds the hollow between the bridge and the
 * eye, but that hollow runs up and in along the side of the bridge and its deepest point
 * wanders along it from face to face (up to 4 mm on the ICT heads); the corner itself is
 * the sharpest crease, the deepest point at 5 mm within 8 mm of it. The eye's centre lies
 * EYE_FROM_CANTHUS_MM outward of the corner, in the columns' spacing near the nose (half
 * the lid opening, about 28 to 30 mm along the curved surface: 17 mm in these columns, the
 * mean of the ICT-FaceKit heads' lid contours). A fixed offset, not a fraction of the
 * distance between the two corners: a fraction multiplies the corners' errors (0.45 of
 * the corner distance gave eye distances 10 % too long on some heads and right on others),
 * an offset only carries them. Where there is colour the dark pupil (6 mm up or down, 12
 * mm to either side) refines it. (The convex eyeball did not: the ICT meshes' eyelashes,
 * scanned as spikes up to 8 mm high round the lids, outweigh it.) */
#define EYE_FROM_CANTHUS_MM 17.0
static int find_canthus(const det *d, int rn, int cn, int side, eye_guess *e)
{
    double lo = side < 0 ? cn - mm_c(d, 25) : cn + mm_c(d, 3), hi = side < 0 ? cn - mm_c(d, 3) : cn + mm_c(d, 25), v, v5;
    int rr, cc, r5, c5;
    if (!window_max(d, d->h[H12], -1.0, rn - mm_r(d, 50), rn - mm_r(d, 22), lo, hi, &rr, &cc, &v) || !(v > 0))
        return 0;
    if (window_max(d, d->h[H5], -1.0, rr - mm_r(d, 8), rr + mm_r(d, 8), cc - mm_c(d, 8), cc + mm_c(d, 8), &r5, &c5, &v5))
        refine(d, d->h[H5], r5, c5, &e->row, &e->col);
    else
        refine(d, d->h[H12], rr, cc, &e->row, &e->col);
    e->depth = v;
    return 1;
}

/* The lid opening: the lids' margins stand out of the eyeball, so at 5 mm an open eye is a
 * convex ring (an almond LID_ASPECT as high as it is wide) round a flatter or hollow
 * inside. Its score at centre (r, c) and half width a mm: the mean height at 5 mm on the
 * ring (0.85 to 1.25 of the almond's size) less the mean inside (within 0.7; 0 when less
 * than a third of the inside was scanned: an opening modelled as a hole). NAN when the
 * ring holds too few samples. */
#define LID_ASPECT 0.4
static double lid_ring(const det *d, int r, int c, double a)
{
    double ra = mm_r(d, a * LID_ASPECT * 1.25), ca = mm_c(d, a * 1.25), ring = 0, in = 0;
    double ia = mm_r(d, a * LID_ASPECT), ic = mm_c(d, a);
    int x, y, nr = 0, ni = 0, tr = 0, ti = 0, r0 = ceil_i(r - ra), r1 = floor_i(r + ra), c0 = ceil_i(c - ca),
                                          c1 = floor_i(c + ca);
    for (y = r0 < 0 ? 0 : r0; y <= r1 && y < d->rows; y++)
        for (x = c0 < 0 ? 0 : c0; x <= c1 && x < d->cols; x++) {
            double u = (y - r) / ia, v = (x - c) / ic, rho2 = u * u + v * v, h = d->h[H5][y * d->cols + x];
            if (rho2 < 0.49) {
                ti++;
                if (isfinite(h)) {
                    in += h;
                    ni++;
                }
            } else if (rho2 >= 0.7225 && rho2 <= 1.5625) {
                tr++;
                if (isfinite(h)) {
                    ring += h;
                    nr++;
                }
            }
        }
    if (nr < 8 || 2 * nr < tr)
        return NAN;
    return ring / nr - (3 * ni >= ti && ni ? in / ni : 0);
}

/* The best lid opening with its centre in rows [ra, rb] x columns [ca, cb], half widths
 * 11 to 17 mm (the opening of an adult eye is 25 to 35 mm wide); the centre refined
 * between samples. Returns the score (metres), NAN when none could be measured. */
static double find_lid_opening(const det *d, double ra, double rb, double ca, double cb, double *row, double *col)
{
    static const double half[] = { 11.0, 13.0, 15.0, 17.0 };
    double best = NAN, ba = 0;
    int r, c, k, br = 0, bc = 0, a0 = ceil_i(ra), a1 = floor_i(rb), b0 = ceil_i(ca), b1 = floor_i(cb);
    for (r = a0 < 0 ? 0 : a0; r <= a1 && r < d->rows; r++)
        for (c = b0 < 0 ? 0 : b0; c <= b1 && c < d->cols; c++)
            for (k = 0; k < 4; k++) {
                double v = lid_ring(d, r, c, half[k]);
                if (isfinite(v) && !(v <= best)) {
                    best = v;
                    br = r;
                    bc = c;
                    ba = half[k];
                }
            }
    if (!isfinite(best))
        return NAN;
    *row = br + parabola(lid_ring(d, br - 1, bc, ba), best, lid_ring(d, br + 1, bc, ba));
    *col = bc + parabola(lid_ring(d, br, bc - 1, ba), best, lid_ring(d, br, bc + 1, ba));
    {
        /* The inside of the opening: the centroid of how far each sample within the almond
         * lies below the ring's mean (the eyeball, away from the lashes and the lids). */
        double ia = mm_r(d, ba * LID_ASPECT), ic = mm_c(d, ba), sw = 0, sr = 0, sc = 0, ring = 0;
        int x, y, nr = 0;
        for (y = ceil_i(*row - 1.25 * ia); y <= floor_i(*row + 1.25 * ia); y++)
            for (x = ceil_i(*col - 1.25 * ic); x <= floor_i(*col + 1.25 * ic); x++) {
                double u = (y - *row) / ia, v = (x - *col) / ic, rho2 = u * u + v * v, h = at(d, d->h[H5], y, x);
                if (rho2 >= 0.7225 && rho2 <= 1.5625 && isfinite(h)) {
                    ring += h;
                    nr++;
                }
            }
        ring /= nr ? nr : 1;
        for (y = ceil_i(*row - ia); y <= floor_i(*row + ia); y++)
            for (x = ceil_i(*col - ic); x <= floor_i(*col + ic); x++) {
                double u = (y - *row) / ia, v = (x - *col) / ic, h = at(d, d->h[H5], y, x), w;
                if (u * u + v * v > 1 || !isfinite(h) || !((w = ring - h) > 0))
                    continue;
                sw += w;
                sr += w * y;
                sc += w * x;
            }
        if (sw > 0) {
            *row = sr / sw;
            *col = sc / sw;
        }
    }
    return best;
}

/* A lid ring this much (metres at 5 mm) higher than its inside is an open eye's. */
#define LID_RING_MIN 0.0003

/* The lid opening round a guess (r0, c0) of its centre, by columns. At 5 mm the lid
 * margins of an open eye stand out of the eyeball and the skin round it as a convex almond
 * (the ICT meshes' margins stand 1 to 3 mm out): in the band of rows within LID_BAND_MM
 * of r0 (an opening is 10 to 16 mm high) every column between the two corners holds a
 * margin, and beyond the corners the skin is flat or concave (the hollow beside the nasal
 * bridge inside, the temple outside). A column is "lid" when its highest sample in the
 * band stands above LID_FRACTION of the high heights (the 95th percentile) of the box
 * LID_REACH_MM either side of the guess; the lid run is the run of lid columns through the
 * guess (or within 3 mm of it), gaps of up to 1.5 mm bridged. Its open columns hold a
 * margin above and one below a stretch of samples at or under the threshold (the eyeball
 * between the lids; beyond the outer corner the lower margin runs on alone): the opening
 * spans the first to the last of them, and must be an eye's width (18 to 45 mm; an adult's
 * is 25 to 35 mm). The centre's column is the middle of that span (the eye centre is the
 * mean of the lid contour, half way between the corners), its row the median of the
 * stretches' middles (the lids' edges, where the contour runs). Returns 0 (the guess
 * stands) when the lid run reaches the box's edge (other convex skin joins it: no corner)
 * or is wider than an eye, the opening is not an eye's width, or the samples are coarser than LID_SAMPLE_MM (a
 * margin is 1 to 3 mm wide: on a whole turn of 200 columns, 2 mm a sample, the run's ends
 * came out a sample or two off); else the margins' height (the 95th percentile, metres at
 * 5 mm). Every length is in the detector's millimetres, a fraction of the head's own eye
 * distance. */
#define LID_BAND_MM 8.0
#define LID_REACH_MM 50.0
#define LID_FRACTION 0.35
#define LID_SAMPLE_MM 1.8
static double find_lid_columns(const det *d, double r0, double c0, double *row, double *col)
{
    double hr = mm_r(d, LID_BAND_MM), hc = mm_c(d, LID_REACH_MM), thr, *hv = d->scratch, *cm = d->tmp;
    int ra = ceil_i(r0 - hr), rb = floor_i(r0 + hr), ca = ceil_i(c0 - hc), cb = floor_i(c0 + hc), r, c, m = 0;
    int cs = floor_i(c0 + 0.5), lo, hi, gap, maxgap = ceil_i(mm_c(d, 1.5)), nm = 0;
    clip_to_grid(d, &ra, &rb, &ca, &cb);
    if (!(d->sr * 1e3 <= LID_SAMPLE_MM && d->sc * 1e3 <= LID_SAMPLE_MM) || cb - ca < 4 || rb - ra < 2 || cs < ca ||
        cs > cb)
        return 0;
    for (r = ra; r <= rb; r++)
        for (c = ca; c <= cb; c++) {
            double v = d->h[H5][r * d->cols + c];
            if (isfinite(v))
                hv[m++] = v;
        }
    if (m < 16)
        return 0;
    thr = LID_FRACTION * fspi_select_kth(hv, m, (int)(0.95 * m));
    if (!(thr > 0))
        return 0;
    for (c = ca; c <= cb; c++) {
        double best = -HUGE_VAL;
        for (r = ra; r <= rb; r++) {
            double v = d->h[H5][r * d->cols + c];
            if (isfinite(v) && v > best)
                best = v;
        }
        cm[c - ca] = best;
    }
    if (!(cm[cs - ca] > thr)) {
        int k, w = ceil_i(mm_c(d, 3)), f = -1;
        for (k = 1; k <= w && f < 0; k++) {
            if (cs - k >= ca && cm[cs - k - ca] > thr)
                f = cs - k;
            else if (cs + k <= cb && cm[cs + k - ca] > thr)
                f = cs + k;
        }
        if (f < 0)
            return 0;
        cs = f;
    }
    for (lo = cs, gap = 0, c = cs - 1; c >= ca; c--) {
        if (cm[c - ca] > thr) {
            lo = c;
            gap = 0;
        } else if (++gap > maxgap)
            break;
    }
    if (c < ca)
        return 0;
    for (hi = cs, gap = 0, c = cs + 1; c <= cb; c++) {
        if (cm[c - ca] > thr) {
            hi = c;
            gap = 0;
        } else if (++gap > maxgap)
            break;
    }
    if (c > cb || !((hi - lo) * d->sc * 1e3 <= 45.0))
        return 0;
    {
        int o0 = -1, o1 = -1;
        for (c = lo; c <= hi; c++) {
            int top = -1, bot = -1, i0 = -1, i1 = -1, s0 = -1, len = 0;
            for (r = ra; r <= rb; r++)
                if (d->h[H5][r * d->cols + c] > thr) {
                    if (top < 0)
                        top = r;
                    bot = r;
                }
            for (r = top + 1; top >= 0 && r < bot; r++) {
                double v = d->h[H5][r * d->cols + c];
                if (!(v > thr)) {
                    if (s0 < 0)
                        s0 = r;
                    if (r - s0 + 1 > len) {
                        len = r - s0 + 1;
                        i0 = s0;
                        i1 = r;
                    }
                } else
                    s0 = -1;
            }
            if (i0 < 0)
                continue;
            if (o0 < 0)
                o0 = c;
            o1 = c;
            cm[nm++] = 0.5 * (i0 + i1);
        }
        if (nm < 1 || !((o1 - o0) * d->sc * 1e3 >= 18.0 && (o1 - o0) * d->sc * 1e3 <= 45.0))
            return 0;
        lo = o0;
        hi = o1;
    }
    *row = fspi_select_kth(cm, nm, nm / 2);
    *col = 0.5 * (lo + hi);
    return thr / LID_FRACTION;
}

/* The eye on one side: the centre of the lid opening (find_lid_columns) round the point
 * EYE_FROM_CANTHUS_MM out of its inner corner, or that point where the opening is not
 * found (closed eyes, an opening modelled as a hole, a grid too coarse for the lids);
 * where the scan has colour, then the dark pupil up to 12 mm to either side and 6 mm
 * above or below it. */
static void find_eye(const det *d, const eye_guess canthus[2], int side, eye_guess *e)
{
    const eye_guess *k = &canthus[side < 0 ? 0 : 1];
    double v, rr2, cc2;
    int rr, cc;
    e->depth = k->depth;
    e->row = k->row;
    e->col = k->col + side * mm_c(d, EYE_FROM_CANTHUS_MM);
    if (find_lid_columns(d, e->row, e->col, &rr2, &cc2) > 0) {
        e->row = rr2;
        e->col = cc2;
    }
    if (d->color && window_max(d, d->lum, -1.0, e->row - mm_r(d, 6), e->row + mm_r(d, 6), e->col - mm_c(d, 12),
                               e->col + mm_c(d, 12), &rr, &cc, &v))
        refine(d, d->lum, rr, cc, &e->row, &e->col);
}

/* The crease measure of the lip line at (r, c): negative where concave (and dark). The
 * height at 5 mm on every grid: at 2 mm (which finer grids used) the lip line is deep only
 * in the middle and fades to a trace towards the corners, so it broke off early. */
static double crease(const det *d, int r, int c)
{
    double v = at(d, d->h[H5], r, c);
    if (d->color) {
        double l = at(d, d->lum, r, c);
        if (isfinite(l))
            v += 0.002 * (l - 0.5); /* a dark line counts as 1 mm of crease per half step */
    }
    return v;
}

typedef struct mouth_guess {
    double row[2], col[2]; /* [0] the subject's right corner, [1] the left */
    double strength;       /* the lip line's depth in the middle, metres */
    double lips;           /* the lower of the two lips' heights at 12 mm, metres */
} mouth_guess;

/* Traces the lip line from (r, c) towards side (-1, +1) while it is at least 1 mm deep
 * (half its depth in the middle when that is less), bridging gaps of up to 6 mm (a
 * coarse or resampled scan's lip line comes and goes), 12 mm where the line stays at
 * least half that deep (beside the middle the upper lip's tubercle presses on the lower
 * lip and the line fades for 6 to 8 mm on some faces before it deepens towards the
 * corner: a resampling of the same head then broke the trace off there); returns the
 * end's position. The threshold is a depth, not a fraction of the middle's: the middle of
 * the lip line is several times deeper than its ends. */
#define STAY 0.6
static void trace_lip(const det *d, int r, int c, int side, double s0, double *er, double *ec)
{
    int step, gap = 0, maxgap = ceil_i(mm_c(d, 6)), reach = ceil_i(mm_c(d, 40));
    int win = ceil_i(mm_r(d, 1.5)), last_r = r, last_c = c;
    double thr = fmin(0.001, 0.5 * s0), last_v = s0, next_v = NAN;
    if (win < 1)
        win = 1;
    for (step = 1; step <= reach; step++) {
        int cc = c + side * step, k, br = r;
        double best = NAN;
        if (cc < 0 || cc >= d->cols)
            break;
        /* The line keeps its row unless a neighbouring row is clearly deeper: at the
         * corner the crease turns down into the cheek, the lips do not. */
        for (k = -win; k <= win; k++) {
            double v = crease(d, r + k, cc);
            if (isfinite(v) && k != 0)
                v *= 1.0 / (1.0 + STAY * (k < 0 ? -k : k));
            if (isfinite(v) && (!isfinite(best) || v < best)) {
                best = v;
                br = r + k;
            }
        }
        if (isfinite(best) && br != r)
            best = crease(d, br, cc);
        if (isfinite(best) && -best > thr) {
            r = br;
            last_r = br;
            last_c = cc;
            last_v = -best;
            next_v = NAN;
            gap = 0;
        } else {
            if (gap == 0)
                next_v = isfinite(best) ? -best : NAN;
            gap += isfinite(best) && -best > 0.5 * thr ? 1 : 2; /* in half steps */
            if (gap > 2 * maxgap)
                break;
        }
    }
    *er = last_r;
    *ec = last_c;
    /* The end lies where the crease falls through the threshold after the last strong
     * sample. */
    if (isfinite(next_v) && last_v > next_v)
        *ec += side * fmin(1.0, (last_v - thr) / (last_v - next_v));
}

/* The mean of field f over columns cn +- half at row r (NAN when none is defined). */
static double row_mean(const det *d, const double *f, int r, int cn, int half)
{
    double sum = 0;
    int k, n = 0;
    for (k = -half; k <= half; k++) {
        double v = at(d, f, r, cn + k);
        if (isfinite(v)) {
            sum += v;
            n++;
        }
    }
    return n ? sum / n : NAN;
}

/* The crease measure averaged over columns cn +- half at row r. */
static double crease_mean(const det *d, int r, int cn, int half)
{
    double c = 0;
    int k, nk = 0;
    for (k = -half; k <= half; k++) {
        double e = crease(d, r, cn + k);
        if (isfinite(e)) {
            c += e;
            nk++;
        }
    }
    return nk ? c / nk : NAN;
}

/* The convex lip at index i of the middle profile h (n entries) towards dir (-1 up, +1
 * down): the highest local maximum of h within `reach` samples that stands above zero
 * (convex at 12 mm) and is not at the end of the reach (a rising slope is no lip).
 * Returns its height, 0 when there is none. `stop` bounds the search (exclusive). */
static double lip_height(const double *h, int n, int i, int dir, int reach, int stop)
{
    double best = 0;
    int k;
    for (k = 1; k <= reach; k++) {
        int j = i + dir * k;
        if (j <= 0 || j + 1 >= n || (dir < 0 && j <= stop) || (dir > 0 && j >= stop))
            break;
        if (k == reach)
            break;
        if (isfinite(h[j]) && h[j] > best && isfinite(h[j - 1]) && isfinite(h[j + 1]) && h[j] >= h[j - 1] &&
            h[j] >= h[j + 1])
            best = h[j];
    }
    return best;
}

/* The mouth below a nose tip at (rn, cn). Down the middle are the crease under the nose,
 * the upper lip, the lip line, the lower lip, the crease under it, the chin. The lip line
 * is the crease that lies between the two convex lips: of the creases below the one under
 * the nose (local minima of the crease measure down the middle, 0.2 mm deep or more), the
 * one with the most of its depth plus the lower of the two lips beside it (the highest
 * convex bump at 12 mm within 15 mm above and below, a local maximum, not a slope). The
 * crease under the nose has only the small ridge of the nostril sill above it, the crease
 * under the lower lip only the rising slope of the chin below it. (The widest crease,
 * which the detector took before, traced the crease under the nose out along the
 * nasolabial folds on some whole-head grids; the deepest was the one under the lower lip
 * on some faces.) The line is then traced to both sides; its ends are the corners. */
static int find_mouth(const det *d, int rn, int cn, mouth_guess *m)
{
    double *prof = d->scratch, *hp;
    int half = floor_i(mm_c(d, 2)), n = ceil_i(mm_r(d, 60)), i, sub = -1, found = 0;
    int reach = ceil_i(mm_r(d, 15));
    double best_score = 0;
    if (n > d->rows - rn)
        n = d->rows - rn;
    if (n < 4)
        return 0;
    if (reach < 2)
        reach = 2;
    hp = prof + n;
    for (i = 0; i < n; i++)
        hp[i] = row_mean(d, d->h[H12], rn + i, cn, half);
    for (i = ceil_i(mm_r(d, 3)); i < n && i <= ceil_i(mm_r(d, 25)); i++)
        if (isfinite(hp[i]) && (sub < 0 || hp[i] < hp[sub]))
            sub = i;
    if (sub < 0)
        return 0;
    for (i = 0; i < n; i++)
        prof[i] = crease_mean(d, rn + i, cn, half);
    for (i = sub + 1; i + 1 < n; i++) {
        double s0 = -prof[i], up, down, score, r0, c0, r1, c1;
        if (!isfinite(prof[i]) || !(s0 >= 0.0002) || !(prof[i] <= prof[i - 1]) || !(prof[i] <= prof[i + 1]))
            continue;
        up = lip_height(hp, n, i, -1, reach, sub);
        down = lip_height(hp, n, i, 1, reach, n);
        score = s0 + fmin(up, down);
        if (found && score <= best_score)
            continue;
        trace_lip(d, rn + i, cn, -1, s0, &r0, &c0);
        trace_lip(d, rn + i, cn, 1, s0, &r1, &c1);
        best_score = score;
        m->row[0] = r0;
        m->col[0] = c0;
        m->row[1] = r1;
        m->col[1] = c1;
        m->strength = s0;
        m->lips = fmin(up, down);
        found = 1;
    }
    return found;
}

/* The point of the scan at fractional (row, col): the bilinear mean of the valid corners
 * (fsp_scan_point), else the nearest valid sample. */
static void surface_point(const fsp_scan *s, double row, double col, double p[3])
{
    int rn = (int)floor(row + 0.5), cn = (int)floor(col + 0.5), rad, best = -1, dr, dc, k;
    if (fsp_scan_point(s, row, col, p))
        return;
    p[0] = p[1] = p[2] = 0;
    for (rad = 0; rad < s->rows + s->cols && best < 0; rad++)
        for (dr = -rad; dr <= rad && best < 0; dr++)
            for (dc = -rad; dc <= rad; dc++) {
                int r = rn + dr, c = cn + dc;
                if (r >= 0 && r < s->rows && c >= 0 && c < s->cols && s->valid[r * s->cols + c]) {
                    best = r * s->cols + c;
                    break;
                }
            }
    if (best >= 0)
        for (k = 0; k < 3; k++)
            p[k] = s->xyz[best][k];
}

static double clamp01(double x)
{
    return x < 0 ? 0 : x > 1 ? 1 : x;
}

/* A head's eye distance in the detector's millimetres: every length below is a fraction of
 * the head's own eye distance (measured on the found or the given eyes), written as the
 * millimetres it is on a head whose eyes are EYE_MM apart (an adult's are 55 to 70 mm). */
#define EYE_MM 63.0
/* Before the eye centres are found, the fraction is of the distance between the inner
 * corners of the eyes, the sharpest creases beside the nasal bridge, which do not move
 * with the size they are searched at (the eye centres, found in boxes of that size, do):
 * CANTHI_MM on a head whose eyes are EYE_MM apart (an adult's inner corners are 28 to 35
 * mm apart, about half the eye distance). */
#define CANTHI_MM 32.0
/* The radius of a head's rows (an adult head is 140 to 160 mm wide, 180 to 200 deep). */
#define HEAD_RADIUS_MM 70.0
/* An eye distance this many samples or fewer resolves no eye. */
#define MIN_EYE_SAMPLES 6.0

/* Checks the input and lays the workspace out; d->step_* get the median steps in scan
 * units and *extent the robust size of the samples (the 2nd to the 98th percentile along
 * each axis, so a stray sample does not count). */
static fsp_result setup(det *d, const fsp_scan *scan, const fsp_landmarks_detect_desc *o, void *work,
                        size_t work_size, double *extent, fsp_diag *diag)
{
    double *w = (double *)work, ext2 = 0, span;
    int i, k, f, nvalid = 0;
    if (scan->rows < 8 || scan->cols < 8 || scan->rows > FSP_SCAN_MAX_ROWS || scan->cols > FSP_SCAN_MAX_COLS)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "size",
                             "a %d x %d grid is too small to find a face in (at least 8 x 8)", scan->rows,
                             scan->cols);
    if (!(o->unit >= 0) || !isfinite(o->unit))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "unit", "the unit must be a positive number of metres");
    if (!work || work_size < fsp_landmarks_detect_work_size(scan->rows, scan->cols) ||
        ((uintptr_t)work % sizeof(double)) != 0)
        return fspi_diag_fail(diag, FSP_E_BUFFER, 0, "work", "the workspace needs %lu bytes, 8-byte aligned",
                             (unsigned long)fsp_landmarks_detect_work_size(scan->rows, scan->cols));
    memset(d, 0, sizeof *d);
    d->scan = scan;
    d->rows = scan->rows;
    d->cols = scan->cols;
    d->n = d->rows * d->cols;
    d->color = scan->has_color && !o->no_color;
    d->sm = w;
    d->tmp = w + 4 * d->n;
    d->in = w + 8 * d->n;
    d->nrm = w + 12 * d->n;
    for (f = 0; f < NH; f++)
        d->h[f] = w + (size_t)(15 + f) * (size_t)d->n;
    d->lum = w + (15 + NH) * (size_t)d->n;
    d->red = w + (16 + NH) * (size_t)d->n;
    d->scratch = w + (17 + NH) * (size_t)d->n;
    d->base = w + (18 + NH) * (size_t)d->n;
    for (i = 0; i < d->n; i++)
        if (scan->valid[i]) {
            for (k = 0; k < 3; k++)
                if (!isfinite(scan->xyz[i][k]))
                    return fspi_diag_fail(diag, FSP_E_NOT_FINITE, 0, "xyz", "sample %d is not finite", i);
            nvalid++;
        }
    if (nvalid < 16)
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "valid", "the grid has %d valid samples", nvalid);
    for (k = 0; k < 3; k++) {
        double lo, hi;
        int m = 0;
        for (i = 0; i < d->n; i++)
            if (scan->valid[i])
                d->scratch[m++] = scan->xyz[i][k];
        lo = fspi_select_kth(d->scratch, m, m / 50);
        hi = fspi_select_kth(d->scratch, m, m - 1 - m / 50);
        ext2 += (hi - lo) * (hi - lo);
    }
    *extent = sqrt(ext2);
    span = fsp_points_span((const fsp_real(*)[3])scan->xyz, scan->valid, d->n);
    if (span > 0 && !(span >= FSP_SPAN_MIN && span <= FSP_SPAN_MAX))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "xyz", "the samples span %g scan units, outside %g to %g", span,
                             FSP_SPAN_MIN, FSP_SPAN_MAX);
    d->step_r = median_step(d, 1, 0);
    d->step_c = median_step(d, 0, 1);
    if (!(d->step_r > 0) || !(d->step_c > 0))
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "spacing", "no two neighbouring samples are apart");
    return FSP_OK;
}

/* The radius of the circle through the valid samples of row r (a least-squares circle in
 * the plane that best holds them); 0 when fewer than 8 are valid or they lie on a line.
 * On a head the rows run round it: their radius is the head's, whatever the scan's unit,
 * and it does not grow with shoulders below or with how much of the turn the grid
 * holds, as the extent does. */
static double row_radius(const det *d, int r)
{
    double cen[3] = { 0, 0, 0 }, m[3][3] = { { 0 } }, e1[3], e2[3], len, a[3][3] = { { 0 } }, b[3] = { 0, 0, 0 };
    double u, v, det3, sol[3];
    int c, k, j, n = 0, it;
    for (c = 0; c < d->cols; c++)
        if (d->scan->valid[r * d->cols + c]) {
            for (k = 0; k < 3; k++)
                cen[k] += d->scan->xyz[r * d->cols + c][k];
            n++;
        }
    if (n < 8)
        return 0;
    for (k = 0; k < 3; k++)
        cen[k] /= n;
    for (c = 0; c < d->cols; c++)
        if (d->scan->valid[r * d->cols + c])
            for (k = 0; k < 3; k++)
                for (j = 0; j < 3; j++)
                    m[k][j] += (d->scan->xyz[r * d->cols + c][k] - cen[k]) * (d->scan->xyz[r * d->cols + c][j] - cen[j]);
    /* The plane's two axes: the largest eigenvectors by power iteration (the first, then
     * the second orthogonal to it). */
    e1[0] = 1, e1[1] = 0.3, e1[2] = 0.1;
    for (it = 0; it < 60; it++) {
        double t[3];
        for (k = 0; k < 3; k++)
            t[k] = m[k][0] * e1[0] + m[k][1] * e1[1] + m[k][2] * e1[2];
        len = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
        if (!(len > 0))
            return 0;
        for (k = 0; k < 3; k++)
            e1[k] = t[k] / len;
    }
    e2[0] = 0.2, e2[1] = 1, e2[2] = 0.4;
    for (it = 0; it < 60; it++) {
        double t[3], p;
        for (k = 0; k < 3; k++)
            t[k] = m[k][0] * e2[0] + m[k][1] * e2[1] + m[k][2] * e2[2];
        p = t[0] * e1[0] + t[1] * e1[1] + t[2] * e1[2];
        for (k = 0; k < 3; k++)
            t[k] -= p * e1[k];
        len = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
        if (!(len > 0))
            return 0;
        for (k = 0; k < 3; k++)
            e2[k] = t[k] / len;
    }
    /* Kasa's fit: u^2 + v^2 = A u + B v + C in the plane, least squares. */
    for (c = 0; c < d->cols; c++)
        if (d->scan->valid[r * d->cols + c]) {
            const double *x = d->scan->xyz[r * d->cols + c];
            double q[3], z;
            u = (x[0] - cen[0]) * e1[0] + (x[1] - cen[1]) * e1[1] + (x[2] - cen[2]) * e1[2];
            v = (x[0] - cen[0]) * e2[0] + (x[1] - cen[1]) * e2[1] + (x[2] - cen[2]) * e2[2];
            q[0] = u, q[1] = v, q[2] = 1, z = u * u + v * v;
            for (k = 0; k < 3; k++) {
                for (j = 0; j < 3; j++)
                    a[k][j] += q[k] * q[j];
                b[k] += q[k] * z;
            }
        }
    det3 = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    if (!(fabs(det3) > 0) || !isfinite(det3))
        return 0;
    for (k = 0; k < 3; k++) {
        double t[3][3];
        memcpy(t, a, sizeof t);
        for (j = 0; j < 3; j++)
            t[j][k] = b[j];
        sol[k] = (t[0][0] * (t[1][1] * t[2][2] - t[1][2] * t[2][1]) - t[0][1] * (t[1][0] * t[2][2] - t[1][2] * t[2][0]) +
                  t[0][2] * (t[1][0] * t[2][1] - t[1][1] * t[2][0])) / det3;
    }
    u = sol[2] + 0.25 * (sol[0] * sol[0] + sol[1] * sol[1]);
    return u > 0 && isfinite(u) ? sqrt(u) : 0;
}

/* The head's radius: the median of the rows' radii. */
static double head_radius(det *d)
{
    double *rad = d->scratch;
    int r, m = 0;
    for (r = 0; r < d->rows; r++) {
        double v = row_radius(d, r);
        if (v > 0)
            rad[m++] = v;
    }
    return m ? fspi_select_kth(rad, m, m / 2) : 0;
}

/* The fields at `unit` metres per scan unit. */
static void fields(det *d, double unit)
{
    int f;
    d->unit = unit;
    d->sr = d->step_r * unit;
    d->sc = d->step_c * unit;
    despike(d);
    load_xyz(d);
    blur(d, h_scale_mm[H20]);
    normals(d);
    for (f = 0; f < NH; f++) {
        load_xyz(d);
        height_field(d, f);
    }
    if (d->color)
        color_fields(d);
}

/* The 3-D distance between the surface points at two grid positions, in scan units. */
static double surface_distance(const fsp_scan *s, double r0, double c0, double r1, double c1)
{
    double a[3], b[3];
    surface_point(s, r0, c0, a);
    surface_point(s, r1, c1, b);
    return sqrt(dist2(a, b));
}

/* The points on the scan and the spacing (scan units). */
static void finish(const det *d, fsp_landmarks_found *res)
{
    int f;
    for (f = 0; f < FSP_FEATURE_COUNT; f++)
        surface_point(d->scan, res->lm.row[f], res->lm.col[f], res->xyz[f]);
    surface_point(d->scan, res->nose_row, res->nose_col, res->xyz[FSP_FEATURE_NOSE_TIP]);
    res->spacing[0] = d->step_r;
    res->spacing[1] = d->step_c;
}

/* Whether points t and a nose tip at (rn, cn) have a face's proportions (an adult's mouth
 * is 0.7 to 0.9 of the eye distance wide, the mouth 1.0 to 1.3 of it below the eyes, the
 * nose tip 0.6 to 0.9 of it below them; the bounds here are twice as loose): a cap with
 * two hollows above and a crease below found at the wrong size, or made of an ear, the
 * chin and the lips, has not. */
static int face_proportions(const det *d, const fsp_landmarks *t, double rn, double cn)
{
    double p[FSP_FEATURE_COUNT + 1][3], eye, em[3], mm[3], nose[3], mouth, down, tip;
    int f, k;
    for (f = 0; f < FSP_FEATURE_COUNT; f++)
        surface_point(d->scan, t->row[f], t->col[f], p[f]);
    surface_point(d->scan, rn, cn, p[FSP_FEATURE_COUNT]);
    for (k = 0; k < 3; k++) {
        em[k] = 0.5 * (p[FSP_RIGHT_EYE][k] + p[FSP_LEFT_EYE][k]);
        mm[k] = 0.5 * (p[FSP_RIGHT_MOUTH][k] + p[FSP_LEFT_MOUTH][k]);
        nose[k] = p[FSP_FEATURE_COUNT][k];
    }
    eye = sqrt(dist2(p[FSP_RIGHT_EYE], p[FSP_LEFT_EYE]));
    if (!(eye > 0))
        return 0;
    mouth = sqrt(dist2(p[FSP_RIGHT_MOUTH], p[FSP_LEFT_MOUTH])) / eye;
    down = sqrt(dist2(em, mm)) / eye;
    tip = sqrt(dist2(em, nose)) / eye;
    return mouth >= 0.35 && mouth <= 1.8 && down >= 0.5 && down <= 2.6 && tip >= 0.3 && tip <= 1.8;
}

/* The face on fields made at some unit: res's points and confidences, *score the nose's
 * height at 12 mm plus its height at 20 mm, in metres at that unit. 0 when none is found. */
static int search(det *d, fsp_landmarks_found *res, double *score_out, double *canthi)
{
    det loc, mouth_at;
    double best_score = 0;
    int k, best = -1, cand;
    eye_guess eyes[2], best_eyes[2], best_canthi[2];
    mouth_guess mouth;
    memset(&mouth, 0, sizeof mouth);
    memset(best_canthi, 0, sizeof best_canthi);
    memset(best_eyes, 0, sizeof best_eyes);
    /* Nose candidates: local maxima of h_12 over 10 mm; the face is the strongest that
     * has an inner eye corner on either side above it and a lip line below it, all in the
     * order of a face. (On a whole head the ears are caps too.) */
    for (cand = 0; cand < d->n; cand++) {
        int r = cand / d->cols, c = cand % d->cols, rr, cc;
        double v = d->h[H12][cand], m, score;
        eye_guess e2[2];
        mouth_guess mo;
        fsp_landmarks t;
        if (!isfinite(v) || v < 0.003)
            continue;
        if (!window_max(d, d->h[H12], 1.0, r - mm_r(d, 10), r + mm_r(d, 10), c - mm_c(d, 10), c + mm_c(d, 10),
                        &rr, &cc, &m) || rr != r || cc != c)
            continue;
        loc = *d;
        local_spacing(&loc, r, c);
        /* The mouth's scales from the spacing where the mouth is, 30 mm below the tip: on
         * a cylindrical grid a column is narrower there than at the nose, which stands
         * further from the axis, and the nose's steep sides lengthen its steps. */
        mouth_at = loc;
        local_spacing(&mouth_at, r + floor_i(mm_r(&loc, 30) + 0.5), c);
        if (!find_canthus(&loc, r, c, -1, &eyes[0]) || !find_canthus(&loc, r, c, 1, &eyes[1]))
            continue;
        /* The cap's height at 12 and at 20 mm, not the hollows beside it: the creases
         * beside the nostrils are deeper than the inner eye corners, and with their depth
         * in the score the upper lip (the nostrils' creases as its "eyes") outscored the
         * nose on some faces. The nose is the face's cap that stands highest at the
         * face's scale; the hollows and the lip line only have to be there. */
        score = v + d->h[H20][cand];
        if (best >= 0 && score <= best_score)
            continue;
        find_eye(&loc, eyes, -1, &e2[0]);
        find_eye(&loc, eyes, 1, &e2[1]);
        if (!find_mouth(&mouth_at, r, c, &mo))
            continue;
        for (k = 0; k < 2; k++) {
            t.row[FSP_RIGHT_EYE + k] = e2[k].row;
            t.col[FSP_RIGHT_EYE + k] = e2[k].col;
            t.row[FSP_RIGHT_MOUTH + k] = mo.row[k];
            t.col[FSP_RIGHT_MOUTH + k] = mo.col[k];
        }
        if (fsp_landmarks_check(&t, d->rows, d->cols, NULL) != FSP_OK || !face_proportions(d, &t, r, c))
            continue;
        best_score = score;
        best = cand;
        best_eyes[0] = e2[0];
        best_eyes[1] = e2[1];
        best_canthi[0] = eyes[0];
        best_canthi[1] = eyes[1];
        mouth = mo;
    }
    if (best < 0)
        return 0;
    memset(res, 0, sizeof *res);
    refine(d, d->h[H12], best / d->cols, best % d->cols, &res->nose_row, &res->nose_col);
    res->confidence[FSP_FEATURE_NOSE_TIP] = clamp01(d->h[H12][best] / 0.012);
    for (k = 0; k < 2; k++) {
        res->lm.row[FSP_RIGHT_EYE + k] = best_eyes[k].row;
        res->lm.col[FSP_RIGHT_EYE + k] = best_eyes[k].col;
        res->confidence[FSP_RIGHT_EYE + k] = clamp01(best_eyes[k].depth / 0.006);
        res->lm.row[FSP_RIGHT_MOUTH + k] = mouth.row[k];
        res->lm.col[FSP_RIGHT_MOUTH + k] = mouth.col[k];
        res->confidence[FSP_RIGHT_MOUTH + k] = fmin(clamp01(mouth.strength / 0.0015), clamp01(mouth.lips / 0.002));
    }
    *score_out = best_score;
    if (canthi)
        *canthi = surface_distance(d->scan, best_canthi[0].row, best_canthi[0].col, best_canthi[1].row,
                                   best_canthi[1].col);
    return 1;
}

static double found_eye_distance(const det *d, const fsp_landmarks_found *res)
{
    return surface_distance(d->scan, res->lm.row[FSP_RIGHT_EYE], res->lm.col[FSP_RIGHT_EYE],
                            res->lm.row[FSP_LEFT_EYE], res->lm.col[FSP_LEFT_EYE]);
}

/* A face found at an assumed size is the face when its eyes lie within this factor of the
 * size assumed. */
#define SELF_CONSISTENT 1.5

fsp_result fsp_landmarks_detect(fsp_landmarks_found *found, const fsp_scan *scan,
                                const fsp_landmarks_detect_desc *desc, void *work,
                                size_t work_size, fsp_diag *diag)
{
    fsp_landmarks_detect_desc o;
    fsp_landmarks_found res, cand;
    det d;
    double ext = 0, score, best_score = -1;
    int k, tried = 0;
    fsp_result rc;
    assert(found && scan);
    memset(&o, 0, sizeof o);
    if (desc)
        o = *desc;
    if ((rc = setup(&d, scan, &o, work, work_size, &ext, diag)) != FSP_OK)
        return rc;
    memset(&res, 0, sizeof res);
    if (o.unit > 0) {
        fields(&d, o.unit);
        if (search(&d, &res, &score, NULL))
            best_score = score;
    } else {
        /* The head's own size first: its rows' radius (HEAD_RADIUS_MM on a head whose
         * eyes are EYE_MM apart); where no face is found at it, sizes sqrt 2 and 2 times
         * smaller and larger (a face window's rows, or a bust's, are rounder or flatter
         * than a head's). A face whose eyes lie more than SELF_CONSISTENT from the size
         * searched at is none. */
        static const double factor[] = { 1.0, 1 / 1.41421356, 1.41421356, 0.5, 2.0 };
        double radius = head_radius(&d);
        if (!(radius > 0))
            return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "rows", "no row of the grid curves round a head");
        for (k = 0; k < 5 && best_score < 0; k++) {
            double eye = radius * factor[k] * (EYE_MM / HEAD_RADIUS_MM), q;
            if (eye / fmax(d.step_r, d.step_c) < MIN_EYE_SAMPLES)
                continue;
            tried++;
            fields(&d, EYE_MM * 1e-3 / eye);
            if (!search(&d, &cand, &score, NULL))
                continue;
            q = found_eye_distance(&d, &cand) / eye;
            if (!(q > 1 / SELF_CONSISTENT && q < SELF_CONSISTENT))
                continue;
            res = cand;
            best_score = score;
        }
        if (!tried)
            return fspi_diag_fail(diag, FSP_E_RANGE, 0, "spacing",
                                 "the samples are %g x %g apart in a grid %g across: a face would span fewer than "
                                 "%g samples between the eyes",
                                 d.step_r, d.step_c, ext, MIN_EYE_SAMPLES);
    }
    if (best_score < 0)
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "nose_tip",
                             "no convex cap with the eyes above it and a mouth below it: is this an upright face?");
    finish(&d, &res);
    if ((rc = fsp_landmarks_check(&res.lm, d.rows, d.cols, diag)) != FSP_OK)
        return rc;
    *found = res;
    return FSP_OK;
}

/* Refinement near given points (fsp_landmarks_refine). */

/* The lip line near the mouth seeds: of the creases down the column between them within
 * `rad` mm of their mean row, the deepest, traced to both sides; its ends are the corners.
 * An end more than twice `rad` mm from its seed is not that corner: the seed stays. */
static void refine_mouth(const det *d, const fsp_landmarks_seed *seed, double rad, fsp_landmarks_found *res)
{
    double rm = 0.5 * (seed->row[FSP_RIGHT_MOUTH] + seed->row[FSP_LEFT_MOUTH]);
    double cm = 0.5 * (seed->col[FSP_RIGHT_MOUTH] + seed->col[FSP_LEFT_MOUTH]), best = 0, end[2][2];
    int half = floor_i(mm_c(d, 2)), c0 = floor_i(cm + 0.5), r, br = -1, k;
    int ra = ceil_i(rm - mm_r(d, rad)), rb = floor_i(rm + mm_r(d, rad));
    for (k = 0; k < 2; k++) {
        res->lm.row[FSP_RIGHT_MOUTH + k] = seed->row[FSP_RIGHT_MOUTH + k];
        res->lm.col[FSP_RIGHT_MOUTH + k] = seed->col[FSP_RIGHT_MOUTH + k];
        res->confidence[FSP_RIGHT_MOUTH + k] = 0;
    }
    for (r = ra < 1 ? 1 : ra; r <= rb && r + 1 < d->rows; r++) {
        double v = crease_mean(d, r, c0, half), up = crease_mean(d, r - 1, c0, half), dn = crease_mean(d, r + 1, c0, half);
        if (isfinite(v) && v <= up && v <= dn && -v > best) {
            best = -v;
            br = r;
        }
    }
    if (br < 0)
        return;
    trace_lip(d, br, c0, -1, best, &end[0][0], &end[0][1]);
    trace_lip(d, br, c0, 1, best, &end[1][0], &end[1][1]);
    for (k = 0; k < 2; k++) {
        double dr = (end[k][0] - seed->row[FSP_RIGHT_MOUTH + k]) * d->sr * 1e3;
        double dc = (end[k][1] - seed->col[FSP_RIGHT_MOUTH + k]) * d->sc * 1e3;
        if (dr * dr + dc * dc > 4 * rad * rad)
            continue;
        res->lm.row[FSP_RIGHT_MOUTH + k] = end[k][0];
        res->lm.col[FSP_RIGHT_MOUTH + k] = end[k][1];
        res->confidence[FSP_RIGHT_MOUTH + k] = clamp01(best / 0.0015);
    }
}

fsp_result fsp_landmarks_refine(fsp_landmarks_found *found, const fsp_scan *scan, const fsp_landmarks_seed *seed,
                                const fsp_landmarks_detect_desc *desc, void *work, size_t work_size,
                                fsp_diag *diag)
{
    fsp_landmarks_detect_desc o;
    fsp_landmarks_found res;
    fsp_landmarks lm;
    det d;
    double ext = 0, eye, rad, rr, cc, v;
    int f, k;
    fsp_result rc;
    assert(found && scan && seed);
    memset(&o, 0, sizeof o);
    if (desc)
        o = *desc;
    if ((rc = setup(&d, scan, &o, work, work_size, &ext, diag)) != FSP_OK)
        return rc;
    for (f = 0; f <= FSP_FEATURE_COUNT; f++)
        if (!(seed->row[f] >= 0 && seed->row[f] <= d.rows - 1 && seed->col[f] >= 0 && seed->col[f] <= d.cols - 1))
            return fspi_diag_fail(diag, FSP_E_RANGE, 0, f < FSP_FEATURE_COUNT ? fsp_feature_name((fsp_feature)f) : "nose_tip",
                                 "the seed (%g, %g) is not inside the %d x %d grid", seed->row[f], seed->col[f], d.rows,
                                 d.cols);
    if (!(seed->radius >= 0 && seed->radius <= 1))
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "radius", "the radius is %g eye distances: allowed 0 to 1",
                             seed->radius);
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        lm.row[f] = seed->row[f];
        lm.col[f] = seed->col[f];
    }
    if ((rc = fsp_landmarks_check(&lm, d.rows, d.cols, diag)) != FSP_OK)
        return rc;
    eye = surface_distance(scan, seed->row[FSP_RIGHT_EYE], seed->col[FSP_RIGHT_EYE], seed->row[FSP_LEFT_EYE],
                           seed->col[FSP_LEFT_EYE]);
    if (!(eye > 0))
        return fspi_diag_fail(diag, FSP_E_DEGENERATE, 0, "left_eye", "the eye seeds lie on the same point of the scan");
    if (eye / fmax(d.step_r, d.step_c) < MIN_EYE_SAMPLES)
        return fspi_diag_fail(diag, FSP_E_RANGE, 0, "spacing",
                             "the eye seeds are %g samples apart: at least %g resolve an eye",
                             eye / fmax(d.step_r, d.step_c), MIN_EYE_SAMPLES);
    fields(&d, o.unit > 0 ? o.unit : EYE_MM * 1e-3 / eye);
    rad = (seed->radius > 0 ? seed->radius : FSP_LANDMARKS_SEED_RADIUS) * eye * d.unit * 1e3;
    memset(&res, 0, sizeof res);
    /* The nose tip: the highest cap at 12 mm within the radius. */
    res.nose_row = seed->row[FSP_FEATURE_NOSE_TIP];
    res.nose_col = seed->col[FSP_FEATURE_NOSE_TIP];
    {
        int br, bc;
        if (window_max(&d, d.h[H12], 1.0, res.nose_row - mm_r(&d, rad), res.nose_row + mm_r(&d, rad),
                       res.nose_col - mm_c(&d, rad), res.nose_col + mm_c(&d, rad), &br, &bc, &v) && v > 0) {
            refine(&d, d.h[H12], br, bc, &res.nose_row, &res.nose_col);
            res.confidence[FSP_FEATURE_NOSE_TIP] = clamp01(v / 0.012);
        }
    }
    /* The eyes: the centre of the lid opening whose centre lies within the radius. */
    for (k = 0; k < 2; k++) {
        double dr, dc, r0 = seed->row[FSP_RIGHT_EYE + k], c0 = seed->col[FSP_RIGHT_EYE + k];
        res.lm.row[FSP_RIGHT_EYE + k] = r0;
        res.lm.col[FSP_RIGHT_EYE + k] = c0;
        v = find_lid_opening(&d, r0 - mm_r(&d, rad), r0 + mm_r(&d, rad), c0 - mm_c(&d, rad), c0 + mm_c(&d, rad), &rr,
                             &cc);
        dr = (rr - r0) * d.sr * 1e3;
        dc = (cc - c0) * d.sc * 1e3;
        if (v > LID_RING_MIN && dr * dr + dc * dc <= rad * rad) {
            res.lm.row[FSP_RIGHT_EYE + k] = rr;
            res.lm.col[FSP_RIGHT_EYE + k] = cc;
            res.confidence[FSP_RIGHT_EYE + k] = clamp01(v / (4 * LID_RING_MIN));
        }
    }
    refine_mouth(&d, seed, rad, &res);
    finish(&d, &res);
    if ((rc = fsp_landmarks_check(&res.lm, d.rows, d.cols, diag)) != FSP_OK)
        return rc;
    *found = res;
    return FSP_OK;
}
