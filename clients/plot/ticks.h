/* Axis ticks: "nice" linear steps (1, 2, 5 times a power of ten; Heckbert's
 * rule) and logarithmic ticks (decades major, 2..9 minor, thinned when the
 * range spans many decades), with their labels. */
#ifndef PLOT_TICKS_H
#define PLOT_TICKS_H

#include <stdbool.h>
#include <stddef.h>

#define PLOT_MAX_TICKS 128

typedef struct {
    double v;
    bool major;        /* labelled and gridded strongly */
} plot_tick;

/* The nice number near x > 0: rounded (round) or the next one up. */
double plot_nice_num(double x, bool round);

/* About target major ticks over [lo, hi] (lo < hi) at a nice step, and
 * unlabelled minor ticks between them; *step = the major step. */
size_t plot_ticks_linear(double lo, double hi, int target, plot_tick *out, size_t cap,
                         double *step);

/* Ticks over [lo, hi], 0 < lo < hi. */
size_t plot_ticks_log(double lo, double hi, plot_tick *out, size_t cap);

/* [lo, hi] widened to multiples of a nice step (about target ticks). */
void plot_nice_range(double *lo, double *hi, int target);

/* A tick's label: as few digits as the step needs ("0.25", "1000", "1e-06");
 * step 0 (log axes): the value on its own ("100", "1k" for >= 10000: "10k"). */
void plot_tick_label(double v, double step, char *buf, size_t len);

#endif
