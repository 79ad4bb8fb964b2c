/* An axis: a value range on a linear or logarithmic scale and the pixel
 * span it is drawn over.  plot_axis_map is the mapping the plots use and the
 * layout JSON (--emit-layout) states, so a test can predict where a value
 * lands: p = p0 + (p1 - p0) * (s(v) - s(min)) / (s(max) - s(min)), s = log10
 * on a log axis, else the identity. */
#ifndef PLOT_AXIS_H
#define PLOT_AXIS_H

#include <stdbool.h>

typedef struct {
    double min, max;       /* min < max; > 0 on a log axis */
    bool log;
    double p0, p1;         /* pixels where min and max land */
} plot_axis;

double plot_axis_map(const plot_axis *a, double v);
/* Whether v lies in [min, max] (and is > 0 on a log axis). */
bool plot_axis_contains(const plot_axis *a, double v);

#endif
