/* PLACEHOLDER (rectangular and hann only, props partial) until the window module lands. */
#include "window.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *names[VIB_WINDOW_COUNT] = {
    "rectangular", "hann", "hamming", "blackman", "blackmanharris",
    "nuttall", "flattop", "hft95", "exponential", "force",
};

const char *vib_window_kind_name(vib_window_kind kind)
{
    return (unsigned)kind < VIB_WINDOW_COUNT ? names[kind] : "?";
}

int vib_window_parse(const char *text, vib_window_spec *out, vib_error *err)
{
    memset(out, 0, sizeof *out);
    if (!strcmp(text, "boxcar") || !strcmp(text, "rectangular")) {
        out->kind = VIB_WINDOW_RECTANGULAR;
        return 0;
    }
    if (!strcmp(text, "hann")) {
        out->kind = VIB_WINDOW_HANN;
        return 0;
    }
    return vib_fail(err, VIB_EINVAL, "unknown window '%s'", text);
}

int vib_window_format(const vib_window_spec *spec, char *buf, size_t len)
{
    return snprintf(buf, len, "%s", vib_window_kind_name(spec->kind));
}

int vib_window_fill(const vib_window_spec *spec, size_t n, double *w, vib_error *err)
{
    double m = spec->symmetric ? (double)n - 1 : (double)n;
    for (size_t i = 0; i < n; i++)
        w[i] = spec->kind == VIB_WINDOW_HANN ? 0.5 - 0.5 * cos(2 * M_PI * i / m) : 1.0;
    (void)err;
    return 0;
}

int vib_window_props_compute(const double *w, size_t n, vib_window_props *p, vib_error *err)
{
    (void)err;
    memset(p, 0, sizeof *p);
    p->n = n;
    for (size_t i = 0; i < n; i++) {
        p->s1 += w[i];
        p->s2 += w[i] * w[i];
    }
    p->coherent_gain = p->s1 / n;
    p->nenbw_bins = n * p->s2 / (p->s1 * p->s1);
    p->amplitude_correction = n / p->s1;
    p->energy_correction = sqrt(n / p->s2);
    return 0;
}

double vib_window_enbw_hz(const vib_window_props *p, double fs)
{
    return p->nenbw_bins * fs / (double)p->n;
}

double vib_window_response(const double *w, size_t n, double bins)
{
    double sr = 0, si = 0, s1 = 0;
    for (size_t i = 0; i < n; i++) {
        double ph = 2 * M_PI * bins * (double)i / (double)n;
        sr += w[i] * cos(ph);
        si -= w[i] * sin(ph);
        s1 += w[i];
    }
    return sqrt(sr * sr + si * si) / s1;
}
