/* src/vec_int.h — 3-vector arithmetic in double shared by the core's modules (private:
 * fspi_ prefix, static inline, nothing exported). */
#ifndef FACESPLINE_VEC_INT_H
#define FACESPLINE_VEC_INT_H

#include <math.h>

#include "facespline/config.h"

static inline fsp_real fspi_dot3(const fsp_real a[3], const fsp_real b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* o = a x b (o may not alias a or b). */
static inline void fspi_cross3(fsp_real o[3], const fsp_real a[3], const fsp_real b[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

static inline fsp_real fspi_norm3(const fsp_real a[3])
{
    return sqrt(fspi_dot3(a, a));
}

/* Scales a to unit length and returns its length before; a zero vector stays zero. */
static inline fsp_real fspi_normalize3(fsp_real a[3])
{
    fsp_real l = fspi_norm3(a);
    if (l > 0) {
        a[0] /= l;
        a[1] /= l;
        a[2] /= l;
    }
    return l;
}

#endif
