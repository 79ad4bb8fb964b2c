/* Progress of a long job on stderr, shown only when stderr is a terminal, so
 * that logs and pipes stay clean. */
#ifndef VIBC_PROGRESS_H
#define VIBC_PROGRESS_H

#include <stdbool.h>
#include <stdint.h>

typedef struct {
    bool shown;
    const char *label;
    uint64_t total;
    int last_percent;
} vibc_progress;

/* Shows nothing unless stderr is a terminal and total >= min_total. */
void vibc_progress_start(vibc_progress *p, const char *label, uint64_t total, uint64_t min_total);
void vibc_progress_update(vibc_progress *p, uint64_t done);
/* Erases the progress line. */
void vibc_progress_end(vibc_progress *p);

#endif
