/* The project's own transform (see dft.h and docs/dft.md).
 *
 * Layout: complex data are split (separate re and im arrays) so that four
 * independent butterflies map onto one 4-wide vector without shuffles.  A
 * complex transform of size nc is a Stockham autosort sequence of radix-r
 * stages (r = 8, 4, 3, 5, 7, 11, 13, 2), ping-ponging between the output and
 * a scratch buffer, so no bit-reversal pass is needed.  Sizes with a larger
 * prime factor use Bluestein's chirp convolution on a smooth length.  Real
 * input of even length N is packed into N/2 complex points and untangled
 * afterwards; odd N runs a complex transform of size N.
 *
 * The butterflies are written once on GCC vector types; they are compiled
 * twice, for the baseline ISA and for AVX2, and the plan picks one at
 * creation (the portable one on request, so that both are testable).
 */
#include "dft.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* 32-byte vectors passed between inlined helpers only; the ABI note does not
 * apply to a translation-unit-internal interface. */
#pragma GCC diagnostic ignored "-Wpsabi"
/* GCC 12 flags the lane-wise construction of vectors in small arrays as
 * "maybe uninitialized" although every element used is written first. */
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

typedef double vd __attribute__((vector_size(32)));
#define VL 4
#define MAX_RADIX 13
#define MAX_STAGES 64
#define INLINE static inline __attribute__((always_inline))
#define UNROLL _Pragma("GCC unroll 16")

/* ---- twiddles ---------------------------------------------------------- */

/* exp(-2 pi i j / n) from the exact integer phase: the quadrant is taken in
 * integers and cos/sin only ever see an angle in [0, pi/4]. */
static void unit_root(uint64_t j, uint64_t n, double *re, double *im)
{
    j %= n;
    uint64_t q = (4 * j) / n, r = (4 * j) % n;
    double c, s;
    if (2 * r <= n) {
        double phi = M_PI_2 * (double)r / (double)n;
        c = cos(phi);
        s = sin(phi);
    } else {
        double phi = M_PI_2 * (double)(n - r) / (double)n;
        c = sin(phi);
        s = cos(phi);
    }
    /* rotate (c, s) = angle phi by q quarter turns */
    double cr, sr;
    switch (q) {
    case 0: cr = c; sr = s; break;
    case 1: cr = -s; sr = c; break;
    case 2: cr = -c; sr = -s; break;
    default: cr = s; sr = -c; break;
    }
    *re = cr;
    *im = -sr;
}

/* ---- complex Stockham plan --------------------------------------------- */

typedef struct {
    int r;          /* radix */
    size_t m, s;    /* r * m * s = n; m is the sub-transform count, s the stride */
    double *wr, *wi;    /* [(t-1)*m + p] = exp(-2 pi i p t / (r m)), t = 1..r-1 */
    double rc[MAX_RADIX], rs[MAX_RADIX];  /* cos, sin(2 pi k / r) for odd r */
} stage;

typedef struct {
    size_t n;
    int nst;
    stage st[MAX_STAGES];
} cfft;

static void cfft_free(cfft *f)
{
    for (int i = 0; i < f->nst; i++) {
        free(f->st[i].wr);
        free(f->st[i].wi);
    }
    f->nst = 0;
}

static double *alloc_doubles(size_t count)
{
    if (count == 0)
        count = 1;
    size_t bytes = (count * sizeof(double) + 63) / 64 * 64;
    return aligned_alloc(64, bytes);
}

/* The radices of n in stage order, 0-terminated; returns the unfactored rest
 * (1 if n is smooth). */
static size_t factorize(size_t n, int *radix, int *count)
{
    static const int odd[] = {3, 5, 7, 11, 13};
    int c = 0, e = 0;
    while (n % 2 == 0) {
        e++;
        n /= 2;
    }
    /* 2^e as radix-8 passes, a leftover 2 folded with one 8 into 4 * 4
     * (radix-2 passes are the least work per memory sweep) */
    int n8 = e / 3, n4 = 0, n2 = 0;
    if (e % 3 == 2)
        n4 = 1;
    else if (e % 3 == 1 && n8 > 0) {
        n8--;
        n4 = 2;
    } else if (e % 3 == 1)
        n2 = 1;
    for (int i = 0; i < n8; i++)
        radix[c++] = 8;
    for (int i = 0; i < n4; i++)
        radix[c++] = 4;
    for (size_t i = 0; i < sizeof odd / sizeof odd[0]; i++)
        while (n % (size_t)odd[i] == 0) {
            radix[c++] = odd[i];
            n /= (size_t)odd[i];
        }
    if (n2)
        radix[c++] = 2;
    *count = c;
    return n;
}

static int is_smooth(size_t n)
{
    int radix[MAX_STAGES], c;
    return factorize(n, radix, &c) == 1;
}

/* Builds the stages for a smooth n; 0 on success, -1 on out of memory. */
static int cfft_init(cfft *f, size_t n)
{
    int radix[MAX_STAGES], c;
    memset(f, 0, sizeof *f);
    f->n = n;
    factorize(n, radix, &c);
    /* factorize's order: radix 8 and 4 first (at stride 1 they vectorize
     * over p and read the packed real input themselves), odd radices next,
     * a radix-2 stage last where the stride is largest */
    int *order = radix;
    size_t s = 1;
    for (int i = 0; i < c; i++) {
        stage *st = &f->st[i];
        int r = order[i];
        st->r = r;
        st->s = s;
        st->m = n / (s * (size_t)r);
        size_t m = st->m;
        st->wr = alloc_doubles((size_t)(r - 1) * m);
        st->wi = alloc_doubles((size_t)(r - 1) * m);
        f->nst = i + 1;
        if (!st->wr || !st->wi) {
            cfft_free(f);
            return -1;
        }
        for (int t = 1; t < r; t++)
            for (size_t p = 0; p < m; p++)
                unit_root((uint64_t)p * (uint64_t)t * s, n, &st->wr[(size_t)(t - 1) * m + p],
                          &st->wi[(size_t)(t - 1) * m + p]);
        for (int q = 0; q < r && r <= MAX_RADIX; q++) {
            double re, im;
            unit_root((uint64_t)q, (uint64_t)r, &re, &im);
            st->rc[q] = re;
            st->rs[q] = -im;
        }
        s *= (size_t)r;
    }
    return 0;
}

/* ---- butterflies ------------------------------------------------------- */

/* In-place DFT of size r over ar/ai (lane-wise), exp(-2 pi i / r) kernel. */
INLINE void bfly(const stage *st, int r, vd *ar, vd *ai)
{
    switch (r) {
    case 2: {
        vd tr = ar[0] - ar[1], ti = ai[0] - ai[1];
        ar[0] += ar[1];
        ai[0] += ai[1];
        ar[1] = tr;
        ai[1] = ti;
        return;
    }
    case 4: {
        vd t0r = ar[0] + ar[2], t0i = ai[0] + ai[2];
        vd t1r = ar[0] - ar[2], t1i = ai[0] - ai[2];
        vd t2r = ar[1] + ar[3], t2i = ai[1] + ai[3];
        vd t3r = ar[1] - ar[3], t3i = ai[1] - ai[3];
        ar[0] = t0r + t2r;
        ai[0] = t0i + t2i;
        ar[2] = t0r - t2r;
        ai[2] = t0i - t2i;
        ar[1] = t1r + t3i;
        ai[1] = t1i - t3r;
        ar[3] = t1r - t3i;
        ai[3] = t1i + t3r;
        return;
    }
    case 8: {
        const double h = M_SQRT1_2;
        /* two radix-4 on even and odd samples, then combine with w8^k */
        vd e0r = ar[0] + ar[4], e0i = ai[0] + ai[4];
        vd e1r = ar[0] - ar[4], e1i = ai[0] - ai[4];
        vd e2r = ar[2] + ar[6], e2i = ai[2] + ai[6];
        vd e3r = ar[2] - ar[6], e3i = ai[2] - ai[6];
        vd E0r = e0r + e2r, E0i = e0i + e2i;
        vd E2r = e0r - e2r, E2i = e0i - e2i;
        vd E1r = e1r + e3i, E1i = e1i - e3r;
        vd E3r = e1r - e3i, E3i = e1i + e3r;
        vd o0r = ar[1] + ar[5], o0i = ai[1] + ai[5];
        vd o1r = ar[1] - ar[5], o1i = ai[1] - ai[5];
        vd o2r = ar[3] + ar[7], o2i = ai[3] + ai[7];
        vd o3r = ar[3] - ar[7], o3i = ai[3] - ai[7];
        vd O0r = o0r + o2r, O0i = o0i + o2i;
        vd O2r = o0r - o2r, O2i = o0i - o2i;
        vd O1r = o1r + o3i, O1i = o1i - o3r;
        vd O3r = o1r - o3i, O3i = o1i + o3r;
        /* w8 = (1 - i)/sqrt2, w8^2 = -i, w8^3 = -(1 + i)/sqrt2 */
        vd P1r = (O1r + O1i) * h, P1i = (O1i - O1r) * h;
        vd P2r = O2i, P2i = -O2r;
        vd P3r = (O3i - O3r) * h, P3i = -(O3r + O3i) * h;
        ar[0] = E0r + O0r;
        ai[0] = E0i + O0i;
        ar[4] = E0r - O0r;
        ai[4] = E0i - O0i;
        ar[1] = E1r + P1r;
        ai[1] = E1i + P1i;
        ar[5] = E1r - P1r;
        ai[5] = E1i - P1i;
        ar[2] = E2r + P2r;
        ai[2] = E2i + P2i;
        ar[6] = E2r - P2r;
        ai[6] = E2i - P2i;
        ar[3] = E3r + P3r;
        ai[3] = E3i + P3i;
        ar[7] = E3r - P3r;
        ai[7] = E3i - P3i;
        return;
    }
    case 3: {
        const double k = 0.86602540378443864676; /* sqrt(3)/2 */
        vd sr = ar[1] + ar[2], si = ai[1] + ai[2];
        vd dr = ar[1] - ar[2], di = ai[1] - ai[2];
        vd mr = ar[0] - 0.5 * sr, mi = ai[0] - 0.5 * si;
        ar[0] += sr;
        ai[0] += si;
        ar[1] = mr + k * di;
        ai[1] = mi - k * dr;
        ar[2] = mr - k * di;
        ai[2] = mi + k * dr;
        return;
    }
    case 5: {
        const double c1 = st->rc[1], c2 = st->rc[2], s1 = st->rs[1], s2 = st->rs[2];
        vd s1r = ar[1] + ar[4], s1i = ai[1] + ai[4];
        vd d1r = ar[1] - ar[4], d1i = ai[1] - ai[4];
        vd s2r = ar[2] + ar[3], s2i = ai[2] + ai[3];
        vd d2r = ar[2] - ar[3], d2i = ai[2] - ai[3];
        vd m1r = ar[0] + c1 * s1r + c2 * s2r, m1i = ai[0] + c1 * s1i + c2 * s2i;
        vd m2r = ar[0] + c2 * s1r + c1 * s2r, m2i = ai[0] + c2 * s1i + c1 * s2i;
        vd n1r = s1 * d1r + s2 * d2r, n1i = s1 * d1i + s2 * d2i;
        vd n2r = s2 * d1r - s1 * d2r, n2i = s2 * d1i - s1 * d2i;
        ar[0] += s1r + s2r;
        ai[0] += s1i + s2i;
        ar[1] = m1r + n1i;
        ai[1] = m1i - n1r;
        ar[4] = m1r - n1i;
        ai[4] = m1i + n1r;
        ar[2] = m2r + n2i;
        ai[2] = m2i - n2r;
        ar[3] = m2r - n2i;
        ai[3] = m2i + n2r;
        return;
    }
    default: {
        /* odd prime r: pair j with r - j, c_t = m_t -+ i n_t */
        int hr = r / 2;
        vd sr[MAX_RADIX / 2 + 1], si[MAX_RADIX / 2 + 1], dr[MAX_RADIX / 2 + 1], di[MAX_RADIX / 2 + 1];
        vd x0r = ar[0], x0i = ai[0];
        vd totr = x0r, toti = x0i;
        UNROLL
        for (int j = 1; j <= hr; j++) {
            sr[j] = ar[j] + ar[r - j];
            si[j] = ai[j] + ai[r - j];
            dr[j] = ar[j] - ar[r - j];
            di[j] = ai[j] - ai[r - j];
            totr += sr[j];
            toti += si[j];
        }
        ar[0] = totr;
        ai[0] = toti;
        UNROLL
        for (int t = 1; t <= hr; t++) {
            vd mr = x0r, mi = x0i, nr = (vd){0, 0, 0, 0}, ni = nr;
            UNROLL
            for (int j = 1; j <= hr; j++) {
                int ph = (j * t) % r;
                mr += st->rc[ph] * sr[j];
                mi += st->rc[ph] * si[j];
                nr += st->rs[ph] * dr[j];
                ni += st->rs[ph] * di[j];
            }
            ar[t] = mr + ni;
            ai[t] = mi - nr;
            ar[r - t] = mr - ni;
            ai[r - t] = mi + nr;
        }
        return;
    }
    }
}

INLINE void twiddle(int r, vd *ar, vd *ai, const vd *wr, const vd *wi)
{
    UNROLL
    for (int t = 1; t < r; t++) {
        vd xr = ar[t], xi = ai[t];
        ar[t] = xr * wr[t] - xi * wi[t];
        ai[t] = xr * wi[t] + xi * wr[t];
    }
}

/* s a multiple of 4: four consecutive q share p (one twiddle, broadcast). */
INLINE void stage_q(const stage *st, int r, const double *restrict xr, const double *restrict xi,
                    double *restrict yr, double *restrict yi)
{
    size_t m = st->m, s = st->s, sm = s * m, sr = s * (size_t)r;
    for (size_t p = 0; p < m; p++) {
        vd wr[MAX_RADIX + 1], wi[MAX_RADIX + 1];
        UNROLL
        for (int t = 1; t < r; t++) {
            double a = st->wr[(size_t)(t - 1) * m + p], b = st->wi[(size_t)(t - 1) * m + p];
            wr[t] = (vd){a, a, a, a};
            wi[t] = (vd){b, b, b, b};
        }
        const double *ir = xr + s * p, *ii = xi + s * p;
        double *orr = yr + sr * p, *oi = yi + sr * p;
        for (size_t q = 0; q < s; q += VL) {
            vd ar[MAX_RADIX], ai[MAX_RADIX];
            UNROLL
            for (int j = 0; j < r; j++) {
                memcpy(&ar[j], ir + q + (size_t)j * sm, sizeof(vd));
                memcpy(&ai[j], ii + q + (size_t)j * sm, sizeof(vd));
            }
            bfly(st, r, ar, ai);
            if (p != 0)
                twiddle(r, ar, ai, wr, wi);
            UNROLL
            for (int t = 0; t < r; t++) {
                memcpy(orr + q + (size_t)t * s, &ar[t], sizeof(vd));
                memcpy(oi + q + (size_t)t * s, &ai[t], sizeof(vd));
            }
        }
    }
}

typedef long long vi __attribute__((vector_size(32)));

/* Rows of the 4x4 matrix whose columns are c0..c3. */
INLINE void transpose4(vd *c0, vd *c1, vd *c2, vd *c3)
{
    vd t0 = __builtin_shuffle(*c0, *c1, (vi){0, 4, 2, 6});
    vd t1 = __builtin_shuffle(*c0, *c1, (vi){1, 5, 3, 7});
    vd t2 = __builtin_shuffle(*c2, *c3, (vi){0, 4, 2, 6});
    vd t3 = __builtin_shuffle(*c2, *c3, (vi){1, 5, 3, 7});
    *c0 = __builtin_shuffle(t0, t2, (vi){0, 1, 4, 5});
    *c1 = __builtin_shuffle(t1, t3, (vi){0, 1, 4, 5});
    *c2 = __builtin_shuffle(t0, t2, (vi){2, 3, 6, 7});
    *c3 = __builtin_shuffle(t1, t3, (vi){2, 3, 6, 7});
}

/* s == 1, m a multiple of 4: four consecutive p, contiguous loads and
 * twiddles, outputs transposed into place.  With xi == NULL the input is
 * interleaved (re, im, re, im, ...) in xr: real data packed as complex. */
INLINE void stage_p(const stage *st, int r, const double *restrict xr, const double *restrict xi,
                    double *restrict yr, double *restrict yi)
{
    size_t m = st->m;
    for (size_t p = 0; p + VL <= m; p += VL) {
        vd ar[MAX_RADIX], ai[MAX_RADIX], wr[MAX_RADIX + 1], wi[MAX_RADIX + 1];
        UNROLL
        for (int j = 0; j < r; j++) {
            if (xi) {
                memcpy(&ar[j], xr + p + (size_t)j * m, sizeof(vd));
                memcpy(&ai[j], xi + p + (size_t)j * m, sizeof(vd));
            } else {
                vd v0, v1;
                memcpy(&v0, xr + 2 * (p + (size_t)j * m), sizeof(vd));
                memcpy(&v1, xr + 2 * (p + (size_t)j * m) + VL, sizeof(vd));
                ar[j] = __builtin_shuffle(v0, v1, (vi){0, 2, 4, 6});
                ai[j] = __builtin_shuffle(v0, v1, (vi){1, 3, 5, 7});
            }
        }
        UNROLL
        for (int t = 1; t < r; t++) {
            memcpy(&wr[t], st->wr + (size_t)(t - 1) * m + p, sizeof(vd));
            memcpy(&wi[t], st->wi + (size_t)(t - 1) * m + p, sizeof(vd));
        }
        bfly(st, r, ar, ai);
        twiddle(r, ar, ai, wr, wi);
        double *orr = yr + (size_t)r * p, *oi = yi + (size_t)r * p;
        if (r % 4 == 0) {
            UNROLL
            for (int t = 0; t < r; t += 4) {
                transpose4(&ar[t], &ar[t + 1], &ar[t + 2], &ar[t + 3]);
                transpose4(&ai[t], &ai[t + 1], &ai[t + 2], &ai[t + 3]);
                UNROLL
                for (int l = 0; l < VL; l++) {
                    memcpy(orr + (size_t)r * l + t, &ar[t + l], sizeof(vd));
                    memcpy(oi + (size_t)r * l + t, &ai[t + l], sizeof(vd));
                }
            }
        } else {
            UNROLL
            for (int l = 0; l < VL; l++)
                UNROLL
                for (int t = 0; t < r; t++) {
                    orr[(size_t)r * l + t] = ar[t][l];
                    oi[(size_t)r * l + t] = ai[t][l];
                }
        }
    }
}

/* Any s and m: butterflies b = p*s + q taken four at a time with gathers; the
 * last group repeats its final butterfly in unused lanes (same values to the
 * same places). */
INLINE void stage_g(const stage *st, int r, size_t first, const double *restrict xr,
                    const double *restrict xi, double *restrict yr, double *restrict yi)
{
    size_t m = st->m, s = st->s, sm = s * m, total = m * s;
    for (size_t b = first; b < total; b += VL) {
        size_t in[VL], out[VL], pp[VL];
        UNROLL
        for (int l = 0; l < VL; l++) {
            size_t bl = b + (size_t)l < total ? b + (size_t)l : total - 1;
            size_t p = bl / s, q = bl % s;
            in[l] = q + s * p;
            out[l] = q + s * (size_t)r * p;
            pp[l] = p;
        }
        vd ar[MAX_RADIX], ai[MAX_RADIX], wr[MAX_RADIX + 1], wi[MAX_RADIX + 1];
        UNROLL
        for (int j = 0; j < r; j++) {
            size_t o = (size_t)j * sm;
            ar[j] = (vd){xr[in[0] + o], xr[in[1] + o], xr[in[2] + o], xr[in[3] + o]};
            ai[j] = (vd){xi[in[0] + o], xi[in[1] + o], xi[in[2] + o], xi[in[3] + o]};
        }
        UNROLL
        for (int t = 1; t < r; t++) {
            const double *tr = st->wr + (size_t)(t - 1) * m, *ti = st->wi + (size_t)(t - 1) * m;
            wr[t] = (vd){tr[pp[0]], tr[pp[1]], tr[pp[2]], tr[pp[3]]};
            wi[t] = (vd){ti[pp[0]], ti[pp[1]], ti[pp[2]], ti[pp[3]]};
        }
        bfly(st, r, ar, ai);
        twiddle(r, ar, ai, wr, wi);
        UNROLL
        for (int t = 0; t < r; t++)
            UNROLL
            for (int l = 0; l < VL; l++) {
                yr[out[l] + (size_t)t * s] = ar[t][l];
                yi[out[l] + (size_t)t * s] = ai[t][l];
            }
    }
}

INLINE void stage_r(const stage *st, int r, const double *xr, const double *xi, double *yr,
                    double *yi)
{
    if (!xi) {
        stage_p(st, r, xr, NULL, yr, yi);
    } else if (st->s % VL == 0) {
        stage_q(st, r, xr, xi, yr, yi);
    } else {
        /* at stride 1 the bulk goes four p at a time, the last m % 4
         * butterflies (and everything at other strides) gather */
        size_t first = 0;
        if (st->s == 1 && st->m >= VL) {
            stage_p(st, r, xr, xi, yr, yi);
            first = st->m / VL * VL;
        }
        if (first < st->m * st->s)
            stage_g(st, r, first, xr, xi, yr, yi);
    }
}

INLINE void run_stage_body(const stage *st, const double *xr, const double *xi, double *yr,
                           double *yi)
{
    switch (st->r) {
    case 2: stage_r(st, 2, xr, xi, yr, yi); break;
    case 3: stage_r(st, 3, xr, xi, yr, yi); break;
    case 4: stage_r(st, 4, xr, xi, yr, yi); break;
    case 5: stage_r(st, 5, xr, xi, yr, yi); break;
    case 8: stage_r(st, 8, xr, xi, yr, yi); break;
    default:   /* 7, 11, 13: one kernel with the radix at run time */
        if (st->r > MAX_RADIX)
            __builtin_unreachable();
        stage_r(st, st->r, xr, xi, yr, yi);
        break;
    }
}

/* The kernels are compiled once per instruction set; everything around them
 * is ordinary code that picks one through this flag. */
__attribute__((target("avx2,fma"))) static void run_stage_avx2(const stage *st, const double *xr,
                                                                const double *xi, double *yr,
                                                                double *yi)
{
    run_stage_body(st, xr, xi, yr, yi);
}

static void run_stage_portable(const stage *st, const double *xr, const double *xi, double *yr,
                               double *yi)
{
    run_stage_body(st, xr, xi, yr, yi);
}

static void run_stage(int avx2, const stage *st, const double *xr, const double *xi, double *yr,
                      double *yi)
{
    if (avx2)
        run_stage_avx2(st, xr, xi, yr, yi);
    else
        run_stage_portable(st, xr, xi, yr, yi);
}

/* Whether the first stage can read interleaved complex input itself. */
static int reads_interleaved(const cfft *f)
{
    return f->nst > 0 && f->st[0].s == 1 && f->st[0].m % VL == 0;
}

/* in -> out; tmp is scratch; the three must be distinct.  in is not written.
 * ini == NULL: inr holds interleaved complex data (needs reads_interleaved). */
static void cfft_exec(int avx2, const cfft *f, const double *inr, const double *ini, double *outr,
                      double *outi, double *tmpr, double *tmpi)
{
    if (f->nst == 0) {
        for (size_t k = 0; k < f->n; k++) {
            outr[k] = ini ? inr[k] : inr[2 * k];
            outi[k] = ini ? ini[k] : inr[2 * k + 1];
        }
        return;
    }
    const double *sr = inr, *si = ini;
    for (int i = 0; i < f->nst; i++) {
        int to_out = (f->nst - 1 - i) % 2 == 0;
        double *dr = to_out ? outr : tmpr, *di = to_out ? outi : tmpi;
        run_stage(avx2, &f->st[i], sr, si, dr, di);
        sr = dr;
        si = di;
    }
}

/* ---- Bluestein --------------------------------------------------------- */

typedef struct {
    size_t n, m;
    int avx2;
    cfft inner;             /* size m, smooth */
    double *chr, *chi;      /* w_k = exp(-pi i k^2 / n), k < n */
    double *bhr, *bhi;      /* DFT of conj(w) wrapped to length m, over m */
    double *pr, *pi, *qr, *qi, *rr, *ri;   /* three m-point buffers */
} bluestein;

static void blu_free(bluestein *b)
{
    if (!b)
        return;
    cfft_free(&b->inner);
    free(b->chr); free(b->chi); free(b->bhr); free(b->bhi);
    free(b->pr); free(b->pi); free(b->qr); free(b->qi); free(b->rr); free(b->ri);
    free(b);
}

/* The smallest 2^a * {1, 3, 5} not below need. */
static size_t convolution_size(size_t need)
{
    size_t best = 0;
    static const size_t mult[] = {1, 3, 5};
    for (size_t i = 0; i < 3; i++) {
        size_t v = mult[i];
        while (v < need)
            v *= 2;
        if (best == 0 || v < best)
            best = v;
    }
    return best;
}


static bluestein *blu_create(size_t n, int avx2)
{
    bluestein *b = calloc(1, sizeof *b);
    if (!b)
        return NULL;
    b->n = n;
    b->avx2 = avx2;
    b->m = convolution_size(2 * n - 1);
    size_t m = b->m;
    if (cfft_init(&b->inner, m) != 0) {
        free(b);
        return NULL;
    }
    b->chr = alloc_doubles(n); b->chi = alloc_doubles(n);
    b->bhr = alloc_doubles(m); b->bhi = alloc_doubles(m);
    b->pr = alloc_doubles(m); b->pi = alloc_doubles(m);
    b->qr = alloc_doubles(m); b->qi = alloc_doubles(m);
    b->rr = alloc_doubles(m); b->ri = alloc_doubles(m);
    if (!b->chr || !b->chi || !b->bhr || !b->bhi || !b->pr || !b->pi || !b->qr || !b->qi ||
        !b->rr || !b->ri) {
        blu_free(b);
        return NULL;
    }
    uint64_t n2 = 2 * (uint64_t)n;
    for (size_t k = 0; k < n; k++)
        unit_root(((uint64_t)k * (uint64_t)k) % n2, n2, &b->chr[k], &b->chi[k]);
    memset(b->pr, 0, m * sizeof(double));
    memset(b->pi, 0, m * sizeof(double));
    double inv = 1.0 / (double)m;
    for (size_t k = 0; k < n; k++) {
        b->pr[k] = b->chr[k] * inv;
        b->pi[k] = -b->chi[k] * inv;
        if (k > 0) {
            b->pr[m - k] = b->pr[k];
            b->pi[m - k] = b->pi[k];
        }
    }
    cfft_exec(b->avx2, &b->inner, b->pr, b->pi, b->bhr, b->bhi, b->rr, b->ri);
    return b;
}

/* X_k = w_k * sum_j (x_j w_j) conj(w_{k-j}); the inverse transform of the
 * convolution is a forward one on conjugated data. */
static void blu_exec(bluestein *b, const double *inr, const double *ini, double *outr,
                     double *outi)
{
    size_t n = b->n, m = b->m;
    for (size_t k = 0; k < n; k++) {
        double xr = inr[k], xi = ini[k], wr = b->chr[k], wi = b->chi[k];
        b->pr[k] = xr * wr - xi * wi;
        b->pi[k] = xr * wi + xi * wr;
    }
    memset(b->pr + n, 0, (m - n) * sizeof(double));
    memset(b->pi + n, 0, (m - n) * sizeof(double));
    cfft_exec(b->avx2, &b->inner, b->pr, b->pi, b->qr, b->qi, b->rr, b->ri);
    for (size_t k = 0; k < m; k++) {
        double xr = b->qr[k], xi = b->qi[k], hr = b->bhr[k], hi = b->bhi[k];
        b->qr[k] = xr * hr - xi * hi;
        b->qi[k] = -(xr * hi + xi * hr);
    }
    cfft_exec(b->avx2, &b->inner, b->qr, b->qi, b->pr, b->pi, b->rr, b->ri);
    for (size_t k = 0; k < n; k++) {
        double xr = b->pr[k], xi = -b->pi[k], wr = b->chr[k], wi = b->chi[k];
        outr[k] = xr * wr - xi * wi;
        outi[k] = xr * wi + xi * wr;
    }
}

/* ---- the real transform ------------------------------------------------ */

struct vib_dft {
    size_t n, nc;           /* real size, complex size (n/2 or n) */
    int odd;
    int avx2;               /* run the AVX2 kernels */
    cfft fft;               /* when nc is smooth */
    bluestein *blu;         /* otherwise */
    double *ur, *ui;        /* exp(-2 pi i k / n), k = 0..n/4 (even n untangling) */
    double *ar, *ai, *br, *bi, *cr, *ci;   /* nc-point work buffers */
    double *zero;           /* odd n: the zero imaginary part of the input */
    char algo[96];
};

void vib_dft_destroy(vib_dft *p)
{
    if (!p)
        return;
    cfft_free(&p->fft);
    blu_free(p->blu);
    free(p->ur); free(p->ui);
    free(p->ar); free(p->ai); free(p->br); free(p->bi); free(p->cr); free(p->ci);
    free(p->zero);
    free(p);
}

static void describe(vib_dft *p)
{
    char radices[48] = "";
    const cfft *f = p->blu ? &p->blu->inner : &p->fft;
    size_t len = 0;
    for (int i = 0; i < f->nst && len + 4 < sizeof radices; i++)
        len += (size_t)snprintf(radices + len, sizeof radices - len, "%s%d", i ? "." : "",
                                f->st[i].r);
    if (f->nst == 0)
        snprintf(radices, sizeof radices, "1");
    const char *pack = p->odd ? "complex" : "real packed";
    if (p->blu)
        snprintf(p->algo, sizeof p->algo, "bluestein %zu via stockham %s, %s", p->nc, radices, pack);
    else
        snprintf(p->algo, sizeof p->algo, "stockham %s, %s", radices, pack);
}

vib_dft *vib_dft_create_ex(size_t n, unsigned flags, vib_error *err)
{
    if (n < 2 || n > VIB_DFT_MAX_N) {
        vib_fail(err, VIB_ERANGE, "transform size %zu outside 2..%zu", n, (size_t)VIB_DFT_MAX_N);
        return NULL;
    }
    vib_dft *p = calloc(1, sizeof *p);
    if (!p)
        goto oom;
    p->n = n;
    p->odd = n % 2;
    p->nc = p->odd ? n : n / 2;
    p->avx2 = !(flags & VIB_DFT_PORTABLE) && __builtin_cpu_supports("avx2") &&
              __builtin_cpu_supports("fma");
    if (is_smooth(p->nc)) {
        if (cfft_init(&p->fft, p->nc) != 0)
            goto oom;
    } else if (!(p->blu = blu_create(p->nc, p->avx2))) {
        goto oom;
    }
    size_t nc = p->nc;
    p->ar = alloc_doubles(nc); p->ai = alloc_doubles(nc);
    p->br = alloc_doubles(nc); p->bi = alloc_doubles(nc);
    p->cr = alloc_doubles(nc); p->ci = alloc_doubles(nc);
    if (!p->ar || !p->ai || !p->br || !p->bi || !p->cr || !p->ci)
        goto oom;
    if (p->odd) {
        if (!(p->zero = calloc(n, sizeof(double))))
            goto oom;
    } else {
        size_t q = n / 4 + 1;
        p->ur = alloc_doubles(q);
        p->ui = alloc_doubles(q);
        if (!p->ur || !p->ui)
            goto oom;
        for (size_t k = 0; k < q; k++)
            unit_root(k, n, &p->ur[k], &p->ui[k]);
    }
    describe(p);
    return p;
oom:
    vib_dft_destroy(p);
    vib_fail(err, VIB_ENOMEM, "out of memory for a transform of size %zu", n);
    return NULL;
}

vib_dft *vib_dft_create(size_t n, vib_error *err) { return vib_dft_create_ex(n, 0, err); }

size_t vib_dft_size(const vib_dft *p) { return p->n; }
const char *vib_dft_algorithm(const vib_dft *p) { return p->algo; }

static void complex_exec(vib_dft *p, const double *inr, const double *ini, double *outr,
                         double *outi, double *tmpr, double *tmpi)
{
    if (p->blu)
        blu_exec(p->blu, inr, ini, outr, outi);
    else
        cfft_exec(p->avx2, &p->fft, inr, ini, outr, outi, tmpr, tmpi);
}

/* Z = FFT_{n/2}(x[2j] + i x[2j+1]) in re/im (n/2 entries) becomes X_0..X_{n/2},
 * scaled by sc (imaginary parts also by sgn):
 *   X_k = E_k + W^k O_k,  X_{h-k} = conj(E_k - W^k O_k),
 *   E_k = (Z_k + conj Z_{h-k}) / 2,  O_k = (Z_k - conj Z_{h-k}) / 2i. */
INLINE void untangle_body(const vib_dft *p, double *re, double *im, double sc, double sgn)
{
    size_t h = p->nc;
    double z0r = re[0], z0i = im[0];
    re[0] = (z0r + z0i) * sc;
    im[0] = 0;
    re[h] = (z0r - z0i) * sc;
    im[h] = 0;
    double hs = 0.5 * sc, hsi = 0.5 * sc * sgn;
    size_t k = 1, j = h - 1;
    /* four k upwards and four j = h - k downwards at a time, while the two
     * blocks stay disjoint */
    for (; k + 2 * VL <= j + 1; k += VL, j -= VL) {
        const vi rev = {3, 2, 1, 0};
        vd zkr, zki, zjr, zji, wr, wi;
        memcpy(&zkr, re + k, sizeof(vd));
        memcpy(&zki, im + k, sizeof(vd));
        memcpy(&zjr, re + j - (VL - 1), sizeof(vd));
        memcpy(&zji, im + j - (VL - 1), sizeof(vd));
        memcpy(&wr, p->ur + k, sizeof(vd));
        memcpy(&wi, p->ui + k, sizeof(vd));
        zjr = __builtin_shuffle(zjr, rev);
        zji = __builtin_shuffle(zji, rev);
        vd er = zkr + zjr, ei = zki - zji;
        vd or_ = zki + zji, oi = zjr - zkr;
        vd tr = wr * or_ - wi * oi, ti = wr * oi + wi * or_;
        vd xkr = (er + tr) * hs, xki = (ei + ti) * hsi;
        vd xjr = (er - tr) * hs, xji = (ti - ei) * hsi;
        xjr = __builtin_shuffle(xjr, rev);
        xji = __builtin_shuffle(xji, rev);
        memcpy(re + k, &xkr, sizeof(vd));
        memcpy(im + k, &xki, sizeof(vd));
        memcpy(re + j - (VL - 1), &xjr, sizeof(vd));
        memcpy(im + j - (VL - 1), &xji, sizeof(vd));
    }
    for (; k <= j; k++, j--) {
        double zkr = re[k], zki = im[k], zjr = re[j], zji = im[j];
        double er = zkr + zjr, ei = zki - zji;       /* 2 E_k */
        double dr = zkr - zjr, di = zki + zji;       /* 2i O_k = d  ->  O = (di - i dr)/2 */
        double or_ = di, oi = -dr;
        double wr = p->ur[k], wi = p->ui[k];
        double tr = wr * or_ - wi * oi, ti = wr * oi + wi * or_;
        re[k] = (er + tr) * hs;
        im[k] = (ei + ti) * hsi;
        re[j] = (er - tr) * hs;
        im[j] = -(ei - ti) * hsi;
    }
}

__attribute__((target("avx2,fma"))) static void untangle_avx2(const vib_dft *p, double *re,
                                                               double *im, double sc, double sgn)
{
    untangle_body(p, re, im, sc, sgn);
}

static void untangle_portable(const vib_dft *p, double *re, double *im, double sc, double sgn)
{
    untangle_body(p, re, im, sc, sgn);
}

static void r2c_scaled(vib_dft *p, const double *x, double *re, double *im, double sc, double sgn)
{
    if (p->odd) {
        complex_exec(p, x, p->zero, p->br, p->bi, p->cr, p->ci);
        size_t h = p->n / 2;
        for (size_t k = 0; k <= h; k++) {
            re[k] = p->br[k] * sc;
            im[k] = p->bi[k] * sc * sgn;
        }
        return;
    }
    if (!p->blu && reads_interleaved(&p->fft)) {
        cfft_exec(p->avx2, &p->fft, x, NULL, re, im, p->br, p->bi);
    } else {
        for (size_t j = 0; j < p->nc; j++) {
            p->ar[j] = x[2 * j];
            p->ai[j] = x[2 * j + 1];
        }
        complex_exec(p, p->ar, p->ai, re, im, p->br, p->bi);
    }
    if (p->avx2)
        untangle_avx2(p, re, im, sc, sgn);
    else
        untangle_portable(p, re, im, sc, sgn);
}

void vib_dft_r2c(vib_dft *p, const double *x, double *re, double *im)
{
    r2c_scaled(p, x, re, im, 1.0, 1.0);
}

void vib_dft_ls(vib_dft *p, const double *x, double *a, double *b)
{
    size_t n = p->n;
    r2c_scaled(p, x, a, b, 2.0 / (double)n, -1.0);
    a[0] *= 0.5;
    b[0] = 0;
    if (n % 2 == 0) {
        a[n / 2] *= 0.5;
        b[n / 2] = 0;
    }
}
