/* tests/fuzz/driver.c — a deterministic mutation driver for the fuzz targets, so that
 * `make check` fuzzes every parser under ASan + UBSan with gcc alone. `make fuzz` links the
 * same targets with clang's libFuzzer instead, for coverage-guided runs.
 *
 * Usage: fuzz_NAME SEED-DIR [ITERATIONS]. Every seed is run as it is, then ITERATIONS
 * mutants (default $FSP_FUZZ_ITER or 20000): byte flips, truncations, inserted and
 * deleted runs, duplicated lines, numbers replaced by extreme values. Each input is
 * given in a buffer of exactly its size, so a read past the end is caught. */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "facespline/synth.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define MAX_SEEDS 64
#define MAX_INPUT (1 << 20)

static uint64_t rng_state = 0x5EEDF00Dull;

static uint64_t next(void)
{
    return fsp_synth_splitmix64(&rng_state);
}

static size_t pick(size_t n)
{
    return n ? (size_t)(next() % n) : 0;
}

static void run(const unsigned char *buf, size_t n)
{
    unsigned char *copy = malloc(n ? n : 1);
    if (!copy)
        abort();
    memcpy(copy, buf, n);
    LLVMFuzzerTestOneInput(copy, n);
    free(copy);
}

static const char *const tokens[] = {
    "nan", "inf", "-inf", "1e308", "-1e308", "1e-320", "0", "-1", "999999999999",
    "2147483648", "\r\n", "\n", "#", " ", "\t", "0x1p3", "", "-0", "65536", "513",
};

static size_t mutate(unsigned char *b, size_t n, size_t cap)
{
    size_t k, i, a, len;
    int rounds = 1 + (int)pick(4);
    while (rounds--) {
        switch (pick(7)) {
        case 0: /* flip a byte */
            if (n)
                b[pick(n)] ^= (unsigned char)(1u << pick(8));
            break;
        case 1: /* truncate */
            n = pick(n + 1);
            break;
        case 2: /* delete a run */
            if (n) {
                a = pick(n);
                len = 1 + pick(16);
                if (a + len > n)
                    len = n - a;
                memmove(b + a, b + a + len, n - a - len);
                n -= len;
            }
            break;
        case 3: /* insert a token */
            k = pick(sizeof tokens / sizeof tokens[0]);
            len = strlen(tokens[k]);
            a = pick(n + 1);
            if (n + len <= cap) {
                memmove(b + a + len, b + a, n - a);
                memcpy(b + a, tokens[k], len);
                n += len;
            }
            break;
        case 4: /* replace a word by a token */
            if (n) {
                size_t e;
                a = pick(n);
                while (a > 0 && b[a - 1] != ' ' && b[a - 1] != '\n')
                    a--;
                e = a;
                while (e < n && b[e] != ' ' && b[e] != '\n')
                    e++;
                k = pick(sizeof tokens / sizeof tokens[0]);
                len = strlen(tokens[k]);
                if (n - (e - a) + len <= cap) {
                    memmove(b + a + len, b + e, n - e);
                    memcpy(b + a, tokens[k], len);
                    n = n - (e - a) + len;
                }
            }
            break;
        case 5: /* duplicate a line */
            if (n) {
                size_t e;
                a = pick(n);
                while (a > 0 && b[a - 1] != '\n')
                    a--;
                e = a;
                while (e < n && b[e] != '\n')
                    e++;
                if (e < n)
                    e++;
                len = e - a;
                if (n + len <= cap) {
                    memmove(b + e + len, b + e, n - e);
                    memmove(b + e, b + a, len);
                    n += len;
                }
            }
            break;
        default: /* random byte */
            if (n)
                b[pick(n)] = (unsigned char)next();
            break;
        }
    }
    (void)i;
    return n;
}

int main(int argc, char **argv)
{
    static unsigned char *seeds[MAX_SEEDS];
    static size_t seed_len[MAX_SEEDS];
    int nseeds = 0;
    long iters = 20000, it;
    const char *env = getenv("FSP_FUZZ_ITER");
    unsigned char *work;
    DIR *d;
    struct dirent *e;
    int i;

    if (argc < 2) {
        fprintf(stderr, "usage: %s SEED-DIR [ITERATIONS]\n", argv[0]);
        return 2;
    }
    if (env)
        iters = atol(env);
    if (argc > 2)
        iters = atol(argv[2]);
    d = opendir(argv[1]);
    if (!d) {
        fprintf(stderr, "%s: cannot open seed folder %s\n", argv[0], argv[1]);
        return 1;
    }
    while ((e = readdir(d)) && nseeds < MAX_SEEDS) {
        char path[4096];
        FILE *f;
        long n;
        if (e->d_name[0] == '.')
            continue;
        snprintf(path, sizeof path, "%s/%s", argv[1], e->d_name);
        f = fopen(path, "rb");
        if (!f)
            continue;
        fseek(f, 0, SEEK_END);
        n = ftell(f);
        fseek(f, 0, SEEK_SET);
        if (n < 0 || n > MAX_INPUT / 2) {
            fclose(f);
            continue;
        }
        seeds[nseeds] = malloc((size_t)n + 1);
        seed_len[nseeds] = fread(seeds[nseeds], 1, (size_t)n, f);
        fclose(f);
        nseeds++;
    }
    closedir(d);
    if (nseeds == 0) {
        fprintf(stderr, "%s: no seeds in %s\n", argv[0], argv[1]);
        return 1;
    }
    for (i = 0; i < nseeds; i++)
        run(seeds[i], seed_len[i]);
    run((const unsigned char *)"", 0);
    work = malloc(MAX_INPUT);
    for (it = 0; it < iters; it++) {
        size_t s = pick((size_t)nseeds), n = seed_len[s];
        memcpy(work, seeds[s], n);
        n = mutate(work, n, MAX_INPUT);
        run(work, n);
    }
    printf("%s: %d seeds and %ld mutants, no crash\n", argv[0], nseeds, iters);
    free(work);
    for (i = 0; i < nseeds; i++)
        free(seeds[i]);
    return 0;
}
