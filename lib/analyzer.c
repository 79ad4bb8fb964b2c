/* A channel's pipeline (see analyzer.h).
 *
 * Blocks are cut from a linear buffer of n samples: when it is full the block
 * is analysed and the last n - hop samples move to the front.  The move costs
 * O(n) per block, which the O(n log n) transform dwarfs, and it keeps every
 * block contiguous for the spectrum.
 *
 * A block is skipped when it holds a non-finite sample.  Rather than scanning
 * each block, the stream position just past the last non-finite sample is
 * remembered: a block is bad exactly when it starts before that position.
 *
 * Result spans (first_sample, end_sample): none, linear:K and peak:K cover the
 * blocks of their own group; exp and unbounded linear cover every block since
 * the last reset, since every one of them weighs in.  An unbounded linear
 * average has no K to reach, so the result handed over by flush counts as
 * done. */
#include "analyzer.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dft_check.h"

struct vib_analyzer {
    vib_analyzer_config cfg;
    vib_spectrum *spectrum;
    vib_averager *averager;
    vib_peak_finder *peak_finder;
    vib_dft_check *checker;        /* NULL unless cfg.fftw_check */

    size_t n, hop, lines;
    double df;
    double *block;                 /* n samples; the first fill are valid */
    size_t fill;
    double *power;                 /* lines: the block's power-domain spectrum */
    double *values;                /* lines: a result in the configured scaling */
    vib_peak peaks[VIB_MAX_PEAKS];

    uint64_t block_start;          /* stream index of block[0] */
    uint64_t bad_end;              /* one past the last non-finite sample seen */
    bool group_open;               /* blocks have been added since the last result/reset */
    uint64_t group_first;          /* start of the first block in the current span */
    uint64_t last_end;             /* end of the last block averaged */
    unsigned unreported;           /* blocks added but not yet handed to a callback */

    vib_analyzer_stats stats;
};

static bool span_since_reset(const vib_avg_spec *a)
{
    return a->mode == VIB_AVG_EXP || (a->mode == VIB_AVG_LINEAR && a->k == 0);
}

static int check_config(const vib_analyzer_config *cfg, vib_error *err)
{
    if (!(cfg->overlap >= 0.0 && cfg->overlap < 1.0))
        return vib_fail(err, VIB_EINVAL, "overlap %g outside [0, 1)", cfg->overlap);
    if (cfg->peaks > VIB_MAX_PEAKS)
        return vib_fail(err, VIB_ERANGE, "peaks %zu: at most %d", cfg->peaks, VIB_MAX_PEAKS);
    if (!(cfg->peak_floor_rel >= 0.0 && cfg->peak_floor_rel <= 1.0))
        return vib_fail(err, VIB_EINVAL, "peak floor %g outside [0, 1]", cfg->peak_floor_rel);
    return VIB_OK;
}

vib_analyzer *vib_analyzer_create(const vib_analyzer_config *cfg, vib_error *err)
{
    if (check_config(cfg, err) != VIB_OK)
        return NULL;
    vib_analyzer *an = calloc(1, sizeof *an);
    if (!an) {
        vib_fail(err, VIB_ENOMEM, "out of memory for an analyzer");
        return NULL;
    }
    an->cfg = *cfg;
    an->spectrum = vib_spectrum_create(&cfg->spectrum, err);
    if (!an->spectrum)
        goto fail;
    an->n = cfg->spectrum.n;
    an->lines = vib_spectrum_lines(an->spectrum);
    an->df = vib_spectrum_df(an->spectrum);
    size_t shared = (size_t)llround(cfg->overlap * (double)an->n);
    an->hop = shared < an->n ? an->n - shared : 1;

    an->averager = vib_averager_create(an->lines, &cfg->average, err);
    if (!an->averager)
        goto fail;
    an->peak_finder = vib_peak_finder_create(vib_spectrum_window(an->spectrum), an->n,
                                             cfg->spectrum.scaling, err);
    if (!an->peak_finder)
        goto fail;
    if (cfg->fftw_check) {
        an->checker = vib_dft_check_create(an->n, err);
        if (!an->checker)
            goto fail;
    }
    an->block = malloc(an->n * sizeof *an->block);
    an->power = malloc(an->lines * sizeof *an->power);
    an->values = malloc(an->lines * sizeof *an->values);
    if (!an->block || !an->power || !an->values) {
        vib_fail(err, VIB_ENOMEM, "out of memory for analyzer buffers of %zu samples", an->n);
        goto fail;
    }
    return an;
fail:
    vib_analyzer_destroy(an);
    return NULL;
}

void vib_analyzer_destroy(vib_analyzer *an)
{
    if (!an)
        return;
    vib_spectrum_destroy(an->spectrum);
    vib_averager_destroy(an->averager);
    vib_peak_finder_destroy(an->peak_finder);
    if (an->checker)
        vib_dft_check_destroy(an->checker);
    free(an->block);
    free(an->power);
    free(an->values);
    free(an);
}

const vib_analyzer_config *vib_analyzer_config_of(const vib_analyzer *an) { return &an->cfg; }
const vib_spectrum *vib_analyzer_spectrum(const vib_analyzer *an) { return an->spectrum; }
size_t vib_analyzer_hop(const vib_analyzer *an) { return an->hop; }

static void report(vib_analyzer *an, const double *power, unsigned count, bool done,
                   vib_result_fn cb, void *ctx)
{
    vib_spectrum_values(an->spectrum, power, an->values);
    vib_analyzer_result res = {
        .values = an->values,
        .lines = an->lines,
        .df = an->df,
        .avg_count = count,
        .avg_done = done,
        .peaks = an->peaks,
        .first_sample = an->group_first,
        .end_sample = an->last_end,
    };
    res.npeaks = vib_peaks_find(an->peak_finder, an->values, an->lines, an->df,
                                an->cfg.peak_floor_rel, an->peaks, an->cfg.peaks);
    an->unreported = 0;
    an->stats.spectra++;
    if (cb)
        cb(ctx, &res);
}

static void verify_transform(vib_analyzer *an)
{
    const double *windowed, *a, *b;
    vib_spectrum_last(an->spectrum, &windowed, &a, &b);
    double rel = vib_dft_check_ls(an->checker, windowed, a, b);
    an->stats.dft_checked++;
    /* A NaN error must not hide behind fmax: it is the worst error there is. */
    if (!(rel <= an->stats.dft_max_rel_err))
        an->stats.dft_max_rel_err = isnan(rel) ? INFINITY : rel;
}

static void analyse_block(vib_analyzer *an, vib_result_fn cb, void *ctx)
{
    uint64_t start = an->block_start;
    if (an->bad_end > start) {
        an->stats.blocks_skipped_nonfinite++;
        return;
    }
    vib_spectrum_block(an->spectrum, an->block, an->power);
    if (an->checker && an->stats.blocks % an->cfg.fftw_check == 0)
        verify_transform(an);
    an->stats.blocks++;

    if (!an->group_open) {
        an->group_open = true;
        an->group_first = start;
    }
    an->last_end = start + an->n;
    an->unreported++;
    if (vib_averager_add(an->averager, an->power)) {
        unsigned count;
        const double *avg = vib_averager_result(an->averager, &count);
        report(an, avg, count, true, cb, ctx);
        if (!span_since_reset(&an->cfg.average))
            an->group_open = false;
    }
}

void vib_analyzer_push(vib_analyzer *an, const double *x, size_t count, size_t stride,
                       vib_result_fn cb, void *ctx)
{
    an->stats.samples_in += count;
    while (count > 0) {
        size_t take = an->n - an->fill;
        if (take > count)
            take = count;
        double *dst = an->block + an->fill;
        uint64_t pos = an->block_start + an->fill;
        for (size_t i = 0; i < take; i++) {
            double v = x[i * stride];
            dst[i] = v;
            if (!isfinite(v)) {
                an->stats.nonfinite_samples++;
                an->bad_end = pos + i + 1;
            }
        }
        x += take * stride;
        count -= take;
        an->fill += take;
        if (an->fill == an->n) {
            analyse_block(an, cb, ctx);
            memmove(an->block, an->block + an->hop, (an->n - an->hop) * sizeof *an->block);
            an->fill = an->n - an->hop;
            an->block_start += an->hop;
        }
    }
}

bool vib_analyzer_flush(vib_analyzer *an, vib_result_fn cb, void *ctx)
{
    if (an->unreported == 0)
        return false;
    unsigned count;
    const double *avg = vib_averager_result(an->averager, &count);
    if (count == 0)
        return false;
    bool unbounded = an->cfg.average.mode == VIB_AVG_LINEAR && an->cfg.average.k == 0;
    report(an, avg, count, unbounded, cb, ctx);
    return true;
}

void vib_analyzer_reset(vib_analyzer *an)
{
    vib_averager_reset(an->averager);
    an->group_open = false;
    an->unreported = 0;
}

void vib_analyzer_stats_get(const vib_analyzer *an, vib_analyzer_stats *out)
{
    *out = an->stats;
}
