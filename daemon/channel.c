#include "channel.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "log.h"
#include "msg_json.h"

const char *vibd_channel_state_name(vibd_channel_state s)
{
    static const char *names[] = {"waiting", "running", "error", "unsupported"};
    return (unsigned)s < 4 ? names[s] : "?";
}

static void free_history(vibd_channel *ch)
{
    free(ch->hist);
    free(ch->hist_payloads);
    ch->hist = NULL;
    ch->hist_payloads = NULL;
    ch->hist_cap = ch->hist_count = ch->hist_next = 0;
}

/* The ring: history slots of lines float32 each, in one block. */
static int alloc_history(vibd_channel *ch, vib_error *err)
{
    size_t lines = ch->analysis.n / 2 + 1;
    unsigned cap = ch->analysis.history ? ch->analysis.history : 1;
    vibd_spectrum_slot *hist = calloc(cap, sizeof *hist);
    uint8_t *pay = calloc(cap, lines * 4);
    if (!hist || !pay) {
        free(hist);
        free(pay);
        return vib_fail(err, VIB_ENOMEM, "channel %s: out of memory for a history of %u x %zu "
                        "lines", ch->name, cap, lines);
    }
    free_history(ch);
    ch->hist = hist;
    ch->hist_payloads = pay;
    ch->hist_cap = cap;
    ch->lines = lines;
    for (unsigned i = 0; i < cap; i++)
        hist[i].payload = pay + (size_t)i * lines * 4;
    return VIB_OK;
}

vibd_channel *vibd_channel_create(const char *name, const char *source, bool configured,
                                  const vibd_analysis *a, const char *unit, double fs,
                                  vib_error *err)
{
    vibd_channel *ch = calloc(1, sizeof *ch);
    if (!ch) {
        vib_fail(err, VIB_ENOMEM, "channel %s: out of memory", name);
        return NULL;
    }
    snprintf(ch->name, sizeof ch->name, "%s", name);
    snprintf(ch->source, sizeof ch->source, "%s", source);
    snprintf(ch->unit, sizeof ch->unit, "%s", unit ? unit : "");
    ch->configured = configured;
    ch->analysis = *a;
    ch->state = VIBD_CH_WAITING;
    if (alloc_history(ch, err)) {
        free(ch);
        return NULL;
    }
    if (fs > 0 && vibd_channel_set_stream(ch, fs, ch->unit, err)) {
        vibd_channel_destroy(ch);
        return NULL;
    }
    return ch;
}

void vibd_channel_destroy(vibd_channel *ch)
{
    if (!ch)
        return;
    vib_analyzer_destroy(ch->an);
    free_history(ch);
    free(ch);
}

static uint64_t analysed_now(const vibd_channel *ch)
{
    if (!ch->an)
        return 0;
    vib_analyzer_stats s;
    vib_analyzer_stats_get(ch->an, &s);
    uint64_t blocks = s.blocks + s.blocks_skipped_nonfinite;
    if (!blocks)
        return 0;
    /* Block k covers [k * hop, k * hop + n). */
    uint64_t end = (blocks - 1) * (uint64_t)vib_analyzer_hop(ch->an) + ch->analysis.n;
    return end < s.samples_in ? end : s.samples_in;
}

uint64_t vibd_channel_analysed(const vibd_channel *ch)
{
    return ch->c.analysed_before + analysed_now(ch);
}

uint64_t vibd_channel_pending(const vibd_channel *ch)
{
    if (!ch->an)
        return 0;
    vib_analyzer_stats s;
    vib_analyzer_stats_get(ch->an, &s);
    return s.samples_in - analysed_now(ch);
}

/* Retires the analyzer: its counters go into the totals, its pending samples
 * are dropped. */
static void retire_analyzer(vibd_channel *ch)
{
    if (!ch->an)
        return;
    vib_analyzer_stats s;
    vib_analyzer_stats_get(ch->an, &s);
    vib_analyzer_stats *b = &ch->c.before;
    b->samples_in += s.samples_in;
    b->blocks += s.blocks;
    b->blocks_skipped_nonfinite += s.blocks_skipped_nonfinite;
    b->nonfinite_samples += s.nonfinite_samples;
    b->spectra += s.spectra;
    b->dft_checked += s.dft_checked;
    if (s.dft_checked && !(s.dft_max_rel_err <= b->dft_max_rel_err))
        b->dft_max_rel_err = s.dft_max_rel_err;
    ch->c.analysed_before += analysed_now(ch);
    ch->c.dropped_restart += vibd_channel_pending(ch);
    vib_analyzer_destroy(ch->an);
    ch->an = NULL;
}

static int make_analyzer(vibd_channel *ch, double fs, vib_error *err)
{
    vib_analyzer_config ac;
    int rc = vibd_analysis_to_analyzer(&ch->analysis, fs, &ac, err);
    if (rc == VIB_OK) {
        ch->an = vib_analyzer_create(&ac, err);
        rc = ch->an ? VIB_OK : err->code;
    }
    if (rc) {
        ch->state = VIBD_CH_ERROR;
        vibd_channel_error(ch, "channel %s: no analysis at fs = %.17g: %s", ch->name, fs,
                           err->msg);
        return rc;
    }
    ch->fs = fs;
    ch->state = VIBD_CH_RUNNING;
    return VIB_OK;
}

int vibd_channel_set_stream(vibd_channel *ch, double fs, const char *unit, vib_error *err)
{
    bool same_unit = !strcmp(ch->unit, unit);
    if (ch->an && ch->fs == fs && same_unit)
        return VIB_OK;
    if (ch->an) {
        char what[160];
        if (ch->fs != fs)
            snprintf(what, sizeof what, "fs %.17g -> %.17g Hz", ch->fs, fs);
        else
            snprintf(what, sizeof what, "unit '%s' -> '%s'", ch->unit, unit);
        uint64_t pending = vibd_channel_pending(ch);
        snprintf(ch->last_restart, sizeof ch->last_restart,
                 "channel %s: %s: analysis restarted, %llu pending samples dropped", ch->name,
                 what, (unsigned long long)pending);
        vibd_log(VIBD_LOG_WARNING, "%s", ch->last_restart);
        ch->c.restarts++;
        retire_analyzer(ch);
        ch->have_origin = false;   /* a new stream: its own time base */
    }
    if (unit != ch->unit)   /* create passes the channel's own unit: no overlapping copy */
        snprintf(ch->unit, sizeof ch->unit, "%s", unit);
    if (ch->state == VIBD_CH_ERROR && ch->fs == fs && !ch->an)
        return vib_fail(err, VIB_EINVAL, "%s", ch->last_error);   /* failed before: no retry */
    ch->fs = fs;
    return make_analyzer(ch, fs, err);
}

int vibd_channel_reconfigure(vibd_channel *ch, const vibd_analysis *a, const char *why,
                             vib_error *err)
{
    uint64_t pending = vibd_channel_pending(ch);
    retire_analyzer(ch);
    bool new_lines = a->n != ch->analysis.n || a->history != ch->analysis.history;
    ch->analysis = *a;
    ch->c.restarts++;
    snprintf(ch->last_restart, sizeof ch->last_restart,
             "channel %s: %s: analysis restarted, %llu pending samples dropped", ch->name, why,
             (unsigned long long)pending);
    vibd_log(VIBD_LOG_INFO, "%s", ch->last_restart);
    if (new_lines) {
        int rc = alloc_history(ch, err);
        if (rc)
            return rc;
    }
    if (ch->state == VIBD_CH_UNSUPPORTED)
        return VIB_OK;
    ch->state = VIBD_CH_WAITING;
    ch->have_origin = false;
    return ch->fs > 0 ? make_analyzer(ch, ch->fs, err) : VIB_OK;
}

void vibd_channel_set_time(vibd_channel *ch, double t)
{
    if (!ch->an)
        return;
    vib_analyzer_stats s;
    vib_analyzer_stats_get(ch->an, &s);
    ch->t_origin = t - (double)s.samples_in / ch->fs;
    ch->have_origin = true;
}

static void on_result(void *ctx, const vib_analyzer_result *res)
{
    vibd_channel *ch = ctx;
    vibd_spectrum_slot *slot = &ch->hist[ch->hist_next];
    vib_error err;
    if (vib_spectrum_header_from_result(&slot->header, ch->an, res, ch->name, ch->unit, ch->seq,
                                        ch->t_origin, &err) ||
        vib_spectrum_payload_encode(res->values, res->lines, slot->payload, ch->lines * 4,
                                    &err)) {
        vibd_channel_error(ch, "channel %s: spectrum %llu not published: %s", ch->name,
                           (unsigned long long)ch->seq, err.msg);
        return;
    }
    ch->seq++;
    ch->hist_next = (ch->hist_next + 1) % ch->hist_cap;
    if (ch->hist_count < ch->hist_cap)
        ch->hist_count++;
    if (ch->pub)
        vibd_publisher_spectrum(ch->pub, &slot->header, slot->payload, res->lines * 4);
}

void vibd_channel_push(vibd_channel *ch, const double *x, size_t count, size_t stride,
                       vibd_publisher *pub)
{
    ch->c.samples_in += count;
    if (!ch->an) {
        ch->c.dropped_no_analyzer += count;
        return;
    }
    ch->pub = pub;
    vib_analyzer_push(ch->an, x, count, stride, on_result, ch);
    ch->pub = NULL;
}

void vibd_channel_drop_no_analyzer(vibd_channel *ch, uint64_t samples)
{
    ch->c.samples_in += samples;
    ch->c.dropped_no_analyzer += samples;
}

void vibd_channel_reset(vibd_channel *ch)
{
    if (ch->an)
        vib_analyzer_reset(ch->an);
}

void vibd_channel_error(vibd_channel *ch, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(ch->last_error, sizeof ch->last_error, fmt, ap);
    va_end(ap);
    ch->c.errors++;
}

unsigned vibd_channel_history_count(const vibd_channel *ch) { return ch->hist_count; }

const vibd_spectrum_slot *vibd_channel_history_at(const vibd_channel *ch, unsigned i)
{
    if (i >= ch->hist_count)
        return NULL;
    unsigned oldest = (ch->hist_next + ch->hist_cap - ch->hist_count) % ch->hist_cap;
    return &ch->hist[(oldest + i) % ch->hist_cap];
}

static int set_u64(json_t *o, const char *key, uint64_t v)
{
    return json_object_set_new(o, key, json_integer((json_int_t)v));
}

json_t *vibd_channel_list_json(const vibd_channel *ch)
{
    char window[64], avg[32];
    vib_window_format(&ch->analysis.window, window, sizeof window);
    vib_avg_format(&ch->analysis.average, avg, sizeof avg);
    json_t *o = json_object();
    if (!o)
        return NULL;
    int bad = json_object_set_new(o, "name", json_string(ch->name)) |
              json_object_set_new(o, "source", json_string(ch->source)) |
              json_object_set_new(o, "configured", json_boolean(ch->configured)) |
              json_object_set_new(o, "state", json_string(vibd_channel_state_name(ch->state))) |
              json_object_set_new(o, "fs", ch->fs > 0 ? vib_json_number(ch->fs) : json_null()) |
              json_object_set_new(o, "unit", json_string(ch->unit)) |
              set_u64(o, "n", ch->analysis.n) |
              json_object_set_new(o, "window", json_string(window)) |
              json_object_set_new(o, "scaling",
                                  json_string(vib_scaling_name(ch->analysis.scaling))) |
              json_object_set_new(o, "average", json_string(avg)) |
              set_u64(o, "history", ch->hist_cap) |
              set_u64(o, "spectra", ch->seq);
    if (bad) {
        json_decref(o);
        return NULL;
    }
    return o;
}

json_t *vibd_channel_status_json(const vibd_channel *ch)
{
    vib_analyzer_stats s = ch->c.before, now = {0};
    if (ch->an)
        vib_analyzer_stats_get(ch->an, &now);
    double max_err = s.dft_max_rel_err;
    if (now.dft_checked && !(now.dft_max_rel_err <= max_err))
        max_err = now.dft_max_rel_err;
    uint64_t checked = s.dft_checked + now.dft_checked;
    json_t *o = json_object(), *drop = json_object(), *dft = json_object();
    if (!o || !drop || !dft) {
        json_decref(o);
        json_decref(drop);
        json_decref(dft);
        return NULL;
    }
    int bad = set_u64(drop, "restart", ch->c.dropped_restart) |
              set_u64(drop, "no_analyzer", ch->c.dropped_no_analyzer);
    bad |= set_u64(dft, "checked", checked) |
           json_object_set_new(dft, "max_rel_err",
                               checked ? vib_json_number(max_err) : json_null());
    bad |= json_object_set_new(o, "name", json_string(ch->name)) |
           json_object_set_new(o, "source", json_string(ch->source)) |
           json_object_set_new(o, "state", json_string(vibd_channel_state_name(ch->state))) |
           json_object_set_new(o, "fs", ch->fs > 0 ? vib_json_number(ch->fs) : json_null()) |
           json_object_set_new(o, "unit", json_string(ch->unit)) |
           set_u64(o, "samples_in", ch->c.samples_in) |
           set_u64(o, "samples_analysed", vibd_channel_analysed(ch)) |
           set_u64(o, "samples_pending", vibd_channel_pending(ch)) |
           json_object_set_new(o, "dropped", drop) |
           set_u64(o, "messages", ch->c.messages) |
           set_u64(o, "blocks", s.blocks + now.blocks) |
           set_u64(o, "blocks_skipped_nonfinite",
                   s.blocks_skipped_nonfinite + now.blocks_skipped_nonfinite) |
           set_u64(o, "nonfinite_samples", s.nonfinite_samples + now.nonfinite_samples) |
           set_u64(o, "spectra", ch->seq) |
           set_u64(o, "seq_gaps", ch->c.seq_gaps) |
           set_u64(o, "messages_lost", ch->c.messages_lost) |
           set_u64(o, "seq_backwards", ch->c.seq_backwards) |
           set_u64(o, "restarts", ch->c.restarts) |
           json_object_set_new(o, "last_restart",
                               ch->last_restart[0] ? json_string(ch->last_restart)
                                                   : json_null()) |
           set_u64(o, "errors", ch->c.errors) |
           json_object_set_new(o, "last_error",
                               ch->last_error[0] ? json_string(ch->last_error) : json_null()) |
           json_object_set_new(o, "dft_check", dft);
    if (bad) {
        json_decref(o);
        return NULL;
    }
    return o;
}
