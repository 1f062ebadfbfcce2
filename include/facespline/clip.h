/* include/facespline/clip.h — clipping lines and segments against a convex polyhedron.
 *
 * The methods of Kolingerová (1994), "3D-line clipping algorithms – a comparative study":
 *   fsp_clip_cyrus_beck       Cyrus–Beck, the textbook loop over every facet plane (O(N)).
 *   fsp_clip_cyrus_beck_simd  Cyrus–Beck over a structure-of-arrays plane layout: with
 *                             AVX-512, eight planes a step in one branch-free pass (up to
 *                             16 planes held in registers); with AVX2, up to 16 planes the
 *                             same in four blocks of four, above four a step; else eight in
 *                             portable code (compiler vector extensions, plain C where
 *                             there are none); those last two stop once the entry passes
 *                             the exit. The path is chosen at run time (O(N)).
 *   fsp_clip_dual_plane       the line as the intersection of two planes through it; the
 *                             vertices are classified by their two plane values and the
 *                             (at most two) facets whose projection contains the line are
 *                             searched, stopping once both are found (O(N)).
 *   fsp_clip_dual_plane_cut   the same, computing the second plane value only at the ends
 *                             of the edges that cross the first plane (O(N)).
 *   fsp_clip_walk             a walk over facet adjacency by the facets' planes, from
 *                             the facets a direction map (built once) gives where the
 *                             line meets the sphere about the polyhedron in its box
 *                             scaled to a cube: the point where the line crosses a facing
 *                             facet's plane lies inside the planes of its neighbours
 *                             exactly at the entry; outside a facing neighbour, the walk
 *                             moves there (the crossing only moves on along the line);
 *                             outside one facing away, the line misses. The same for the
 *                             exit. Under one step a walk on round, long or flat
 *                             polyhedra, whatever N (measured); longer for starts far
 *                             from the surface. Two neighbouring facets in one plane (a
 *                             mesh's triangles in a box's face) leave their shared edge
 *                             to no plane test: a line too close to call there runs
 *                             fsp_clip_cyrus_beck_simd, and where an eighth of the edges
 *                             or more are such, every line does.
 *   fsp_clip_exact            the reference: Cyrus–Beck in exact arithmetic.
 *
 * THE POLYHEDRON is the intersection of the half-spaces n_j · x <= d_j of its facets, with
 * the planes as this module stores them: the caller's planes (or, when none are given,
 * planes computed from the facet loops) divided by |n_j|. fsp_clip_plane() returns them.
 *
 * WHAT A QUERY ANSWERS. A query is a line x(t) = p + t s restricted to t0 <= t <= t1
 * (t0 = -INFINITY and t1 = +INFINITY for a whole line; t0 = t1 for a point). The set
 *     I = { t in [t0, t1] : n_j · (p + t s) <= d_j for every facet j }
 * is evaluated exactly (real arithmetic on the double inputs, no tolerance). The query
 * HITS when I is not empty; then t_in = min I and t_out = max I. So a line that only
 * touches a vertex or an edge, or runs along an edge or inside a facet, hits (with
 * t_in == t_out for a single touching point), and a segment that ends exactly on the
 * surface hits at that end. A miss is reported with hit = 0, t_in = t_out = 0 and both
 * facets -1.
 * facet_in is a facet whose plane meets the line at t_in and is entered there
 * (n_j · s < 0), or -1 when t_in = t0 lies inside (the segment starts inside); facet_out
 * likewise with n_j · s > 0 and t1. Where several facets qualify (the line passes through
 * an edge or a vertex) any one of them may be returned, and methods may differ in which.
 * When s = 0 the query is the point p: it hits (t_in = t0, t_out = t1, facets -1) when p
 * lies in the polyhedron.
 *
 * EXACTNESS. Every method returns the same hit/miss as fsp_clip_exact, and t_in, t_out
 * to about 1e-12 relative to the size of the polyhedron seen from the line. The fast
 * methods work in double precision with error bounds; when a decision is too close to
 * call (a line grazing a vertex or an edge, lying in a facet plane, a segment ending on
 * the surface) they hand the query to the exact path, so degenerate queries are slower,
 * not wrong. The Cyrus–Beck methods need only floating-point error bounds; the methods
 * that follow the facet loops (dual-plane by the vertices, walk by the adjacency) also rely
 * on the vertices lying on their facets' planes, to within a margin of max(1e-9 x the
 * largest coordinate, 1000 x the residual fsp_clip_build measures), and treat anything
 * closer than that margin (to a vertex, or for the walk to a facet's edge) as too close to
 * call.
 *
 * MEMORY. fsp_clip_build lays out everything the methods need (plane arrays for
 * vectorising, vertex arrays, facet adjacency, the walk's direction map) in a caller
 * workspace of fsp_clip_workspace_size() bytes; the fsp_clip_poly it returns points into
 * that workspace and copies nothing the caller must keep. Queries only read the polyhedron,
 * so any number of threads may query one polyhedron at once; the dual-plane methods
 * need a scratch of fsp_clip_scratch_size() bytes per thread. */
#ifndef FACESPLINE_CLIP_H
#define FACESPLINE_CLIP_H

#include <stddef.h>

#include "facespline/config.h"
#include "facespline/diag.h"

/* Largest polyhedron: facets, vertices, and facet-vertex indices in all. */
#define FSP_CLIP_MAX_FACETS (1 << 22)
#define FSP_CLIP_MAX_VERTICES (1 << 22)
#define FSP_CLIP_MAX_INDICES (1 << 24)

/* A convex polyhedron as an engine has it. Facet f is the vertex loop
 * facet_vertices[facet_start[f] .. facet_start[f + 1] - 1], counter-clockwise seen from
 * outside (so the loop's normal points out). `planes` holds nx ny nz d for each facet
 * with the inside n · x <= d (n need not be unit length), or is NULL: the planes are then
 * computed from the loops (Newell's normal through the loop's centroid). */
typedef struct fsp_polyhedron {
    const fsp_real *vertices; /* 3 * nvertices: x y z */
    int nvertices;
    const int *facet_start;   /* nfacets + 1 offsets, facet_start[0] == 0 */
    const int *facet_vertices;
    int nfacets;
    const fsp_real *planes;   /* 4 * nfacets, or NULL */
} fsp_polyhedron;

/* The code paths of fsp_clip_cyrus_beck_simd, widest last. */
typedef enum fsp_clip_simd {
    FSP_CLIP_SIMD_AUTO,     /* (a request) the widest path the CPU has */
    FSP_CLIP_SIMD_PORTABLE, /* no intrinsics (two-lane vectors of GCC/Clang), any CPU */
    FSP_CLIP_SIMD_AVX2,     /* AVX2 and FMA, four planes a register */
    FSP_CLIP_SIMD_AVX512    /* AVX-512F, eight planes a step */
} fsp_clip_simd;

/* Options of fsp_clip_build; all zero means the defaults. */
typedef struct fsp_clip_desc {
    /* How far (in the polyhedron's units) a vertex may lie from its facet's plane or
     * outside another facet's plane before the polyhedron counts as not planar / not
     * convex. 0: 1e-9 times the largest vertex coordinate magnitude. */
    fsp_real tolerance;
    /* The widest path fsp_clip_cyrus_beck_simd may take on this polyhedron; it takes
     * the widest the CPU has up to that one (a path the CPU lacks is never taken), so
     * AUTO and AVX512 both mean the widest there is. For comparing the paths and testing
     * each on a CPU that has them all: every path gives the same answers. */
    fsp_clip_simd simd;
} fsp_clip_desc;

/* A checked polyhedron with the methods' data; lives in the caller's workspace. */
typedef struct fsp_clip_poly fsp_clip_poly;

/* A query: points p + t s for t0 <= t <= t1 (see "What a query answers" above). All of
 * p, s finite; t0 <= t1, either may be infinite; neither is NaN. */
typedef struct fsp_clip_line {
    fsp_real p[3], s[3];
    fsp_real t0, t1;
} fsp_clip_line;

typedef struct fsp_clip_result {
    int hit;
    fsp_real t_in, t_out;
    int facet_in, facet_out;
} fsp_clip_result;

/* The methods, for tools that choose one by name. */
typedef enum fsp_clip_method {
    FSP_CLIP_CYRUS_BECK_SCALAR,
    FSP_CLIP_CYRUS_BECK_SIMD,
    FSP_CLIP_DUAL_PLANE,
    FSP_CLIP_DUAL_PLANE_CUT,
    FSP_CLIP_WALK,
    FSP_CLIP_EXACT,
    FSP_CLIP_METHOD_COUNT
} fsp_clip_method;

/* Bytes of workspace fsp_clip_build needs for a polyhedron of these counts (nindices =
 * facet_start[nfacets]); 0 when a count is negative or above the FSP_CLIP_MAX_* limits. */
size_t fsp_clip_workspace_size(int nvertices, int nfacets, int nindices);

/* Checks `poly` and builds the clipping data in `work` (work_size bytes, at least
 * fsp_clip_workspace_size(...), aligned to 8 bytes; the function aligns further itself).
 * On success *out points into `work`, which must outlive it and stay unchanged.
 * Returns FSP_OK, or on bad data (diag names the facet or vertex):
 *   FSP_E_TOO_LARGE     counts above the limits; FSP_E_BUFFER  work_size too small;
 *   FSP_E_RANGE         a facet with fewer than 3 vertices or an index out of range, or
 *                       desc->simd not an fsp_clip_simd (diag->field "simd");
 *   FSP_E_NOT_FINITE    a NaN or infinite coordinate or plane;
 *   FSP_E_DEGENERATE    a facet with a repeated vertex, zero area or a zero normal, a
 *                       vertex farther than the tolerance from its facet's plane;
 *   FSP_E_NOT_CLOSED    an edge without exactly one opposite edge, or a surface that is
 *                       not one sphere (V - E + F != 2);
 *   FSP_E_ORIENTATION   an edge used twice in one direction (inconsistent winding), or a
 *                       plane whose normal points inward (against its loop, or with the
 *                       polyhedron's centroid outside);
 *   FSP_E_NOT_CONVEX    a vertex outside a neighbouring facet's plane by more than the
 *                       tolerance (with V - E + F = 2 and outward planes this local test
 *                       implies global convexity).
 * Where one facet is at fault diag->field names it ("facet 12", 0-based, in the order of
 * poly), so a tool can point at the facet's line in a file.
 * On failure *out is left unchanged. `desc` may be NULL. */
fsp_result fsp_clip_build(fsp_clip_poly **out, const fsp_polyhedron *poly,
                          const fsp_clip_desc *desc, void *work, size_t work_size,
                          fsp_diag *diag);

/* Bytes of per-thread scratch the dual-plane methods need (8-byte aligned). */
size_t fsp_clip_scratch_size(const fsp_clip_poly *poly);

/* Counts of a built polyhedron. */
int fsp_clip_facets(const fsp_clip_poly *poly);
int fsp_clip_vertices(const fsp_clip_poly *poly);

/* The stored (unit-normal) plane of `facet`: out[0..2] = n, out[3] = d. */
void fsp_clip_plane(fsp_real out[4], const fsp_clip_poly *poly, int facet);

/* The queries. Each fills *res and returns res->hit. `poly` from fsp_clip_build; `line`
 * as documented at fsp_clip_line (violations are asserts). `scratch` holds
 * fsp_clip_scratch_size(poly) bytes (its contents on entry do not matter). */
int fsp_clip_cyrus_beck(fsp_clip_result *res, const fsp_clip_poly *poly,
                        const fsp_clip_line *line);
int fsp_clip_cyrus_beck_simd(fsp_clip_result *res, const fsp_clip_poly *poly,
                             const fsp_clip_line *line);
int fsp_clip_dual_plane(fsp_clip_result *res, const fsp_clip_poly *poly,
                        const fsp_clip_line *line, void *scratch);
int fsp_clip_dual_plane_cut(fsp_clip_result *res, const fsp_clip_poly *poly,
                            const fsp_clip_line *line, void *scratch);
int fsp_clip_walk(fsp_clip_result *res, const fsp_clip_poly *poly,
                  const fsp_clip_line *line);
int fsp_clip_exact(fsp_clip_result *res, const fsp_clip_poly *poly,
                   const fsp_clip_line *line);

/* Runs `method` (scratch as above; the methods that need none ignore it). */
int fsp_clip_run(fsp_clip_result *res, fsp_clip_method method, const fsp_clip_poly *poly,
                 const fsp_clip_line *line, void *scratch);

/* Many queries against one polyhedron: res[i] answers lines[i] for i < n (each line as
 * documented at fsp_clip_line), as `method` would one line at a time — the same hit or
 * miss, t_in and t_out to the same accuracy, facets that qualify (where several do, the
 * batch may return another one). `scratch` as for fsp_clip_run. Returns the number of hits.
 * Two methods gain from the batch:
 *   FSP_CLIP_CYRUS_BECK_SIMD  up to FSP_CLIP_BATCH_ACROSS facets, SIMD across lines instead
 *                             of across planes, every plane once per group of lines, no
 *                             horizontal reduction. The lines that stay outside the
 *                             polyhedron's bounding sphere are answered first, four a
 *                             vector and without a branch, and the groups are made of the
 *                             others, while that culls enough lines to pay for the test
 *                             (it is tried again now and then when it stops). With
 *                             AVX-512 8 lines a register, no
 *                             division per plane (fractions compared by cross products);
 *                             with AVX2 4 lines a register, each lane computing what the
 *                             one-line AVX2 method computes (a division a plane), so up to
 *                             16 facets its answers are the one-line method's bit for bit.
 *                             A line the group cannot certify (a point, a facet near
 *                             parallel to it, with AVX2 a start within rounding of a
 *                             facet's plane, a decision too close to call) goes alone to
 *                             the one-line method, which hands what it cannot decide to the
 *                             exact path. Above it, and on the portable path (where it
 *                             measured slower), the one-line method for each line.
 *   FSP_CLIP_WALK             from FSP_CLIP_BATCH_WALK_AHEAD facets up, a pipeline over
 *                             the lines: the starts of the line eight ahead found and
 *                             their planes fetched, the neighbour lists of the line four
 *                             ahead and the neighbours' planes of the line two ahead
 *                             fetched, then the line walked, so the walk finds its data
 *                             in the cache. Below it, the one-line walk for each line.
 * The others run their one-line method for each line. The path (desc.simd) is the one
 * fsp_clip_simd_path() names. */
size_t fsp_clip_batch(fsp_clip_result *res, fsp_clip_method method, const fsp_clip_poly *poly,
                      const fsp_clip_line *lines, size_t n, void *scratch);

/* The largest facet count at which fsp_clip_batch runs Cyrus–Beck across lines. */
#define FSP_CLIP_BATCH_ACROSS 64

/* The smallest facet count at which fsp_clip_batch's walk fetches ahead (below it the
 * walk's data stays in the cache, and the lines are walked one after the other). */
#define FSP_CLIP_BATCH_WALK_AHEAD 8192

/* The older name of FSP_CLIP_BATCH_WALK_AHEAD (the batch's walks once took turns). */
#define FSP_CLIP_BATCH_WALK_TURNS FSP_CLIP_BATCH_WALK_AHEAD

/* The method's name as tools print it ("cyrus_beck_scalar", "cyrus_beck_simd",
 * "dual_plane", "dual_plane_cut", "walk", "exact"); NULL for a bad value. */
const char *fsp_clip_method_name(fsp_clip_method method);

/* 1 when this CPU (and this build) has the SIMD Cyrus–Beck's AVX2 path, else 0. */
int fsp_clip_simd_avx2(void);

/* 1 when this CPU (and this build) has its AVX-512 path, else 0. fsp_clip_build checks
 * both once per polyhedron. */
int fsp_clip_simd_avx512(void);

/* The path fsp_clip_cyrus_beck_simd takes on `poly` (never FSP_CLIP_SIMD_AUTO). */
fsp_clip_simd fsp_clip_simd_path(const fsp_clip_poly *poly);

#endif
