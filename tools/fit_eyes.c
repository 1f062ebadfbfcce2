/* tools/fit_eyes.c — `fit`'s eye trims from the detected lids (see fit_eyes.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fit_eyes.h"
#include "fit_mouth.h"
#include "import.h"

static const char *const eye_name[2] = { "right_eye", "left_eye" };
static const char *const kind_name[3] = { "canonical", "lids", "closed" };

/* |a - b| across the view (the part perpendicular to the unit direction v). */
static double across(const double *a, const double *b, const double v[3])
{
    double d[3], along = 0, s = 0;
    int q;
    for (q = 0; q < 3; q++) {
        d[q] = a[q] - b[q];
        along += d[q] * v[q];
    }
    for (q = 0; q < 3; q++)
        s += (d[q] - along * v[q]) * (d[q] - along * v[q]);
    return sqrt(s);
}

/* The opening of the eye whose points start at p[0] (iBUG 36 or 42): the lids' mean gap
 * over the corners' distance, across the view (a lid point over an opening modelled as a
 * hole can take the depth of what lies behind it). */
static double opening(const double (*p)[5], const double v[3])
{
    double width = across(p[0] + 2, p[3] + 2, v);
    double gap = 0.5 * (across(p[1] + 2, p[5] + 2, v) + across(p[2] + 2, p[4] + 2, v));
    return width > 0 ? gap / width : HUGE_VAL;
}

/* The order an outline of six lid points must have, (u, w) of 36..41 or 42..47: the
 * corners beyond the lids' middles along w, the upper lid (1, 2) above (smaller u than)
 * the lower one under it (5, 4). */
static int in_order(const fsp_real (*uw)[2])
{
    int k;
    for (k = 1; k <= 5; k++)
        if (k != 3 && !(uw[0][1] < uw[k][1] && uw[k][1] < uw[3][1]))
            return 0;
    return uw[1][0] < uw[5][0] && uw[2][0] < uw[4][0];
}

void fit_eye_trims(fsp_mask *mask, const tool_detection *d, fit_eye_report *rep)
{
    double eye = 0, v[3] = { 0, 0, 0 }, vn = 0;
    fsp_real uw[2][6][2];
    fsp_trim t[2];
    int e, k, q, slot[2] = { -1, -1 }, set[2] = { 0, 0 };
    fsp_result r;
    memset(rep, 0, sizeof *rep);
    rep->note[0] = rep->note[1] = "";
    rep->opening[0] = rep->opening[1] = NAN;
    if (!d || !d->has68 || d->used != TOOL_DETECTOR_DLIB)
        return;
    rep->detected = 1;
    tool_mouth_open(d, &eye, NULL);
    for (q = 0; q < 3; q++)
        vn += d->view_dir[q] * d->view_dir[q];
    vn = sqrt(vn);
    for (q = 0; q < 3 && vn > 0; q++)
        v[q] = d->view_dir[q] / vn;
    for (e = 0; e < 2; e++) {
        for (k = 0; k < mask->ntrims; k++)
            if (!strcmp(mask->trims[k].name, eye_name[e]))
                slot[e] = k;
        if (slot[e] < 0 || !(eye > 0) || !(vn > 0)) {
            rep->note[e] = slot[e] < 0 ? "the mask has no such trim" : "no eye distance or view";
            continue;
        }
        rep->opening[e] = opening((const double(*)[5])d->p68[36 + 6 * e], v);
        for (k = 0; k < 6; k++) {
            double u, w, dist = fit_trim_project(mask, &d->p68[36 + 6 * e + k][2], 2, 6, 2, 11, &u, &w);
            uw[e][k][0] = rep->uw[e][k][0] = u;
            uw[e][k][1] = rep->uw[e][k][1] = w;
            rep->distance[e][k] = dist / eye;
            if (!(rep->distance[e][k] <= FIT_EYE_FAR))
                rep->note[e] = "a lid point lies off the surface";
        }
        if (*rep->note[e])
            continue;
        if (rep->opening[e] < FIT_EYE_CLOSED) {
            set[e] = FIT_EYE_CLOSED_NONE;
            continue;
        }
        if (!in_order((const fsp_real(*)[2])uw[e])) {
            rep->note[e] = "the lid points are out of order";
            continue;
        }
        r = fsp_mask_trim_spline(&t[e], eye_name[e], (const fsp_real(*)[2])uw[e], 6, FIT_EYE_STEPS);
        if (r != FSP_OK) {
            rep->note[e] = r == FSP_E_RANGE ? "the lids' outline leaves the mask's domain"
                                            : "the lids' outline crosses itself";
            continue;
        }
        set[e] = FIT_EYE_LIDS;
    }
    /* the right eye (small w) right of the left one: two outlines that share a column of
     * the mask are not two eyes */
    if (set[0] && set[1]) {
        double right_w = -HUGE_VAL, left_w = HUGE_VAL;
        for (k = 0; k < 6; k++) {
            right_w = fmax(right_w, uw[0][k][1]);
            left_w = fmin(left_w, uw[1][k][1]);
        }
        if (!(right_w < left_w)) {
            set[0] = set[1] = 0;
            rep->note[0] = rep->note[1] = "the eyes' outlines overlap";
        }
    }
    for (e = 0; e < 2; e++)
        if (set[e] == FIT_EYE_LIDS)
            mask->trims[slot[e]] = t[e];
    /* removed last: removing shifts the slots after it */
    for (e = 1; e >= 0; e--)
        if (set[e] == FIT_EYE_CLOSED_NONE)
            fsp_mask_trim_remove(mask, eye_name[e]);
    for (e = 0; e < 2; e++)
        rep->kind[e] = set[e];
}

void fit_eye_print(int json, const fit_eye_report *rep)
{
    int e;
    if (json) {
        printf(", \"eye_trim\": {\"right_eye\": \"%s\", \"left_eye\": \"%s\"}", kind_name[rep->kind[0]],
               kind_name[rep->kind[1]]);
        if (rep->detected) {
            printf(", \"eye_opening\": {");
            for (e = 0; e < 2; e++) /* null where it was not measured (no width, no view) */
                printf(isfinite(rep->opening[e]) ? "%s\"%s\": %.4g" : "%s\"%s\": null", e ? ", " : "",
                       eye_name[e], rep->opening[e]);
            printf("}");
            if (*rep->note[0] || *rep->note[1]) {
                printf(", \"eye_trim_note\": {");
                for (e = 0; e < 2; e++)
                    printf("%s\"%s\": \"%s\"", e ? ", " : "", eye_name[e], rep->note[e]);
                printf("}");
            }
        }
        return;
    }
    printf("eye trims   ");
    for (e = 0; e < 2; e++) {
        printf(" %s %s", e ? "left" : "right", kind_name[rep->kind[e]]);
        if (rep->kind[e] == FIT_EYE_LIDS)
            printf(" (%d vertices)", 6 * FIT_EYE_STEPS);
        else if (rep->kind[e] == FIT_EYE_CLOSED_NONE)
            printf(" (no hole: opening %.2f of the eye's width)", rep->opening[e]);
        else if (*rep->note[e])
            printf(" (%s)", rep->note[e]);
        printf(e ? "\n" : ",");
    }
}
