/* src/clip/cb_scalar.c — Cyrus–Beck, the textbook loop over every facet plane, certified by
 * the bounds of bounds.c. */

#include "clip_int.h"

#define BETA FSPI_CLIP_BETA
#define UNIT FSPI_CLIP_UNIT

int fsp_clip_cyrus_beck(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L)
{
    fspi_clip_qbounds q;
    double te = -INFINITY, tx = INFINITY;
    int j, je = -1, jx = -1;
    assert(res && P);
    fspi_clip_check_line(L);
    if (fspi_clip_is_point(L))
        return fspi_clip_exact_query(res, P, L);
    fspi_clip_make_bounds(&q, P, L);
    for (j = 0; j < P->nf; j++) {
        const fsp_real *n = P->pl + 4 * j;
        double a = n[3] - (n[0] * L->p[0] + n[1] * L->p[1] + n[2] * L->p[2]);
        double b = n[0] * L->s[0] + n[1] * L->s[1] + n[2] * L->s[2];
        if (fabs(b) < q.bth && fabs(a) < q.ath)
            return fspi_clip_exact_query(res, P, L);
        if (b < 0) {
            double t = a / b;
            if (t > te) {
                te = t;
                je = j;
            }
        } else if (b > 0) {
            double t = a / b;
            if (t < tx) {
                tx = t;
                jx = j;
            }
        } else if (a < 0) {
            return fspi_clip_miss(res);
        }
    }
    return fspi_clip_finish(res, P, L, &q, te, je, tx, jx);
}
