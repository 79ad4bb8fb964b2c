/* vibctl analyze: the spectrum of a sound file, offline (docs/analyze.md).
 *
 * The file is streamed in chunks through one analyser per channel, exactly as
 * the daemon would; the reported result per channel is the last completed
 * average, or the partial one when none completed (unbounded linear: all
 * blocks; exp: the final state; none: the last block). */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analyzer.h"
#include "common/numparse.h"
#include "common/output.h"
#include "common/progress.h"
#include "sound_file.h"
#include "common/spectrum_report.h"
#include "vibctl.h"

#define CHUNK_FRAMES 16384
#define UNIT_LEN 64
/* Files shorter than this many frames finish before progress would help. */
#define PROGRESS_MIN_FRAMES (1u << 22)

typedef struct {
    const char *file;
    long channel;                  /* -1: all */
    vib_analyzer_config an;
    const char *scale_text;        /* NULL: 1 */
    const char *unit_text;         /* NULL: the default unit */
    vibc_format format;
    bool counts;
    bool all_lines;
} options;

typedef struct {
    unsigned index;
    double scale;
    char unit[UNIT_LEN];
    vib_analyzer *an;
    /* The result to report, copied from the callback. */
    double *values;
    vib_peak peaks[VIB_MAX_PEAKS];
    size_t npeaks;
    unsigned count;
    bool done, have;
    uint64_t first_sample, end_sample;
    vib_diagnostics diag;          /* the reported result's, when have_diag */
    bool have_diag;
} channel_job;

static void usage(FILE *out)
{
    fputs("usage: vibctl analyze FILE [options]\n"
          "  the spectrum of a sound file (WAV, FLAC, AIFF, ... anything libsndfile reads)\n\n"
          "  --channel I      analyse channel I only (0-based); default every channel\n"
          "  --n N            block length, 2..16777216 (default 4096)\n"
          "  --window W       rectangular|boxcar, hann, hamming, blackman, blackmanharris,\n"
          "                   nuttall, flattop, hft95, exponential[:F], force[:W]\n"
          "                   [,symmetric] (default hann)\n"
          "  --overlap F      fraction of a block shared with the next, [0, 1) (default 0.5)\n"
          "  --scaling S      amplitude, rms, power, psd, asd (default psd)\n"
          "  --average MODE   none, linear, linear:K, exp:K, peak:K (default linear: all blocks)\n"
          "  --detrend D      none, mean, linear (default none)\n"
          "  --peaks K        peaks to report, 0..64 (default 5)\n"
          "  --peak-floor F   ignore peaks below F times the largest value (default 0)\n"
          "  --scale X[,X..]  multiply samples by X (one per channel, or one for all)\n"
          "  --unit U[,U..]   the samples' unit after --scale (default FS, full scale;\n"
          "                   counts with --counts; none with --scale)\n"
          "  --counts         raw integer counts instead of samples normalised to +-1\n"
          "  --fftw-check K   verify one transform in K against FFTW (default 0: off)\n"
          "  --format F       json, csv or table (default json)\n"
          "  --spectrum       table format: list every line, not only the peaks\n"
          "  --help           this text\n"
          "diagnostics (docs/diagnostics.md; on by default):\n"
          "  --expect-hz F[,F...]  expected excitation frequencies, Hz (aliasing rule 1)\n"
          "  --sensor-bw-hz F  the sensor's bandwidth, Hz (aliasing rule 3)\n"
          "  --aa-filter-hz F  the anti-alias filter's cutoff, Hz (aliasing rule 3)\n"
          "  --alias-edge F   the top band starts at F fs/2 (default 0.8)\n"
          "  --alias-edge-ratio F  top-band power share above F: possible (default 0.05)\n"
          "  --alias-peak-rel F  aliasing peaks hold F times the largest line (default 0.001)\n"
          "  --leakage-possible F, --leakage-likely F  leakage score thresholds\n"
          "                   (default 0.01, 0.05)\n"
          "  --leakage-tone-rel F  a tone's line holds F times the median line (default 100)\n"
          "  --max-missing F  blocks missing more than this fraction are skipped (default 0.2)\n"
          "  --gap-energy-likely F  fitted blocks losing more window energy: likely (0.1)\n"
          "  --no-diagnostics don't evaluate them\n",
          out);
}

/* Exit statuses: 2 for a bad command line, 1 for a file or data problem. */
#define EXIT_USAGE 2
#define EXIT_DATA 1

static int fail(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static int fail(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("vibctl analyze: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    return EXIT_USAGE;
}

static void set_defaults(options *o)
{
    memset(o, 0, sizeof *o);
    o->channel = -1;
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
    o->format = VIBC_FORMAT_JSON;
}

/* "F[,F...]" -> the expected frequencies. */
static int parse_expect(const char *val, vib_diag_config *d, vib_error *err)
{
    d->nexpect = 0;
    const char *p = val;
    for (;;) {
        const char *end = strchr(p, ',');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        char text[64];
        if (len >= sizeof text)
            return vib_fail(err, VIB_EINVAL, "--expect-hz '%s': an entry longer than %zu "
                            "characters", val, sizeof text - 1);
        memcpy(text, p, len);
        text[len] = 0;
        if (d->nexpect >= VIB_DIAG_MAX_EXPECT)
            return vib_fail(err, VIB_ERANGE, "--expect-hz '%s': more than %d frequencies", val,
                            VIB_DIAG_MAX_EXPECT);
        double f;
        if (vibc_parse_double("--expect-hz", text, &f, err))
            return err->code;
        if (!(f > 0))
            return vib_fail(err, VIB_ERANGE, "--expect-hz %s: must be positive", text);
        d->expect_hz[d->nexpect++] = f;
        if (!end)
            return VIB_OK;
        p = end + 1;
    }
}

/* The diagnostics options that take one number: name -> field. */
static double *diag_field(vib_diag_config *d, const char *name)
{
    static const struct {
        const char *name;
        size_t offset;
    } fields[] = {
        {"--sensor-bw-hz", offsetof(vib_diag_config, sensor_bw_hz)},
        {"--aa-filter-hz", offsetof(vib_diag_config, aa_filter_hz)},
        {"--alias-edge", offsetof(vib_diag_config, alias_edge)},
        {"--alias-edge-ratio", offsetof(vib_diag_config, alias_edge_ratio)},
        {"--alias-peak-rel", offsetof(vib_diag_config, alias_peak_rel)},
        {"--leakage-possible", offsetof(vib_diag_config, leakage_possible)},
        {"--leakage-likely", offsetof(vib_diag_config, leakage_likely)},
        {"--leakage-tone-rel", offsetof(vib_diag_config, leakage_tone_rel)},
        {"--max-missing", offsetof(vib_diag_config, max_missing)},
        {"--gap-energy-likely", offsetof(vib_diag_config, gap_energy_likely)},
    };
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; i++)
        if (!strcmp(name, fields[i].name))
            return (double *)((char *)d + fields[i].offset);
    return NULL;
}

/* One option with its value; "--name value" and "--name=value" both work. */
static int apply_option(options *o, const char *name, const char *val, vib_error *err)
{
    size_t v;
    if (!strcmp(name, "--channel")) {
        if (vibc_parse_size("--channel", val, 0, 65535, &v, err))
            return err->code;
        o->channel = (long)v;
    } else if (!strcmp(name, "--n")) {
        if (vibc_parse_size("--n", val, 2, VIB_DFT_MAX_N, &o->an.spectrum.n, err))
            return err->code;
    } else if (!strcmp(name, "--window")) {
        if (vib_window_parse(val, &o->an.spectrum.window, err))
            return err->code;
    } else if (!strcmp(name, "--overlap")) {
        if (vibc_parse_double("--overlap", val, &o->an.overlap, err))
            return err->code;
        if (!(o->an.overlap >= 0 && o->an.overlap < 1))
            return vib_fail(err, VIB_ERANGE, "--overlap %s: outside [0, 1)", val);
    } else if (!strcmp(name, "--scaling")) {
        if (vib_scaling_parse(val, &o->an.spectrum.scaling, err))
            return err->code;
    } else if (!strcmp(name, "--average")) {
        if (vib_avg_parse(val, &o->an.average, err))
            return err->code;
    } else if (!strcmp(name, "--detrend")) {
        if (vib_detrend_parse(val, &o->an.spectrum.detrend, err))
            return err->code;
    } else if (!strcmp(name, "--peaks")) {
        if (vibc_parse_size("--peaks", val, 0, VIB_MAX_PEAKS, &o->an.peaks, err))
            return err->code;
    } else if (!strcmp(name, "--peak-floor")) {
        if (vibc_parse_double("--peak-floor", val, &o->an.peak_floor_rel, err))
            return err->code;
        if (!(o->an.peak_floor_rel >= 0 && o->an.peak_floor_rel <= 1))
            return vib_fail(err, VIB_ERANGE, "--peak-floor %s: outside [0, 1]", val);
    } else if (!strcmp(name, "--fftw-check")) {
        if (vibc_parse_size("--fftw-check", val, 0, 1000000000, &v, err))
            return err->code;
        o->an.fftw_check = (unsigned)v;
    } else if (!strcmp(name, "--scale")) {
        o->scale_text = val;
    } else if (!strcmp(name, "--unit")) {
        o->unit_text = val;
    } else if (!strcmp(name, "--format")) {
        if (vibc_format_parse(val, &o->format, err))
            return err->code;
    } else if (!strcmp(name, "--expect-hz")) {
        if (parse_expect(val, &o->an.diag, err))
            return err->code;
    } else if (diag_field(&o->an.diag, name)) {
        if (vibc_parse_double(name, val, diag_field(&o->an.diag, name), err))
            return err->code;
    } else {
        return vib_fail(err, VIB_EINVAL, "unknown option '%s' (try 'vibctl analyze --help')",
                        name);
    }
    return VIB_OK;
}

/* Returns -1 to go on, else the exit status. */
static int parse_args(int argc, char **argv, options *o)
{
    set_defaults(o);
    vib_error err = {0};
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        if (!strcmp(arg, "--help") || !strcmp(arg, "-h")) {
            usage(stdout);
            return 0;
        }
        if (!strcmp(arg, "--counts")) {
            o->counts = true;
            continue;
        }
        if (!strcmp(arg, "--spectrum")) {
            o->all_lines = true;
            continue;
        }
        if (!strcmp(arg, "--no-diagnostics")) {
            o->an.diagnostics = false;
            continue;
        }
        if (strncmp(arg, "--", 2) || !arg[2]) {
            if (o->file)
                return fail("more than one file given ('%s' and '%s')", o->file, arg);
            o->file = arg;
            continue;
        }
        char name[64];
        const char *eq = strchr(arg, '=');
        const char *val;
        if (eq) {
            snprintf(name, sizeof name, "%.*s", (int)(eq - arg), arg);
            val = eq + 1;
        } else {
            snprintf(name, sizeof name, "%s", arg);
            if (i + 1 >= argc)
                return fail("option %s needs a value", name);
            val = argv[++i];
        }
        if (apply_option(o, name, val, &err))
            return fail("%s", err.msg);
    }
    if (!o->file)
        return fail("no file given (usage: vibctl analyze FILE [options]; try --help)");
    if (vib_diag_config_check(&o->an.diag, &err))
        return fail("diagnostics option: %s", err.msg);
    return -1;
}

/* "a,b,c" -> the entry for channel ch: one entry applies to every channel. */
static int list_entry(const char *opt, const char *list, unsigned channels, unsigned ch,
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

static void keep_result(void *ctx, const vib_analyzer_result *res)
{
    channel_job *job = ctx;
    /* A partial average only stands in when nothing completed (docs/analyze.md). */
    if (job->have && job->done && !res->avg_done)
        return;
    memcpy(job->values, res->values, res->lines * sizeof *res->values);
    memcpy(job->peaks, res->peaks, res->npeaks * sizeof *res->peaks);
    job->npeaks = res->npeaks;
    job->count = res->avg_count;
    job->done = res->avg_done;
    job->have = true;
    job->first_sample = res->first_sample;
    job->end_sample = res->end_sample;
    job->have_diag = res->diag != NULL;
    if (res->diag)
        job->diag = *res->diag;
}

static int setup_job(channel_job *job, unsigned ch, const options *o,
                     const vib_sound_info *info, vib_error *err)
{
    job->index = ch;
    job->scale = 1.0;
    if (o->scale_text) {
        char text[UNIT_LEN];
        if (list_entry("--scale", o->scale_text, info->channels, ch, text, sizeof text, err) ||
            vibc_parse_double("--scale", text, &job->scale, err))
            return err->code;
    }
    if (o->unit_text) {
        if (list_entry("--unit", o->unit_text, info->channels, ch, job->unit, sizeof job->unit,
                       err))
            return err->code;
    } else {
        /* Once scaled, the samples are no longer in full scale or counts, and
         * only the user knows their unit. */
        const char *unit = o->scale_text ? "" : o->counts ? "counts" : "FS";
        snprintf(job->unit, sizeof job->unit, "%s", unit);
    }
    vib_analyzer_config cfg = o->an;
    cfg.spectrum.fs = info->fs;
    job->an = vib_analyzer_create(&cfg, err);
    if (!job->an)
        return err->code;
    job->values = calloc(vib_spectrum_lines(vib_analyzer_spectrum(job->an)), sizeof *job->values);
    if (!job->values)
        return vib_fail(err, VIB_ENOMEM, "out of memory for channel %u's spectrum", ch);
    return VIB_OK;
}

/* Streams the whole file through the analysers. */
static int run_file(vib_sound *snd, channel_job *jobs, unsigned njobs, const char *file,
                    vib_error *err)
{
    const vib_sound_info *info = vib_sound_info_of(snd);
    double *buf = malloc((size_t)CHUNK_FRAMES * info->channels * sizeof *buf);
    if (!buf)
        return vib_fail(err, VIB_ENOMEM, "%s: out of memory for a read buffer", file);
    vibc_progress progress;
    vibc_progress_start(&progress, file, info->frames, PROGRESS_MIN_FRAMES);
    uint64_t done = 0;
    long got;
    while ((got = vib_sound_read(snd, buf, CHUNK_FRAMES, err)) > 0) {
        for (unsigned j = 0; j < njobs; j++) {
            double *col = buf + jobs[j].index;
            if (jobs[j].scale != 1.0)
                for (long i = 0; i < got; i++)
                    col[(size_t)i * info->channels] *= jobs[j].scale;
            vib_analyzer_push(jobs[j].an, col, (size_t)got, info->channels, keep_result, &jobs[j]);
        }
        done += (uint64_t)got;
        vibc_progress_update(&progress, done);
    }
    vibc_progress_end(&progress);
    free(buf);
    if (got < 0)
        return (int)got;
    for (unsigned j = 0; j < njobs; j++)
        vib_analyzer_flush(jobs[j].an, keep_result, &jobs[j]);
    return VIB_OK;
}

/* Non-finite samples are reported on stderr; a channel with nothing left to
 * analyse is an error. */
static int check_nonfinite(const channel_job *jobs, unsigned njobs, const char *file,
                           vib_error *err)
{
    for (unsigned j = 0; j < njobs; j++) {
        vib_analyzer_stats s;
        vib_analyzer_stats_get(jobs[j].an, &s);
        if (s.blocks == 0)
            return vib_fail(err, VIB_EDATA,
                            "%s channel %u: every block misses more than max_missing of its "
                            "samples (%llu non-finite samples, %llu blocks skipped): nothing to "
                            "analyse",
                            file, jobs[j].index, (unsigned long long)s.nonfinite_samples,
                            (unsigned long long)s.blocks_skipped);
    }
    for (unsigned j = 0; j < njobs; j++) {
        vib_analyzer_stats s;
        vib_analyzer_stats_get(jobs[j].an, &s);
        if (s.nonfinite_samples)
            fprintf(stderr,
                    "vibctl analyze: warning: %s channel %u: %llu non-finite samples, "
                    "%llu blocks fitted over them, %llu blocks skipped\n",
                    file, jobs[j].index, (unsigned long long)s.nonfinite_samples,
                    (unsigned long long)s.blocks_gapped, (unsigned long long)s.blocks_skipped);
    }
    return VIB_OK;
}

typedef struct {
    char window[64], average[32], unit[UNIT_LEN * 2];
} report_text;

static void fill_report(vibc_spectrum_report *r, report_text *t, const channel_job *job,
                        const char *file)
{
    const vib_spectrum *sp = vib_analyzer_spectrum(job->an);
    const vib_spectrum_config *sc = vib_spectrum_config_of(sp);
    const vib_analyzer_config *ac = vib_analyzer_config_of(job->an);
    vib_window_format(&sc->window, t->window, sizeof t->window);
    vib_avg_format(&ac->average, t->average, sizeof t->average);
    vib_scaling_unit(sc->scaling, job->unit, t->unit, sizeof t->unit);
    *r = (vibc_spectrum_report){
        .source = file,
        .channel = job->index,
        .fs = sc->fs,
        .n = sc->n,
        .lines = vib_spectrum_lines(sp),
        .hop = vib_analyzer_hop(job->an),
        .df = vib_spectrum_df(sp),
        .enbw_hz = vib_window_enbw_hz(vib_spectrum_window_props(sp), sc->fs),
        .overlap = ac->overlap,
        .window = t->window,
        .scaling = vib_scaling_name(sc->scaling),
        .unit = t->unit,
        .channel_unit = job->unit,
        .detrend = vib_detrend_name(sc->detrend),
        .average_spec = t->average,
        .average_mode = vib_avg_mode_name(ac->average.mode),
        .average_count = job->count,
        .average_done = job->done,
        .values = job->values,
        .peaks = job->peaks,
        .npeaks = job->npeaks,
        .first_sample = job->first_sample,
        .end_sample = job->end_sample,
        .dft_checked = ac->fftw_check > 0,
        .diag = job->have_diag ? &job->diag : NULL,
    };
    vib_analyzer_stats_get(job->an, &r->stats);
}

static int print_reports(const channel_job *jobs, unsigned njobs, bool single,
                         const options *o, vib_error *err)
{
    vibc_spectrum_report *reports = calloc(njobs, sizeof *reports);
    report_text *texts = calloc(njobs, sizeof *texts);
    int rc = VIB_OK;
    if (!reports || !texts) {
        rc = vib_fail(err, VIB_ENOMEM, "out of memory for the output");
        goto out;
    }
    for (unsigned j = 0; j < njobs; j++)
        fill_report(&reports[j], &texts[j], &jobs[j], o->file);
    if (o->format == VIBC_FORMAT_JSON) {
        json_t *doc = single ? vibc_spectrum_json(&reports[0]) : json_array();
        for (unsigned j = 0; !single && doc && j < njobs; j++) {
            json_t *one = vibc_spectrum_json(&reports[j]);
            if (!one || json_array_append_new(doc, one)) {
                json_decref(doc);
                doc = NULL;
            }
        }
        rc = vibc_json_write(stdout, doc, err);
    } else if (o->format == VIBC_FORMAT_CSV) {
        vibc_spectrum_csv(stdout, reports, njobs);
    } else {
        for (unsigned j = 0; j < njobs; j++) {
            if (j)
                fputc('\n', stdout);
            vibc_spectrum_table(stdout, &reports[j], o->all_lines);
        }
    }
    if (rc == VIB_OK && (fflush(stdout) != 0 || ferror(stdout)))
        rc = vib_fail(err, VIB_EDATA, "cannot write the output");
out:
    free(reports);
    free(texts);
    return rc;
}

static int check_sizes(const options *o, const vib_sound_info *info, vib_error *err)
{
    if (info->frames == 0)
        return vib_fail(err, VIB_EDATA, "%s: no samples (0 frames)", o->file);
    if (o->channel >= 0 && (unsigned long)o->channel >= info->channels)
        return vib_fail(err, VIB_ERANGE, "--channel %ld: %s has %u channel%s (0..%u)",
                        o->channel, o->file, info->channels, info->channels == 1 ? "" : "s",
                        info->channels - 1);
    if (o->an.spectrum.n > info->frames)
        return vib_fail(err, VIB_ERANGE, "--n %zu: longer than %s (%llu frames)",
                        o->an.spectrum.n, o->file, (unsigned long long)info->frames);
    return VIB_OK;
}

int vibctl_analyze(int argc, char **argv)
{
    options o;
    int status = parse_args(argc, argv, &o);
    if (status >= 0)
        return status;

    vib_error err = {0};
    channel_job *jobs = NULL;
    unsigned njobs = 0;
    vib_sound *snd = vib_sound_open(o.file, o.counts, true, &err);
    if (!snd) {
        fprintf(stderr, "vibctl analyze: %s\n", err.msg);
        return EXIT_DATA;
    }
    const vib_sound_info *info = vib_sound_info_of(snd);
    int rc = check_sizes(&o, info, &err);
    if (rc == VIB_OK) {
        njobs = o.channel >= 0 ? 1 : info->channels;
        jobs = calloc(njobs, sizeof *jobs);
        if (!jobs)
            rc = vib_fail(&err, VIB_ENOMEM, "out of memory for %u channels", njobs);
    }
    for (unsigned j = 0; rc == VIB_OK && j < njobs; j++)
        rc = setup_job(&jobs[j], o.channel >= 0 ? (unsigned)o.channel : j, &o, info, &err);
    if (rc == VIB_OK)
        rc = run_file(snd, jobs, njobs, o.file, &err);
    if (rc == VIB_OK)
        rc = check_nonfinite(jobs, njobs, o.file, &err);
    if (rc == VIB_OK)
        /* An array only where there are several channels to tell apart. */
        rc = print_reports(jobs, njobs, o.channel >= 0 || info->channels == 1, &o, &err);

    status = 0;
    if (rc != VIB_OK) {
        fprintf(stderr, "vibctl analyze: %s\n", err.msg);
        status = EXIT_DATA;
    }
    for (unsigned j = 0; jobs && j < njobs; j++) {
        vib_analyzer_destroy(jobs[j].an);
        free(jobs[j].values);
    }
    free(jobs);
    vib_sound_close(snd);
    return status;
}
