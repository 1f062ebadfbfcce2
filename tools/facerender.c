/* tools/facerender.c — the facerender command: dispatches to the subcommands. */
#include <stdio.h>
#include <string.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "commands.h"
#include "detect.h"
#include "tool.h"

static const struct {
    const char *name;
    command_fn fn;
    const char *summary;
} commands[] = {
    { "import", cmd_import, "scan an OBJ, PLY or VTK mesh into a range grid" },
    { "landmarks", cmd_landmarks, "find the eyes, mouth corners and nose tip of a scan" },
    { "synth", cmd_synth, "write the built-in synthetic face scan" },
    { "fit", cmd_fit, "fit the 13 x 16 mask to a scan" },
    { "eval", cmd_eval, "error figures of a mask against a scan" },
    { "pose", cmd_pose, "move a mask by FACS action units or an expression" },
    { "au", cmd_au, "list an AU table, or print the built-in one" },
    { "export", cmd_export, "write a mask as OBJ, PLY or glTF (AU morph targets)" },
    { "render", cmd_render, "render a mask to PNG or OpenEXR" },
    { "animate", cmd_animate, "render every frame of a sequence" },
    { "demo", cmd_demo, "synthesise, fit, report and render the paper's figures" },
};

static void usage(FILE *f)
{
    size_t i;
    fprintf(f, "usage: facerender COMMAND [OPTIONS]\n\ncommands:\n");
    for (i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(f, "  %-9s %s\n", commands[i].name, commands[i].summary);
    fprintf(f, "\n'facerender COMMAND --help' describes a command; see facerender(1).\n");
}

int main(int argc, char **argv)
{
    size_t i;
    tool_name = "facerender";
    tool_time_mark("start");
#ifdef __GLIBC__
    /* Freed memory kept for the next allocation rather than handed back: a command's
     * grids, meshes and the renderer's buffers come and go in sizes of MBs, and a page
     * handed back costs a fault when it is taken again (fit MESH: 3 000 fewer faults,
     * 30 ms less of the main thread's CPU on a guest where a fault costs 10 us). */
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
    if (argc < 2) {
        usage(stderr);
        return TOOL_EXIT_USAGE;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return TOOL_EXIT_OK;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("facerender %s\n", FSP_VERSION_STRING);
        return TOOL_EXIT_OK;
    }
    for (i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name)) {
            int rc = commands[i].fn(argc - 1, argv + 1);
            tool_detect_finish();
            return rc;
        }
    tool_error("unknown command '%s'", argv[1]);
    usage(stderr);
    return TOOL_EXIT_USAGE;
}
