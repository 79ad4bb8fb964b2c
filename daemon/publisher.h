/* The PUB socket: spectra as "spectrum/<channel>", JSON header, float32
 * payload; the daemon's status as "status", JSON, empty payload (every PUB
 * message has three frames).  Sending never blocks: a subscriber that does
 * not read loses messages at its high-water mark (libzmq's PUB), nobody else
 * does.  Alerts and damping events go out as "alert/<channel>" and
 * "damping/<channel>", JSON header and empty payload.  The header is encoded into a buffer preallocated here, so
 * publishing a spectrum allocates nothing of ours. */
#ifndef VIBD_PUBLISHER_H
#define VIBD_PUBLISHER_H

#include <stddef.h>
#include <stdint.h>

#include <jansson.h>

#include "error.h"
#include "latency.h"
#include "spectrum_msg.h"

typedef struct vibd_publisher vibd_publisher;

/* Binds a PUB socket on endpoint (a zmq context of the caller). */
vibd_publisher *vibd_publisher_create(void *zctx, const char *endpoint, vib_error *err);
void vibd_publisher_destroy(vibd_publisher *p);

/* payload: 4 * h->lines bytes, already float32 little-endian.  0: sent
 * (zmq_send returned for every frame), -1: not sent (counted). */
int vibd_publisher_spectrum(vibd_publisher *p, const vib_spectrum_header *h,
                            const void *payload, size_t len);
void vibd_publisher_status(vibd_publisher *p, const json_t *status);
/* "<kind>/<channel>" (kind "alert" or "damping"), the JSON header, an empty
 * payload. */
void vibd_publisher_event(vibd_publisher *p, const char *kind, const char *channel,
                          const json_t *header);

typedef struct {
    uint64_t spectra, status, events, send_errors, encode_errors;
} vibd_publisher_stats;

void vibd_publisher_stats_get(const vibd_publisher *p, vibd_publisher_stats *out);

/* The daemon's latency record (latency.h): every channel's spectra whose
 * last sample came in an ingest message, from its receipt to the send. */
void vibd_publisher_latency_add(vibd_publisher *p, uint64_t us);
const vibd_latency *vibd_publisher_latency(const vibd_publisher *p);
const char *vibd_publisher_endpoint(const vibd_publisher *p);

/* The header buffer: the query server encodes into it too (same bytes). */
#define VIBD_HEADER_BUF 65536

#endif
