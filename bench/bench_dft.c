/* vibbench dft: times the own least-squares DFT against FFTW (FFTW_MEASURE
 * r2c, same sizes, same machine, same run) and prints microseconds per
 * transform and the ratio own/FFTW.  Each figure is the median of several
 * runs of about 50 ms each.  The last line is `dft_ratio_4096 = X`.
 *
 * Usage: vibbench dft [N...]   (default: the standard size list)
 */
#include <fftw3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench.h"
#include "dft.h"

#define RUNS 7
#define RUN_SECONDS 0.05

static const size_t default_sizes[] = {1024, 4096, 16384, 65536, 1000, 3200, 6400, 51200};

typedef struct {
    vib_dft *own;
    fftw_plan fftw;
    const double *x;
    double *re, *im;
} bench_case;

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void run(const bench_case *c, int use_fftw, long reps)
{
    for (long i = 0; i < reps; i++) {
        if (use_fftw)
            fftw_execute(c->fftw);
        else
            vib_dft_r2c(c->own, c->x, c->re, c->im);
    }
}

/* Repetitions that take about RUN_SECONDS. */
static long calibrate(const bench_case *c, int use_fftw)
{
    long reps = 1;
    for (;;) {
        double t0 = now();
        run(c, use_fftw, reps);
        double dt = now() - t0;
        if (dt >= RUN_SECONDS / 4 || reps > (1L << 28))
            return (long)((double)reps * RUN_SECONDS / (dt > 0 ? dt : 1e-9)) + 1;
        reps *= 4;
    }
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Median microseconds per transform of own (0) and FFTW (1), the runs of the
 * two interleaved so that drifts in clock speed hit both alike. */
static void time_both(const bench_case *c, double us[2])
{
    long reps[2] = {calibrate(c, 0), calibrate(c, 1)};
    double samples[2][RUNS];
    for (int r = 0; r < RUNS; r++)
        for (int w = 0; w < 2; w++) {
            double t0 = now();
            run(c, w, reps[w]);
            samples[w][r] = (now() - t0) / (double)reps[w] * 1e6;
        }
    for (int w = 0; w < 2; w++) {
        qsort(samples[w], RUNS, sizeof samples[w][0], cmp_double);
        us[w] = samples[w][RUNS / 2];
    }
}

static int bench_size(size_t n, double *ratio)
{
    vib_error err;
    vib_dft *own = vib_dft_create(n, &err);
    if (!own) {
        fprintf(stderr, "vibbench: %s\n", err.msg);
        return -1;
    }
    double *x = fftw_malloc(n * sizeof *x);
    fftw_complex *spec = fftw_malloc((n / 2 + 1) * sizeof *spec);
    double *re = malloc((n / 2 + 1) * sizeof *re), *im = malloc((n / 2 + 1) * sizeof *im);
    if (!x || !spec || !re || !im) {
        fprintf(stderr, "vibbench: out of memory for size %zu\n", n);
        return -1;
    }
    /* FFTW_MEASURE overwrites the input while planning: fill it afterwards. */
    fftw_plan plan = fftw_plan_dft_r2c_1d((int)n, x, spec, FFTW_MEASURE);
    srand(12345);
    for (size_t i = 0; i < n; i++)
        x[i] = (double)rand() / RAND_MAX - 0.5;
    bench_case c = {own, plan, x, re, im};
    double us[2];
    time_both(&c, us);
    *ratio = us[0] / us[1];
    printf("%8zu  %10.3f  %10.3f  %6.2f   %s\n", n, us[0], us[1], *ratio,
           vib_dft_algorithm(own));
    fftw_destroy_plan(plan);
    fftw_free(x);
    fftw_free(spec);
    free(re);
    free(im);
    vib_dft_destroy(own);
    return 0;
}

int bench_dft(int argc, char **argv)
{
    size_t sizes[64];
    size_t count = 0;
    for (int i = 1; i < argc && count < 64; i++) {
        char *end;
        unsigned long long v = strtoull(argv[i], &end, 10);
        if (*end || v < 2 || v > VIB_DFT_MAX_N) {
            fprintf(stderr, "vibbench: bad size '%s' (2..%zu)\n", argv[i], (size_t)VIB_DFT_MAX_N);
            return 2;
        }
        sizes[count++] = (size_t)v;
    }
    if (count == 0) {
        count = sizeof default_sizes / sizeof default_sizes[0];
        memcpy(sizes, default_sizes, sizeof default_sizes);
    }
    printf("own least-squares DFT vs FFTW r2c (FFTW_MEASURE); median of %d runs of ~%.0f ms\n",
           RUNS, RUN_SECONDS * 1e3);
    printf("%8s  %10s  %10s  %6s   %s\n", "N", "own us", "fftw us", "ratio", "own algorithm");
    double ratio_4096 = -1;
    int rc = 0;
    for (size_t i = 0; i < count; i++) {
        double ratio;
        if (bench_size(sizes[i], &ratio) != 0) {
            rc = 1;
            continue;
        }
        if (sizes[i] == 4096)
            ratio_4096 = ratio;
    }
    fftw_cleanup();
    if (ratio_4096 < 0) {
        /* the contract's last line needs N = 4096 */
        if (bench_size(4096, &ratio_4096) != 0)
            return 1;
    }
    printf("dft_ratio_4096 = %.3f\n", ratio_4096);
    return rc;
}
