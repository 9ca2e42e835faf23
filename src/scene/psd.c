/* Particle-size distributions: uniform in diameter, or a tabulated
 * cumulative curve (percent passing against diameter, by number or by
 * mass, as the sieve curves of Zhao thesis Fig. 4-1).
 *
 * Model: on each table segment [d_k, d_k+1] the number density is
 * c_k d^p with p = 0 (number basis: the number CDF is linear in d) or
 * p = -3 (mass basis: the mass CDF is linear in d, and a particle of
 * diameter d weighs in proportion to d^3).  Sampling is exact inversion:
 * pick the segment by its number weight, then invert the segment's CDF. */
#include "scene_internal.h"

#include <string.h>

struct granula_psd {
  granula_ctx *ctx;
  size_t nseg;
  int basis;       /* GRANULA_PSD_BY_NUMBER or _BY_MASS */
  double *d;       /* nseg + 1 diameters */
  double *c;       /* nseg density coefficients */
  double *ncum;    /* nseg + 1 cumulative number weights, ncum[nseg] = 1 */
  double *mcum;    /* nseg + 1 cumulative mass weights (of d^3), mcum[nseg] = 1 */
  int mono;        /* dmin == dmax */
  int64_t seed;
  granula__rng rng;
};

/* integral of d^q over [a, b] for q in {-3, 0, 3} */
static double seg_int(int q, double a, double b) {
  switch (q) {
  case -3: return 0.5 * (1.0 / (a * a) - 1.0 / (b * b));
  case 0: return b - a;
  default: return 0.25 * (b * b * b * b - a * a * a * a);
  }
}

static int psd_alloc(granula_ctx *ctx, size_t nseg, granula_psd **out) {
  granula_psd *p = granula__calloc(ctx, 1, sizeof *p);
  double *buf = granula__calloc(ctx, 4 * nseg + 3, sizeof(double));
  if (!p || !buf) {
    granula__free(ctx, p);
    granula__free(ctx, buf);
    return granula__error(ctx, GRANULA_E_NOMEM, "granula_psd_create: out of memory for %zu segments", nseg);
  }
  p->ctx = ctx;
  p->nseg = nseg;
  p->d = buf;
  p->c = buf + nseg + 1;
  p->ncum = buf + 2 * nseg + 1;
  p->mcum = buf + 3 * nseg + 2;
  *out = p;
  return GRANULA_OK;
}

int granula_psd_create_table(granula_ctx *ctx, size_t npts, const double *diam, const double *percent,
                             int basis, int64_t seed, granula_psd **out) {
  if (out) *out = NULL;
  if (!ctx) return GRANULA_E_INVALID;
  if (!out || !diam || !percent)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_psd_create_table: NULL %s",
                          !out ? "psd" : !diam ? "diam" : "percent_passing");
  if (npts < 2) return granula__error(ctx, GRANULA_E_INVALID, "granula_psd_create_table: npts = %zu < 2", npts);
  if (basis != GRANULA_PSD_BY_NUMBER && basis != GRANULA_PSD_BY_MASS)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_psd_create_table: basis %d is not GRANULA_PSD_BY_*", basis);
  for (size_t k = 0; k < npts; k++) {
    if (!(diam[k] > 0) || !isfinite(diam[k]))
      return granula__error(ctx, GRANULA_E_INVALID, "granula_psd_create_table: diam[%zu] = %g is not > 0", k, diam[k]);
    if (k > 0 && !(diam[k] > diam[k - 1]))
      return granula__error(ctx, GRANULA_E_INVALID, "granula_psd_create_table: diam[%zu] = %g not above diam[%zu] = %g",
                            k, diam[k], k - 1, diam[k - 1]);
    if (!(percent[k] >= 0 && percent[k] <= 100))
      return granula__error(ctx, GRANULA_E_INVALID, "granula_psd_create_table: percent_passing[%zu] = %g outside [0, 100]",
                            k, percent[k]);
    if (k > 0 && percent[k] < percent[k - 1])
      return granula__error(ctx, GRANULA_E_INVALID, "granula_psd_create_table: percent_passing[%zu] = %g decreases", k,
                            percent[k]);
  }
  if (percent[0] != 0 || percent[npts - 1] != 100)
    return granula__error(ctx, GRANULA_E_INVALID,
                          "granula_psd_create_table: percent_passing must run from 0 to 100 (got %g .. %g)", percent[0],
                          percent[npts - 1]);
  granula_psd *p;
  int st = psd_alloc(ctx, npts - 1, &p);
  if (st) return st;
  int q = basis == GRANULA_PSD_BY_MASS ? -3 : 0;
  double ntot = 0, mtot = 0;
  p->d[0] = diam[0];
  for (size_t k = 0; k + 1 < npts; k++) {
    double a = diam[k], b = diam[k + 1], w = (percent[k + 1] - percent[k]) / 100.0;
    p->d[k + 1] = b;
    /* the basis fraction w is spread uniformly over [a, b]: basis density
     * w / (b - a) = c d^(q + (basis == mass ? 3 : 0)) */
    p->c[k] = w / (b - a);
    ntot += p->c[k] * seg_int(q, a, b);
    mtot += p->c[k] * seg_int(q + 3, a, b);
  }
  double nc = 0, mc = 0;
  for (size_t k = 0; k + 1 < npts; k++) {
    p->ncum[k] = nc / ntot;
    p->mcum[k] = mc / mtot;
    nc += p->c[k] * seg_int(q, p->d[k], p->d[k + 1]);
    mc += p->c[k] * seg_int(q + 3, p->d[k], p->d[k + 1]);
  }
  p->ncum[npts - 1] = 1.0;
  p->mcum[npts - 1] = 1.0;
  for (size_t k = 0; k + 1 < npts; k++) {
    p->c[k] /= ntot; /* number density normalised to 1 */
  }
  p->basis = basis;
  p->seed = seed;
  granula__rng_seed(&p->rng, seed);
  granula__ctx_retain(ctx);
  *out = p;
  return GRANULA_OK;
}

int granula_psd_create_uniform(granula_ctx *ctx, double dmin, double dmax, int64_t seed, granula_psd **out) {
  if (out) *out = NULL;
  if (!ctx) return GRANULA_E_INVALID;
  if (!out) return granula__error(ctx, GRANULA_E_INVALID, "granula_psd_create_uniform: NULL psd");
  if (!(dmin > 0) || !isfinite(dmin) || !(dmax >= dmin) || !isfinite(dmax))
    return granula__error(ctx, GRANULA_E_INVALID, "granula_psd_create_uniform: need 0 < dmin <= dmax (got %g, %g)", dmin,
                          dmax);
  if (dmax > dmin) {
    const double d[2] = {dmin, dmax}, P[2] = {0, 100};
    return granula_psd_create_table(ctx, 2, d, P, GRANULA_PSD_BY_NUMBER, seed, out);
  }
  granula_psd *p;
  int st = psd_alloc(ctx, 1, &p);
  if (st) return st;
  p->mono = 1;
  p->d[0] = p->d[1] = dmin;
  p->ncum[1] = p->mcum[1] = 1.0;
  p->basis = GRANULA_PSD_BY_NUMBER;
  p->seed = seed;
  granula__rng_seed(&p->rng, seed);
  granula__ctx_retain(ctx);
  *out = p;
  return GRANULA_OK;
}

int granula_psd_destroy(granula_psd *p) {
  if (!p) return GRANULA_OK;
  granula_ctx *ctx = p->ctx;
  granula__free(ctx, p->d);
  granula__free(ctx, p);
  granula__ctx_release(ctx);
  return GRANULA_OK;
}

int granula_psd_seed(granula_psd *p, int64_t seed) {
  if (!p) return GRANULA_E_INVALID;
  p->seed = seed;
  granula__rng_seed(&p->rng, seed);
  return GRANULA_OK;
}

/* one diameter by inversion */
static double psd_draw(granula_psd *p) {
  if (p->mono) return p->d[0];
  double u = granula__rng_uniform(&p->rng);
  /* segment: largest k with ncum[k] <= u (binary search) */
  size_t lo = 0, hi = p->nseg; /* ncum[lo] <= u < ncum[hi] */
  while (hi - lo > 1) {
    size_t mid = (lo + hi) / 2;
    if (p->ncum[mid] <= u) lo = mid;
    else hi = mid;
  }
  size_t k = lo;
  double a = p->d[k], b = p->d[k + 1];
  double span = p->ncum[k + 1] - p->ncum[k];
  double t = span > 0 ? (u - p->ncum[k]) / span : 0.5;
  if (t < 0) t = 0;
  if (t > 1) t = 1;
  double d;
  if (p->basis == GRANULA_PSD_BY_MASS) {
    double ia = 1.0 / (a * a), ib = 1.0 / (b * b);
    d = 1.0 / sqrt(ia - t * (ia - ib));
  } else {
    d = a + t * (b - a);
  }
  return d < a ? a : d > b ? b : d;
}

int granula_psd_sample(granula_psd *p, size_t n, double *diam) {
  if (!p) return GRANULA_E_INVALID;
  if (!diam && n) return granula__error(p->ctx, GRANULA_E_INVALID, "granula_psd_sample: NULL diam for n = %zu", n);
  for (size_t i = 0; i < n; i++) diam[i] = psd_draw(p);
  return GRANULA_OK;
}

double granula__psd_draw(granula_psd *p) { return psd_draw(p); }

int granula_psd_cdf(const granula_psd *p, double d, int basis, double *F) {
  if (!p) return GRANULA_E_INVALID;
  if (!F || (basis != GRANULA_PSD_BY_NUMBER && basis != GRANULA_PSD_BY_MASS) || isnan(d))
    return granula__error(p->ctx, GRANULA_E_INVALID, "granula_psd_cdf: %s", !F ? "NULL fraction" : isnan(d) ? "d is NaN" : "bad basis");
  if (p->mono) {
    *F = d >= p->d[0] ? 1.0 : 0.0;
    return GRANULA_OK;
  }
  if (d <= p->d[0]) {
    *F = 0;
    return GRANULA_OK;
  }
  if (d >= p->d[p->nseg]) {
    *F = 1;
    return GRANULA_OK;
  }
  size_t k = 0;
  while (k + 1 < p->nseg && d >= p->d[k + 1]) k++;
  int q = p->basis == GRANULA_PSD_BY_MASS ? -3 : 0;
  if (basis == GRANULA_PSD_BY_NUMBER) {
    *F = p->ncum[k] + p->c[k] * seg_int(q, p->d[k], d);
  } else {
    /* mass weights: c_k int d^(q+3), normalised by the total */
    double mtot = 0;
    for (size_t j = 0; j < p->nseg; j++) mtot += p->c[j] * seg_int(q + 3, p->d[j], p->d[j + 1]);
    *F = p->mcum[k] + p->c[k] * seg_int(q + 3, p->d[k], d) / mtot;
  }
  if (*F > 1) *F = 1;
  return GRANULA_OK;
}

int granula_psd_range(const granula_psd *p, double *dmin, double *dmax) {
  if (!p) return GRANULA_E_INVALID;
  if (dmin) *dmin = p->d[0];
  if (dmax) *dmax = p->d[p->nseg];
  return GRANULA_OK;
}

int granula_psd_mean_volume(const granula_psd *p, double *v) {
  if (!p) return GRANULA_E_INVALID;
  if (!v) return granula__error(p->ctx, GRANULA_E_INVALID, "granula_psd_mean_volume: NULL volume");
  const double pi6 = 3.14159265358979323846 / 6.0;
  if (p->mono) {
    *v = pi6 * p->d[0] * p->d[0] * p->d[0];
    return GRANULA_OK;
  }
  int q = p->basis == GRANULA_PSD_BY_MASS ? -3 : 0;
  double m3 = 0;
  for (size_t k = 0; k < p->nseg; k++) m3 += p->c[k] * seg_int(q + 3, p->d[k], p->d[k + 1]);
  *v = pi6 * m3;
  return GRANULA_OK;
}

granula_ctx *granula__psd_ctx(const granula_psd *p) { return p->ctx; }
