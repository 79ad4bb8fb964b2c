/* The ingest socket (PULL, bound on [daemon] ingest) as a source: each
 * message is a JSON header and the samples (docs/protocol.md), parsed by
 * lib/ingest_msg, converted in fixed-size chunks (no allocation per message
 * of ours) and pushed into the channels it names.  A bad message is counted,
 * its error kept for status and logged at a limited rate; it never affects
 * other messages or channels.  At most VIBD_INGEST_BATCH messages are taken
 * per loop turn, so queries are served while producers push at full speed.
 *
 * Time: a message's t0 (if given) sets the time of its first sample, so
 * t_start/t_end follow the producer's clock; without t0 a channel's time
 * starts at the receive time of its first message and runs on by sample
 * count (fs). */
#ifndef VIBD_INGEST_H
#define VIBD_INGEST_H

#include "source.h"

#define VIBD_INGEST_BATCH 64
#define VIBD_INGEST_CHUNK 4096   /* samples converted at a time */

vibd_source *vibd_ingest_create(void *zctx, const char *endpoint, vib_error *err);

#endif
