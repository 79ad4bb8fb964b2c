/* One block's calibrated one-sided spectrum: detrend, window, the own
 * least-squares DFT, scaling.
 *
 * lines = N/2 + 1, df = fs/N.  Scalings (unit strings from the channel's unit U):
 *   amplitude  peak amplitude of a sinusoid             U
 *   rms        RMS amplitude (linear spectrum)          U rms
 *   power      power spectrum, = scipy welch 'spectrum' U^2
 *   psd        power spectral density, = welch 'density' U^2/Hz
 *   asd        sqrt(psd)                                U/sqrt(Hz)
 * A block first yields its "power domain" values (what averaging adds up:
 * amplitude^2, rms^2, power, psd, psd); vib_spectrum_values maps those to the
 * scaling's values (square root for amplitude, rms, asd).  Averaging is thus
 * always of power, never of dB or of magnitudes.
 */
#ifndef VIB_SPECTRUM_H
#define VIB_SPECTRUM_H

#include <stddef.h>

#include "detrend.h"
#include "dft.h"
#include "error.h"
#include "window.h"

typedef enum {
    VIB_SCALING_AMPLITUDE,
    VIB_SCALING_RMS,
    VIB_SCALING_POWER,
    VIB_SCALING_PSD,
    VIB_SCALING_ASD
} vib_scaling;

int vib_scaling_parse(const char *text, vib_scaling *out, vib_error *err);
const char *vib_scaling_name(vib_scaling s);
/* The unit of values in this scaling for a channel measured in unit. */
int vib_scaling_unit(vib_scaling s, const char *unit, char *out, size_t len);

typedef struct {
    size_t n;                /* block length, 2 <= n <= VIB_DFT_MAX_N */
    double fs;               /* Hz, > 0 and finite */
    vib_window_spec window;
    vib_scaling scaling;
    vib_detrend detrend;
} vib_spectrum_config;

typedef struct vib_spectrum vib_spectrum;

vib_spectrum *vib_spectrum_create(const vib_spectrum_config *cfg, vib_error *err);
void vib_spectrum_destroy(vib_spectrum *sp);

const vib_spectrum_config *vib_spectrum_config_of(const vib_spectrum *sp);
size_t vib_spectrum_lines(const vib_spectrum *sp);
double vib_spectrum_df(const vib_spectrum *sp);
const double *vib_spectrum_window(const vib_spectrum *sp);          /* n samples */
const vib_window_props *vib_spectrum_window_props(const vib_spectrum *sp);

/* One block x[0..n-1] -> power[0..lines-1] in the power domain.  No allocation.
 * x is not modified. */
void vib_spectrum_block(vib_spectrum *sp, const double *x, double *power);

/* The last block's transform input (detrended, windowed; n values) and its
 * least-squares coefficients (lines values each), valid until the next block:
 * for the FFTW self-check and for diagnostics. */
void vib_spectrum_last(const vib_spectrum *sp, const double **windowed,
                       const double **a, const double **b);

/* Power domain -> values in the configured scaling.  power and values may be
 * the same array. */
void vib_spectrum_values(const vib_spectrum *sp, const double *power, double *values);

#endif
