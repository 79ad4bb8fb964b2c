#include "ingest_msg.h"

#include <math.h>
#include <string.h>

#include "msg_json.h"

/* The float decoders copy bit patterns: they need IEEE-754 binary32/64. */
_Static_assert(sizeof(float) == 4 && sizeof(double) == 8, "IEEE-754 float and double needed");

static const char *const format_names[] = {"f32le", "f64le", "i16le", "i32le"};
static const size_t format_sizes[] = {4, 8, 2, 4};

int vib_sample_format_parse(const char *text, vib_sample_format *out, vib_error *err)
{
    for (size_t i = 0; i < sizeof format_names / sizeof format_names[0]; i++)
        if (strcmp(text, format_names[i]) == 0) {
            *out = (vib_sample_format)i;
            return VIB_OK;
        }
    char q[40];
    vib_text_quote(text, strlen(text), q, sizeof q);
    return vib_fail(err, VIB_EINVAL, "format '%s' is not one of f32le, f64le, i16le, i32le", q);
}

const char *vib_sample_format_name(vib_sample_format f)
{
    return (unsigned)f <= VIB_SAMPLE_I32LE ? format_names[f] : "?";
}

size_t vib_sample_format_size(vib_sample_format f)
{
    return (unsigned)f <= VIB_SAMPLE_I32LE ? format_sizes[f] : 0;
}

int vib_ingest_frames_check(size_t nframes, vib_error *err)
{
    if (nframes != 2)
        return vib_fail(err, VIB_EINVAL,
                        "ingest message of %zu frame%s: expected 2 (JSON header, samples)",
                        nframes, nframes == 1 ? "" : "s");
    return VIB_OK;
}

static int wrong_type(vib_error *err, const char *key, const char *want, const json_t *v)
{
    return vib_fail(err, VIB_EINVAL, "%s: expected %s, got %s", key, want, vib_json_kind(v));
}

static int parse_names(json_t *hdr, vib_ingest_header *h, vib_error *err)
{
    json_t *one = json_object_get(hdr, "channel"), *many = json_object_get(hdr, "channels");
    if (one && many)
        return vib_fail(err, VIB_EINVAL, "both 'channel' and 'channels' given: use one");
    if (!one && !many)
        return vib_fail(err, VIB_EINVAL, "missing 'channel' (or 'channels' for interleaved samples)");
    if (one) {
        if (!json_is_string(one))
            return wrong_type(err, "channel", "a string", one);
        int rc = vib_channel_name_check("channel", json_string_value(one), json_string_length(one), err);
        if (rc)
            return rc;
        memcpy(h->channels[0], json_string_value(one), json_string_length(one) + 1);
        h->nchannels = 1;
        return VIB_OK;
    }
    if (!json_is_array(many))
        return wrong_type(err, "channels", "an array of strings", many);
    size_t n = json_array_size(many);
    if (n == 0)
        return vib_fail(err, VIB_EINVAL, "channels is an empty array: name at least one channel");
    if (n > VIB_INGEST_MAX_CHANNELS)
        return vib_fail(err, VIB_ERANGE, "channels has %zu names: at most %d allowed", n,
                        VIB_INGEST_MAX_CHANNELS);
    for (size_t i = 0; i < n; i++) {
        json_t *v = json_array_get(many, i);
        char what[24];
        snprintf(what, sizeof what, "channels[%zu]", i);
        if (!json_is_string(v))
            return wrong_type(err, what, "a string", v);
        int rc = vib_channel_name_check(what, json_string_value(v), json_string_length(v), err);
        if (rc)
            return rc;
        memcpy(h->channels[i], json_string_value(v), json_string_length(v) + 1);
        for (size_t j = 0; j < i; j++)
            if (strcmp(h->channels[j], h->channels[i]) == 0)
                return vib_fail(err, VIB_EINVAL, "channels[%zu] = '%s' repeats channels[%zu]", i,
                                h->channels[i], j);
    }
    h->nchannels = n;
    return VIB_OK;
}

static int parse_fs(json_t *hdr, vib_ingest_header *h, vib_error *err)
{
    json_t *v = json_object_get(hdr, "fs");
    if (!v)
        return vib_fail(err, VIB_EINVAL, "missing 'fs' (sampling rate in Hz)");
    if (!vib_json_to_double(v, &h->fs))
        return wrong_type(err, "fs", "a number (Hz)", v);
    if (!(h->fs > 0) || !isfinite(h->fs))
        return vib_fail(err, VIB_EINVAL, "fs = %.10g: must be a positive finite number", h->fs);
    if (h->fs > VIB_INGEST_FS_MAX)
        return vib_fail(err, VIB_ERANGE, "fs = %.10g: above the limit of %g Hz", h->fs,
                        VIB_INGEST_FS_MAX);
    return VIB_OK;
}

static int parse_format(json_t *hdr, vib_ingest_header *h, vib_error *err)
{
    json_t *v = json_object_get(hdr, "format");
    if (!v)
        return vib_fail(err, VIB_EINVAL, "missing 'format' (f32le, f64le, i16le or i32le)");
    if (!json_is_string(v))
        return wrong_type(err, "format", "a string", v);
    return vib_sample_format_parse(json_string_value(v), &h->format, err);
}

static int parse_optional(json_t *hdr, vib_ingest_header *h, vib_error *err)
{
    json_t *v;
    h->scale = 1.0;
    if ((v = json_object_get(hdr, "scale"))) {
        if (!vib_json_to_double(v, &h->scale))
            return wrong_type(err, "scale", "a number", v);
        /* 0 would silently turn every sample into 0. */
        if (h->scale == 0 || !isfinite(h->scale))
            return vib_fail(err, VIB_EINVAL, "scale = %.10g: must be a finite nonzero number",
                            h->scale);
    }
    h->unit[0] = '\0';
    if ((v = json_object_get(hdr, "unit"))) {
        if (!json_is_string(v))
            return wrong_type(err, "unit", "a string", v);
        const char *s = json_string_value(v);
        size_t len = json_string_length(v);
        char q[VIB_UNIT_MAX + 8];
        vib_text_quote(s, len, q, sizeof q);
        if (len > VIB_UNIT_MAX)
            return vib_fail(err, VIB_ERANGE, "unit = '%s' is %zu bytes long: at most %d allowed",
                            q, len, VIB_UNIT_MAX);
        for (size_t i = 0; i < len; i++)
            if ((unsigned char)s[i] < 0x20 || s[i] == 0x7F)
                return vib_fail(err, VIB_EINVAL, "unit = '%s': control character at byte %zu", q, i);
        memcpy(h->unit, s, len + 1);
    }
    h->has_seq = false;
    h->seq = 0;
    if ((v = json_object_get(hdr, "seq"))) {
        if (!json_is_integer(v))
            return wrong_type(err, "seq", "an integer", v);
        if (json_integer_value(v) < 0)
            return vib_fail(err, VIB_EINVAL, "seq = %lld: must be >= 0",
                            (long long)json_integer_value(v));
        h->seq = (uint64_t)json_integer_value(v);
        h->has_seq = true;
    }
    h->has_t0 = false;
    h->t0 = 0;
    if ((v = json_object_get(hdr, "t0"))) {
        if (!vib_json_to_double(v, &h->t0))
            return wrong_type(err, "t0", "a number (seconds)", v);
        h->has_t0 = true;
    }
    return VIB_OK;
}

int vib_ingest_header_parse(const void *json, size_t len, vib_ingest_header *out,
                            vib_error *err)
{
    json_t *hdr;
    memset(out, 0, sizeof *out);
    int rc = vib_json_parse_object(json, len, VIB_INGEST_HEADER_MAX, "ingest header", &hdr, err);
    if (rc)
        return rc;
    if (!(rc = parse_names(hdr, out, err)) && !(rc = parse_fs(hdr, out, err)) &&
        !(rc = parse_format(hdr, out, err)))
        rc = parse_optional(hdr, out, err);
    json_decref(hdr);
    return rc;
}

int vib_ingest_payload_check(const vib_ingest_header *h, size_t payload_len, size_t *frames,
                             vib_error *err)
{
    size_t size = vib_sample_format_size(h->format);
    if (size == 0 || h->nchannels == 0 || h->nchannels > VIB_INGEST_MAX_CHANNELS)
        return vib_fail(err, VIB_EINVAL, "ingest header not parsed (format %d, %zu channels)",
                        (int)h->format, h->nchannels);
    size_t frame = size * h->nchannels;
    if (payload_len == 0)
        return vib_fail(err, VIB_EDATA, "payload is empty: 0 samples");
    if (payload_len > VIB_INGEST_PAYLOAD_MAX)
        return vib_fail(err, VIB_ERANGE, "payload of %zu bytes exceeds the %u-byte limit",
                        payload_len, VIB_INGEST_PAYLOAD_MAX);
    if (payload_len % frame)
        return vib_fail(err, VIB_EDATA,
                        "payload of %zu bytes is not a whole number of %s samples for %zu "
                        "channel%s (%zu bytes per frame)",
                        payload_len, format_names[h->format], h->nchannels,
                        h->nchannels == 1 ? "" : "s", frame);
    if (frames)
        *frames = payload_len / frame;
    return VIB_OK;
}

/* Little-endian by arithmetic, so the host's byte order does not matter. */
static uint32_t le32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static double decode(vib_sample_format f, const unsigned char *p)
{
    switch (f) {
    case VIB_SAMPLE_F32LE: {
        uint32_t u = le32(p);
        float x;
        memcpy(&x, &u, sizeof x);
        return x;
    }
    case VIB_SAMPLE_F64LE: {
        uint64_t u = (uint64_t)le32(p) | (uint64_t)le32(p + 4) << 32;
        double x;
        memcpy(&x, &u, sizeof x);
        return x;
    }
    case VIB_SAMPLE_I16LE: {
        /* Two's complement by arithmetic: converting an out-of-range value
         * to a signed type is implementation-defined. */
        int32_t u = p[0] | p[1] << 8;
        return u >= 0x8000 ? u - 0x10000 : u;
    }
    default: {
        int64_t u = le32(p);
        return (double)(u >= 0x80000000 ? u - 0x100000000 : u);
    }
    }
}

int vib_ingest_convert(const vib_ingest_header *h, const void *payload, size_t payload_len,
                       size_t channel, size_t first, size_t count, double *out,
                       size_t *nonfinite, vib_error *err)
{
    size_t frames;
    if (nonfinite)
        *nonfinite = 0;
    int rc = vib_ingest_payload_check(h, payload_len, &frames, err);
    if (rc)
        return rc;
    if (channel >= h->nchannels)
        return vib_fail(err, VIB_EINVAL, "channel index %zu: the message has %zu channel%s",
                        channel, h->nchannels, h->nchannels == 1 ? "" : "s");
    if (first > frames || count > frames - first)
        return vib_fail(err, VIB_ERANGE, "samples %zu..%zu+%zu: the message has %zu per channel",
                        first, first, count, frames);
    size_t size = format_sizes[h->format], stride = size * h->nchannels;
    const unsigned char *p = (const unsigned char *)payload + first * stride + channel * size;
    size_t bad = 0;
    for (size_t i = 0; i < count; i++, p += stride) {
        out[i] = decode(h->format, p) * h->scale;
        bad += !isfinite(out[i]);
    }
    if (nonfinite)
        *nonfinite = bad;
    return VIB_OK;
}

vib_seq_verdict vib_seq_track(vib_seq_tracker *t, uint64_t seq, uint64_t *missing,
                              vib_error *err)
{
    vib_seq_verdict v;
    uint64_t lost = 0;
    if (!t->started)
        v = VIB_SEQ_FIRST;
    else if (seq == t->expected)
        v = VIB_SEQ_NEXT;
    else if (seq > t->expected) {
        v = VIB_SEQ_GAP;
        lost = seq - t->expected;
        vib_fail(err, VIB_EDATA, "seq %llu where %llu was expected: %llu message%s lost",
                 (unsigned long long)seq, (unsigned long long)t->expected,
                 (unsigned long long)lost, lost == 1 ? "" : "s");
    } else {
        v = VIB_SEQ_BACKWARDS;
        vib_fail(err, VIB_EDATA,
                 "seq %llu where %llu was expected: out of order (repeat or producer "
                 "restart); following on from %llu",
                 (unsigned long long)seq, (unsigned long long)t->expected,
                 (unsigned long long)seq);
    }
    t->started = true;
    t->expected = seq + 1;
    if (missing)
        *missing = lost;
    return v;
}
