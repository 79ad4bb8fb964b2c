/* PLACEHOLDER (direct O(N^2) sums) until the fast transform lands: same API. */
#include "dft.h"

#include <math.h>
#include <stdlib.h>

struct vib_dft {
    size_t n;
};

vib_dft *vib_dft_create(size_t n, vib_error *err)
{
    if (n < 2 || n > VIB_DFT_MAX_N) {
        vib_fail(err, VIB_ERANGE, "transform size %zu outside 2..%zu", n, (size_t)VIB_DFT_MAX_N);
        return NULL;
    }
    vib_dft *p = calloc(1, sizeof *p);
    if (!p) {
        vib_fail(err, VIB_ENOMEM, "out of memory for a transform of size %zu", n);
        return NULL;
    }
    p->n = n;
    return p;
}

void vib_dft_destroy(vib_dft *plan) { free(plan); }
size_t vib_dft_size(const vib_dft *plan) { return plan->n; }
const char *vib_dft_algorithm(const vib_dft *plan) { (void)plan; return "direct (placeholder)"; }

void vib_dft_r2c(vib_dft *plan, const double *x, double *re, double *im)
{
    size_t n = plan->n;
    for (size_t k = 0; k <= n / 2; k++) {
        double sr = 0, si = 0;
        for (size_t j = 0; j < n; j++) {
            double ph = 2 * M_PI * (double)((k * j) % n) / (double)n;
            sr += x[j] * cos(ph);
            si -= x[j] * sin(ph);
        }
        re[k] = sr;
        im[k] = si;
    }
}

void vib_dft_ls(vib_dft *plan, const double *x, double *a, double *b)
{
    size_t n = plan->n;
    vib_dft_r2c(plan, x, a, b);
    for (size_t k = 0; k <= n / 2; k++) {
        double f = (k == 0 || 2 * k == n) ? 1.0 / n : 2.0 / n;
        a[k] *= f;
        b[k] *= -f;
    }
    b[0] = 0;
    if (n % 2 == 0)
        b[n / 2] = 0;
}
