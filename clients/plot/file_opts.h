/* The analysis options of an offline plot, spelled as `vibctl analyze`
 * spells them (docs/analyze.md), plus the declarations the diagnostics use
 * (--expect-hz, --sensor-bw-hz, --aa-filter-hz, --max-missing) and the
 * damping detector's settings (the config keys' names: --decay-trigger,
 * --decay-max-s, --damping-modes, --damping-floor-db, --damping-min-r2).
 * Defaults are analyze's: n 4096, hann, overlap 0.5, psd, linear average of
 * every block, 5 peaks; diagnostics on with vib_diag_config_defaults. */
#ifndef PLOT_FILE_OPTS_H
#define PLOT_FILE_OPTS_H

#include <stdbool.h>
#include <stddef.h>

#include "analyzer.h"
#include "damping.h"
#include "error.h"

#define PLOT_MAX_CHANNELS 16

typedef struct {
    vib_analyzer_config an;
    vib_damping_config damping;
    const char *scale_text;        /* "X" or "X,Y,..." per channel; NULL: 1 */
    const char *unit_text;         /* likewise; NULL: FS (counts with --counts) */
    bool counts;
    unsigned channels[PLOT_MAX_CHANNELS];
    size_t nchannels;              /* 0: every channel */
} plot_file_opts;

void plot_file_opts_defaults(plot_file_opts *o);

/* name (an option taking a value) with val: 1 applied, 0 not one of these
 * options, < 0 a bad value (err names option and value). */
int plot_file_opt(plot_file_opts *o, const char *name, const char *val, vib_error *err);

/* Whether name is one of these options taking a value. */
bool plot_file_opt_known(const char *name);

/* The entry for channel ch of a "a,b,c" list (one entry: for every
 * channel) into out. */
int plot_list_entry(const char *opt, const char *list, unsigned channels, unsigned ch,
                    char *out, size_t len, vib_error *err);

/* The help lines of these options. */
extern const char plot_file_opts_help[];

#endif
