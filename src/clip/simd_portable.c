/* src/clip/simd_portable.c — the portable path of fsp_clip_cyrus_beck_simd: GCC/Clang vector
 * extensions, or plain C for other compilers (and -DFSP_NO_VECTOR_EXT). */
#include <stdint.h>

#include "clip_int.h"

#define BETA FSPI_CLIP_BETA
#define UNIT FSPI_CLIP_UNIT

/* The plain-C portable path (like the AVX2 one) keeps, per lane, the best entry a/b and
 * exit a/b as fractions (no division in the loop): a/b > ae/be with b, be < 0 is
 * a·be > ae·b, and a/b < ax/bx with b, bx > 0 is a·bx < ax·b. Lanes start at 1/-0 = -inf
 * and 1/+0 = +inf. */

#if defined(__GNUC__) && !defined(FSP_NO_VECTOR_EXT)
/* The portable path in GCC/Clang vector extensions, two lanes a vector (SSE2, NEON), eight
 * planes a step. The plain C below (kept for other compilers, and built with
 * -DFSP_NO_VECTOR_EXT) is slower than the textbook loop: gcc does not vectorise it, and it
 * branches. Here, as in the AVX-512 path, each plane's t = a/b is divided out and the sign
 * bit of b (not b < 0: b may be -0) makes it an entry or an exit; a NaN t (a = b = 0, a
 * plane too close to call) loses every comparison. Each lane keeps its best entry and exit
 * and their planes with masks: the only branch is the step's early exit. The rare steps
 * with a plane near parallel to the line are looked at again, for a plane too close to
 * call or one parallel with p outside. No select is on an and/or of two comparisons: gcc
 * 12 has no SSE2 expansion of those and goes one lane at a time. */
typedef double v2d __attribute__((vector_size(16)));
typedef long long v2l __attribute__((vector_size(16)));
typedef double v2d_alias __attribute__((vector_size(16), may_alias)); /* to load doubles */

/* The two lanes' best entry te and exit tx and their planes (-1: none); idx: the planes
 * of the next two. */
typedef struct v2_lanes {
    v2d te, tx;
    v2l je, jx, idx;
} v2_lanes;

/* The line (p, s) and the bounds bth, ath in both lanes. */
typedef struct v2_line {
    v2d px, py, pz, sx, sy, sz, bth, ath;
} v2_line;

static inline v2d v2_abs(v2d x)
{
    const v2l magnitude = { INT64_MAX, INT64_MAX };
    return (v2d)((v2l)x & magnitude);
}

/* m ? x : y in each lane, m all ones or all zeros there. */
static inline v2d v2_sel(v2l m, v2d x, v2d y)
{
    return (v2d)((((v2l)x ^ (v2l)y) & m) ^ (v2l)y);
}

static inline v2l v2_seli(v2l m, v2l x, v2l y)
{
    return ((x ^ y) & m) ^ y;
}

/* a = d - n . p and b = n . s of planes j, j + 1 (j even: the loads are 16-byte aligned). */
static inline void v2_ab(v2d *a, v2d *b, const fsp_clip_poly *P, const v2_line *C, int j)
{
    const v2d nx = *(const v2d_alias *)(P->nx + j), ny = *(const v2d_alias *)(P->ny + j);
    const v2d nz = *(const v2d_alias *)(P->nz + j), nd = *(const v2d_alias *)(P->nd + j);
    *a = nd - (nx * C->px + ny * C->py + nz * C->pz);
    *b = nx * C->sx + ny * C->sy + nz * C->sz;
}

/* Planes j, j + 1 into the lanes of S. Returns the lanes where the plane is near parallel
 * to the line, |b| <= bth: those too close to call and those parallel to it are among them
 * (and the padding planes, b = 0). */
__attribute__((always_inline)) static inline v2l v2_planes(v2_lanes *S, const fsp_clip_poly *P,
                                                           const v2_line *C, int j)
{
    const v2l two = { 2, 2 };
    v2d a, b, t;
    v2l neg, ge, lx;
    v2_ab(&a, &b, P, C, j);
    t = a / b;
    neg = (v2l)b >> 63; /* all ones where the sign bit of b is set */
    ge = (v2l)(t > S->te) & neg;
    lx = (v2l)(t < S->tx) & ~neg;
    S->te = v2_sel(ge, t, S->te);
    S->je = v2_seli(ge, S->idx, S->je);
    S->tx = v2_sel(lx, t, S->tx);
    S->jx = v2_seli(lx, S->idx, S->jx);
    S->idx += two;
    return (v2l)(v2_abs(b) <= C->bth);
}

/* The eight planes from j (padding included), when one is near parallel: -1 when one is
 * too close to call (|b| < bth and |a| < ath), else 1 when one is parallel to the line with
 * p outside it (b == 0 and a < 0), else 0. */
static int v2_parallel(const fsp_clip_poly *P, const v2_line *C, int j)
{
    const v2d zero = { 0, 0 }, pinf = { INFINITY, INFINITY };
    v2l bad = { 0, 0 }, par = { 0, 0 };
    int k;
    for (k = j; k < j + 8; k += 2) {
        v2d a, b;
        v2_ab(&a, &b, P, C, k);
        bad |= (v2l)(v2_sel((v2l)(v2_abs(b) < C->bth), v2_abs(a), pinf) < C->ath);
        par |= (v2l)(v2_sel((v2l)(b == zero), a, zero) < zero);
    }
    return (bad[0] | bad[1]) != 0 ? -1 : (par[0] | par[1]) != 0;
}

int fspi_clip_cb_portable(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                          const fspi_clip_qbounds *q)
{
    const v2_line C = { { L->p[0], L->p[0] }, { L->p[1], L->p[1] }, { L->p[2], L->p[2] },
                        { L->s[0], L->s[0] }, { L->s[1], L->s[1] }, { L->s[2], L->s[2] },
                        { q->bth, q->bth },   { q->ath, q->ath } };
    const v2d gap = { q->gap, q->gap };
    const v2d t0g = { L->t0 - q->gap, L->t0 - q->gap }, t1g = { L->t1 + q->gap, L->t1 + q->gap };
    v2_lanes S = { { -INFINITY, -INFINITY }, { INFINITY, INFINITY }, { -1, -1 }, { -1, -1 },
                   { 0, 1 } };
    int j, ke, kx;
    /* Eight planes a step, the last one four when no more are left; past nf the layout
     * has padding planes that never decide, to a multiple of 8 (P->nf8) at least. */
    for (j = 0; j < P->nf; j += 8) {
        v2l near = v2_planes(&S, P, &C, j) | v2_planes(&S, P, &C, j + 2), stop, end;
        if (j + 4 < P->nf)
            near |= v2_planes(&S, P, &C, j + 4) | v2_planes(&S, P, &C, j + 6);
        /* Early exit: in a lane the entry passed the exit, or left [t0, t1]. */
        stop = (v2l)(S.te - S.tx > gap) | (v2l)(S.te > t1g) | (v2l)(S.tx < t0g);
        end = near | stop;
        if ((end[0] | end[1]) != 0) {
            const int par = (near[0] | near[1]) != 0 ? v2_parallel(P, &C, j) : 0;
            if (par < 0)
                return fspi_clip_exact_query(res, P, L);
            if (par > 0 || (stop[0] | stop[1]) != 0)
                return fspi_clip_miss(res);
        }
    }
    /* The better lane, without a branch: it is as unpredictable as the line. */
    ke = S.te[1] > S.te[0];
    kx = S.tx[1] < S.tx[0];
    return fspi_clip_finish(res, P, L, q, S.te[ke], (int)S.je[ke], S.tx[kx], (int)S.jx[kx]);
}
#else
/* Four planes a block, in plain C. */
int fspi_clip_cb_portable(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                          const fspi_clip_qbounds *q)
{
    double ae[4], be[4], ax[4], bx[4], te[4], tx[4];
    int je[4], jx[4], k, j, flag = 0, par = 0, stop = 0, best_e = 0, best_x = 0;
    const double px = L->p[0], py = L->p[1], pz = L->p[2];
    const double sx = L->s[0], sy = L->s[1], sz = L->s[2];
    const double t1g = L->t1 + q->gap, t0g = L->t0 - q->gap;
    for (k = 0; k < 4; k++) {
        ae[k] = ax[k] = 1;
        be[k] = -0.0;
        bx[k] = 0.0;
        je[k] = jx[k] = -1;
    }
    for (j = 0; j < P->nf4; j += 4) {
        for (k = 0; k < 4; k++) {
            double a = P->nd[j + k] - (P->nx[j + k] * px + P->ny[j + k] * py + P->nz[j + k] * pz);
            double b = P->nx[j + k] * sx + P->ny[j + k] * sy + P->nz[j + k] * sz;
            int ent = (b < 0) & (a * be[k] > ae[k] * b), ext = (b > 0) & (a * bx[k] < ax[k] * b);
            flag |= (fabs(b) < q->bth) & (fabs(a) < q->ath);
            par |= (b == 0) & (a < 0);
            ae[k] = ent ? a : ae[k];
            be[k] = ent ? b : be[k];
            je[k] = ent ? j + k : je[k];
            ax[k] = ext ? a : ax[k];
            bx[k] = ext ? b : bx[k];
            jx[k] = ext ? j + k : jx[k];
            stop |= (ae[k] * bx[k] - ax[k] * be[k] < q->gap * be[k] * bx[k]) |
                    (ae[k] < t1g * be[k]) | (ax[k] < t0g * bx[k]);
        }
        if (flag | par | stop) {
            if (flag)
                return fspi_clip_exact_query(res, P, L);
            return fspi_clip_miss(res);
        }
    }
    for (k = 0; k < 4; k++) {
        te[k] = ae[k] / be[k];
        tx[k] = ax[k] / bx[k];
    }
    for (k = 1; k < 4; k++) {
        if (te[k] > te[best_e])
            best_e = k;
        if (tx[k] < tx[best_x])
            best_x = k;
    }
    return fspi_clip_finish(res, P, L, q, te[best_e], je[best_e], tx[best_x], jx[best_x]);
}
#endif
