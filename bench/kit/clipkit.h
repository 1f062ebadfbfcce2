/* bench/kit/clipkit.h — what clipbench and tests/test_clip.c share, a small library
 * (libclipkit.a) of the build: polyhedra from qhull (the trusted hull), the random and
 * degenerate line sets, and the oracle.
 *
 * The oracle is independent of src/clip/: Cyrus–Beck in long double, and where a decision
 * is close (a grazing line, a plane nearly containing the line, a segment ending on the
 * surface) the same Cyrus–Beck in exact big-integer arithmetic. It reads the polyhedron
 * only through the public fsp_clip_facets() and fsp_clip_plane(). Not part of the library
 * (it mallocs, prints to stderr and uses qhull). */
#ifndef FSP_CLIPKIT_H
#define FSP_CLIPKIT_H

#include <stdint.h>

#include "facespline.h"

typedef struct kit_rng { uint64_t s; } kit_rng;

typedef struct kit_poly {
    double *v;     /* 3 * nv */
    int nv, nf;
    int *fstart;   /* nf + 1 */
    int *fv;
    double *planes; /* 4 * nf, n · x <= d */
    void *work;
    void *scratch;
    fsp_clip_poly *clip;
} kit_poly;

/* splitmix64 (Steele, Lea and Flood 2014): the one generator of the kit, of clipbench and
 * of the tests. */
uint64_t kit_next(kit_rng *r);

/* Uniform in [lo, hi). */
double kit_uniform(kit_rng *r, double lo, double hi);

/* A uniform direction (a unit vector). */
void kit_sphere(kit_rng *r, double out[3]);

/* Frees what k holds and zeroes it. */
void kit_free(kit_poly *k);

/* Builds the clipping data of k with the options desc (NULL: the defaults); returns the
 * result of fsp_clip_build. */
fsp_result kit_build_desc(kit_poly *k, const fsp_clip_desc *desc, fsp_diag *diag);

/* The fsp_clip_simd named "auto", "portable", "avx2" or "avx512"; -1 for another name. */
int kit_simd_name(const char *name);

/* The cap on the SIMD path the environment variable FSP_CLIP_SIMD names (unset or empty:
 * FSP_CLIP_SIMD_AUTO), or -1 when it names none. `make check` runs the clip tests again
 * with it set to avx2 and to portable, so each path is tested on a CPU that has wider
 * ones; the library itself never reads the environment (tools pass fsp_clip_desc.simd). */
int kit_simd_env(void);

/* kit_build_desc() with the defaults, except desc.simd from kit_simd_env() (an unknown
 * name aborts). */
fsp_result kit_build(kit_poly *k, fsp_diag *diag);

/* The convex hull of n points by qhull (reentrant). `triangulate`: option Qt, so every
 * facet is a triangle; otherwise qhull's default merging of coplanar facets gives
 * polygons. Facet loops are oriented to agree with qhull's outward normal. Returns 0. */
int kit_hull(kit_poly *k, const double *pts, int n, int triangulate);

/* Family T: the hull of random points on the unit sphere, triangulated, with `facets` =
 * 2n - 4 facets (facets even, >= 4). */
int kit_family_t(kit_poly *k, int facets, uint64_t seed);

/* Family E: family T stretched into an elongated ellipsoid, axes 1.4 x 0.35 x 0.35: the
 * walk's starts, where the line meets the bounding sphere, lie farther from where it
 * meets the surface. */
int kit_family_e(kit_poly *k, int facets, uint64_t seed);

/* Family S: the polar dual of a family-T hull of `facets` points about its vertex
 * centroid: `facets` facets, every vertex of degree three. */
int kit_family_s(kit_poly *k, int facets, uint64_t seed);

/* The oracle: long double Cyrus–Beck, exact (big integers) where the decision is close. */
int kit_oracle(fsp_clip_result *res, const fsp_clip_poly *P, const fsp_clip_line *L);

/* How many queries the oracle settled exactly (for reports). */
extern long kit_oracle_exact_calls;

/* 0 when `got` agrees with the oracle's `want`: the same hit; t_in, t_out within 1e-9
 * relative (to max(1, |t|)); and each facet a witness: its plane meets the line within the
 * same tolerance of the parameter, entering (n·s < 0) for facet_in and leaving for
 * facet_out; -1 only where the parameter is the segment end t0 / t1. */
int kit_mismatch(const fsp_clip_result *got, const fsp_clip_result *want,
                 const fsp_clip_poly *P, const fsp_clip_line *L);

typedef enum kit_hits { KIT_MIXED, KIT_ALL, KIT_NONE } kit_hits;

/* A random line through two uniform points p, q of the cube [-1.5, 1.5]^3 (about 60 % of
 * them hit the unit-sphere families), s = q - p; with `segments`, the segment pq
 * (t0 = 0, t1 = 1). */
void kit_random_line(fsp_clip_line *L, kit_rng *r, int segments);

/* Fills n lines with the hit mix asked for (by rejection against the oracle). */
void kit_lines(fsp_clip_line *out, int n, const fsp_clip_poly *P, kit_rng *r,
               kit_hits hits, int segments);

/* The degenerate set: lines through vertices, along edges, inside facet planes, tangent
 * at vertices and edge points, zero-length and huge segments. Writes up to n lines and
 * returns how many. Uses the polyhedron's own vertex coordinates and stored planes. */
int kit_degenerate_lines(fsp_clip_line *out, int n, const kit_poly *K, kit_rng *r);

#endif
