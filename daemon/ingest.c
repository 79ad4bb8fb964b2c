#include "ingest.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "channels.h"
#include "clock.h"
#include "ingest_msg.h"
#include "log.h"
#include "zsock.h"

typedef struct {
    void *sock;
    char endpoint[VIBD_TEXT_SIZE];
    uint64_t messages, bad_messages, samples;
    uint64_t dropped_unknown_channel, dropped_refused;   /* samples */
    uint64_t seq_gaps, messages_lost, seq_backwards, nonfinite_samples;
    vibd_log_limit limit;
    vib_ingest_header h;                  /* of the message at hand */
    vibd_channel *targets[VIB_INGEST_MAX_CHANNELS];
    double chunk[VIBD_INGEST_CHUNK];
} ingest;

static size_t ingest_poll(vibd_source *s, zmq_pollitem_t *items, size_t max)
{
    ingest *in = s->impl;
    if (max < 1)
        return 0;
    items[0] = (zmq_pollitem_t){.socket = in->sock, .events = ZMQ_POLLIN};
    return 1;
}

static void peer_of(zmq_msg_t *m, char *out, size_t cap)
{
    const char *p = zmq_msg_gets(m, "Peer-Address");
    snprintf(out, cap, "%s", p ? p : "a local peer");
}

/* A bad message: counted, kept, logged at a limited rate. */
static void reject(vibd_source *s, const char *peer, const char *why)
{
    ingest *in = s->impl;
    in->bad_messages++;
    vibd_source_error(s, "ingest %s: message from %s: %s", in->endpoint, peer, why);
    vibd_log_limited(&in->limit, VIBD_LOG_WARNING, "%s", s->error);
}

/* One channel's samples out of the message, chunk by chunk. */
static void feed(vibd_source *s, vibd_channel *ch, size_t ci, const void *payload, size_t len,
                 size_t frames, double now, const vibd_sink *sink)
{
    ingest *in = s->impl;
    const vib_ingest_header *h = &in->h;
    vib_error err;
    ch->c.messages++;
    if (h->has_seq) {
        uint64_t missing = 0;
        vib_seq_verdict v = vib_seq_track(&ch->seq_track, h->seq, &missing, &err);
        if (v == VIB_SEQ_GAP) {
            ch->c.seq_gaps++;
            ch->c.messages_lost += missing;
            vibd_channel_error(ch, "channel %s: %s", ch->name, err.msg);
        } else if (v == VIB_SEQ_BACKWARDS) {
            ch->c.seq_backwards++;
            vibd_channel_error(ch, "channel %s: %s", ch->name, err.msg);
        }
    }
    if (vibd_channel_set_stream(ch, h->fs, h->unit, &err)) {
        vibd_channel_drop_no_analyzer(ch, frames);
        vibd_log_limited(&in->limit, VIBD_LOG_WARNING, "%s", ch->last_error);
        return;
    }
    if (h->has_t0)
        vibd_channel_set_time(ch, h->t0);
    else if (!ch->have_origin)
        vibd_channel_set_time(ch, now);
    size_t nonfinite_total = 0;
    for (size_t first = 0; first < frames; first += VIBD_INGEST_CHUNK) {
        size_t count = frames - first < VIBD_INGEST_CHUNK ? frames - first : VIBD_INGEST_CHUNK;
        size_t nonfinite = 0;
        if (vib_ingest_convert(h, payload, len, ci, first, count, in->chunk, &nonfinite, &err)) {
            /* Cannot happen after the payload check; counted if it does. */
            vibd_channel_drop_no_analyzer(ch, frames - first);
            vibd_channel_error(ch, "channel %s: %s", ch->name, err.msg);
            return;
        }
        nonfinite_total += nonfinite;
        vibd_channel_push(ch, in->chunk, count, 1, sink->pub);
    }
    if (nonfinite_total) {
        in->nonfinite_samples += nonfinite_total;
        vibd_channel_error(ch, "channel %s: %zu NaN/Inf samples in a message from ingest "
                           "(seq %lld): the blocks holding them are skipped", ch->name,
                           nonfinite_total, h->has_seq ? (long long)h->seq : -1LL);
        vibd_log_limited(&in->limit, VIBD_LOG_WARNING, "%s", ch->last_error);
    }
}

static void handle(vibd_source *s, zmq_msg_t *hdr, zmq_msg_t *pay, size_t nframes,
                   const vibd_sink *sink)
{
    ingest *in = s->impl;
    vib_ingest_header *h = &in->h;
    char peer[64];
    peer_of(hdr, peer, sizeof peer);
    vib_error err;
    size_t frames;
    if (vib_ingest_frames_check(nframes, &err) ||
        vib_ingest_header_parse(zmq_msg_data(hdr), zmq_msg_size(hdr), h, &err) ||
        vib_ingest_payload_check(h, zmq_msg_size(pay), &frames, &err)) {
        reject(s, peer, err.msg);
        return;
    }
    /* Every channel first: a message is taken whole or refused whole. */
    for (size_t i = 0; i < h->nchannels; i++) {
        in->targets[i] = vibd_channels_for_stream(sink->channels, h->channels[i], "ingest",
                                                  sink->cfg, &err);
        if (!in->targets[i]) {
            uint64_t lost = (uint64_t)frames * h->nchannels;
            if (sink->cfg->daemon.auto_channels)
                in->dropped_refused += lost;
            else
                in->dropped_unknown_channel += lost;
            char why[VIBD_TEXT_LEN];
            snprintf(why, sizeof why, "%s: %llu samples dropped", err.msg,
                     (unsigned long long)lost);
            reject(s, peer, why);
            return;
        }
    }
    in->messages++;
    in->samples += (uint64_t)frames * h->nchannels;
    if (h->has_seq) {
        /* Per daemon, judged on the first channel's stream. */
        vibd_channel *first = in->targets[0];
        vib_seq_tracker t = first->seq_track;
        uint64_t missing = 0;
        vib_seq_verdict v = vib_seq_track(&t, h->seq, &missing, NULL);
        in->seq_gaps += v == VIB_SEQ_GAP;
        in->messages_lost += missing;
        in->seq_backwards += v == VIB_SEQ_BACKWARDS;
    }
    double now = vibd_clock_unix();
    for (size_t i = 0; i < h->nchannels; i++)
        feed(s, in->targets[i], i, zmq_msg_data(pay), zmq_msg_size(pay), frames, now, sink);
}

static void ingest_ready(vibd_source *s, const zmq_pollitem_t *item, const vibd_sink *sink)
{
    ingest *in = s->impl;
    (void)item;
    for (int k = 0; k < VIBD_INGEST_BATCH; k++) {
        zmq_msg_t hdr, pay;
        zmq_msg_init(&hdr);
        zmq_msg_init(&pay);
        if (zmq_msg_recv(&hdr, in->sock, ZMQ_DONTWAIT) < 0) {
            zmq_msg_close(&hdr);
            zmq_msg_close(&pay);
            if (errno != EAGAIN && errno != EINTR)
                vibd_source_error(s, "ingest %s: receive: %s", in->endpoint,
                                  zmq_strerror(errno));
            return;
        }
        /* The rest of a multipart message is there already (atomic delivery);
         * frames beyond the second are counted and let go. */
        size_t nframes = 1;
        bool more = zmq_msg_more(&hdr);
        if (more) {
            more = false;
            if (zmq_msg_recv(&pay, in->sock, 0) >= 0) {
                nframes++;
                more = zmq_msg_more(&pay);
            }
        }
        while (more) {
            zmq_msg_t extra;
            zmq_msg_init(&extra);
            more = false;
            if (zmq_msg_recv(&extra, in->sock, 0) >= 0) {
                nframes++;
                more = zmq_msg_more(&extra);
            }
            zmq_msg_close(&extra);
        }
        handle(s, &hdr, &pay, nframes, sink);
        zmq_msg_close(&hdr);
        zmq_msg_close(&pay);
    }
}

static int ingest_status(const vibd_source *s, json_t *o)
{
    const ingest *in = s->impl;
    json_t *drop = json_object();
    if (!drop)
        return -1;
    int bad = json_object_set_new(drop, "unknown_channel",
                                  json_integer((json_int_t)in->dropped_unknown_channel)) |
              json_object_set_new(drop, "refused", json_integer((json_int_t)in->dropped_refused));
    bad |= json_object_set_new(o, "endpoint", json_string(in->endpoint)) |
           json_object_set_new(o, "messages", json_integer((json_int_t)in->messages)) |
           json_object_set_new(o, "bad_messages", json_integer((json_int_t)in->bad_messages)) |
           json_object_set_new(o, "samples_in", json_integer((json_int_t)in->samples)) |
           json_object_set_new(o, "dropped", drop) |
           json_object_set_new(o, "seq_gaps", json_integer((json_int_t)in->seq_gaps)) |
           json_object_set_new(o, "messages_lost", json_integer((json_int_t)in->messages_lost)) |
           json_object_set_new(o, "seq_backwards", json_integer((json_int_t)in->seq_backwards)) |
           json_object_set_new(o, "nonfinite_samples",
                               json_integer((json_int_t)in->nonfinite_samples));
    return bad ? -1 : 0;
}

static void ingest_destroy(vibd_source *s)
{
    ingest *in = s->impl;
    if (!in)
        return;
    vibd_zsock_close(in->sock);
    free(in);
}

static const vibd_source_ops ingest_ops = {
    .poll_items = ingest_poll, .ready = ingest_ready, .status = ingest_status,
    .destroy = ingest_destroy,
};

vibd_source *vibd_ingest_create(void *zctx, const char *endpoint, vib_error *err)
{
    vibd_source *s = calloc(1, sizeof *s);
    ingest *in = calloc(1, sizeof *in);
    if (!s || !in) {
        free(s);
        free(in);
        vib_fail(err, VIB_ENOMEM, "ingest %s: out of memory", endpoint);
        return NULL;
    }
    snprintf(in->endpoint, sizeof in->endpoint, "%s", endpoint);
    /* Frames beyond header + payload limits drop the connection in libzmq. */
    in->sock = vibd_zsock_bind(zctx, ZMQ_PULL, "ingest", endpoint,
                               (int64_t)VIB_INGEST_PAYLOAD_MAX, err);
    if (!in->sock) {
        free(s);
        free(in);
        return NULL;
    }
    snprintf(s->name, sizeof s->name, "ingest");
    s->type = "ingest";
    s->ops = &ingest_ops;
    s->impl = in;
    s->state = VIBD_SRC_RUNNING;
    return s;
}
