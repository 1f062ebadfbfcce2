/* src/clip/batch_across.h — Cyrus–Beck across lines, included by batch.c once per path with
 * BK_W (lanes: lines a vector) and BK_NAME (the function's name) defined, under the
 * path's target options. Each lane is one line; every plane is broadcast to all lanes once
 * per group. The decision is that of the AVX-512 one-line path (simd_x86.c): the interval
 * longer than the gap is a hit when its deciding parameters are finite and accurate,
 * shorter than minus the gap a miss; a lane with a plane too close to call, a point, or
 * anything else goes to the exact path on its own. Writes res[0..n-1] (n <= BK_W) and
 * returns the hits. */

typedef double BK_CAT(BK_NAME, _vd) __attribute__((vector_size(8 * BK_W)));
typedef long long BK_CAT(BK_NAME, _vl) __attribute__((vector_size(8 * BK_W)));
#define VD BK_CAT(BK_NAME, _vd)
#define VL BK_CAT(BK_NAME, _vl)

/* The lanes whose parameter t (at = |t|, b its plane's n · s) is accurate: the one-line
 * paths' test 2 (ea + |t| eb) <= c max(1, |t|) |b|. Pointers, not vector values: a vector
 * argument's ABI differs between the paths. */
static inline void BK_CAT(BK_NAME, _accurate)(VL *out, const VD *at, const VD *b, const VD *ea2,
                                              const VD *eb2)
{
    const VD one = (VD){ 0 } + 1.0;
    const VL small = *at < one;
    const VD m = (VD)(((VL)one & small) | ((VL)*at & ~small));
    const VD ab = (VD)((VL)*b & ((VL){ 0 } | INT64_MAX));
    *out = *at * *eb2 + *ea2 <= m * ab;
}

static int BK_NAME(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L,
                   int n)
{
    const double c = 1.0 / (1e-12 - 2 * FSPI_CLIP_UNIT); /* as the AVX-512 path's */
    const VL sign = (VL){ 0 } | INT64_MIN, mag = (VL){ 0 } | INT64_MAX;
    VD px, py, pz, sx, sy, sz, t0, t1, p1, s1, bth, ath, gaps, ea2, eb2;
    VD te, tx, be, bx, lo, hi, ds, ate, atx;
    VL je, jx, bad = { 0 }, in_e, in_x, acc_e, acc_x, ok;
    double buf[8][BK_W] __attribute__((aligned(64)));
    int l, j, hits = 0;
    for (l = 0; l < BK_W; l++) {
        const fsp_clip_line *q = L + (l < n ? l : n - 1);
        fspi_clip_check_line(q);
        buf[0][l] = q->p[0];
        buf[1][l] = q->p[1];
        buf[2][l] = q->p[2];
        buf[3][l] = q->s[0];
        buf[4][l] = q->s[1];
        buf[5][l] = q->s[2];
        buf[6][l] = q->t0;
        buf[7][l] = q->t1;
    }
    memcpy(&px, buf[0], sizeof px);
    memcpy(&py, buf[1], sizeof py);
    memcpy(&pz, buf[2], sizeof pz);
    memcpy(&sx, buf[3], sizeof sx);
    memcpy(&sy, buf[4], sizeof sy);
    memcpy(&sz, buf[5], sizeof sz);
    memcpy(&t0, buf[6], sizeof t0);
    memcpy(&t1, buf[7], sizeof t1);
    p1 = (VD)((VL)px & mag) + (VD)((VL)py & mag) + (VD)((VL)pz & mag);
    s1 = (VD)((VL)sx & mag) + (VD)((VL)sy & mag) + (VD)((VL)sz & mag);
    bth = FSPI_CLIP_BETA * s1;
    ath = P->ath0 + P->ath1 * p1;
    gaps = P->gap0 + P->gap1 * p1 + 64 * DBL_MIN * s1;
    ea2 = 2 * c * 8 * FSPI_CLIP_UNIT * (P->dmax + p1);
    eb2 = 2 * c * 8 * FSPI_CLIP_UNIT * s1;
    te = (VD){ 0 } - INFINITY;
    tx = (VD){ 0 } + INFINITY;
    be = bx = (VD){ 0 };
    je = jx = (VL){ 0 } - 1;
    for (j = 0; j < P->nf; j++) {
        const double nx = P->nx[j], ny = P->ny[j], nz = P->nz[j], nd = P->nd[j];
        const VD a = nd - (nx * px + ny * py + nz * pz);
        const VD b = nx * sx + ny * sy + nz * sz;
        const VD t = a / b;
        const VL neg = ((VL)b & sign) != 0; /* the sign bit: b may be -0 */
        const VL ge = (t > te) & neg, lx = (t < tx) & ~neg;
        bad |= ((VD)((VL)b & mag) < bth) & ((VD)((VL)a & mag) < ath);
        te = (VD)(((VL)t & ge) | ((VL)te & ~ge));
        be = (VD)(((VL)b & ge) | ((VL)be & ~ge));
        je = (j & ge) | (je & ~ge);
        tx = (VD)(((VL)t & lx) | ((VL)tx & ~lx));
        bx = (VD)(((VL)b & lx) | ((VL)bx & ~lx));
        jx = (j & lx) | (jx & ~lx);
    }
    in_e = t0 >= te;
    in_x = tx >= t1;
    lo = (VD)(((VL)t0 & in_e) | ((VL)te & ~in_e));
    hi = (VD)(((VL)t1 & in_x) | ((VL)tx & ~in_x));
    ds = (hi - lo) * s1;
    ate = (VD)((VL)te & mag);
    atx = (VD)((VL)tx & mag);
    /* A sure hit: longer than the gap, finite ends, each deciding parameter accurate (the
     * AVX-512 path's test, 2 (ea + |t| eb) <= c max(1, |t|) |b|); a sure miss: shorter
     * than minus the gap. Points (s = 0) and lanes with a plane too close go to exact. */
    BK_CAT(BK_NAME, _accurate)(&acc_e, &ate, &be, &ea2, &eb2);
    BK_CAT(BK_NAME, _accurate)(&acc_x, &atx, &bx, &ea2, &eb2);
    ok = (ds > gaps) & (te > -INFINITY) & (tx < INFINITY) & (in_e | acc_e) & (in_x | acc_x);
    ok |= -ds > gaps;
    ok &= ~bad & (s1 > 0);
    for (l = 0; l < n; l++) {
        fsp_clip_result *r = res + l;
        if (!ok[l]) {
            hits += fspi_clip_exact_query(r, P, L + l);
        } else if (ds[l] > 0) {
            r->hit = 1;
            r->t_in = lo[l];
            r->t_out = hi[l];
            r->facet_in = in_e[l] ? -1 : (int)je[l];
            r->facet_out = in_x[l] ? -1 : (int)jx[l];
            hits++;
        } else {
            fspi_clip_miss(r);
        }
    }
    return hits;
}

#undef VD
#undef VL
