/* tools/cmd_fit.c — facerender synth, fit, eval, demo. */
#include "commands.h"
#include "tool.h"

int cmd_synth(int argc, char **argv) { (void)argc; (void)argv; tool_error("synth: not yet built"); return TOOL_EXIT_FAIL; }
int cmd_fit(int argc, char **argv) { (void)argc; (void)argv; tool_error("fit: not yet built"); return TOOL_EXIT_FAIL; }
int cmd_eval(int argc, char **argv) { (void)argc; (void)argv; tool_error("eval: not yet built"); return TOOL_EXIT_FAIL; }
int cmd_demo(int argc, char **argv) { (void)argc; (void)argv; tool_error("demo: not yet built"); return TOOL_EXIT_FAIL; }
