/* Spectral peaks refined by the window's own amplitude response.
 *
 * Averaged spectra are power, so only magnitudes are known.  Around a local
 * maximum at bin k the magnitudes m_j of bins k-M..k+M are fitted, in the
 * least-squares sense, by A R(|j - d|), R = |W|/W(0) the window's normalised
 * response: for a trial offset d the best A is closed form, and d is found
 * by a scan over [-0.6, 0.6] followed by golden-section refinement.  Using
 * 3 (M = 1) or 5 (M = 2, wide-lobe windows) bins on both sides keeps the fit
 * well conditioned where a two-bin ratio is not (flattop's flat top).
 *
 * Magnitudes are made proportional to |X_k| first: sqrt for power-like
 * scalings, and the DC and Nyquist lines (not doubled by the one-sided
 * scalings) are scaled up to match their neighbours.  Bins beyond the
 * spectrum's ends are mirrored (X_{-k} = conj X_k, X_{N-k} = conj X_k).  The
 * negative-frequency image itself is not modelled: it biases tones within a
 * few main-lobe widths of DC or Nyquist (docs/spectra.md gives the figures).
 */
#include "peaks.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>

#define FINE_PER_BIN 32             /* response table step: 1/32 bin */
#define FINE_BINS 3                 /* fine table covers [0, 3] bins (+ cubic margin) */
#define FINE_LEN (FINE_BINS * FINE_PER_BIN + 3)
#define COARSE_PER_BIN 4            /* for the main-lobe width and sidelobe envelope */
#define ENV_BINS 24                 /* sidelobe envelope tabulated this far, 1/d beyond */
#define SIDELOBE_MARGIN 1.5         /* a candidate this close to leakage is leakage */
#define LOBE_REJECT_MAX 6.0         /* windows without a near null (exponential): beyond
                                       this the leakage test alone decides */

typedef struct {
    size_t k;
    double v;
} candidate;

struct vib_peak_finder {
    size_t n;
    vib_scaling scaling;
    bool power_like;
    double edge_gain;               /* magnitude factor for the DC and Nyquist lines */
    double fine[FINE_LEN];          /* R(i / FINE_PER_BIN) */
    double env[ENV_BINS + 1];       /* env[d] = max R over [d, ENV_BINS] */
    double lobe;                    /* main-lobe half width (first minimum of R), bins */
    int fit_half;                   /* M */
    candidate *cand;                /* n/2 + 1 */
};

/* R(d) by 4-point Lagrange interpolation of the table; R is even in d. */
static double response(const vib_peak_finder *pf, double d)
{
    d = fabs(d) * FINE_PER_BIN;
    if (d > FINE_BINS * FINE_PER_BIN)
        d = FINE_BINS * FINE_PER_BIN;
    int i = (int)d;
    double t = d - i;
    double y0 = pf->fine[i == 0 ? 1 : i - 1], y1 = pf->fine[i], y2 = pf->fine[i + 1],
           y3 = pf->fine[i + 2];
    return y1 + t * ((y2 - y0) / 2 +
                     t * ((2 * y0 - 5 * y1 + 4 * y2 - y3) / 2 +
                          t * (3 * (y1 - y2) + y3 - y0) / 2));
}

vib_peak_finder *vib_peak_finder_create(const double *w, size_t n, vib_scaling scaling,
                                        vib_error *err)
{
    if (!w || n < 2 || n > VIB_DFT_MAX_N) {
        vib_fail(err, VIB_EINVAL, "peak finder: window of %zu samples (need 2..%zu)", n,
                 (size_t)VIB_DFT_MAX_N);
        return NULL;
    }
    if ((unsigned)scaling > VIB_SCALING_ASD) {
        vib_fail(err, VIB_EINVAL, "peak finder: scaling %d unknown", (int)scaling);
        return NULL;
    }
    double s1 = 0;
    for (size_t i = 0; i < n; i++)
        s1 += w[i];
    if (!(s1 > 0) || !isfinite(s1)) {
        vib_fail(err, VIB_EINVAL, "peak finder: window sum %g is not positive", s1);
        return NULL;
    }
    vib_peak_finder *pf = calloc(1, sizeof *pf);
    if (pf)
        pf->cand = malloc((n / 2 + 1) * sizeof *pf->cand);
    if (!pf || !pf->cand) {
        free(pf);
        vib_fail(err, VIB_ENOMEM, "out of memory for a peak finder of %zu lines", n / 2 + 1);
        return NULL;
    }
    pf->n = n;
    pf->scaling = scaling;
    pf->power_like = scaling == VIB_SCALING_POWER || scaling == VIB_SCALING_PSD;
    pf->edge_gain = scaling == VIB_SCALING_AMPLITUDE ? 2.0 : sqrt(2.0);
    for (int i = 0; i < FINE_LEN; i++)
        pf->fine[i] = vib_window_response(w, n, (double)i / FINE_PER_BIN);

    double coarse[ENV_BINS * COARSE_PER_BIN + 2];
    const int coarse_len = ENV_BINS * COARSE_PER_BIN + 2;
    const int per = FINE_PER_BIN / COARSE_PER_BIN;
    for (int i = 0; i < coarse_len; i++)
        coarse[i] = i * per < FINE_LEN ? pf->fine[i * per]
                                       : vib_window_response(w, n, (double)i / COARSE_PER_BIN);
    pf->lobe = ENV_BINS;
    for (int i = 1; i + 1 < coarse_len; i++) {
        if (coarse[i] <= coarse[i - 1] && coarse[i] <= coarse[i + 1]) {
            pf->lobe = (double)i / COARSE_PER_BIN;
            break;
        }
    }
    double run = 0;
    for (int d = ENV_BINS; d >= 0; d--) {
        for (int i = d * COARSE_PER_BIN; i < (d + 1) * COARSE_PER_BIN && i < coarse_len; i++)
            if (coarse[i] > run)
                run = coarse[i];
        pf->env[d] = run;
    }
    /* Bins used by the fit stay inside the main lobe where it is wide. */
    pf->fit_half = pf->lobe >= 2.75 ? 2 : 1;
    return pf;
}

void vib_peak_finder_destroy(vib_peak_finder *pf)
{
    if (!pf)
        return;
    free(pf->cand);
    free(pf);
}

/* Magnitude proportional to |X_i| at any bin index, mirrored into range. */
static double magnitude(const vib_peak_finder *pf, const double *values, long i)
{
    long n = (long)pf->n;
    if (i < 0)
        i = -i;
    i %= n;
    if (i > n / 2)
        i = n - i;
    double v = values[i];
    if (!(v > 0) || !isfinite(v))
        return 0;
    double m = pf->power_like ? sqrt(v) : v;
    if (i == 0 || 2 * i == n)
        m *= pf->edge_gain;
    return m;
}

/* Residual of the best A for offset d; *amp receives that A. */
static double fit_cost(const vib_peak_finder *pf, const double *m, double d, double *amp)
{
    double num = 0, den = 0, sq = 0;
    for (int j = -pf->fit_half; j <= pf->fit_half; j++) {
        double r = response(pf, j - d), y = m[j + pf->fit_half];
        num += y * r;
        den += r * r;
        sq += y * y;
    }
    *amp = den > 0 ? num / den : 0;
    return sq - (den > 0 ? num * num / den : 0);
}

static void refine(const vib_peak_finder *pf, const double *values, size_t k, double *bin,
                   double *amp)
{
    double m[5];
    for (int j = -pf->fit_half; j <= pf->fit_half; j++)
        m[j + pf->fit_half] = magnitude(pf, values, (long)k + j);
    const double lim = 0.6, step = 1.0 / 64;
    double best_d = 0, best = INFINITY, a;
    for (double d = -lim; d <= lim + 1e-12; d += step) {
        double c = fit_cost(pf, m, d, &a);
        if (c < best) {
            best = c;
            best_d = d;
        }
    }
    const double g = 0.5 * (sqrt(5.0) - 1);
    double lo = best_d - step, hi = best_d + step;
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double f1 = fit_cost(pf, m, x1, &a), f2 = fit_cost(pf, m, x2, &a);
    for (int it = 0; it < 40; it++) {
        if (f1 < f2) {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = fit_cost(pf, m, x1, &a);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = fit_cost(pf, m, x2, &a);
        }
    }
    double d = 0.5 * (lo + hi);
    fit_cost(pf, m, d, amp);
    *bin = (double)k + d;
}

/* Upper bound of R at d bins.  Past the table, sidelobes fall at least as
 * fast as a window with a jump makes them: the periodic 1/(N sin(pi d/N)). */
static double leakage(const vib_peak_finder *pf, double d)
{
    if (d < ENV_BINS)
        return pf->env[(int)d];
    double n = (double)pf->n, d0 = ENV_BINS - 1;
    return pf->env[ENV_BINS - 1] * sin(M_PI * d0 / n) / sin(M_PI * fmin(d, n / 2) / n);
}

/* Distance in bins on the DFT's circle of n bins. */
static double circle_distance(double a, double b, double n)
{
    double d = fmod(fabs(a - b), n);
    return d > n / 2 ? n - d : d;
}

static double peak_magnitude(const vib_peak_finder *pf, const vib_peak *p)
{
    return pf->power_like ? sqrt(p->value) : p->value;
}

/* Candidates are taken largest first, equal values by ascending line (the
 * order a stable sort by value gives): a, then b? */
static bool goes_first(const candidate *a, const candidate *b)
{
    return a->v > b->v || (a->v == b->v && a->k < b->k);
}

static void sift_down(candidate *h, size_t count, size_t i)
{
    candidate c = h[i];
    for (;;) {
        size_t child = 2 * i + 1;
        if (child >= count)
            break;
        if (child + 1 < count && goes_first(&h[child + 1], &h[child]))
            child++;
        if (!goes_first(&h[child], &c))
            break;
        h[i] = h[child];
        i = child;
    }
    h[i] = c;
}

/* The candidates as a heap, the first one on top: O(count), so that only the
 * few taken cost a sort step (O(log count) each) rather than all of them. */
static void heap_make(candidate *h, size_t count)
{
    for (size_t i = count / 2; i-- > 0;)
        sift_down(h, count, i);
}

/* Takes the top off the heap of *count candidates. */
static candidate heap_pop(candidate *h, size_t *count)
{
    candidate top = h[0];
    h[0] = h[--*count];
    sift_down(h, *count, 0);
    return top;
}

size_t vib_peaks_find(const vib_peak_finder *pf, const double *values, size_t lines,
                      double df, double floor_rel, vib_peak *out, size_t kmax)
{
    size_t n = pf->n;
    if (!values || !out || kmax == 0 || lines != n / 2 + 1 || lines < 2)
        return 0;
    /* Local maxima only: the skirt of a large DC offset is not the
     * "largest value" the floor is relative to. */
    size_t nc = 0;
    for (size_t k = 1; k < lines; k++) {
        double v = values[k];
        if (!(v > 0) || !isfinite(v) || !(v > values[k - 1]))
            continue;
        if (k + 1 < lines && !(v >= values[k + 1]))
            continue;
        pf->cand[nc++] = (candidate){k, v};
    }
    if (nc == 0)
        return 0;
    heap_make(pf->cand, nc);
    double floor_v = floor_rel > 0 ? floor_rel * pf->cand[0].v : 0;

    size_t found = 0;
    while (nc > 0 && found < kmax) {
        candidate next = heap_pop(pf->cand, &nc);
        if (next.v < floor_v)
            break;   /* so are all the others */
        size_t k = next.k;
        double bin, amp;
        if (2 * k == n) {
            /* At the Nyquist line the tone and its image coincide: no offset
             * can be told, the line is reported as it is. */
            bin = (double)k;
            amp = pf->power_like ? sqrt(values[k]) : values[k];
        } else {
            refine(pf, values, k, &bin, &amp);
        }
        double mk = magnitude(pf, values, (long)k);
        bool reject = false;
        for (size_t p = 0; p < found && !reject; p++) {
            /* A bigger peak at b also shows at its image -b. */
            double direct = circle_distance(bin, out[p].bin, (double)n);
            double image = circle_distance(bin, -out[p].bin, (double)n);
            double lobe = fmin(pf->lobe, LOBE_REJECT_MAX);
            if (direct < lobe || image < lobe)
                reject = true;   /* on the slope of a bigger peak's main lobe */
            else
                reject = mk <= SIDELOBE_MARGIN * peak_magnitude(pf, &out[p]) *
                                   (leakage(pf, direct) + leakage(pf, image));
        }
        if (reject)
            continue;
        out[found].bin = bin;
        out[found].freq_hz = bin * df;
        out[found].value = pf->power_like ? amp * amp : amp;
        found++;
    }
    /* Refinement may reorder close values: largest first, as promised. */
    for (size_t i = 1; i < found; i++) {
        vib_peak p = out[i];
        size_t j = i;
        for (; j > 0 && out[j - 1].value < p.value; j--)
            out[j] = out[j - 1];
        out[j] = p;
    }
    return found;
}
