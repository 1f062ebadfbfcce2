/* tools/features/template.c — --param registered: the template loaded once per process. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "files.h"
#include "template.h"
#include "tool.h"

int tool_param_registered(fsp_params *params, const fsp_scan *scan, const fsp_landmarks *lm,
                          const char *template_path, const fsp_register_desc *desc,
                          fsp_register_report *rep, const char *what)
{
    static fsp_template *tpl;
    static char loaded[4096];
    fsp_diag diag = { 0, 0, -1, "", "" };
    size_t size = fsp_register_workspace_size(scan->rows, scan->cols);
    void *work;
    fsp_result r;
    if (!tpl && !(tpl = malloc(sizeof *tpl))) {
        tool_error("out of memory");
        return -1;
    }
    if (strcmp(loaded, template_path)) {
        loaded[0] = 0;
        if (tool_load_template(tpl, template_path) != 0)
            return -1;
        snprintf(loaded, sizeof loaded, "%s", template_path);
    }
    if (!(work = malloc(size))) {
        tool_error("out of memory");
        return -1;
    }
    r = fsp_param_register(params, scan, lm, tpl, desc, work, size, rep, &diag);
    free(work);
    if (r != FSP_OK) {
        tool_report(what, r, &diag);
        return -1;
    }
    return 0;
}
