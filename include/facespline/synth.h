/* include/facespline/synth.h — the built-in synthetic face: an analytic head (forehead,
 * brows, eye sockets, nose, cheeks, lips, chin) sampled by a virtual cylindrical scanner,
 * with a colour pattern and its four characteristic points known exactly. It is what the
 * demo and many tests fit; units are metres, the face looks along +z, y is up. */
#ifndef FACESPLINE_SYNTH_H
#define FACESPLINE_SYNTH_H

#include <stdint.h>

#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/landmark.h"
#include "facespline/scan.h"

typedef struct fsp_synth_desc {
    int rows, cols;       /* 0: 200 x 200 */
    uint64_t seed;        /* noise seed (0 is a seed like any other) */
    fsp_real noise;       /* standard deviation of radial noise in metres; 0: none */
    fsp_real missing;     /* fraction 0..1 of samples dropped at random; 0: none */
} fsp_synth_desc;

/* Writes the scan and (when lm is not NULL) its characteristic points as fractional
 * grid coordinates. FSP_E_RANGE for sizes outside 8..FSP_SCAN_MAX_* or a negative or
 * non-finite noise, or missing outside [0, 0.5]; FSP_E_BUFFER when the scan's capacity
 * holds fewer than rows x cols samples (then the scan is untouched). */
fsp_result fsp_synth_face(fsp_scan *scan, fsp_landmarks *lm, const fsp_synth_desc *desc);

/* splitmix64 (Steele, Lea and Flood 2014), the generator behind desc->seed: advances
 * *state and returns the next 64 random bits. Public so that the tests, the fuzz driver
 * and the benchmarks draw from this one generator instead of copies of it. */
uint64_t fsp_synth_splitmix64(uint64_t *state);

/* The analytic surface point at height y (metres) and cylinder angle theta (radians,
 * negative on the subject's right); what the virtual scanner samples, without noise. */
void fsp_synth_point(fsp_real y, fsp_real theta, fsp_real xyz[3]);

/* The grid geometry of a synthetic scan: y of row g and theta of column h. */
fsp_real fsp_synth_row_y(int rows, fsp_real g);
fsp_real fsp_synth_col_theta(int cols, fsp_real h);

#endif
