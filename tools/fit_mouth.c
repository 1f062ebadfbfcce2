/* tools/fit_mouth.c — `fit`'s mouth trim on an open mouth (see fit_mouth.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fit_mouth.h"
#include "import.h"

double fit_trim_project(const fsp_mask *mask, const double p[3], double u0, double u1, double w0,
                        double w1, double *u, double *w)
{
    double best = HUGE_VAL, bu = 0.5 * (u0 + u1), bw = 0.5 * (w0 + w1);
    int i, j, q, nu = (int)(4 * (u1 - u0) + 0.5), nw = (int)(4 * (w1 - w0) + 0.5);
    for (i = 0; i <= nu; i++)
        for (j = 0; j <= nw; j++) {
            fsp_real pt[FSP_MASK_DIM], d2 = 0, uu = u0 + 0.25 * i, ww = w0 + 0.25 * j;
            fsp_mask_eval(mask, uu, ww, pt, NULL, NULL);
            for (q = 0; q < 3; q++)
                d2 += (pt[q] - p[q]) * (pt[q] - p[q]);
            if (d2 < best) {
                best = d2;
                bu = uu;
                bw = ww;
            }
        }
    *u = bu;
    *w = bw;
    return fsp_fit_project(mask, p, u, w);
}

void fit_mouth_trim(fsp_mask *mask, const tool_detection *d, int open, fit_mouth_report *rep)
{
    double eye = 0;
    fsp_real uw[8][2];
    fsp_trim t;
    int k, slot = -1;
    fsp_result r;
    memset(rep, 0, sizeof *rep);
    rep->note = "";
    rep->open = open;
    if (!open)
        return;
    for (k = 0; k < mask->ntrims; k++)
        if (!strcmp(mask->trims[k].name, "mouth"))
            slot = k;
    if (slot < 0) {
        rep->note = "the mask has no mouth trim";
        return;
    }
    if (!d || !d->has68 || d->used != TOOL_DETECTOR_DLIB) {
        rep->note = "no inner lip points";
        return;
    }
    tool_mouth_open(d, &eye, NULL);
    if (!(eye > 0)) {
        rep->note = "no eye distance";
        return;
    }
    for (k = 0; k < 8; k++) {
        double u, w, dist = fit_trim_project(mask, &d->p68[60 + k][2], 4, 10, 2, 11, &u, &w);
        uw[k][0] = rep->uw[k][0] = u;
        uw[k][1] = rep->uw[k][1] = w;
        rep->distance[k] = dist / eye;
        if (!(rep->distance[k] <= FIT_MOUTH_FAR)) {
            rep->note = "an inner lip point lies off the surface";
            return;
        }
    }
    /* the outline's order: 60 the corner at the subject's right (small w), 64 the other;
     * the upper lip 61-63 above (smaller u than) the lower 67-65 */
    if (!(uw[0][1] < uw[2][1] && uw[2][1] < uw[4][1] && uw[6][1] > uw[0][1] && uw[6][1] < uw[4][1]))
        rep->note = "the inner lips are out of order";
    for (k = 1; k <= 3; k++)
        if (!(uw[k][0] < uw[8 - k][0]))
            rep->note = "the inner lips are out of order";
    if (*rep->note)
        return;
    r = fsp_mask_trim_spline(&t, "mouth", (const fsp_real(*)[2])uw, 8, FIT_MOUTH_STEPS);
    if (r != FSP_OK) {
        rep->note = r == FSP_E_RANGE ? "the inner lips' outline leaves the mask's domain"
                                     : "the inner lips' outline crosses itself";
        return;
    }
    mask->trims[slot] = t;
    rep->inner = 1;
}

void fit_mouth_print(int json, const fit_mouth_report *rep)
{
    if (json) {
        printf(", \"mouth_trim\": \"%s\"", rep->inner ? "inner lips" : "canonical");
        if (rep->open && !rep->inner)
            printf(", \"mouth_trim_note\": \"%s\"", rep->note);
        return;
    }
    if (rep->inner)
        printf("mouth trim   inner lips   (an open mouth: 8 points on the mask, %d vertices)\n",
               8 * FIT_MOUTH_STEPS);
    else if (rep->open)
        printf("mouth trim   canonical   (an open mouth, but %s)\n", rep->note);
    else
        printf("mouth trim   canonical\n");
}
