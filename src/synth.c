/* src/synth.c — the built-in synthetic face and its virtual cylindrical scanner.
 *
 * The head is a radius function r(y, theta) on a cylinder around the y axis: an
 * elliptical cross-section narrowing to the chin and neck, plus smooth bumps for the
 * brows, eye sockets with eyeballs, nose, cheeks, lips and chin. Features are placed in
 * (y, theta) so the characteristic points are known exactly. */
#include <math.h>
#include <string.h>

#include "facespline/synth.h"

/* Grid extent of the virtual scanner. */
#define Y_TOP 0.13
#define Y_BOTTOM (-0.13)
#define THETA_MAX 1.6

/* Characteristic points (theta in radians, y in metres); the subject's right is theta < 0. */
#define EYE_THETA 0.36
#define EYE_Y 0.030
#define MOUTH_THETA 0.27
#define MOUTH_Y (-0.045)

static fsp_real sq(fsp_real x)
{
    return x * x;
}

static fsp_real gauss2(fsp_real s, fsp_real y, fsp_real s0, fsp_real y0, fsp_real rs, fsp_real ry)
{
    return exp(-(sq((s - s0) / rs) + sq((y - y0) / ry)));
}

static fsp_real smoothstep(fsp_real e0, fsp_real e1, fsp_real x)
{
    fsp_real t = (x - e0) / (e1 - e0);
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    return t * t * (3 - 2 * t);
}

/* Radius and colour at (y, theta). */
static fsp_real head(fsp_real y, fsp_real theta, float rgb[3])
{
    const fsp_real a = 0.100, b = 0.078; /* half depth (front) and half width (side) */
    fsp_real c = cos(theta), sn = sin(theta);
    fsp_real r = a * b / sqrt(sq(b * c) + sq(a * sn));
    fsp_real s = 0.09 * theta; /* arc length across the face, roughly */
    fsp_real front = smoothstep(1.2, 0.5, fabs(theta)); /* features only on the face */
    fsp_real eye_r = gauss2(s, y, -0.09 * EYE_THETA, EYE_Y, 0.013, 0.009);
    fsp_real eye_l = gauss2(s, y, 0.09 * EYE_THETA, EYE_Y, 0.013, 0.009);
    fsp_real ball_r = gauss2(s, y, -0.09 * EYE_THETA, EYE_Y, 0.006, 0.0045);
    fsp_real ball_l = gauss2(s, y, 0.09 * EYE_THETA, EYE_Y, 0.006, 0.0045);
    fsp_real brow = exp(-sq((y - 0.047) / 0.006)) * exp(-sq((fabs(s) - 0.033) / 0.018));
    fsp_real nose = exp(-sq(s / 0.0095)) * exp(-sq((y + 0.004) / 0.021)) * (1.0 - 0.5 * smoothstep(-0.03, 0.03, y));
    fsp_real cheeks = gauss2(fabs(s), y, 0.045, -0.008, 0.018, 0.02);
    fsp_real mouth_w = exp(-pow(fabs(s) / (0.09 * MOUTH_THETA), 4.0));
    fsp_real upper = exp(-sq((y - (MOUTH_Y + 0.0055)) / 0.0045));
    fsp_real lower = exp(-sq((y - (MOUTH_Y - 0.0065)) / 0.005));
    fsp_real groove = exp(-sq((y - MOUTH_Y) / 0.0016));
    fsp_real chin = gauss2(s, y, 0.0, -0.085, 0.022, 0.014);
    fsp_real iris_r = gauss2(s, y, -0.09 * EYE_THETA, EYE_Y, 0.0035, 0.0035);
    fsp_real iris_l = gauss2(s, y, 0.09 * EYE_THETA, EYE_Y, 0.0035, 0.0035);
    fsp_real f;

    /* Forehead slopes back above the brows; the jaw and neck narrow below the chin. */
    r *= 1.0 - 0.10 * smoothstep(0.06, 0.13, y) - 0.22 * smoothstep(-0.08, -0.13, y) -
         0.06 * smoothstep(0.0, -0.09, y) * smoothstep(0.2, 0.9, fabs(theta));
    f = 0.0070 * brow - 0.0110 * (eye_r + eye_l) + 0.0060 * (ball_r + ball_l) +
        0.0240 * nose + 0.0050 * cheeks + mouth_w * (0.0045 * upper + 0.0050 * lower - 0.0030 * groove) +
        0.0090 * chin;
    r += front * f;

    if (rgb) {
        fsp_real lips = front * mouth_w * (upper + lower);
        fsp_real white = front * (ball_r + ball_l);
        fsp_real iris = front * (iris_r + iris_l);
        fsp_real hair = smoothstep(0.085, 0.10, y + 0.01 * cos(3 * theta));
        fsp_real k;
        rgb[0] = 0.86f;
        rgb[1] = 0.66f;
        rgb[2] = 0.55f;
        k = brow * front;
        rgb[0] = (float)(rgb[0] * (1 - k) + 0.30 * k);
        rgb[1] = (float)(rgb[1] * (1 - k) + 0.20 * k);
        rgb[2] = (float)(rgb[2] * (1 - k) + 0.14 * k);
        k = lips > 1 ? 1 : lips;
        rgb[0] = (float)(rgb[0] * (1 - k) + 0.72 * k);
        rgb[1] = (float)(rgb[1] * (1 - k) + 0.30 * k);
        rgb[2] = (float)(rgb[2] * (1 - k) + 0.30 * k);
        k = white > 1 ? 1 : white;
        rgb[0] = (float)(rgb[0] * (1 - k) + 0.95 * k);
        rgb[1] = (float)(rgb[1] * (1 - k) + 0.95 * k);
        rgb[2] = (float)(rgb[2] * (1 - k) + 0.93 * k);
        k = iris > 1 ? 1 : iris;
        rgb[0] = (float)(rgb[0] * (1 - k) + 0.20 * k);
        rgb[1] = (float)(rgb[1] * (1 - k) + 0.35 * k);
        rgb[2] = (float)(rgb[2] * (1 - k) + 0.45 * k);
        rgb[0] = (float)(rgb[0] * (1 - hair) + 0.25 * hair);
        rgb[1] = (float)(rgb[1] * (1 - hair) + 0.16 * hair);
        rgb[2] = (float)(rgb[2] * (1 - hair) + 0.10 * hair);
    }
    return r;
}

void fsp_synth_point(fsp_real y, fsp_real theta, fsp_real xyz[3])
{
    fsp_real r = head(y, theta, NULL);
    xyz[0] = r * sin(theta);
    xyz[1] = y;
    xyz[2] = r * cos(theta);
}

fsp_real fsp_synth_row_y(int rows, fsp_real g)
{
    return Y_TOP + (Y_BOTTOM - Y_TOP) * g / (fsp_real)(rows - 1);
}

fsp_real fsp_synth_col_theta(int cols, fsp_real h)
{
    return -THETA_MAX + 2.0 * THETA_MAX * h / (fsp_real)(cols - 1);
}

uint64_t fsp_synth_splitmix64(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static fsp_real uniform01(uint64_t *s)
{
    return (fsp_real)(fsp_synth_splitmix64(s) >> 11) * 0x1.0p-53;
}

fsp_result fsp_synth_face(fsp_scan *scan, fsp_landmarks *lm, const fsp_synth_desc *desc)
{
    fsp_synth_desc d;
    uint64_t rng;
    int g, h;
    memset(&d, 0, sizeof d);
    if (desc)
        d = *desc;
    if (d.rows == 0)
        d.rows = 200;
    if (d.cols == 0)
        d.cols = 200;
    if (d.rows < 8 || d.rows > FSP_SCAN_MAX_ROWS || d.cols < 8 || d.cols > FSP_SCAN_MAX_COLS ||
        !(d.noise >= 0.0) || !isfinite(d.noise) || !(d.missing >= 0.0 && d.missing <= 0.5))
        return FSP_E_RANGE;
    if (fsp_scan_reset(scan, d.rows, d.cols) != FSP_OK)
        return FSP_E_BUFFER;
    rng = d.seed ^ 0xFACE5EEDull;
    scan->has_color = 1;
    scan->has_cylinder = 1;
    scan->cylinder[0] = Y_TOP;
    scan->cylinder[1] = (Y_BOTTOM - Y_TOP) / (fsp_real)(d.rows - 1);
    scan->cylinder[2] = -THETA_MAX;
    scan->cylinder[3] = 2.0 * THETA_MAX / (fsp_real)(d.cols - 1);
    for (g = 0; g < d.rows; g++)
        for (h = 0; h < d.cols; h++) {
            int i = g * d.cols + h;
            fsp_real y = fsp_synth_row_y(d.rows, g), th = fsp_synth_col_theta(d.cols, h);
            fsp_real r = head(y, th, scan->rgb[i]);
            if (d.noise > 0.0) {
                fsp_real u1 = uniform01(&rng), u2 = uniform01(&rng);
                r += d.noise * sqrt(-2.0 * log(u1 > 0 ? u1 : 1e-300)) * cos(6.283185307179586 * u2);
            }
            scan->xyz[i][0] = r * sin(th);
            scan->xyz[i][1] = y;
            scan->xyz[i][2] = r * cos(th);
            scan->valid[i] = 1;
            if (d.missing > 0.0 && uniform01(&rng) < d.missing)
                scan->valid[i] = 0;
        }
    if (lm) {
        const fsp_real th[FSP_FEATURE_COUNT] = { -EYE_THETA, EYE_THETA, -MOUTH_THETA, MOUTH_THETA };
        const fsp_real ys[FSP_FEATURE_COUNT] = { EYE_Y, EYE_Y, MOUTH_Y, MOUTH_Y };
        int f;
        for (f = 0; f < FSP_FEATURE_COUNT; f++) {
            lm->row[f] = (ys[f] - Y_TOP) / (Y_BOTTOM - Y_TOP) * (fsp_real)(d.rows - 1);
            lm->col[f] = (th[f] + THETA_MAX) / (2.0 * THETA_MAX) * (fsp_real)(d.cols - 1);
        }
    }
    return FSP_OK;
}
