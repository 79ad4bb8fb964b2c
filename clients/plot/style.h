/* The plots' look in one place: colours (r, g, b in 0..1), font sizes and
 * line widths.  The marker colour is also written to the layout JSON, so
 * that tests find the peak markers in the pixels. */
#ifndef PLOT_STYLE_H
#define PLOT_STYLE_H

typedef struct {
    double r, g, b;
} plot_rgb;

#define PLOT_FONT "sans-serif"

static const plot_rgb PLOT_INK = {0.13, 0.13, 0.15};        /* text, axes */
static const plot_rgb PLOT_MUTED = {0.40, 0.42, 0.46};      /* secondary text */
static const plot_rgb PLOT_GRID = {0.88, 0.89, 0.91};       /* major grid */
static const plot_rgb PLOT_GRID_MINOR = {0.95, 0.95, 0.96};
static const plot_rgb PLOT_TRACE = {0.12, 0.35, 0.64};      /* the spectrum */
static const plot_rgb PLOT_MARKER = {0.84, 0.15, 0.16};     /* peak markers: pure enough to find */
static const plot_rgb PLOT_FIT = {0.89, 0.45, 0.05};        /* fitted envelopes */
static const plot_rgb PLOT_SIGNAL = {0.45, 0.55, 0.68};     /* raw signals */
static const plot_rgb PLOT_RISK_POSSIBLE = {0.93, 0.62, 0.05};
static const plot_rgb PLOT_RISK_LIKELY = {0.80, 0.10, 0.12};

#define PLOT_FONT_TITLE 16.0
#define PLOT_FONT_LABEL 13.0
#define PLOT_FONT_TICK 11.5
#define PLOT_FONT_SMALL 11.0

#endif
