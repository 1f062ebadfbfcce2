/* tests/tools/renameshim.c — an LD_PRELOAD library for tests/cli_hostile.sh: rename(2) as
 * the environment says, to make the failures and the timing a test needs happen for sure.
 *   SHIM_RENAME_FAIL=SUFFIX  a rename onto a name ending in SUFFIX fails with EIO;
 *   SHIM_RENAME_HANG=SUFFIX  a rename onto a name ending in SUFFIX creates the file
 *                            $SHIM_READY and then waits for a signal, forever.
 * Every other rename is the system's. Built by the test with `cc -shared -fPIC`. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/syscall.h>
#include <unistd.h>

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return m > 0 && n >= m && strcmp(s + n - m, suffix) == 0;
}

int rename(const char *from, const char *to)
{
    const char *fail = getenv("SHIM_RENAME_FAIL"), *hang = getenv("SHIM_RENAME_HANG");
    if (fail && ends_with(to, fail)) {
        errno = EIO;
        return -1;
    }
    if (hang && ends_with(to, hang)) {
        const char *ready = getenv("SHIM_READY");
        if (ready) {
            int fd = open(ready, O_WRONLY | O_CREAT | O_TRUNC, 0644);
            if (fd >= 0)
                close(fd);
        }
        for (;;)
            pause();
    }
#ifdef SYS_renameat2
    return (int)syscall(SYS_renameat2, AT_FDCWD, from, AT_FDCWD, to, 0);
#else
    return (int)syscall(SYS_renameat, AT_FDCWD, from, AT_FDCWD, to);
#endif
}
