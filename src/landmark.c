/* src/landmark.c — characteristic points: their file format, checks, and the face frame. */
#include <assert.h>
#include <math.h>
#include <string.h>

#include "facespline/landmark.h"
#include "text_int.h"

static const char *const feature_names[FSP_FEATURE_COUNT] = {
    "right_eye", "left_eye", "right_mouth", "left_mouth"
};
static const int feature_cp[FSP_FEATURE_COUNT][2] = { { 5, 6 }, { 5, 9 }, { 8, 6 }, { 8, 9 } };

const char *fsp_feature_name(fsp_feature f)
{
    assert(f >= 0 && f < FSP_FEATURE_COUNT);
    return feature_names[f];
}

void fsp_feature_cp(fsp_feature f, int *row, int *col)
{
    assert(f >= 0 && f < FSP_FEATURE_COUNT);
    *row = feature_cp[f][0];
    *col = feature_cp[f][1];
}

fsp_result fsp_landmarks_read(fsp_landmarks *lm, const char *buf, size_t len, fsp_diag *diag)
{
    fspi_text t;
    fsp_result r;
    fsp_landmarks tmp;
    int seen[FSP_FEATURE_COUNT] = { 0 }, f;
    assert(lm && (buf || len == 0));
    fspi_text_init(&t, buf, len);
    if ((r = fspi_text_header(&t, "facespline-landmarks", 1, diag)) != FSP_OK)
        return r;
    while (fspi_text_next_line(&t)) {
        char name[64]; /* for messages; other names may be of any length */
        const char *w;
        size_t n, k;
        fsp_real row, col;
        fspi_text_word(&t, &w, &n); /* the line has content */
        k = n < sizeof name - 1 ? n : sizeof name - 1;
        memcpy(name, w, k);
        name[k] = '\0';
        if ((r = fspi_text_real(&t, &row, "row", diag)) != FSP_OK ||
            (r = fspi_text_real(&t, &col, "col", diag)) != FSP_OK ||
            (r = fspi_text_line_end(&t, name, diag)) != FSP_OK)
            return r;
        for (f = 0; f < FSP_FEATURE_COUNT; f++)
            if (n == strlen(feature_names[f]) && memcmp(w, feature_names[f], n) == 0)
                break;
        if (f == FSP_FEATURE_COUNT)
            continue; /* other landmarks are allowed and ignored */
        if (seen[f])
            return fspi_diag_index(diag, f,
                                   fspi_text_fail(&t, diag, FSP_E_DUPLICATE, name,
                                                  "%s given twice (first on line %d)", name, seen[f]));
        seen[f] = t.line;
        tmp.row[f] = row;
        tmp.col[f] = col;
    }
    for (f = 0; f < FSP_FEATURE_COUNT; f++)
        if (!seen[f])
            return fspi_diag_index(diag, f,
                                   fspi_diag_fail(diag, FSP_E_MISSING, t.line, feature_names[f],
                                                  "the landmark %s is missing", feature_names[f]));
    *lm = tmp;
    return FSP_OK;
}

fsp_result fsp_landmarks_write(const fsp_landmarks *lm, fsp_sink_fn sink, void *user)
{
    fspi_out o;
    int f;
    fspi_out_init(&o, sink, user);
    fspi_out_printf(&o, "facespline-landmarks 1\n# NAME ROW COL (fractional grid coordinates)\n");
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        fspi_out_printf(&o, "%s", feature_names[f]);
        fspi_out_real(&o, lm->row[f]);
        fspi_out_real(&o, lm->col[f]);
        fspi_out_printf(&o, "\n");
    }
    return fspi_out_finish(&o);
}

fsp_result fsp_landmarks_check(const fsp_landmarks *lm, int rows, int cols, fsp_diag *diag)
{
    int f;
    for (f = 0; f < FSP_FEATURE_COUNT; f++)
        if (!(lm->row[f] > 0.0 && lm->row[f] < (fsp_real)(rows - 1) && lm->col[f] > 0.0 &&
              lm->col[f] < (fsp_real)(cols - 1)))
            return fspi_diag_index(diag, f,
                                   fspi_diag_fail(diag, FSP_E_LANDMARKS, 0, feature_names[f],
                                                  "%s (%g, %g) is not strictly inside the %d x %d grid",
                                                  feature_names[f], lm->row[f], lm->col[f], rows, cols));
    if (!(lm->col[FSP_RIGHT_EYE] < lm->col[FSP_LEFT_EYE]))
        return fspi_diag_index(diag, FSP_LEFT_EYE, fspi_diag_fail(diag, FSP_E_LANDMARKS, 0, "left_eye",
                             "the right eye must be left of the left eye in the grid (smaller column)"));
    if (!(lm->col[FSP_RIGHT_MOUTH] < lm->col[FSP_LEFT_MOUTH]))
        return fspi_diag_index(diag, FSP_LEFT_MOUTH, fspi_diag_fail(diag, FSP_E_LANDMARKS, 0, "left_mouth",
                             "the right mouth corner must have a smaller column than the left"));
    if (!(lm->row[FSP_RIGHT_EYE] < lm->row[FSP_RIGHT_MOUTH]))
        return fspi_diag_index(diag, FSP_RIGHT_MOUTH, fspi_diag_fail(diag, FSP_E_LANDMARKS, 0, "right_mouth",
                             "the right mouth corner must be below the right eye"));
    if (!(lm->row[FSP_LEFT_EYE] < lm->row[FSP_LEFT_MOUTH]))
        return fspi_diag_index(diag, FSP_LEFT_MOUTH, fspi_diag_fail(diag, FSP_E_LANDMARKS, 0, "left_mouth",
                             "the left mouth corner must be below the left eye"));
    if (!(lm->row[FSP_RIGHT_EYE] < lm->row[FSP_LEFT_MOUTH]) ||
        !(lm->row[FSP_LEFT_EYE] < lm->row[FSP_RIGHT_MOUTH]))
        return fspi_diag_index(diag, FSP_RIGHT_MOUTH, fspi_diag_fail(diag, FSP_E_LANDMARKS, 0, "right_mouth",
                             "both eyes must be above both mouth corners"));
    if (!(lm->col[FSP_RIGHT_EYE] < lm->col[FSP_LEFT_MOUTH]) ||
        !(lm->col[FSP_RIGHT_MOUTH] < lm->col[FSP_LEFT_EYE]))
        return fspi_diag_index(diag, FSP_LEFT_EYE, fspi_diag_fail(diag, FSP_E_LANDMARKS, 0, "left_eye",
                             "the right features must have smaller columns than the left ones"));
    for (f = 0; f < FSP_FEATURE_COUNT; f++) {
        int g;
        for (g = f + 1; g < FSP_FEATURE_COUNT; g++) {
            fsp_real dr = lm->row[g] - lm->row[f], dc = lm->col[g] - lm->col[f];
            fsp_real dist = sqrt(dr * dr + dc * dc);
            if (!(dist >= FSP_LANDMARK_MIN_SPACING))
                return fspi_diag_index(diag, g,
                                       fspi_diag_fail(diag, FSP_E_LANDMARKS, 0, feature_names[g],
                                                      "%s and %s are %.4g samples apart: the points must be "
                                                      "at least %g samples apart",
                                                      feature_names[f], feature_names[g], dist,
                                                      FSP_LANDMARK_MIN_SPACING));
        }
    }
    return FSP_OK;
}

static fsp_real dot3(const fsp_real a[3], const fsp_real b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

fsp_result fsp_frame_from_points(fsp_frame *frame, const fsp_real p[FSP_FEATURE_COUNT][3])
{
    fsp_frame f;
    fsp_real y[3], len;
    int i;
    for (i = 0; i < 3; i++) {
        f.origin[i] = 0.25 * (p[0][i] + p[1][i] + p[2][i] + p[3][i]);
        f.x[i] = p[FSP_LEFT_EYE][i] - p[FSP_RIGHT_EYE][i];
        y[i] = 0.5 * (p[FSP_RIGHT_EYE][i] + p[FSP_LEFT_EYE][i]) -
               0.5 * (p[FSP_RIGHT_MOUTH][i] + p[FSP_LEFT_MOUTH][i]);
    }
    f.unit = sqrt(dot3(f.x, f.x));
    if (!(f.unit > 0.0) || !isfinite(f.unit))
        return FSP_E_DEGENERATE;
    for (i = 0; i < 3; i++)
        f.x[i] /= f.unit;
    len = dot3(y, f.x);
    for (i = 0; i < 3; i++)
        y[i] -= len * f.x[i];
    len = sqrt(dot3(y, y));
    if (!(len > 1e-12 * f.unit))
        return FSP_E_DEGENERATE;
    for (i = 0; i < 3; i++)
        f.y[i] = y[i] / len;
    f.z[0] = f.x[1] * f.y[2] - f.x[2] * f.y[1];
    f.z[1] = f.x[2] * f.y[0] - f.x[0] * f.y[2];
    f.z[2] = f.x[0] * f.y[1] - f.x[1] * f.y[0];
    *frame = f;
    return FSP_OK;
}

fsp_result fsp_frame_from_points_up(fsp_frame *frame, const fsp_real p[FSP_FEATURE_COUNT][3],
                                    const fsp_real up[3])
{
    const fsp_real deg = 3.14159265358979323846 / 180.0;
    fsp_frame f;
    fsp_real a[3], b[3], len, c, phi, turn;
    int i;
    fsp_result r = fsp_frame_from_points(&f, p);
    if (r != FSP_OK)
        return r;
    len = dot3(up, f.x);
    for (i = 0; i < 3; i++)
        a[i] = up[i] - len * f.x[i];
    len = sqrt(dot3(a, a));
    /* an up along the eye line (or none, or not finite) says nothing: the four points' y */
    if (!(len > 1e-9 * sqrt(dot3(up, up))) || !isfinite(len))
        goto done;
    for (i = 0; i < 3; i++)
        a[i] /= len;
    /* phi: the four points' y against that up, a turn about the eye line (both are
     * orthogonal to x); up to FSP_FRAME_UP_FULL y is the up, from FSP_FRAME_UP_NONE on the
     * four points' y, and between them it turns from one to the other, continuously */
    c = dot3(a, f.y);
    phi = acos(c < -1.0 ? -1.0 : c > 1.0 ? 1.0 : c);
    if (phi >= FSP_FRAME_UP_NONE * deg)
        goto done;
    turn = phi <= FSP_FRAME_UP_FULL * deg
               ? 0.0
               : phi * (phi - FSP_FRAME_UP_FULL * deg) / ((FSP_FRAME_UP_NONE - FSP_FRAME_UP_FULL) * deg);
    for (i = 0; i < 3; i++)
        b[i] = f.y[i] - c * a[i];
    len = sqrt(dot3(b, b));
    for (i = 0; i < 3; i++)
        f.y[i] = turn > 0.0 ? cos(turn) * a[i] + sin(turn) * b[i] / len : a[i];
    f.z[0] = f.x[1] * f.y[2] - f.x[2] * f.y[1];
    f.z[1] = f.x[2] * f.y[0] - f.x[0] * f.y[2];
    f.z[2] = f.x[0] * f.y[1] - f.x[1] * f.y[0];
done:
    *frame = f;
    return FSP_OK;
}

void fsp_frame_vector_to_world(const fsp_frame *frame, const fsp_real local[3], fsp_real world[3])
{
    int i;
    fsp_real out[3];
    for (i = 0; i < 3; i++)
        out[i] = frame->unit * (local[0] * frame->x[i] + local[1] * frame->y[i] +
                                local[2] * frame->z[i]);
    memcpy(world, out, sizeof out);
}

void fsp_frame_vector_to_local(const fsp_frame *frame, const fsp_real world[3], fsp_real local[3])
{
    fsp_real out[3];
    out[0] = dot3(world, frame->x) / frame->unit;
    out[1] = dot3(world, frame->y) / frame->unit;
    out[2] = dot3(world, frame->z) / frame->unit;
    memcpy(local, out, sizeof out);
}
