/* Data windows, and their properties measured from the samples themselves. */
#include "window.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dft.h"

#define MAX_COSINE_TERMS 5

static const char *const kind_names[VIB_WINDOW_COUNT] = {
    "rectangular", "hann", "hamming", "blackman", "blackmanharris",
    "nuttall", "flattop", "hft95", "exponential", "force",
};

/* Defaults documented in window.h. */
static const double EXPONENTIAL_DEFAULT_END = 0.01;
static const double FORCE_DEFAULT_WIDTH = 0.1;

const char *vib_window_kind_name(vib_window_kind kind)
{
    return (unsigned)kind < VIB_WINDOW_COUNT ? kind_names[kind] : "?";
}

static bool has_param(vib_window_kind kind)
{
    return kind == VIB_WINDOW_EXPONENTIAL || kind == VIB_WINDOW_FORCE;
}

/* Both parameters are fractions in (0, 1]: an end value of 0 or a gate of
 * zero width would make an all-zero (or undefined) window. */
static int check_param(vib_window_kind kind, double param, vib_error *err)
{
    if (!has_param(kind))
        return VIB_OK;
    if (!(param > 0 && param <= 1))
        return vib_fail(err, VIB_EINVAL, "%s window parameter %g outside (0, 1]",
                        kind_names[kind], param);
    return VIB_OK;
}

int vib_window_parse(const char *text, vib_window_spec *out, vib_error *err)
{
    if (!text || !out)
        return vib_fail(err, VIB_EINVAL, "window text or output is NULL");
    memset(out, 0, sizeof *out);

    size_t name_len = strcspn(text, ":,");
    char name[32];
    if (name_len == 0)
        return vib_fail(err, VIB_EINVAL, "missing window name in '%s'", text);
    if (name_len >= sizeof name)
        return vib_fail(err, VIB_EINVAL, "unknown window '%.*s...'", 24, text);
    memcpy(name, text, name_len);
    name[name_len] = '\0';

    int kind = -1;
    if (!strcmp(name, "boxcar"))
        kind = VIB_WINDOW_RECTANGULAR;
    for (int k = 0; k < VIB_WINDOW_COUNT && kind < 0; k++)
        if (!strcmp(name, kind_names[k]))
            kind = k;
    if (kind < 0)
        return vib_fail(err, VIB_EINVAL,
                        "unknown window '%s' (known: rectangular, boxcar, hann, hamming, "
                        "blackman, blackmanharris, nuttall, flattop, hft95, exponential, force)",
                        name);
    out->kind = (vib_window_kind)kind;
    if (kind == VIB_WINDOW_EXPONENTIAL)
        out->param = EXPONENTIAL_DEFAULT_END;
    else if (kind == VIB_WINDOW_FORCE)
        out->param = FORCE_DEFAULT_WIDTH;

    const char *rest = text + name_len;
    if (*rest == ':') {
        const char *value = rest + 1;
        size_t value_len = strcspn(value, ",");
        if (!has_param(out->kind))
            return vib_fail(err, VIB_EINVAL, "window '%s' takes no parameter (got '%.*s')",
                            name, (int)value_len, value);
        if (value_len == 0)
            return vib_fail(err, VIB_EINVAL, "window '%s': missing parameter after ':'", name);
        char *end;
        errno = 0;
        double param = strtod(value, &end);
        /* strtod skips leading blanks; a parameter with any is malformed. */
        if (end != value + value_len || isspace((unsigned char)value[0]) || errno == ERANGE ||
            !isfinite(param))
            return vib_fail(err, VIB_EINVAL, "window '%s': parameter '%.*s' is not a number",
                            name, (int)value_len, value);
        int rc = check_param(out->kind, param, err);
        if (rc)
            return rc;
        out->param = param;
        rest = value + value_len;
    }
    if (*rest == ',') {
        const char *mode = rest + 1;
        if (!strcmp(mode, "symmetric"))
            out->symmetric = true;
        else if (!strcmp(mode, "periodic"))
            out->symmetric = false;
        else
            return vib_fail(err, VIB_EINVAL,
                            "window '%s': unknown option '%s' (expected 'symmetric' or 'periodic')",
                            name, mode);
    }
    return VIB_OK;
}

int vib_window_format(const vib_window_spec *spec, char *buf, size_t len)
{
    const char *mode = spec->symmetric ? ",symmetric" : "";
    const char *name = vib_window_kind_name(spec->kind);
    if (!has_param(spec->kind))
        return snprintf(buf, len, "%s%s", name, mode);
    /* The shortest form that reads back as the same double. */
    char value[32];
    snprintf(value, sizeof value, "%.15g", spec->param);
    if (strtod(value, NULL) != spec->param)
        snprintf(value, sizeof value, "%.17g", spec->param);
    return snprintf(buf, len, "%s:%s%s", name, value, mode);
}

/* Coefficients a_k of w = sum_k (-1)^k a_k cos(2 pi k n / M), as scipy's
 * general_cosine takes them (scipy.signal.windows source, Heinzel 2002).
 * Returns the number of terms. */
static int cosine_terms(vib_window_kind kind, double a[MAX_COSINE_TERMS])
{
    switch (kind) {
    case VIB_WINDOW_HANN:
        a[0] = 0.5, a[1] = 1.0 - 0.5;
        return 2;
    case VIB_WINDOW_HAMMING:
        /* 1 - 0.54 as scipy computes it, not the literal 0.46. */
        a[0] = 0.54, a[1] = 1.0 - 0.54;
        return 2;
    case VIB_WINDOW_BLACKMAN:
        a[0] = 0.42, a[1] = 0.50, a[2] = 0.08;
        return 3;
    case VIB_WINDOW_BLACKMANHARRIS:
        a[0] = 0.35875, a[1] = 0.48829, a[2] = 0.14128, a[3] = 0.01168;
        return 4;
    case VIB_WINDOW_NUTTALL:
        a[0] = 0.3635819, a[1] = 0.4891775, a[2] = 0.1365995, a[3] = 0.0106411;
        return 4;
    case VIB_WINDOW_FLATTOP:
        a[0] = 0.21557895, a[1] = 0.41663158, a[2] = 0.277263158, a[3] = 0.083578947,
        a[4] = 0.006947368;
        return 5;
    case VIB_WINDOW_HFT95: {
        /* Heinzel's coefficients peak at their sum (4.6807516); scaled to a peak
         * of 1 like every other window here.  The properties are scale-free. */
        static const double heinzel[5] = {1.0, 1.9383379, 1.3045202, 0.4028270, 0.0350665};
        double sum = 0;
        for (int k = 0; k < 5; k++)
            sum += heinzel[k];
        for (int k = 0; k < 5; k++)
            a[k] = heinzel[k] / sum;
        return 5;
    }
    default:
        return 0;
    }
}

/* cos(2 pi m / period) with m reduced exactly in integers first, so that the
 * argument stays in [0, pi] and symmetric windows come out exactly symmetric. */
static double cos_of_fraction(size_t m, size_t period)
{
    m %= period;
    if (2 * m > period)
        m = period - m;
    return cos(2 * M_PI * (double)m / (double)period);
}

int vib_window_fill(const vib_window_spec *spec, size_t n, double *w, vib_error *err)
{
    if (!spec || !w)
        return vib_fail(err, VIB_EINVAL, "window spec or output is NULL");
    if ((unsigned)spec->kind >= VIB_WINDOW_COUNT)
        return vib_fail(err, VIB_EINVAL, "unknown window kind %d", (int)spec->kind);
    if (n < 1)
        return vib_fail(err, VIB_EINVAL, "%s window length 0 (must be >= 1)",
                        kind_names[spec->kind]);
    int rc = check_param(spec->kind, spec->param, err);
    if (rc)
        return rc;

    /* A symmetric window spans n-1 sample intervals; a periodic one is the first
     * n samples of the symmetric window of length n+1 (scipy's fftbins=True). */
    size_t period = spec->symmetric ? n - 1 : n;

    if (spec->kind == VIB_WINDOW_FORCE) {
        /* Gate from the trigger at the block start: the same in both modes. */
        double rounded = round(spec->param * (double)n);
        size_t gate = rounded < 1 ? 1 : (size_t)rounded;
        for (size_t i = 0; i < n; i++)
            w[i] = i < gate ? 1.0 : 0.0;
        return VIB_OK;
    }
    if (n == 1 || period == 0 || spec->kind == VIB_WINDOW_RECTANGULAR) {
        for (size_t i = 0; i < n; i++)
            w[i] = 1.0;
        return VIB_OK;
    }
    if (spec->kind == VIB_WINDOW_EXPONENTIAL) {
        for (size_t i = 0; i < n; i++)
            w[i] = pow(spec->param, (double)i / (double)period);
        return VIB_OK;
    }

    double a[MAX_COSINE_TERMS] = {0};
    int terms = cosine_terms(spec->kind, a);
    for (size_t i = 0; i < n; i++) {
        double sum = a[0];
        for (int k = 1; k < terms; k++) {
            double c = cos_of_fraction((size_t)k * i, period);
            sum += (k % 2 ? -a[k] : a[k]) * c;
        }
        w[i] = sum;
    }
    return VIB_OK;
}

/* |W(f)| = |sum w[i] exp(-2 pi i f i / n)| at f in bins, summed directly. */
static double dtft_magnitude(const double *w, size_t n, double bins)
{
    /* exp(-2 pi i f j / n) by rotation, anchored afresh from the exact phase
     * every RESYNC samples: the recurrence's rounding stays ~RESYNC eps, and
     * cos/sin run once per RESYNC samples instead of twice per sample (peak
     * finders tabulate ~200 responses per window: this makes them cheap). */
    enum { RESYNC = 256 };
    double f = fmod(bins, (double)n);   /* f j mod n keeps phases small for large n */
    double step = 2 * M_PI * f / (double)n;
    double cs = cos(step), sn = sin(step);
    double re = 0, im = 0;
    for (size_t j0 = 0; j0 < n; j0 += RESYNC) {
        double phase = 2 * M_PI * fmod(f * (double)j0, (double)n) / (double)n;
        double c = cos(phase), s = sin(phase);
        size_t end = j0 + RESYNC < n ? j0 + RESYNC : n;
        for (size_t j = j0; j < end; j++) {
            re += w[j] * c;
            im -= w[j] * s;
            double c_next = c * cs - s * sn;
            s = s * cs + c * sn;
            c = c_next;
        }
    }
    return hypot(re, im);
}

double vib_window_response(const double *w, size_t n, double bins)
{
    double s1 = 0;
    for (size_t i = 0; i < n; i++)
        s1 += w[i];
    return dtft_magnitude(w, n, bins) / fabs(s1);
}

/* Golden-section search for the extremum of |W| on [lo, hi]; sign = +1 finds
 * the maximum, -1 the minimum.  Returns the location; *value gets |W| there. */
static double golden_extremum(const double *w, size_t n, double lo, double hi, double sign,
                              double *value)
{
    const double inv_phi = 0.6180339887498949;
    double x1 = hi - inv_phi * (hi - lo), x2 = lo + inv_phi * (hi - lo);
    double f1 = sign * dtft_magnitude(w, n, x1), f2 = sign * dtft_magnitude(w, n, x2);
    while (hi - lo > 1e-11 * (1 + fabs(hi))) {
        if (f1 > f2) {
            hi = x2, x2 = x1, f2 = f1;
            x1 = hi - inv_phi * (hi - lo);
            f1 = sign * dtft_magnitude(w, n, x1);
        } else {
            lo = x1, x1 = x2, f1 = f2;
            x2 = lo + inv_phi * (hi - lo);
            f2 = sign * dtft_magnitude(w, n, x2);
        }
    }
    double x = f1 > f2 ? x1 : x2;
    *value = sign * (f1 > f2 ? f1 : f2);
    return x;
}

/* Where |W| falls through level between lo (above) and hi (below): bisection,
 * which needs nothing but the bracket. */
static double crossing(const double *w, size_t n, double lo, double hi, double level)
{
    for (int it = 0; it < 200 && hi - lo > 1e-13 * (1 + hi); it++) {
        double mid = 0.5 * (lo + hi);
        if (dtft_magnitude(w, n, mid) > level)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* Grid oversampling of the zero-padded transform: sidelobes are about a bin
 * wide, so 8 points per bin put a grid maximum on every lobe. */
static size_t padding_factor(size_t n)
{
    size_t pad = 8;
    while (pad * n < 64)
        pad *= 2;
    return pad;
}

/* How many of the grid's highest sidelobes are refined on the exact response:
 * the grid can misorder lobes that differ by less than its own error. */
#define SIDELOBE_CANDIDATES 8

/* The response on a grid of 1/pad bin over 0..n/2 bins (a real window's
 * response mirrors about n/2): mag[k] = |W(k/pad)| / W(0), and slope[k] the
 * sign of d|W|/df there (+1, -1, or 0 where it is lost in rounding).  The slope
 * comes from a second transform, of i w[i]: d|W|^2/df is proportional to
 * Im(conj(W) T) with T the transform of i w[i].  Knowing the slope's sign finds
 * a minimum or maximum even where a ripple is too shallow or too narrow to show
 * in the magnitudes, as on the exponential window. */
static int response_grid(const double *w, size_t n, size_t pad, double w0, double *mag,
                         signed char *slope, vib_error *err)
{
    size_t m = pad * n, half = m / 2;
    double *padded = calloc(m, sizeof *padded);
    double *re = malloc((half + 1) * sizeof *re), *im = malloc((half + 1) * sizeof *im);
    double *tre = malloc((half + 1) * sizeof *tre), *tim = malloc((half + 1) * sizeof *tim);
    vib_dft *plan = NULL;
    int rc = VIB_OK;
    if (!padded || !re || !im || !tre || !tim)
        rc = vib_fail(err, VIB_ENOMEM, "out of memory for window properties at n %zu", n);
    else if (!(plan = vib_dft_create(m, err)))
        rc = err ? err->code : VIB_ENOMEM;
    if (rc == VIB_OK) {
        memcpy(padded, w, n * sizeof *w);
        vib_dft_r2c(plan, padded, re, im);
        for (size_t i = 0; i < n; i++)
            padded[i] = (double)i * w[i];
        vib_dft_r2c(plan, padded, tre, tim);
        for (size_t k = 0; k <= half; k++) {
            double abs_w = hypot(re[k], im[k]), abs_t = hypot(tre[k], tim[k]);
            double d = re[k] * tim[k] - im[k] * tre[k];
            mag[k] = abs_w / w0;
            /* |d| <= |W||T|; a smaller fraction than this is rounding. */
            slope[k] = fabs(d) <= 1e-10 * abs_w * abs_t ? 0 : d > 0 ? 1 : -1;
        }
    }
    vib_dft_destroy(plan);
    free(padded), free(re), free(im), free(tre), free(tim);
    return rc;
}

/* Scalloping: the worst level over [0, 1/2] bin (|W| is even in f), searched
 * on the exact response because a flat top can dip inside the half bin. */
static double scalloping_loss_db(const double *w, size_t n, double w0)
{
    const int points = 64;
    double worst = dtft_magnitude(w, n, 0.5), worst_at = 0.5;
    for (int j = 0; j < points; j++) {
        double f = 0.5 * j / points, v = dtft_magnitude(w, n, f);
        if (v < worst)
            worst = v, worst_at = f;
    }
    if (worst_at < 0.5) {
        double v;
        golden_extremum(w, n, fmax(0, worst_at - 0.5 / points),
                        fmin(0.5, worst_at + 0.5 / points), -1, &v);
        worst = fmin(worst, v);
    }
    double ratio = worst / w0;
    return ratio >= 1 ? 0.0 : -20 * log10(ratio);
}

int vib_window_props_compute(const double *w, size_t n, vib_window_props *p, vib_error *err)
{
    if (!w || !p)
        return vib_fail(err, VIB_EINVAL, "window samples or output is NULL");
    if (n < 1)
        return vib_fail(err, VIB_EINVAL, "window length 0 (must be >= 1)");
    size_t pad = padding_factor(n);
    if (n > VIB_DFT_MAX_N / pad)
        return vib_fail(err, VIB_ERANGE, "window length %zu above %zu for its properties", n,
                        (size_t)VIB_DFT_MAX_N / pad);

    memset(p, 0, sizeof *p);
    p->n = n;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(w[i]))
            return vib_fail(err, VIB_EDATA, "window sample %zu is %g", i, w[i]);
        p->s1 += w[i];
        p->s2 += w[i] * w[i];
    }
    if (!(p->s1 > 0))
        return vib_fail(err, VIB_EDATA, "window of length %zu sums to %g (must be > 0)", n,
                        p->s1);
    p->coherent_gain = p->s1 / (double)n;
    p->nenbw_bins = (double)n * p->s2 / (p->s1 * p->s1);
    p->amplitude_correction = (double)n / p->s1;
    p->energy_correction = sqrt((double)n / p->s2);

    const double w0 = p->s1, step = 1.0 / (double)pad, band_edge = (double)n / 2;
    size_t half = pad * n / 2;
    double *mag = malloc((half + 1) * sizeof *mag);
    signed char *slope = malloc(half + 1);
    int rc = mag && slope ? response_grid(w, n, pad, w0, mag, slope, err)
                          : vib_fail(err, VIB_ENOMEM,
                                     "out of memory for window properties at n %zu", n);
    if (rc) {
        free(mag), free(slope);
        return rc;
    }

    /* 3 dB: the first grid point below 1/sqrt(2) brackets the crossing.  A
     * response that never falls that far is given the whole band, n bins. */
    p->bw3db_bins = (double)n;
    for (size_t k = 1; k <= half; k++)
        if (mag[k] < M_SQRT1_2) {
            p->bw3db_bins =
                2 * crossing(w, n, (double)(k - 1) * step, (double)k * step, w0 * M_SQRT1_2);
            break;
        }

    p->scalloping_loss_db = scalloping_loss_db(w, n, w0);

    /* Extrema of |W| are where the slope's sign changes between two grid points
     * (zeros skipped).  The main lobe ends at the first minimum; the highest
     * sidelobe is the largest maximum beyond it, over the whole band, the band
     * edge included (the response mirrors there).  A response with no minimum
     * is all main lobe: its level at the band edge is reported instead. */
    double null_at = -1, highest = dtft_magnitude(w, n, band_edge) / w0;
    size_t cand_lo[SIDELOBE_CANDIDATES], cand_hi[SIDELOBE_CANDIDATES];
    double cand_level[SIDELOBE_CANDIDATES];
    int ncand = 0;
    size_t last = 0;
    int last_sign = 0;
    for (size_t k = 0; k <= half; k++) {
        int s = slope[k];
        bool at_edge = k == half && last_sign > 0 && null_at >= 0;
        if (s == 0 && !at_edge)
            continue;
        if (last_sign < 0 && s > 0 && null_at < 0) {
            double v;
            null_at = golden_extremum(w, n, (double)last * step, (double)k * step, -1, &v);
        } else if (null_at >= 0 && ((last_sign > 0 && s < 0) || at_edge)) {
            double level = fmax(mag[last], mag[k]);
            int slot = ncand < SIDELOBE_CANDIDATES ? ncand++ : -1;
            if (slot < 0) {
                slot = 0;
                for (int c = 1; c < SIDELOBE_CANDIDATES; c++)
                    if (cand_level[c] < cand_level[slot])
                        slot = c;
                if (cand_level[slot] >= level)
                    slot = -1;
            }
            if (slot >= 0)
                cand_lo[slot] = last, cand_hi[slot] = k, cand_level[slot] = level;
        }
        if (s != 0)
            last = k, last_sign = s;
    }
    if (null_at >= 0) {
        highest = 0;
        for (int c = 0; c < ncand; c++) {
            double lo = fmax(null_at, (double)cand_lo[c] * step);
            double hi = fmin(band_edge, (double)cand_hi[c] * step), v;
            golden_extremum(w, n, lo, hi, +1, &v);
            highest = fmax(highest, fmax(v / w0, cand_level[c]));
        }
    }
    free(mag), free(slope);
    /* An exact null would be -inf dB; the floor keeps the number finite. */
    p->highest_sidelobe_db = 20 * log10(fmax(highest, 1e-300));
    return VIB_OK;
}

double vib_window_enbw_hz(const vib_window_props *p, double fs)
{
    return p->nenbw_bins * fs / (double)p->n;
}
