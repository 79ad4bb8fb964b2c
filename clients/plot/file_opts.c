#include "plot/file_opts.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/numparse.h"

const char plot_file_opts_help[] =
    "  analysis (offline; as 'vibctl analyze', docs/analyze.md):\n"
    "  --channel I      plot channel I (0-based); repeatable; default every channel\n"
    "  --n N  --window W  --overlap F  --scaling S  --average MODE  --detrend D\n"
    "  --peaks K  --peak-floor F  --scale X[,X..]  --unit U[,U..]  --counts  --fftw-check K\n"
    "  --expect-hz F[,F..]  --sensor-bw-hz F  --aa-filter-hz F  --max-missing F\n"
    "                   declarations and thresholds for the diagnostics' badges\n"
    "  --decay-trigger X  --decay-max-s S  --damping-modes K  --damping-floor-db DB\n"
    "  --damping-min-r2 R   the damping detector's settings (plot damping FILE)\n";

void plot_file_opts_defaults(plot_file_opts *o)
{
    memset(o, 0, sizeof *o);
    o->an.spectrum.n = 4096;
    o->an.spectrum.window.kind = VIB_WINDOW_HANN;
    o->an.spectrum.scaling = VIB_SCALING_PSD;
    o->an.spectrum.detrend = VIB_DETREND_NONE;
    o->an.overlap = 0.5;
    o->an.average.mode = VIB_AVG_LINEAR;
    o->an.average.k = 0;
    o->an.peaks = 5;
    o->an.diagnostics = true;
    vib_diag_config_defaults(&o->an.diag);
    vib_damping_config_defaults(&o->damping);
}

static const char *const names[] = {
    "--channel", "--n", "--window", "--overlap", "--scaling", "--average", "--detrend",
    "--peaks", "--peak-floor", "--fftw-check", "--scale", "--unit", "--expect-hz",
    "--sensor-bw-hz", "--aa-filter-hz", "--max-missing", "--decay-trigger", "--decay-max-s",
    "--damping-modes", "--damping-floor-db", "--damping-min-r2",
};

bool plot_file_opt_known(const char *name)
{
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (!strcmp(name, names[i]))
            return true;
    return false;
}

static int positive(const char *name, const char *val, double *out, vib_error *err)
{
    if (vibc_parse_double(name, val, out, err))
        return err->code;
    if (!(*out > 0))
        return vib_fail(err, VIB_ERANGE, "%s %s: must be > 0", name, val);
    return VIB_OK;
}

static int expect_list(vib_diag_config *d, const char *val, vib_error *err)
{
    d->nexpect = 0;
    const char *p = val;
    while (1) {
        const char *comma = strchr(p, ',');
        size_t len = comma ? (size_t)(comma - p) : strlen(p);
        char one[64];
        if (len == 0 || len >= sizeof one)
            return vib_fail(err, VIB_EINVAL, "--expect-hz '%s': expected F[,F...] in Hz", val);
        if (d->nexpect == VIB_DIAG_MAX_EXPECT)
            return vib_fail(err, VIB_ERANGE, "--expect-hz '%s': more than %d frequencies", val,
                            VIB_DIAG_MAX_EXPECT);
        memcpy(one, p, len);
        one[len] = 0;
        if (positive("--expect-hz", one, &d->expect_hz[d->nexpect], err))
            return err->code;
        d->nexpect++;
        if (!comma)
            return VIB_OK;
        p = comma + 1;
    }
}

int plot_file_opt(plot_file_opts *o, const char *name, const char *val, vib_error *err)
{
    size_t v;
    double x;
    vib_analyzer_config *an = &o->an;
    if (!plot_file_opt_known(name))
        return 0;
    if (!strcmp(name, "--channel")) {
        if (vibc_parse_size("--channel", val, 0, 65535, &v, err))
            return err->code;
        if (o->nchannels == PLOT_MAX_CHANNELS)
            return vib_fail(err, VIB_ERANGE, "more than %d --channel options", PLOT_MAX_CHANNELS);
        o->channels[o->nchannels++] = (unsigned)v;
    } else if (!strcmp(name, "--n")) {
        if (vibc_parse_size("--n", val, 2, VIB_DFT_MAX_N, &an->spectrum.n, err))
            return err->code;
    } else if (!strcmp(name, "--window")) {
        if (vib_window_parse(val, &an->spectrum.window, err))
            return err->code;
    } else if (!strcmp(name, "--overlap")) {
        if (vibc_parse_double("--overlap", val, &an->overlap, err))
            return err->code;
        if (!(an->overlap >= 0 && an->overlap < 1))
            return vib_fail(err, VIB_ERANGE, "--overlap %s: outside [0, 1)", val);
    } else if (!strcmp(name, "--scaling")) {
        if (vib_scaling_parse(val, &an->spectrum.scaling, err))
            return err->code;
    } else if (!strcmp(name, "--average")) {
        if (vib_avg_parse(val, &an->average, err))
            return err->code;
    } else if (!strcmp(name, "--detrend")) {
        if (vib_detrend_parse(val, &an->spectrum.detrend, err))
            return err->code;
    } else if (!strcmp(name, "--peaks")) {
        if (vibc_parse_size("--peaks", val, 0, VIB_MAX_PEAKS, &an->peaks, err))
            return err->code;
    } else if (!strcmp(name, "--peak-floor")) {
        if (vibc_parse_double("--peak-floor", val, &an->peak_floor_rel, err))
            return err->code;
        if (!(an->peak_floor_rel >= 0 && an->peak_floor_rel <= 1))
            return vib_fail(err, VIB_ERANGE, "--peak-floor %s: outside [0, 1]", val);
    } else if (!strcmp(name, "--fftw-check")) {
        if (vibc_parse_size("--fftw-check", val, 0, 1000000000, &v, err))
            return err->code;
        an->fftw_check = (unsigned)v;
    } else if (!strcmp(name, "--scale")) {
        o->scale_text = val;
    } else if (!strcmp(name, "--unit")) {
        o->unit_text = val;
    } else if (!strcmp(name, "--expect-hz")) {
        if (expect_list(&an->diag, val, err))
            return err->code;
    } else if (!strcmp(name, "--sensor-bw-hz")) {
        if (positive(name, val, &an->diag.sensor_bw_hz, err))
            return err->code;
    } else if (!strcmp(name, "--aa-filter-hz")) {
        if (positive(name, val, &an->diag.aa_filter_hz, err))
            return err->code;
    } else if (!strcmp(name, "--max-missing")) {
        if (vibc_parse_double(name, val, &an->diag.max_missing, err))
            return err->code;
        if (!(an->diag.max_missing >= 0 && an->diag.max_missing <= 1))
            return vib_fail(err, VIB_ERANGE, "--max-missing %s: outside [0, 1]", val);
    } else if (!strcmp(name, "--decay-trigger")) {
        if (positive(name, val, &o->damping.decay_trigger, err))
            return err->code;
    } else if (!strcmp(name, "--decay-max-s")) {
        if (positive(name, val, &o->damping.decay_max_s, err))
            return err->code;
    } else if (!strcmp(name, "--damping-modes")) {
        if (vibc_parse_size(name, val, 1, VIB_DAMPING_MAX_MODES, &o->damping.max_modes, err))
            return err->code;
    } else if (!strcmp(name, "--damping-floor-db")) {
        if (positive(name, val, &o->damping.mode_floor_db, err))
            return err->code;
    } else if (!strcmp(name, "--damping-min-r2")) {
        if (vibc_parse_double(name, val, &x, err))
            return err->code;
        if (!(x >= 0 && x <= 1))
            return vib_fail(err, VIB_ERANGE, "--damping-min-r2 %s: outside [0, 1]", val);
        o->damping.min_r2 = x;
    }
    return 1;
}

int plot_list_entry(const char *opt, const char *list, unsigned channels, unsigned ch,
                    char *out, size_t len, vib_error *err)
{
    unsigned entries = 1;
    for (const char *p = list; *p; p++)
        entries += *p == ',';
    if (entries != 1 && entries != channels)
        return vib_fail(err, VIB_EINVAL, "%s '%s': %u entries for %u channels", opt, list,
                        entries, channels);
    const char *start = list;
    for (unsigned i = 0; entries > 1 && i < ch; i++)
        start = strchr(start, ',') + 1;
    const char *end = strchr(start, ',');
    size_t n = end ? (size_t)(end - start) : strlen(start);
    if (n >= len)
        return vib_fail(err, VIB_EINVAL, "%s '%s': an entry longer than %zu characters", opt,
                        list, len - 1);
    memcpy(out, start, n);
    out[n] = 0;
    return VIB_OK;
}
