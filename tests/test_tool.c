/* tests/test_tool.c — program support (tools/common/tool.c): how messages escape what they
 * quote, strict option numbers, the checks of outputs before the work, and outputs
 * committed as a group. */
#define _XOPEN_SOURCE 700 /* mkdtemp */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "files.h"
#include "testutil.h"

static void escapes_are(const char *in, const char *want)
{
    const char *got = tool_esc(in);
    if (strcmp(got, want) != 0)
        fail_msg("tool_esc(\"%s\") = \"%s\", want \"%s\"", want, got, want);
}

/* Which bytes a terminal could act on: every C0 control and DEL, the C1 controls however
 * they come (the 8-bit CSI 0x9b alone, or U+009B as UTF-8), and bytes that are not
 * well-formed UTF-8 (overlong forms, surrogates, a sequence cut short). Printable ASCII and
 * well-formed UTF-8 are written as they are. */
static void messages_escape_what_a_terminal_could_act_on(void **state)
{
    (void)state;
    escapes_are("plain text: 0-9 ~", "plain text: 0-9 ~");
    escapes_are("\033]0;PWNED\007", "\\x1b]0;PWNED\\x07");
    escapes_are("a\tb\nc\rd", "a\\x09b\\x0ac\\x0dd");
    escapes_are("\177", "\\x7f");
    escapes_are("\233" "2J", "\\x9b2J");
    escapes_are("\302\233" "2J", "\\xc2\\x9b2J");           /* U+009B, a C1 control */
    escapes_are("caf\303\251", "caf\303\251");              /* U+00E9 */
    escapes_are("\342\202\254", "\342\202\254");            /* U+20AC */
    escapes_are("\360\237\230\200", "\360\237\230\200");    /* U+1F600 */
    escapes_are("\300\257", "\\xc0\\xaf");                  /* overlong '/' */
    escapes_are("\340\200\257", "\\xe0\\x80\\xaf");          /* overlong, 3 bytes */
    escapes_are("\355\240\200", "\\xed\\xa0\\x80");          /* a surrogate */
    escapes_are("\364\220\200\200", "\\xf4\\x90\\x80\\x80"); /* beyond U+10FFFF */
    escapes_are("x\342\202", "x\\xe2\\x82");                /* cut short at the end */
    escapes_are("\342(x", "\\xe2(x");                       /* cut short by ASCII */
}

/* Numbers are taken as written: strtol and strtod skip leading blanks, the tools do not. */
static void option_numbers_refuse_blanks_on_either_side(void **state)
{
    long n = -1;
    double x = -1;
    (void)state;
    assert_int_equal(tool_parse_int("20", 0, 100, &n), 0);
    assert_int_equal(n, 20);
    assert_int_not_equal(tool_parse_int(" 20", 0, 100, &n), 0);
    assert_int_not_equal(tool_parse_int("\t20", 0, 100, &n), 0);
    assert_int_not_equal(tool_parse_int("20 ", 0, 100, &n), 0);
    assert_int_equal(tool_parse_real("1e-4", &x), 0);
    assert_near(x, 1e-4, 0);
    assert_int_not_equal(tool_parse_real(" 1e-4", &x), 0);
    assert_int_not_equal(tool_parse_real("1e-4\n", &x), 0);
}

static char dir[64];

static void path_in(char *out, size_t cap, const char *name)
{
    assert_true(strlen(dir) + 1 + strlen(name) < cap);
    memcpy(out, dir, strlen(dir));
    out[strlen(dir)] = '/';
    strcpy(out + strlen(dir) + 1, name);
}

static int entries(void)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    assert_non_null(d);
    while ((e = readdir(d)) != NULL)
        n += strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0;
    closedir(d);
    return n;
}

static int setup_dir(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "/tmp/test_tool.XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int remove_dir(void **state)
{
    char cmd[128];
    (void)state;
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* An output that cannot be written is a usage error before the work; an input that cannot
 * be read is a failure (exit 1). */
static void outputs_and_inputs_are_checked_before_the_work(void **state)
{
    char p[600], name[300];
    FILE *f;
    (void)state;
    path_in(p, sizeof p, "sub");
    assert_int_equal(mkdir(p, 0755), 0);
    assert_int_equal(tool_check_output(p), TOOL_EXIT_USAGE);             /* a folder */
    path_in(p, sizeof p, "missing/x.fsg");
    assert_int_equal(tool_check_output(p), TOOL_EXIT_USAGE);             /* no such folder */
    path_in(p, sizeof p, "new.fsg");
    assert_int_equal(tool_check_output(p), 0);                           /* a new file */
    memset(name, 'n', 255);
    name[255] = '\0';
    path_in(p, sizeof p, name);
    assert_int_equal(tool_check_output(p), 0);                           /* 255 bytes */
    strcat(name, "n");
    path_in(p, sizeof p, name);
    assert_int_equal(tool_check_output(p), TOOL_EXIT_USAGE);             /* 256 bytes */
    path_in(p, sizeof p, "absent.obj");
    assert_int_equal(tool_check_input(p), TOOL_EXIT_FAIL);
    path_in(p, sizeof p, "sub");
    assert_int_equal(tool_check_input(p), TOOL_EXIT_FAIL);
    path_in(p, sizeof p, "here.obj");
    f = fopen(p, "w");
    assert_non_null(f);
    fclose(f);
    assert_int_equal(tool_check_input(p), 0);
    path_in(p, sizeof p, "sub");
    assert_int_equal(rmdir(p), 0);
    path_in(p, sizeof p, "here.obj");
    assert_int_equal(unlink(p), 0);
    assert_int_equal(entries(), 0);
}

/* A target name of 255 bytes: the temporary beside it may not be longer, or it could not
 * be made. */
static void a_name_at_the_folder_limit_is_written(void **state)
{
    char p[320], name[256];
    tool_out o;
    struct stat st;
    (void)state;
    memset(name, 'l', 255);
    name[255] = '\0';
    path_in(p, sizeof p, name);
    assert_int_equal(tool_out_open(&o, p), 0);
    assert_true(strlen(strrchr(o.tmp, '/') + 1) <= 255);
    assert_int_equal(tool_out_sink(&o, "x", 1), 0);
    assert_int_equal(tool_out_commit(&o), 0);
    assert_int_equal(stat(p, &st), 0);
    assert_int_equal((int)st.st_size, 1);
    assert_int_equal(unlink(p), 0);
    assert_int_equal(entries(), 0);
}

/* A group whose second rename fails (its target became a folder after the check) leaves
 * nothing: not the first output, already renamed, nor either temporary. */
static void a_group_whose_last_rename_fails_leaves_nothing(void **state)
{
    char a[256], b[256];
    tool_out oa, ob, *both[2];
    struct stat st;
    (void)state;
    path_in(a, sizeof a, "texture.png");
    path_in(b, sizeof b, "mask.fsm");
    assert_int_equal(tool_out_open(&oa, a), 0);
    assert_int_equal(tool_out_open(&ob, b), 0);
    assert_int_equal(tool_out_sink(&oa, "png", 3), 0);
    assert_int_equal(tool_out_sink(&ob, "fsm", 3), 0);
    assert_int_equal(mkdir(b, 0755), 0); /* rename(2) of a file onto a folder fails */
    both[0] = &oa;
    both[1] = &ob;
    assert_int_equal(tool_out_commit_all(both, 2), -1);
    assert_int_not_equal(stat(a, &st), 0);
    assert_int_equal(rmdir(b), 0);
    assert_int_equal(entries(), 0);
    /* and the same group, unhindered, writes both */
    assert_int_equal(tool_out_open(&oa, a), 0);
    assert_int_equal(tool_out_open(&ob, b), 0);
    assert_int_equal(tool_out_sink(&oa, "png", 3), 0);
    assert_int_equal(tool_out_sink(&ob, "fsm", 3), 0);
    assert_int_equal(tool_out_commit_all(both, 2), 0);
    assert_int_equal(stat(a, &st), 0);
    assert_int_equal(stat(b, &st), 0);
    assert_int_equal(entries(), 2);
    unlink(a);
    unlink(b);
}

static void the_refined_synthetic_face_is_the_plain_one_with_its_overlays(void **state)
{
    /* tool_synth_mask_refined's base is tool_synth_mask's mask bit for bit, and its refined
     * mask that base with the overlays asked for, fitted (non-zero offsets): mouth and eyes
     * at two levels are four overlays of 55 + 85 + 55 + 125 control points (refine.h). */
    static fsp_mask plain, base, refined;
    fsp_refine_desc rd;
    int k, moved = 0;
    (void)state;
    memset(&rd, 0, sizeof rd);
    rd.regions = FSP_REFINE_MOUTH | FSP_REFINE_EYES;
    rd.levels = 2;
    assert_int_equal(tool_synth_mask(&plain), 0);
    assert_int_equal(tool_synth_mask_refined(&base, &refined, &rd), 0);
    assert_memory_equal(&base, &plain, sizeof plain);
    assert_int_equal(plain.noverlays, 0);
    assert_int_equal(refined.noverlays, 4);
    assert_int_equal(fsp_refine_cp_count(&refined), 55 + 85 + 55 + 125);
    assert_memory_equal(refined.cp, plain.cp, sizeof plain.cp);
    for (k = 0; k < fsp_refine_cp_count(&refined); k++)
        moved += refined.ocp[k][0] != 0 || refined.ocp[k][1] != 0 || refined.ocp[k][2] != 0;
    assert_true(moved > fsp_refine_cp_count(&refined) / 2);
    /* the base may be left out */
    assert_int_equal(tool_synth_mask_refined(NULL, &base, &rd), 0);
    assert_memory_equal(&base, &refined, sizeof refined);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(messages_escape_what_a_terminal_could_act_on),
        cmocka_unit_test(option_numbers_refuse_blanks_on_either_side),
        cmocka_unit_test(outputs_and_inputs_are_checked_before_the_work),
        cmocka_unit_test(a_name_at_the_folder_limit_is_written),
        cmocka_unit_test(a_group_whose_last_rename_fails_leaves_nothing),
        cmocka_unit_test(the_refined_synthetic_face_is_the_plain_one_with_its_overlays),
    };
    return cmocka_run_group_tests(tests, setup_dir, remove_dir);
}
