/* tools/commands.h — the subcommands of facerender; each lives in tools/cmd_*.c and
 * returns an exit code (TOOL_EXIT_OK, TOOL_EXIT_FAIL, TOOL_EXIT_USAGE). */
#ifndef FSP_COMMANDS_H
#define FSP_COMMANDS_H

typedef int (*command_fn)(int argc, char **argv);

/* Fit (tools/cmd_fit.c). */
int cmd_synth(int argc, char **argv);
int cmd_fit(int argc, char **argv);
int cmd_eval(int argc, char **argv);
int cmd_demo(int argc, char **argv);
/* Import (tools/cmd_import.c). */
int cmd_import(int argc, char **argv);
/* Automatic characteristic points (tools/cmd_landmarks.c). */
int cmd_landmarks(int argc, char **argv);

/* FACS (tools/cmd_facs.c). */
int cmd_pose(int argc, char **argv);
int cmd_au(int argc, char **argv);
int cmd_export(int argc, char **argv);
/* au learn (tools/cmd_au_learn.c), reached through cmd_au. */
int cmd_au_learn(int argc, char **argv);

/* Rendering (tools/cmd_render.c). */
int cmd_render(int argc, char **argv);
int cmd_animate(int argc, char **argv);

#endif
