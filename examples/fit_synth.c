/* examples/fit_synth.c — the smallest complete use of libfacespline: synthesise the
 * built-in face, fit the 13 x 16 mask with pinned parameters, print the fit's error and
 * where the right eye's control point landed. Build against an installed facespline:
 *     cc examples/fit_synth.c $(pkg-config --cflags --libs facespline) -o fit_synth */
#include <stdio.h>
#include <stdlib.h>

#include <facespline.h>

int main(void)
{
    fsp_scan scan;     /* small structs; their samples live in memory we give them */
    fsp_params params;
    void *scan_mem = malloc(fsp_scan_bytes(200, 200));     /* about 1.5 MB */
    void *params_mem = malloc(fsp_params_bytes(200, 200)); /* about 0.6 MB */
    fsp_landmarks lm;
    fsp_mask mask;
    fsp_fit_report rep;
    fsp_diag diag;
    fsp_result r;
    fsp_real p[FSP_MASK_DIM];
    size_t n;
    void *work;

    if (fsp_scan_init(&scan, 200, 200, scan_mem, fsp_scan_bytes(200, 200)) != FSP_OK ||
        fsp_params_init(&params, 200, 200, params_mem, fsp_params_bytes(200, 200)) != FSP_OK)
        return 1; /* out of memory */
    fsp_synth_face(&scan, &lm, NULL);
    r = fsp_param_pinned(&params, &scan, &lm, &diag);
    if (r != FSP_OK) {
        fprintf(stderr, "landmarks: %s: %s\n", diag.field, diag.message);
        return 1;
    }
    n = fsp_fit_workspace_size(&scan);
    work = malloc(n);
    if (!work)
        return 1;
    fsp_mask_init(&mask);
    fsp_mask_default_trims(&mask);
    r = fsp_fit_grid(&mask, &scan, &params, NULL, work, n, &rep, &diag);
    free(work);
    free(params_mem);
    free(scan_mem);
    if (r != FSP_OK) {
        fprintf(stderr, "fit: %s (%s)\n", diag.message, fsp_result_string(r));
        return 1;
    }
    fsp_mask_eval(&mask, 4.0, 5.0, p, NULL, NULL); /* the Greville values of (6, 5) */
    printf("%d samples, rms %.3f mm, right eye at (%.4f, %.4f, %.4f) m\n", rep.points,
           1e3 * rep.errors.rms, p[0], p[1], p[2]);
    return 0;
}
