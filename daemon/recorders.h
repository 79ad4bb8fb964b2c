/* The recordings the configuration asks for: one recorder per [channel] with
 * record = true and one per [source] with record = true (its channels, in
 * the order of their sections, as the columns of one file).  Kept in step
 * with the configuration at start and on SIGHUP: a recorder whose settings
 * and channels are unchanged keeps its file; the others are closed and new
 * ones made.  Each recorded channel points at its recorder (channel.h). */
#ifndef VIBD_RECORDERS_H
#define VIBD_RECORDERS_H

#include <jansson.h>

#include "channels.h"
#include "config.h"
#include "recorder.h"

#define VIBD_RECORDERS_MAX (VIBD_MAX_SOURCES + VIBD_MAX_CHANNELS)

typedef struct vibd_recorders vibd_recorders;

vibd_recorders *vibd_recorders_create(void);
void vibd_recorders_destroy(vibd_recorders *s);   /* every file finished */

/* After vibd_channels_apply: recorders made, kept or closed, and attached
 * to the channels of cfg (every channel's attachment set anew). */
void vibd_recorders_apply(vibd_recorders *s, const vibd_config *cfg, vibd_channels *channels);

/* Flushes when due (now: monotonic s). */
void vibd_recorders_tick(vibd_recorders *s, double now);

/* [{...}, ...] one per recorder (recorder.h); NULL when out of memory. */
json_t *vibd_recorders_status_json(const vibd_recorders *s);

#endif
