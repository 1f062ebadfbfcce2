/* tests/test_clip_counts.c — the counts of a built polyhedron (fsp_clip_facets,
 * fsp_clip_vertices) against the polyhedron handed in: a cube, 6 facets and 8 vertices,
 * and a tetrahedron, 4 and 4 (Euler: V - E + F = 2). The clippers are tested in test_clip.c. */
#include <stdio.h>
#include <string.h>

#include "testutil.h"

static int counts_of(const fsp_real *v, int nv, const int *fs, const int *fv, int nf,
                     int *facets)
{
    static unsigned char work[1 << 16];
    fsp_polyhedron p;
    fsp_clip_poly *out = NULL;
    fsp_diag d;
    p.vertices = v;
    p.nvertices = nv;
    p.facet_start = fs;
    p.facet_vertices = fv;
    p.nfacets = nf;
    p.planes = NULL;
    assert_true(fsp_clip_workspace_size(nv, nf, fs[nf]) <= sizeof work);
    assert_ok(fsp_clip_build(&out, &p, NULL, work, sizeof work, &d), &d);
    *facets = fsp_clip_facets(out);
    return fsp_clip_vertices(out);
}

static void cube_has_six_facets_and_eight_vertices(void **state)
{
    static const fsp_real v[] = { -1, -1, -1, 1, -1, -1, 1, 1, -1, -1, 1, -1,
                                  -1, -1, 1,  1, -1, 1,  1, 1, 1,  -1, 1, 1 };
    static const int fs[] = { 0, 4, 8, 12, 16, 20, 24 };
    static const int fv[] = { 0, 4, 7, 3, 1, 2, 6, 5, 0, 1, 5, 4,
                              3, 7, 6, 2, 0, 3, 2, 1, 4, 5, 6, 7 };
    int facets = 0;
    (void)state;
    assert_int_equal(counts_of(v, 8, fs, fv, 6, &facets), 8);
    assert_int_equal(facets, 6);
}

static void tetrahedron_has_four_facets_and_four_vertices(void **state)
{
    static const fsp_real v[] = { 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1 };
    static const int fs[] = { 0, 3, 6, 9, 12 };
    static const int fv[] = { 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3 };
    int facets = 0;
    (void)state;
    assert_int_equal(counts_of(v, 4, fs, fv, 4, &facets), 4);
    assert_int_equal(facets, 4);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(cube_has_six_facets_and_eight_vertices),
        cmocka_unit_test(tetrahedron_has_four_facets_and_four_vertices),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
