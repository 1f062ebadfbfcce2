/* tests/test_solve.c — dense and banded Cholesky. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

/* A random SPD matrix of half-bandwidth bw (bw >= n - 1: dense): A = Mᵀ M + I with M
 * banded upper-triangular, so A is banded with the same bandwidth. */
static void random_spd(double *a, int n, int bw, test_rng *rng)
{
    double *m = calloc((size_t)n * (size_t)n, sizeof *m);
    int i, j, k;
    for (i = 0; i < n; i++)
        for (j = i; j < n && j <= i + bw; j++)
            m[i * n + j] = test_rng_uniform(rng, -1, 1);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double s = i == j ? 1.0 : 0.0;
            for (k = 0; k < n; k++)
                s += m[k * n + i] * m[k * n + j];
            a[i * n + j] = s;
        }
    free(m);
}

static void multiply(const double *a, const double *x, double *b, int n, int nrhs)
{
    int i, j, c;
    for (i = 0; i < n; i++)
        for (c = 0; c < nrhs; c++) {
            double s = 0;
            for (j = 0; j < n; j++)
                s += a[i * n + j] * x[j * nrhs + c];
            b[i * nrhs + c] = s;
        }
}

static void dense_cholesky_recovers_known_solutions(void **state)
{
    test_rng rng = { 11 };
    int n = 40, nrhs = 5, i;
    double *a = malloc(sizeof(double) * (size_t)(n * n)), x[40 * 5], b[40 * 5];
    fsp_diag d;
    (void)state;
    random_spd(a, n, n, &rng);
    for (i = 0; i < n * nrhs; i++)
        x[i] = test_rng_uniform(&rng, -3, 3);
    multiply(a, x, b, n, nrhs);
    assert_ok(fsp_solve_cholesky(a, n, b, nrhs, 0, NULL, &d), &d);
    for (i = 0; i < n * nrhs; i++)
        assert_near(b[i], x[i], 1e-10);
    free(a);
}

static void banded_cholesky_matches_the_dense_answer(void **state)
{
    test_rng rng = { 12 };
    int n = 60, bw = 7, nrhs = 3, i, j;
    double *a = malloc(sizeof(double) * (size_t)(n * n));
    double *ab = malloc(sizeof(double) * (size_t)(n * (bw + 1)));
    double x[60 * 3], b[60 * 3];
    fsp_diag d;
    (void)state;
    random_spd(a, n, bw, &rng);
    test_poison_reals(ab, (size_t)(n * (bw + 1)));
    for (i = 0; i < n; i++)
        for (j = i - bw; j <= i; j++)
            if (j >= 0)
                ab[FSP_BAND_INDEX(i, j, bw)] = a[i * n + j];
    for (i = 0; i < n * nrhs; i++)
        x[i] = test_rng_uniform(&rng, -1, 1);
    multiply(a, x, b, n, nrhs);
    assert_ok(fsp_solve_cholesky_banded(ab, n, bw, b, nrhs, 0, NULL, &d), &d);
    for (i = 0; i < n * nrhs; i++)
        assert_near(b[i], x[i], 1e-10);
    free(a);
    free(ab);
}

static void singular_matrix_names_the_pivot_and_keeps_the_right_side(void **state)
{
    /* Row and column 2 are zero: the third pivot is zero. */
    double a[16] = { 4, 1, 0, 0, 1, 3, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2 };
    double b[4] = { 1, 2, 3, 4 }, keep[4];
    int pivot = -1;
    fsp_diag d;
    (void)state;
    memcpy(keep, b, sizeof b);
    assert_result(fsp_solve_cholesky(a, 4, b, 1, 0, &pivot, &d), FSP_E_SINGULAR, &d);
    assert_int_equal(pivot, 2);
    assert_string_equal(d.field, "pivot");
    assert_int_equal(d.index, 2);
    assert_non_null(strstr(d.message, "pivot 2"));
    assert_memory_equal(b, keep, sizeof b);
}

static void banded_singular_and_indefinite_matrices_are_rejected(void **state)
{
    /* Tridiagonal [1 2; 2 1]-like: indefinite (eigenvalues 3 and -1). */
    double ab[2 * 2], b[2] = { 1, 1 };
    int pivot = -1;
    fsp_diag d;
    (void)state;
    ab[FSP_BAND_INDEX(0, 0, 1)] = 1;
    ab[FSP_BAND_INDEX(1, 0, 1)] = 2;
    ab[FSP_BAND_INDEX(1, 1, 1)] = 1;
    assert_result(fsp_solve_cholesky_banded(ab, 2, 1, b, 1, 0, &pivot, &d), FSP_E_SINGULAR, &d);
    assert_int_equal(pivot, 1);
}

static void ill_conditioned_pivot_below_tolerance_is_singular(void **state)
{
    /* diag(1, 1e-15): positive, but below 1e-13 relative to the largest diagonal. */
    double a[4] = { 1, 0, 0, 1e-15 }, b[2] = { 1, 1 };
    int pivot = -1;
    (void)state;
    assert_result(fsp_solve_cholesky(a, 2, b, 1, 0, &pivot, NULL), FSP_E_SINGULAR, NULL);
    assert_int_equal(pivot, 1);
    {
        double a2[4] = { 1, 0, 0, 1e-15 }, b2[2] = { 1, 1 };
        assert_ok(fsp_solve_cholesky(a2, 2, b2, 1, 1e-17, NULL, NULL), NULL);
        assert_near(b2[1], 1e15, 1);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(dense_cholesky_recovers_known_solutions),
        cmocka_unit_test(banded_cholesky_matches_the_dense_answer),
        cmocka_unit_test(singular_matrix_names_the_pivot_and_keeps_the_right_side),
        cmocka_unit_test(banded_singular_and_indefinite_matrices_are_rejected),
        cmocka_unit_test(ill_conditioned_pivot_below_tolerance_is_singular),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
