/* tools/features/template.c — --param registered: the template loaded once per process. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "files.h"
#include "template.h"
#include "tool.h"

const char tool_template_builtin[] = "the built-in template (data/share/ict.fst)";

/* data/share/ict.fst's bytes, written by the Makefile ($(B)/gen/ict_fst.inc) from the
 * file at each build. */
static const unsigned char ict_fst[] = {
#include "ict_fst.inc"
};

/* The built-in template read into tpl: 0, or -1 reported (a build from a broken file). */
static int load_builtin(fsp_template *tpl)
{
    fsp_diag diag = { 0, 0, -1, "", "" };
    fsp_result r = fsp_template_read(tpl, (const char *)ict_fst, sizeof ict_fst, &diag);
    if (r != FSP_OK) {
        tool_report(tool_template_builtin, r, &diag);
        return -1;
    }
    return 0;
}

int tool_param_registered(fsp_params *params, const fsp_scan *scan, const fsp_landmarks *lm,
                          const char *template_path, const fsp_register_desc *desc,
                          fsp_register_report *rep, const char *what, char *note, size_t note_size)
{
    static fsp_template *tpl;
    static char loaded[4096];
    fsp_diag diag = { 0, 0, -1, "", "" };
    size_t size = fsp_register_workspace_size(scan->rows, scan->cols);
    const char *name = template_path ? template_path : tool_template_builtin;
    void *work;
    fsp_result r;
    if (!tpl && !(tpl = malloc(sizeof *tpl))) {
        tool_error("out of memory");
        return -1;
    }
    if (strcmp(loaded, name)) {
        loaded[0] = 0;
        if (template_path ? tool_load_template(tpl, template_path) != 0 : load_builtin(tpl) != 0)
            return -1;
        snprintf(loaded, sizeof loaded, "%s", name);
    }
    if (!(work = malloc(size))) {
        tool_error("out of memory");
        return -1;
    }
    r = fsp_param_register(params, scan, lm, tpl, desc, work, size, rep, &diag);
    free(work);
    if (r != FSP_OK && note) {
        if (diag.message[0])
            snprintf(note, note_size, "registration refused: %s%s%s (%s)", diag.field,
                     diag.field[0] ? ": " : "", diag.message, fsp_result_string(r));
        else
            snprintf(note, note_size, "registration refused: %s", fsp_result_string(r));
        return 1;
    }
    if (r != FSP_OK) {
        tool_report(what, r, &diag);
        return -1;
    }
    return 0;
}
