/* src/render/gl_load.c — the one place that loads the OSMesa library (gl_int.h). */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stddef.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Mesa's own prototypes, for the type check below only: nothing here calls them. */
#define GL_GLEXT_PROTOTYPES 1
#include "gl_int.h"
#include "render_int.h"

#ifndef FSPI_OSMESA_SONAME
#define FSPI_OSMESA_SONAME "libOSMesa.so.8"
#endif

fspi_gl_table fspi_gl;

/* Each entry's name and place in the table, for dlsym. */
static const struct {
    const char *name;
    size_t offset;
} entries[] = {
#define FSPI_GL_ENTRY(ret, name, params) { #name, offsetof(fspi_gl_table, name) },
    FSPI_GL_FUNCS(FSPI_GL_ENTRY)
#undef FSPI_GL_ENTRY
};

/* Each entry's type is Mesa's prototype's: comparing distinct pointer types does not
 * compile under -Werror. sizeof evaluates nothing, so no symbol is referenced. */
#define FSPI_GL_CHECK(ret, name, params) (void)sizeof(t.name == &name);

static pthread_once_t load_once = PTHREAD_ONCE_INIT;
static char load_error[sizeof ((fsp_diag *)0)->message]; /* empty: loaded */

/* Opens the library and fills fspi_gl, or leaves it empty and says why in load_error. The
 * library stays loaded to the process's end (Mesa does not expect to be unloaded). */
static void load(void)
{
    const char *lib = getenv("FSP_OSMESA_LIBRARY");
    fspi_gl_table t;
    void *h, *p;
    size_t n, k;

    if (!lib || !*lib)
        lib = FSPI_OSMESA_SONAME;
    h = dlopen(lib, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        /* dlerror's text begins with the name it was given: say the name once */
        const char *why = dlerror();
        n = strlen(lib);
        if (why && strncmp(why, lib, n) == 0 && why[n] == ':')
            why += n + 1 + (why[n + 1] == ' ');
        snprintf(load_error, sizeof load_error, "cannot load %s, which drawing needs: %s", lib,
                 why ? why : "unknown error");
        return;
    }
    FSPI_GL_FUNCS(FSPI_GL_CHECK)
    for (k = 0; k < sizeof entries / sizeof entries[0]; k++) {
        if (!(p = dlsym(h, entries[k].name))) {
            snprintf(load_error, sizeof load_error, "%s has no %s: not an OSMesa library", lib,
                     entries[k].name);
            dlclose(h);
            return;
        }
        /* a function pointer has a void *'s size and representation (dlsym's contract);
         * ISO C converts neither to the other, so the bytes are copied */
        memcpy((char *)&t + entries[k].offset, &p, sizeof p);
    }
    fspi_gl = t;
}

int fspi_gl_load(fsp_diag *diag)
{
    pthread_once(&load_once, load);
    if (load_error[0]) {
        fspi_render_diag(diag, "OSMesa", "%s", load_error);
        return -1;
    }
    return 0;
}
