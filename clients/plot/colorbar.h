/* A vertical colour bar for a colour-mapped image: viridis from min (bottom)
 * to max (top), ticks and labels on its right, the label (with its unit)
 * written vertically beside them. */
#ifndef PLOT_COLORBAR_H
#define PLOT_COLORBAR_H

#include <cairo.h>
#include <jansson.h>

/* The bar fills (x, y, w, h); its labels need about 70 px to its right.
 * layout (may be NULL) gets "colorbar": {x, y, w, h, min, max, label}. */
void plot_colorbar_draw(cairo_t *cr, double x, double y, double w, double h, double min,
                        double max, const char *label, json_t *layout);

#endif
