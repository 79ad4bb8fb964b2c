/* The analyser's block cutting, chunking, stride, non-finite handling,
 * averaging callbacks, flush and FFTW self-check counts. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "analyzer.h"

#define MAX_RESULTS 256
#define MAX_LINES 129

typedef struct {
    size_t count;
    size_t lines;
    double values[MAX_RESULTS][MAX_LINES];
    unsigned avg_count[MAX_RESULTS];
    bool avg_done[MAX_RESULTS];
    uint64_t first[MAX_RESULTS], end[MAX_RESULTS];
    size_t npeaks[MAX_RESULTS];
} results;

static void collect(void *ctx, const vib_analyzer_result *res)
{
    results *r = ctx;
    assert_true(res->lines <= MAX_LINES);
    size_t i = r->count++;
    if (i >= MAX_RESULTS)
        return;  /* counted, not kept */
    r->lines = res->lines;
    memcpy(r->values[i], res->values, res->lines * sizeof *res->values);
    r->avg_count[i] = res->avg_count;
    r->avg_done[i] = res->avg_done;
    r->first[i] = res->first_sample;
    r->end[i] = res->end_sample;
    r->npeaks[i] = res->npeaks;
}

static vib_analyzer_config config(size_t n, double overlap, vib_avg_mode mode, unsigned k)
{
    vib_analyzer_config c = {
        .spectrum = {.n = n, .fs = 1000.0, .window = {.kind = VIB_WINDOW_HANN},
                     .scaling = VIB_SCALING_PSD, .detrend = VIB_DETREND_NONE},
        .overlap = overlap,
        .average = {.mode = mode, .k = k},
        .peaks = 3,
    };
    return c;
}

static vib_analyzer *make(const vib_analyzer_config *c)
{
    vib_error err = {0};
    vib_analyzer *an = vib_analyzer_create(c, &err);
    if (!an)
        fail_msg("create: %s", err.msg);
    return an;
}

/* Deterministic test data: two tones and a little pseudo-noise. */
static void signal(double *x, size_t len, unsigned seed)
{
    uint32_t s = 2463534242u + seed;
    for (size_t i = 0; i < len; i++) {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        x[i] = sin(0.37 * (double)i + seed) + 0.2 * cos(1.91 * (double)i) +
               0.01 * ((double)s / 4294967296.0 - 0.5);
    }
}

static results *new_results(void)
{
    results *r = calloc(1, sizeof *r);
    assert_non_null(r);
    return r;
}

static void test_hop_and_block_counts(void **state)
{
    (void)state;
    static const struct {
        size_t n;
        double overlap;
        size_t hop;        /* n - round(overlap n), worked out by hand */
    } cases[] = {
        {64, 0.0, 64}, {64, 0.5, 32}, {64, 0.75, 16}, {100, 0.3, 70},
        {33, 0.5, 16},  /* 16.5 rounds away from zero */
        {16, 0.99, 1},  /* round(15.84) = 16 would leave no hop: at least 1 */
        {10, 0.04, 10},
    };
    static const size_t lengths[] = {0, 1, 9, 10, 16, 33, 63, 64, 65, 100, 511, 1000};
    double x[1000];
    signal(x, 1000, 1);
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        for (size_t l = 0; l < sizeof lengths / sizeof lengths[0]; l++) {
            size_t m = lengths[l];
            vib_analyzer_config cfg = config(cases[c].n, cases[c].overlap, VIB_AVG_NONE, 0);
            vib_analyzer *an = make(&cfg);
            assert_int_equal(vib_analyzer_hop(an), cases[c].hop);
            results *r = new_results();
            vib_analyzer_push(an, x, m, 1, collect, r);
            size_t n = cases[c].n, hop = cases[c].hop;
            size_t expect = m < n ? 0 : (m - n) / hop + 1;
            vib_analyzer_stats st;
            vib_analyzer_stats_get(an, &st);
            assert_int_equal(st.blocks, expect);
            assert_int_equal(st.samples_in, m);
            assert_int_equal(r->count, expect);
            for (size_t i = 0; i < r->count && i < MAX_RESULTS; i++) {
                assert_int_equal(r->first[i], i * hop);
                assert_int_equal(r->end[i], i * hop + n);
                assert_int_equal(r->avg_count[i], 1);
                assert_true(r->avg_done[i]);
            }
            free(r);
            vib_analyzer_destroy(an);
        }
    }
}

static void test_chunks_equal_one_push(void **state)
{
    (void)state;
    enum { M = 3001 };
    static double x[M];
    signal(x, M, 2);
    vib_analyzer_config cfg = config(128, 0.6, VIB_AVG_LINEAR, 3);
    vib_analyzer *whole = make(&cfg), *pieces = make(&cfg);
    results *a = new_results(), *b = new_results();
    vib_analyzer_push(whole, x, M, 1, collect, a);
    static const size_t sizes[] = {1, 7, 13, 127, 128, 129, 2, 300, 5};
    size_t done = 0;
    for (size_t i = 0; done < M; i++) {
        size_t take = sizes[i % (sizeof sizes / sizeof sizes[0])];
        if (take > M - done)
            take = M - done;
        vib_analyzer_push(pieces, x + done, take, 1, collect, b);
        done += take;
    }
    assert_true(a->count > 5);
    assert_int_equal(a->count, b->count);
    for (size_t i = 0; i < a->count; i++) {
        assert_memory_equal(a->values[i], b->values[i], a->lines * sizeof(double));
        assert_int_equal(a->first[i], b->first[i]);
        assert_int_equal(a->end[i], b->end[i]);
    }
    free(a);
    free(b);
    vib_analyzer_destroy(whole);
    vib_analyzer_destroy(pieces);
}

static void test_stride_reads_one_channel(void **state)
{
    (void)state;
    enum { FRAMES = 1500, CH = 3 };
    static double inter[FRAMES * CH], plain[FRAMES];
    double tmp[FRAMES];
    for (unsigned c = 0; c < CH; c++) {
        signal(tmp, FRAMES, 10 + c);
        for (size_t i = 0; i < FRAMES; i++)
            inter[i * CH + c] = tmp[i];
        if (c == 1)
            memcpy(plain, tmp, sizeof plain);
    }
    vib_analyzer_config cfg = config(100, 0.5, VIB_AVG_NONE, 0);
    vib_analyzer *s = make(&cfg), *p = make(&cfg);
    results *a = new_results(), *b = new_results();
    /* In two uneven pieces, so the stride carries over a chunk boundary. */
    vib_analyzer_push(s, inter + 1, 777, CH, collect, a);
    vib_analyzer_push(s, inter + 1 + 777 * CH, FRAMES - 777, CH, collect, a);
    vib_analyzer_push(p, plain, FRAMES, 1, collect, b);
    assert_int_equal(a->count, (FRAMES - 100) / 50 + 1);
    assert_int_equal(a->count, b->count);
    for (size_t i = 0; i < a->count; i++)
        assert_memory_equal(a->values[i], b->values[i], a->lines * sizeof(double));
    free(a);
    free(b);
    vib_analyzer_destroy(s);
    vib_analyzer_destroy(p);
}

static void test_nonfinite_blocks_skipped_and_counted(void **state)
{
    (void)state;
    enum { M = 32 + 16 * 39 };  /* 40 blocks of 32, hop 16 */
    double x[M], clean[M];
    signal(x, M, 3);
    memcpy(clean, x, sizeof x);
    x[100] = NAN;       /* in the blocks starting at 80 and 96 */
    x[300] = INFINITY;  /* 272 and 288 */
    x[301] = -INFINITY; /* the same two */
    x[400] = NAN;       /* the first sample of the block at 400, the last of 384's */
    x[M - 1] = NAN;     /* the last block only */
    vib_analyzer_config cfg = config(32, 0.5, VIB_AVG_NONE, 0);
    vib_analyzer *an = make(&cfg), *ref = make(&cfg);
    results *a = new_results(), *b = new_results();
    vib_analyzer_push(an, x, M, 1, collect, a);
    vib_analyzer_push(ref, clean, M, 1, collect, b);
    vib_analyzer_stats st;
    vib_analyzer_stats_get(an, &st);
    assert_int_equal(st.nonfinite_samples, 5);
    assert_int_equal(st.blocks_skipped_nonfinite, 7);
    assert_int_equal(st.blocks, 33);
    assert_int_equal(a->count, 33);
    /* The blocks kept are exactly the clean ones, untouched. */
    static const uint64_t skipped[] = {80, 96, 272, 288, 384, 400, M - 32};
    size_t j = 0;
    for (size_t i = 0; i < b->count; i++) {
        bool skip = false;
        for (size_t s = 0; s < sizeof skipped / sizeof skipped[0]; s++)
            skip |= b->first[i] == skipped[s];
        if (skip)
            continue;
        assert_int_equal(a->first[j], b->first[i]);
        assert_memory_equal(a->values[j], b->values[i], a->lines * sizeof(double));
        for (size_t k = 0; k < a->lines; k++)
            assert_true(isfinite(a->values[j][k]));
        j++;
    }
    assert_int_equal(j, 33);
    free(a);
    free(b);
    vib_analyzer_destroy(an);
    vib_analyzer_destroy(ref);
}

static void test_linear_k_every_k_blocks_and_flush(void **state)
{
    (void)state;
    enum { N = 64, BLOCKS = 10 };
    double x[N * BLOCKS];
    signal(x, N * BLOCKS, 4);
    vib_analyzer_config cfg = config(N, 0.0, VIB_AVG_LINEAR, 4);
    vib_analyzer *an = make(&cfg);
    results *r = new_results();
    vib_analyzer_push(an, x, N * BLOCKS, 1, collect, r);
    assert_int_equal(r->count, 2);
    for (size_t i = 0; i < 2; i++) {
        assert_int_equal(r->avg_count[i], 4);
        assert_true(r->avg_done[i]);
        assert_int_equal(r->first[i], i * 4 * N);
        assert_int_equal(r->end[i], (i + 1) * 4 * N);
        assert_int_equal(r->npeaks[i], 3);
    }
    assert_true(vib_analyzer_flush(an, collect, r));
    assert_int_equal(r->count, 3);
    assert_int_equal(r->avg_count[2], 2);
    assert_false(r->avg_done[2]);
    assert_int_equal(r->first[2], 8 * N);
    assert_int_equal(r->end[2], 10 * N);
    assert_false(vib_analyzer_flush(an, collect, r));  /* nothing new to hand over */

    /* The mean of blocks 4..7 against each block's own spectrum. */
    const vib_spectrum *sp = vib_analyzer_spectrum(an);
    vib_error err;
    vib_spectrum *own = vib_spectrum_create(vib_spectrum_config_of(sp), &err);
    assert_non_null(own);
    double p[N / 2 + 1], mean[N / 2 + 1] = {0};
    for (size_t b = 4; b < 8; b++) {
        vib_spectrum_block(own, x + b * N, p);
        for (size_t k = 0; k <= N / 2; k++)
            mean[k] += p[k] / 4;
    }
    for (size_t k = 0; k <= N / 2; k++)
        assert_true(fabs(r->values[1][k] - mean[k]) <= 1e-12 * fabs(mean[k]) + 1e-300);
    vib_spectrum_destroy(own);

    vib_analyzer_stats st;
    vib_analyzer_stats_get(an, &st);
    assert_int_equal(st.spectra, 3);
    free(r);
    vib_analyzer_destroy(an);
}

static void test_unbounded_linear_only_on_flush(void **state)
{
    (void)state;
    enum { N = 50, M = 1000 };
    double x[M];
    signal(x, M, 5);
    vib_analyzer_config cfg = config(N, 0.5, VIB_AVG_LINEAR, 0);
    vib_analyzer *an = make(&cfg);
    results *r = new_results();
    vib_analyzer_push(an, x, M, 1, collect, r);
    assert_int_equal(r->count, 0);
    assert_true(vib_analyzer_flush(an, collect, r));
    assert_int_equal(r->count, 1);
    assert_int_equal(r->avg_count[0], (M - N) / 25 + 1);
    assert_true(r->avg_done[0]);
    assert_int_equal(r->first[0], 0);
    assert_int_equal(r->end[0], (uint64_t)((M - N) / 25) * 25 + N);
    assert_false(vib_analyzer_flush(an, collect, r));

    /* reset restarts the average but not the stream. */
    vib_analyzer_reset(an);
    assert_false(vib_analyzer_flush(an, collect, r));
    vib_analyzer_push(an, x, 100, 1, collect, r);
    assert_true(vib_analyzer_flush(an, collect, r));
    assert_int_equal(r->avg_count[1], 4);
    assert_int_equal(r->first[1], 1000 - 25 * 1);  /* the first block after reset */
    free(r);
    vib_analyzer_destroy(an);
}

static void test_exp_spans_since_reset(void **state)
{
    (void)state;
    enum { N = 32, M = 32 * 6 };
    double x[M];
    signal(x, M, 6);
    vib_analyzer_config cfg = config(N, 0.0, VIB_AVG_EXP, 3);
    vib_analyzer *an = make(&cfg);
    results *r = new_results();
    vib_analyzer_push(an, x, M, 1, collect, r);
    assert_int_equal(r->count, 6);
    for (size_t i = 0; i < 6; i++) {
        assert_int_equal(r->first[i], 0);
        assert_int_equal(r->end[i], (i + 1) * N);
        assert_true(r->avg_done[i]);
    }
    assert_false(vib_analyzer_flush(an, collect, r));
    free(r);
    vib_analyzer_destroy(an);
}

static void test_fftw_check_one_in_k(void **state)
{
    (void)state;
    enum { N = 100, BLOCKS = 10 };
    double x[N * BLOCKS];
    signal(x, N * BLOCKS, 7);
    static const struct {
        unsigned k;
        uint64_t checked;  /* blocks 0, k, 2k, ... of 10 */
    } cases[] = {{0, 0}, {1, 10}, {3, 4}, {10, 1}, {11, 1}};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        vib_analyzer_config cfg = config(N, 0.0, VIB_AVG_NONE, 0);
        cfg.fftw_check = cases[c].k;
        vib_analyzer *an = make(&cfg);
        vib_analyzer_push(an, x, N * BLOCKS, 1, NULL, NULL);
        vib_analyzer_stats st;
        vib_analyzer_stats_get(an, &st);
        assert_int_equal(st.blocks, BLOCKS);
        assert_int_equal(st.dft_checked, cases[c].checked);
        assert_true(st.dft_max_rel_err >= 0 && st.dft_max_rel_err < 1e-12);
        assert_int_equal(st.spectra, BLOCKS);
        vib_analyzer_destroy(an);
    }
}

static void test_bad_config_is_refused(void **state)
{
    (void)state;
    static const double overlaps[] = {1.0, -0.1, NAN, INFINITY};
    for (size_t i = 0; i < 4; i++) {
        vib_analyzer_config cfg = config(64, overlaps[i], VIB_AVG_NONE, 0);
        vib_error err = {0};
        assert_null(vib_analyzer_create(&cfg, &err));
        assert_non_null(strstr(err.msg, "overlap"));
    }
    vib_analyzer_config cfg = config(64, 0.5, VIB_AVG_NONE, 0);
    cfg.peaks = VIB_MAX_PEAKS + 1;
    vib_error err = {0};
    assert_null(vib_analyzer_create(&cfg, &err));
    assert_non_null(strstr(err.msg, "peaks"));
    cfg = config(1, 0.5, VIB_AVG_NONE, 0);
    err.msg[0] = 0;
    assert_null(vib_analyzer_create(&cfg, &err));
    assert_true(err.msg[0] != 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hop_and_block_counts),
        cmocka_unit_test(test_chunks_equal_one_push),
        cmocka_unit_test(test_stride_reads_one_channel),
        cmocka_unit_test(test_nonfinite_blocks_skipped_and_counted),
        cmocka_unit_test(test_linear_k_every_k_blocks_and_flush),
        cmocka_unit_test(test_unbounded_linear_only_on_flush),
        cmocka_unit_test(test_exp_spans_since_reset),
        cmocka_unit_test(test_fftw_check_one_in_k),
        cmocka_unit_test(test_bad_config_is_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
