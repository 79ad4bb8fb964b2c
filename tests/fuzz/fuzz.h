/* Shared by the fuzz targets (tests/fuzz/fuzz_*.c): the libFuzzer entry point
 * and an invariant check.  A broken invariant aborts, which libFuzzer reports
 * as a crash and the replay main (replay_main.c) as a failed file. */
#ifndef VIB_FUZZ_H
#define VIB_FUZZ_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FUZZ_CHECK(cond, ...)                                                        \
    do {                                                                             \
        if (!(cond)) {                                                               \
            fprintf(stderr, "%s:%d: invariant broken: %s: ", __FILE__, __LINE__, #cond); \
            fprintf(stderr, __VA_ARGS__);                                            \
            fputc('\n', stderr);                                                     \
            abort();                                                                 \
        }                                                                            \
    } while (0)

/* Whether s[0..cap-1] holds a NUL (a string that stays inside its array). */
static inline int fuzz_terminated(const char *s, size_t cap)
{
    for (size_t i = 0; i < cap; i++)
        if (s[i] == '\0')
            return 1;
    return 0;
}

#endif
