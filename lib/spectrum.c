/* One block's calibrated spectrum through the own least-squares DFT.
 *
 * With c_k = sqrt(a_k^2 + b_k^2) the least-squares amplitude of line k, the
 * windowed tone's amplitude is c_k N/S1 on every line: at DC and Nyquist the
 * least-squares factor 1/N (instead of 2/N) already accounts for the missing
 * negative-frequency twin.  Every scaling follows from that one number:
 *   amplitude^2 = c^2 (N/S1)^2
 *   rms^2       = amplitude^2 / 2 inside, amplitude^2 at DC and Nyquist
 *   power       = rms^2  (= welch 'spectrum': |X|^2/S1^2, doubled inside)
 *   psd         = rms^2 S1^2 / (fs S2)  (= welch 'density': |X|^2/(fs S2), doubled)
 * so the power domain is c^2 times a constant that only depends on whether
 * the line is inside or at an edge. */
#include "spectrum.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *scaling_names[] = {"amplitude", "rms", "power", "psd", "asd"};

int vib_scaling_parse(const char *text, vib_scaling *out, vib_error *err)
{
    if (!text)
        return vib_fail(err, VIB_EINVAL, "scaling: no text given");
    for (int s = VIB_SCALING_AMPLITUDE; s <= VIB_SCALING_ASD; s++) {
        if (!strcmp(text, scaling_names[s])) {
            *out = (vib_scaling)s;
            return VIB_OK;
        }
    }
    return vib_fail(err, VIB_EINVAL,
                    "unknown scaling '%s' (amplitude, rms, power, psd, asd)", text);
}

const char *vib_scaling_name(vib_scaling s)
{
    return (unsigned)s <= VIB_SCALING_ASD ? scaling_names[s] : "?";
}

/* A compound unit ("m/s^2") must be bracketed before it is squared or divided. */
static int is_compound(const char *u)
{
    return strpbrk(u, "/*^ .") != NULL;
}

int vib_scaling_unit(vib_scaling s, const char *unit, char *out, size_t len)
{
    if (!out || len == 0)
        return VIB_ERANGE;
    out[0] = '\0';
    if ((unsigned)s > VIB_SCALING_ASD)
        return VIB_EINVAL;
    const char *u = unit ? unit : "";
    int wrote;
    if (!u[0]) {
        /* Dimensionless samples: the number 1 stands in where a unit is
         * squared or divided, nothing where it would stand alone. */
        static const char *bare[] = {"", "rms", "1", "1/Hz", "1/sqrt(Hz)"};
        wrote = snprintf(out, len, "%s", bare[s]);
    } else {
        const char *lp = is_compound(u) ? "(" : "", *rp = is_compound(u) ? ")" : "";
        switch (s) {
        case VIB_SCALING_AMPLITUDE: wrote = snprintf(out, len, "%s", u); break;
        case VIB_SCALING_RMS: wrote = snprintf(out, len, "%s rms", u); break;
        case VIB_SCALING_POWER: wrote = snprintf(out, len, "%s%s%s^2", lp, u, rp); break;
        case VIB_SCALING_PSD: wrote = snprintf(out, len, "%s%s%s^2/Hz", lp, u, rp); break;
        default: wrote = snprintf(out, len, "%s%s%s/sqrt(Hz)", lp, u, rp); break;
        }
    }
    return (wrote < 0 || (size_t)wrote >= len) ? VIB_ERANGE : VIB_OK;
}

struct vib_spectrum {
    vib_spectrum_config cfg;
    size_t lines;
    double df;
    vib_dft *plan;
    vib_window_props props;
    double *window;    /* n */
    double *work;      /* n: detrended, windowed block */
    double *a, *b;     /* lines each */
    double scale_inside, scale_edge;  /* c_k^2 -> power domain */
};

void vib_spectrum_destroy(vib_spectrum *sp)
{
    if (!sp)
        return;
    vib_dft_destroy(sp->plan);
    free(sp->window);
    free(sp->work);
    free(sp->a);
    free(sp->b);
    free(sp);
}

vib_spectrum *vib_spectrum_create(const vib_spectrum_config *cfg, vib_error *err)
{
    if (!cfg) {
        vib_fail(err, VIB_EINVAL, "spectrum: no configuration given");
        return NULL;
    }
    if (cfg->n < 2 || cfg->n > VIB_DFT_MAX_N) {
        vib_fail(err, VIB_ERANGE, "spectrum block length %zu outside 2..%zu", cfg->n,
                 (size_t)VIB_DFT_MAX_N);
        return NULL;
    }
    if (!(cfg->fs > 0) || !isfinite(cfg->fs)) {
        vib_fail(err, VIB_EINVAL, "spectrum sampling rate %g Hz is not a positive finite number",
                 cfg->fs);
        return NULL;
    }
    if ((unsigned)cfg->scaling > VIB_SCALING_ASD) {
        vib_fail(err, VIB_EINVAL, "spectrum scaling %d unknown", (int)cfg->scaling);
        return NULL;
    }
    if ((unsigned)cfg->detrend > VIB_DETREND_LINEAR) {
        vib_fail(err, VIB_EINVAL, "spectrum detrend %d unknown", (int)cfg->detrend);
        return NULL;
    }
    size_t n = cfg->n;
    vib_spectrum *sp = calloc(1, sizeof *sp);
    if (!sp) {
        vib_fail(err, VIB_ENOMEM, "out of memory for a spectrum of %zu samples", n);
        return NULL;
    }
    sp->cfg = *cfg;
    sp->lines = n / 2 + 1;
    sp->df = cfg->fs / (double)n;
    sp->window = malloc(n * sizeof *sp->window);
    sp->work = malloc(n * sizeof *sp->work);
    sp->a = malloc(sp->lines * sizeof *sp->a);
    sp->b = malloc(sp->lines * sizeof *sp->b);
    if (!sp->window || !sp->work || !sp->a || !sp->b) {
        vib_fail(err, VIB_ENOMEM, "out of memory for a spectrum of %zu samples", n);
        vib_spectrum_destroy(sp);
        return NULL;
    }
    sp->plan = vib_dft_create(n, err);
    if (!sp->plan || vib_window_fill(&cfg->window, n, sp->window, err) != VIB_OK ||
        vib_window_props_compute(sp->window, n, &sp->props, err) != VIB_OK) {
        vib_spectrum_destroy(sp);
        return NULL;
    }
    double s1 = sp->props.s1, s2 = sp->props.s2;
    if (!(s1 > 0) || !(s2 > 0) || !isfinite(s1) || !isfinite(s2)) {
        vib_fail(err, VIB_EINVAL, "window '%s' of %zu samples has sum %g, sum of squares %g: "
                 "both must be positive", vib_window_kind_name(cfg->window.kind), n, s1, s2);
        vib_spectrum_destroy(sp);
        return NULL;
    }
    double amp2 = ((double)n / s1) * ((double)n / s1);
    switch (cfg->scaling) {
    case VIB_SCALING_AMPLITUDE:
        sp->scale_inside = sp->scale_edge = amp2;
        break;
    case VIB_SCALING_RMS:
    case VIB_SCALING_POWER:
        sp->scale_inside = amp2 / 2;
        sp->scale_edge = amp2;
        break;
    default: /* psd, asd */
        sp->scale_inside = (double)n * (double)n / (2 * cfg->fs * s2);
        sp->scale_edge = (double)n * (double)n / (cfg->fs * s2);
        break;
    }
    return sp;
}

const vib_spectrum_config *vib_spectrum_config_of(const vib_spectrum *sp) { return &sp->cfg; }
size_t vib_spectrum_lines(const vib_spectrum *sp) { return sp->lines; }
double vib_spectrum_df(const vib_spectrum *sp) { return sp->df; }
const double *vib_spectrum_window(const vib_spectrum *sp) { return sp->window; }
const vib_window_props *vib_spectrum_window_props(const vib_spectrum *sp) { return &sp->props; }

void vib_spectrum_block(vib_spectrum *sp, const double *x, double *power)
{
    size_t n = sp->cfg.n;
    memcpy(sp->work, x, n * sizeof *x);
    vib_detrend_apply(sp->cfg.detrend, sp->work, n);
    for (size_t i = 0; i < n; i++)
        sp->work[i] *= sp->window[i];
    vib_dft_ls(sp->plan, sp->work, sp->a, sp->b);
    for (size_t k = 0; k < sp->lines; k++) {
        bool edge = k == 0 || 2 * k == n;
        double c2 = sp->a[k] * sp->a[k] + sp->b[k] * sp->b[k];
        power[k] = c2 * (edge ? sp->scale_edge : sp->scale_inside);
    }
}

void vib_spectrum_last(const vib_spectrum *sp, const double **windowed, const double **a,
                       const double **b)
{
    if (windowed)
        *windowed = sp->work;
    if (a)
        *a = sp->a;
    if (b)
        *b = sp->b;
}

void vib_spectrum_values(const vib_spectrum *sp, const double *power, double *values)
{
    bool root = sp->cfg.scaling == VIB_SCALING_AMPLITUDE || sp->cfg.scaling == VIB_SCALING_RMS ||
                sp->cfg.scaling == VIB_SCALING_ASD;
    for (size_t k = 0; k < sp->lines; k++)
        values[k] = root ? sqrt(power[k]) : power[k];
}
