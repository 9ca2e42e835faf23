/* Scene helpers and measurements: PSDs, random packing, Love-Weber stress,
 * principal values, porosity, flow front, profile, energies, fluxes; and,
 * with the DEM engine, floor, deposition and the servo triaxial cell. */
#include "check_util.h"
#include "validate/scene_common.h"

#include <stdio.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

/* ------------------------------------------------------------------ PSD */

static int cmp_d(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Kolmogorov-Smirnov statistic of sorted samples against a CDF callback. */
typedef double (*cdf_fn)(void *user, double x);
static double ks_stat(const double *sorted, size_t n, cdf_fn F, void *user) {
  double D = 0;
  for (size_t i = 0; i < n; i++) {
    double f = F(user, sorted[i]);
    double a = fabs(f - (double)i / (double)n), b = fabs((double)(i + 1) / (double)n - f);
    if (a > D) D = a;
    if (b > D) D = b;
  }
  return D;
}

static double psd_cdf_number(void *user, double x) {
  double F;
  granula_psd_cdf((granula_psd *)user, x, GRANULA_PSD_BY_NUMBER, &F);
  return F;
}

typedef struct {
  double a, b;
} range;
static double uniform_cdf(void *user, double x) {
  range *r = user;
  return x <= r->a ? 0 : x >= r->b ? 1 : (x - r->a) / (r->b - r->a);
}

/* The KS critical value for significance 0.001 is 1.949 / sqrt(N)
 * (Kolmogorov's limit distribution, accurate for N > 100): a correct
 * sampler exceeds it with probability 1e-3; the seeds are fixed, so the
 * test is deterministic. */
#define KS_C001 1.949
#define NKS 20000

START_TEST(psd_uniform_ks_and_seed) {
  granula_ctx *c = gr_ctx();
  granula_psd *p;
  GR_OK(c, granula_psd_create_uniform(c, 1e-3, 2e-3, 42, &p));
  double *d = malloc(NKS * sizeof *d), *e = malloc(NKS * sizeof *e);
  GR_OK(c, granula_psd_sample(p, NKS, d));
  /* reproducible: reseeding repeats the stream, bit for bit */
  GR_OK(c, granula_psd_seed(p, 42));
  GR_OK(c, granula_psd_sample(p, NKS, e));
  ck_assert(memcmp(d, e, NKS * sizeof *d) == 0);
  GR_OK(c, granula_psd_seed(p, 43));
  GR_OK(c, granula_psd_sample(p, NKS, e));
  ck_assert(memcmp(d, e, NKS * sizeof *d) != 0);
  for (size_t i = 0; i < NKS; i++) ck_assert(d[i] >= 1e-3 && d[i] <= 2e-3);
  qsort(d, NKS, sizeof *d, cmp_d);
  range r = {1e-3, 2e-3};
  double D = ks_stat(d, NKS, uniform_cdf, &r);
  fprintf(stderr, "psd uniform: KS D = %.4f (bound %.4f, N = %d)\n", D, KS_C001 / sqrt(NKS), NKS);
  ck_assert_msg(D < KS_C001 / sqrt(NKS), "KS D = %g >= %g", D, KS_C001 / sqrt(NKS));
  /* power: the same sample is far from a uniform law on [1, 2.2] mm */
  range wrong = {1e-3, 2.2e-3};
  ck_assert(ks_stat(d, NKS, uniform_cdf, &wrong) > 3 * KS_C001 / sqrt(NKS));
  double v;
  GR_OK(c, granula_psd_mean_volume(p, &v));
  /* E[pi d^3/6] for d ~ U(a, b): pi (b^4 - a^4) / (24 (b - a)) */
  ck_assert(gr_reldiff(v, PI * (16e-12 - 1e-12) / (24 * 1e-3)) < 1e-12);
  /* monodisperse */
  granula_psd *m;
  GR_OK(c, granula_psd_create_uniform(c, 2e-3, 2e-3, 1, &m));
  GR_OK(c, granula_psd_sample(m, 10, e));
  for (int i = 0; i < 10; i++) ck_assert(e[i] == 2e-3);
  granula_psd_destroy(m);
  free(d);
  free(e);
  granula_psd_destroy(p);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

/* A sieve curve with the thesis's features (Table 4-1 / Fig. 4-1 /
 * Appendix C): D10 = 2 mm, dmax / dmin = 2.  (Fig. 4-1 itself is not in
 * the text extraction; this is a reconstruction, see docs/experiments.md.) */
static const double SIEVE_D[5] = {1.8e-3, 2.0e-3, 2.4e-3, 3.0e-3, 3.6e-3};
static const double SIEVE_P[5] = {0, 10, 50, 85, 100};

START_TEST(psd_mass_curve_reproduced) {
  granula_ctx *c = gr_ctx();
  granula_psd *p;
  GR_OK(c, granula_psd_create_table(c, 5, SIEVE_D, SIEVE_P, GRANULA_PSD_BY_MASS, 7, &p));
  /* the curve itself is the table at its points */
  for (int k = 0; k < 5; k++) {
    double F;
    GR_OK(c, granula_psd_cdf(p, SIEVE_D[k], GRANULA_PSD_BY_MASS, &F));
    ck_assert_msg(fabs(F - SIEVE_P[k] / 100) < 1e-12, "F(%g) = %g", SIEVE_D[k], F);
  }
  double *d = malloc(NKS * sizeof *d);
  GR_OK(c, granula_psd_sample(p, NKS, d));
  /* independent check straight from the table: the sample's MASS fraction
   * finer than each sieve size.  Its standard error with weights d^3
   * (spread 8x) is below sqrt(0.25 / (0.8 N)) = 0.004; tolerance 0.02 is
   * 5 standard errors. */
  double mtot = 0;
  for (size_t i = 0; i < NKS; i++) mtot += d[i] * d[i] * d[i];
  double worst = 0;
  for (int k = 1; k < 4; k++) {
    double mf = 0;
    for (size_t i = 0; i < NKS; i++)
      if (d[i] < SIEVE_D[k]) mf += d[i] * d[i] * d[i];
    double err = fabs(mf / mtot - SIEVE_P[k] / 100);
    if (err > worst) worst = err;
  }
  ck_assert_msg(worst < 0.02, "mass fraction error %g", worst);
  /* KS against the number CDF implied by the curve */
  qsort(d, NKS, sizeof *d, cmp_d);
  double D = ks_stat(d, NKS, psd_cdf_number, p);
  fprintf(stderr, "psd sieve curve: KS D = %.4f (bound %.4f), worst mass-fraction error %.4f (tol 0.02)\n", D,
          KS_C001 / sqrt(NKS), worst);
  ck_assert_msg(D < KS_C001 / sqrt(NKS), "KS D = %g", D);
  /* power: reading the sieve curve as a number curve is detectably wrong */
  granula_psd *wrong;
  GR_OK(c, granula_psd_create_table(c, 5, SIEVE_D, SIEVE_P, GRANULA_PSD_BY_NUMBER, 7, &wrong));
  ck_assert(ks_stat(d, NKS, psd_cdf_number, wrong) > 3 * KS_C001 / sqrt(NKS));
  granula_psd_destroy(wrong);
  free(d);
  granula_psd_destroy(p);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

START_TEST(psd_errors) {
  granula_ctx *c = gr_ctx();
  granula_psd *p = (granula_psd *)1;
  char msg[256];
  ck_assert_int_eq(granula_psd_create_uniform(c, 2e-3, 1e-3, 0, &p), GRANULA_E_INVALID);
  ck_assert_ptr_null(p);
  granula_ctx_last_error(c, msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "dmin"));
  const double dd[3] = {1, 2, 2}, pp[3] = {0, 50, 100}, pq[3] = {0, 60, 50}, pr[3] = {5, 50, 100};
  ck_assert_int_eq(granula_psd_create_table(c, 3, dd, pp, GRANULA_PSD_BY_MASS, 0, &p), GRANULA_E_INVALID);
  const double de[3] = {1, 2, 3};
  ck_assert_int_eq(granula_psd_create_table(c, 3, de, pq, GRANULA_PSD_BY_MASS, 0, &p), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_psd_create_table(c, 3, de, pr, GRANULA_PSD_BY_MASS, 0, &p), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_psd_create_table(c, 3, de, pp, 0, 0, &p), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_psd_create_table(c, 1, de, pp, GRANULA_PSD_BY_MASS, 0, &p), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_psd_create_table(c, 3, NULL, pp, GRANULA_PSD_BY_MASS, 0, &p), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_psd_sample(NULL, 1, NULL), GRANULA_E_INVALID);
  GR_OK(c, granula_psd_create_table(c, 3, de, pp, GRANULA_PSD_BY_MASS, 0, &p));
  ck_assert_int_eq(granula_psd_sample(p, 3, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_psd_cdf(p, 1.5, 99, NULL), GRANULA_E_INVALID);
  granula_psd_destroy(p);
  ck_assert_int_eq(granula_psd_destroy(NULL), GRANULA_OK);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

/* --------------------------------------------------------- random packing */

static double min_gap(size_t n, const double *x, const double *r, const double *len, const int *per) {
  double g = INFINITY;
  for (size_t i = 0; i < n; i++)
    for (size_t j = i + 1; j < n; j++) {
      double d2 = 0;
      for (int k = 0; k < 3; k++) {
        double d = x[3 * i + k] - x[3 * j + k];
        if (per && per[k]) d -= len[k] * nearbyint(d / len[k]);
        d2 += d * d;
      }
      double s = sqrt(d2) - r[i] - r[j];
      if (s < g) g = s;
    }
  return g;
}

START_TEST(pack_no_overlap_reproducible) {
  granula_ctx *c = gr_ctx();
  granula_psd *p;
  GR_OK(c, granula_psd_create_table(c, 5, SIEVE_D, SIEVE_P, GRANULA_PSD_BY_MASS, 11, &p));
  const size_t n = 3000;
  const double lo[3] = {0, 0, 0}, hi[3] = {0.04, 0.03, 0.06};
  double *x = malloc(3 * n * sizeof *x), *r = malloc(n * sizeof *r);
  double *x2 = malloc(3 * n * sizeof *x), *r2 = malloc(n * sizeof *r);
  size_t m, m2;
  double phi, phi2;
  GR_OK(c, granula_pack_random(p, 5, lo, hi, NULL, n, 50, 0.0, x, r, &m, &phi));
  ck_assert_msg(m > n / 2, "placed %zu of %zu", m, n);
  double len[3] = {hi[0], hi[1], hi[2]};
  ck_assert_msg(min_gap(m, x, r, len, NULL) >= 0, "overlap");
  for (size_t i = 0; i < m; i++)
    for (int k = 0; k < 3; k++) ck_assert(x[3 * i + k] - r[i] >= lo[k] && x[3 * i + k] + r[i] <= hi[k]);
  /* porosity as reported = 1 - sum V / V_box */
  double vs = 0;
  for (size_t i = 0; i < m; i++) vs += 4.0 / 3.0 * PI * r[i] * r[i] * r[i];
  ck_assert(gr_reldiff(phi, 1 - vs / (hi[0] * hi[1] * hi[2])) < 1e-12);
  /* the same seeds reproduce the packing bit for bit */
  GR_OK(c, granula_psd_seed(p, 11));
  GR_OK(c, granula_pack_random(p, 5, lo, hi, NULL, n, 50, 0.0, x2, r2, &m2, &phi2));
  ck_assert_uint_eq(m, m2);
  ck_assert(memcmp(x, x2, 3 * m * sizeof *x) == 0 && memcmp(r, r2, m * sizeof *r) == 0);
  /* periodic in x and y, with a surface gap, nearest-image separations */
  const int per[3] = {1, 1, 0};
  GR_OK(c, granula_psd_seed(p, 11));
  GR_OK(c, granula_pack_random(p, 6, lo, hi, per, n, 50, 1e-4, x2, r2, &m2, &phi2));
  ck_assert(memcmp(x, x2, 3 * (m < m2 ? m : m2) * sizeof *x) != 0);
  ck_assert_msg(min_gap(m2, x2, r2, len, per) >= 1e-4 * (1 - 1e-9), "gap violated");
  for (size_t i = 0; i < m2; i++) ck_assert(x2[3 * i] >= 0 && x2[3 * i] < hi[0] && x2[3 * i + 2] - r2[i] >= 0);
  /* errors: box thinner than dmax */
  const double thin[3] = {0.04, 0.03, 0.003};
  ck_assert_int_eq(granula_pack_random(p, 5, lo, thin, NULL, n, 50, 0.0, x, r, &m, &phi), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_pack_random(p, 5, lo, hi, NULL, n, 0, 0.0, x, r, &m, &phi), GRANULA_E_INVALID);
  free(x), free(r), free(x2), free(r2);
  granula_psd_destroy(p);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

START_TEST(pack_and_psd_fault_injection) {
  gr_fail_alloc a = {-1, 0, 0};
  granula_ctx *c = NULL;
  ck_assert_int_eq(granula_ctx_create(gr_fail_alloc_fn, &a, &c), GRANULA_OK);
  double x[300], r[100];
  int ok = 0;
  for (long k = 0; k < 20 && !ok; k++) {
    a.budget = a.count + k;
    granula_psd *p = NULL;
    int st = granula_psd_create_table(c, 5, SIEVE_D, SIEVE_P, GRANULA_PSD_BY_MASS, 3, &p);
    if (st != GRANULA_OK) {
      ck_assert_int_eq(st, GRANULA_E_NOMEM);
      ck_assert_ptr_null(p);
      continue;
    }
    const double lo[3] = {0, 0, 0}, hi[3] = {0.02, 0.02, 0.02};
    size_t m = 99;
    st = granula_pack_random(p, 1, lo, hi, NULL, 100, 20, 0, x, r, &m, NULL);
    if (st != GRANULA_OK) {
      ck_assert_int_eq(st, GRANULA_E_NOMEM);
      ck_assert_uint_eq(m, 99); /* nothing written */
    } else {
      ok = 1;
    }
    granula_psd_destroy(p);
    ck_assert_int_eq(a.live, 1); /* only the context */
  }
  ck_assert(ok);
  a.budget = -1;
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
  ck_assert_int_eq(a.live, 0);
}
END_TEST

/* ------------------------------------------------- Love-Weber stress */

/* Simple cubic lattice of spacing a, every vertical contact carrying a
 * compressive normal force Fz and every x contact Fx: the exact average
 * stress over a box of whole cells is sigma_zz = Fz / a^2,
 * sigma_xx = Fx / a^2, zero elsewhere. */
START_TEST(stress_cubic_lattice) {
  granula_ctx *c = gr_ctx();
  const int nx = 4, ny = 3, nz = 5;
  const double a = 2e-3, Fz = 3.5, Fx = 1.25;
  size_t nc = 0, cap = (size_t)(nx + 2) * (ny + 2) * (nz + 2) * 2;
  double *data = calloc(cap * GRANULA_CONTACT_DATA, sizeof *data);
  /* sites at (i + 1/2) a, i = -1 .. n; contacts between neighbours */
  for (int i = -1; i <= nx; i++)
    for (int j = -1; j <= ny; j++)
      for (int k = -1; k <= nz; k++) {
        double xi[3] = {(i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a};
        for (int dir = 0; dir < 3; dir += 2) { /* x and z neighbours */
          double *d = data + nc * GRANULA_CONTACT_DATA;
          double F = dir == 2 ? Fz : Fx;
          for (int q = 0; q < 3; q++) {
            d[q] = xi[q] + (q == dir ? 0.5 * a : 0);  /* contact point */
            d[3 + q] = q == dir ? a : 0;             /* branch i -> j */
            d[6 + q] = q == dir ? -F : 0;            /* normal force on i: pushed away from j */
            d[9 + q] = 0;
          }
          nc++;
        }
      }
  const double lo[3] = {0, 0, 0}, hi[3] = {nx * a, ny * a, nz * a};
  double s[9];
  GR_OK(c, granula_stress_from_contacts(c, nc, data, lo, hi, s));
  /* exact up to rounding of the sums: 1e-12 relative */
  ck_assert_msg(gr_reldiff(s[8], Fz / (a * a)) < 1e-12, "szz %g vs %g", s[8], Fz / (a * a));
  ck_assert_msg(gr_reldiff(s[0], Fx / (a * a)) < 1e-12, "sxx %g", s[0]);
  for (int q = 1; q < 8; q++)
    if (q != 4) ck_assert(fabs(s[q]) < 1e-12 * Fz / (a * a));
  ck_assert(fabs(s[4]) < 1e-12 * Fz / (a * a));
  /* tension is negative */
  for (size_t q = 0; q < nc; q++)
    for (int k = 6; k < 9; k++) data[q * GRANULA_CONTACT_DATA + k] *= -1;
  GR_OK(c, granula_stress_from_contacts(c, nc, data, lo, hi, s));
  ck_assert(gr_reldiff(s[8], -Fz / (a * a)) < 1e-12);
  /* tangential forces enter too: a shear force on the z contacts gives
   * sigma_xz = -(1/V) sum f_x l_z = T / a^2 for f_x = -T */
  for (size_t q = 0; q < nc; q++) {
    double *d = data + q * GRANULA_CONTACT_DATA;
    if (d[5] != 0) d[9] = -0.5;
  }
  GR_OK(c, granula_stress_from_contacts(c, nc, data, lo, hi, s));
  ck_assert(gr_reldiff(s[2], 0.5 / (a * a)) < 1e-12);
  ck_assert(fabs(s[6]) < 1e-9);
  ck_assert_int_eq(granula_stress_from_contacts(c, nc, data, hi, lo, s), GRANULA_E_INVALID);
  free(data);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

/* A column of N spheres of weight w on a wall: contact k (from the bottom,
 * k = 0 the wall) carries (N - k) w.  Love-Weber over a box holding it:
 * V sigma_zz = N w r (wall, half branch) + sum_{k=1}^{N-1} (N - k) w 2r
 *            = w r N^2. */
START_TEST(stress_column_on_wall) {
  granula_ctx *c = gr_ctx();
  const int N = 7;
  const double r = 1e-3, w = 0.02;
  double data[7 * GRANULA_CONTACT_DATA] = {0};
  for (int k = 0; k < N; k++) {
    double *d = data + k * GRANULA_CONTACT_DATA;
    d[2] = 2 * r * k;                     /* contact point */
    d[5] = k == 0 ? -r : 2 * r;           /* wall: centre -> contact point (down) */
    d[8] = k == 0 ? N * w : -(N - k) * w; /* force on i (the lower particle; the particle itself for the wall) */
  }
  const double lo[3] = {-r, -r, -1e-9}, hi[3] = {r, r, 2 * r * N};
  double s[9];
  GR_OK(c, granula_stress_from_contacts(c, N, data, lo, hi, s));
  double V = 2 * r * 2 * r * (2 * r * N + 1e-9);
  ck_assert_msg(gr_reldiff(s[8], w * r * N * N / V) < 1e-12, "%g vs %g", s[8], w * r * N * N / V);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

/* -------------------------------------------------- principal values */

static void rot_matrix(double ax, double ay, double az, double R[9]) {
  double cx = cos(ax), sx = sin(ax), cy = cos(ay), sy = sin(ay), cz = cos(az), sz = sin(az);
  double Rx[9] = {1, 0, 0, 0, cx, -sx, 0, sx, cx}, Ry[9] = {cy, 0, sy, 0, 1, 0, -sy, 0, cy},
         Rz[9] = {cz, -sz, 0, sz, cz, 0, 0, 0, 1}, T[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      T[3 * i + j] = 0;
      for (int k = 0; k < 3; k++) T[3 * i + j] += Ry[3 * i + k] * Rx[3 * k + j];
    }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      R[3 * i + j] = 0;
      for (int k = 0; k < 3; k++) R[3 * i + j] += Rz[3 * i + k] * T[3 * k + j];
    }
}

/* s = R diag(l) R^T; columns of R are the eigenvectors */
static void make_tensor(const double l[3], const double R[9], double s[9]) {
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      s[3 * i + j] = 0;
      for (int k = 0; k < 3; k++) s[3 * i + j] += R[3 * i + k] * l[k] * R[3 * j + k];
    }
}

START_TEST(principal_values_known) {
  granula_ctx *c = gr_ctx();
  const double cases[6][3] = {{3e5, 1e5, 1e5}, {5, 2, -1}, {2, 2, 1}, {7, 7, 7}, {1, -4, -4}, {1e5, 1e5 - 1e-3, 1e3}};
  /* cases 2-5 have a repeated (or, case 5, 1e-8-close) pair */
  double worst_val = 0, worst_rep = 0, worst_vec = 0;
  for (int t = 0; t < 6; t++)
    for (int rot = 0; rot < 4; rot++) {
      double R[9], s[9], v[3], vec[9];
      rot_matrix(0.3 * rot, 0.7 * rot + 0.1, -0.4 * rot, R);
      make_tensor(cases[t], R, s);
      GR_OK(c, granula_principal_values(c, s, v, vec));
      double scale = fabs(cases[t][0]) + fabs(cases[t][1]) + fabs(cases[t][2]);
      double sorted[3] = {cases[t][0], cases[t][1], cases[t][2]};
      qsort(sorted, 3, sizeof(double), cmp_d);
      for (int k = 0; k < 3; k++) {
        double e = fabs(v[k] - sorted[2 - k]) / scale;
        if (t < 2 && e > worst_val) worst_val = e;
        if (t >= 2 && e > worst_rep) worst_rep = e;
        /* A v = l v for every returned vector, and unit length */
        double res = 0, nrm = 0;
        for (int i = 0; i < 3; i++) {
          double av = 0;
          for (int j = 0; j < 3; j++) av += s[3 * i + j] * vec[3 * k + j];
          res += (av - v[k] * vec[3 * k + i]) * (av - v[k] * vec[3 * k + i]);
          nrm += vec[3 * k + i] * vec[3 * k + i];
        }
        ck_assert_msg(fabs(nrm - 1) < 1e-12, "case %d rot %d vec %d: norm %g", t, rot, k, nrm);
        if (sqrt(res) / scale > worst_vec) worst_vec = sqrt(res) / scale;
      }
      /* orthogonal set */
      for (int k = 0; k < 3; k++)
        for (int m = k + 1; m < 3; m++) {
          double d = vec[3 * k] * vec[3 * m] + vec[3 * k + 1] * vec[3 * m + 1] + vec[3 * k + 2] * vec[3 * m + 2];
          ck_assert_msg(fabs(d) < 1e-6, "case %d: vectors %d %d not orthogonal (%g)", t, k, m, d);
        }
    }
  /* closed form: distinct values to 1e-12 of the tensor's scale.  For a
   * repeated pair acos() is evaluated next to +-1, where its argument's
   * rounding (1e-16) becomes sqrt(1e-16) = 1e-8 in the angle: values to
   * 1e-7 then, and residuals |A v - l v| to 1e-7 of the scale. */
  ck_assert_msg(worst_val < 1e-12, "value error %g", worst_val);
  ck_assert_msg(worst_rep < 1e-7, "repeated-value error %g", worst_rep);
  ck_assert_msg(worst_vec < 1e-7, "vector residual %g", worst_vec);
  /* asymmetric input: the symmetric part is used */
  double s[9] = {1, 2, 0, 0, 1, 0, 0, 0, 5}, v[3];
  GR_OK(c, granula_principal_values(NULL, s, v, NULL));
  ck_assert(fabs(v[0] - 5) < 1e-12 && fabs(v[1] - 2) < 1e-12 && fabs(v[2]) < 1e-12);
  s[0] = NAN;
  ck_assert_int_eq(granula_principal_values(c, s, v, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

/* ------------------------------------------------------------ porosity */

/* Lattice spheres (simple cubic: touching spheres, radius a/2; FCC:
 * touching along face diagonals) in a box of whole unit cells at any
 * offset have the porosity of the lattice exactly: 1 - pi/6 (SC) and
 * 1 - pi/(3 sqrt 2) (FCC); the closed-form overlap gives it to rounding,
 * down to a box of one unit cell. */
static void lattice_case(granula_ctx *c, int fcc, const double off[3], int cells, double *err, double *bound) {
  double a = 1e-3, r = fcc ? a / (2 * sqrt(2.0)) : a / 2;
  const double basis_sc[1][3] = {{0, 0, 0}};
  const double basis_fcc[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  int nb = fcc ? 4 : 1;
  int span = cells + 4;
  size_t n = (size_t)nb * span * span * span;
  double *x = malloc(3 * n * sizeof *x), *rad = malloc(n * sizeof *rad);
  size_t m = 0;
  for (int i = -2; i <= cells + 1; i++)
    for (int j = -2; j <= cells + 1; j++)
      for (int k = -2; k <= cells + 1; k++)
        for (int b = 0; b < nb; b++) {
          const double *bb = fcc ? basis_fcc[b] : basis_sc[b];
          x[3 * m] = (i + bb[0]) * a;
          x[3 * m + 1] = (j + bb[1]) * a;
          x[3 * m + 2] = (k + bb[2]) * a;
          rad[m++] = r;
        }
  double lo[3], hi[3];
  for (int q = 0; q < 3; q++) lo[q] = off[q] * a, hi[q] = lo[q] + cells * a;
  double n_est, eb;
  GR_OK(c, granula_porosity_spheres(c, m, x, rad, lo, hi, &n_est, &eb));
  double exact = fcc ? 1 - PI / (3 * sqrt(2.0)) : 1 - PI / 6;
  *err = n_est - exact;
  *bound = eb;
  free(x);
  free(rad);
}

START_TEST(porosity_lattices) {
  granula_ctx *c = gr_ctx();
  double err, bound;
  /* any offset, any box size: exact to rounding (closed-form overlap) */
  const double offs[5][3] = {{0.5, 0.5, 0.5}, {0.0, 0.5, 0.5}, {0.13, 0.41, 0.77}, {0.0, 0.0, 0.0}, {0.25, 0.6, 0.05}};
  for (int fcc = 0; fcc < 2; fcc++)
    for (int t = 0; t < 5; t++)
      for (int cells = 1; cells <= 8; cells *= 2) {
        lattice_case(c, fcc, offs[t], cells, &err, &bound);
        /* 1e-12: the sum of up to ~6000 overlap volumes, each exact to ~1e-15 relative */
        ck_assert_msg(fabs(err) < 1e-12 && bound == 0, "lattice %d off %d cells %d: err %g bound %g", fcc, t, cells,
                      err, bound);
      }
  /* a sphere thicker than the box: the slab |x| <= 1/2 of the unit ball,
   * pi (1 - 1/12), in a 1 x 10 x 10 box */
  double x[3] = {0, 0, 0}, r = 1.0, lo[3] = {-0.5, -5, -5}, hi[3] = {0.5, 5, 5}, n;
  GR_OK(c, granula_porosity_spheres(c, 1, x, &r, lo, hi, &n, NULL));
  ck_assert_msg(fabs(n - (1 - PI * 11.0 / 12.0 / 100.0)) < 1e-14, "slab porosity %.17g", n);
  r = -1;
  ck_assert_int_eq(granula_porosity_spheres(c, 1, x, &r, lo, hi, &n, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

/* -------------------------------------- front, origin, profile, energies */

START_TEST(front_hand_made) {
  granula_ctx *c = gr_ctx();
  double pos[300] = {0}, m[100], h0[100], hbar[100];
  for (int i = 0; i < 100; i++) {
    pos[3 * ((i * 37) % 100)] = i * 1e-3; /* shuffled order */
    m[i] = 1.0;
    h0[(i * 37) % 100] = i * 1e-3; /* initial height = final x, for the check */
  }
  double xf;
  GR_OK(c, granula_front_position(c, 100, pos, m, 0, 0.01, &xf));
  ck_assert(fabs(xf - 99e-3) < 1e-15); /* nothing ahead of the last: 0 < 1% */
  GR_OK(c, granula_front_position(c, 100, pos, m, 0, 0.05, &xf));
  ck_assert(fabs(xf - 95e-3) < 1e-15); /* 4% strictly ahead, 5% with it */
  /* one heavy straggler far ahead holding 2% of the mass: the 1% front
   * is at the straggler, the 3% front is back in the bulk */
  pos[0] = 1.0;
  m[0] = 100.0 * 0.02 / 0.98;
  GR_OK(c, granula_front_position(c, 100, pos, m, 0, 0.01, &xf));
  ck_assert(xf == 1.0);
  GR_OK(c, granula_front_position(c, 100, pos, m, 0, 0.03, &xf));
  ck_assert(fabs(xf - 99e-3) < 1e-15);
  /* origins of the grains ahead of the 5% front (equal masses again) */
  pos[0] = 0;
  m[0] = 1;
  size_t cnt;
  GR_OK(c, granula_front_origin(c, 100, pos, m, h0, 0, 0.05, 0.0, 0.1, hbar, &cnt));
  ck_assert_uint_eq(cnt, 4);
  double sum = 0;
  for (size_t k = 0; k < cnt; k++) sum += hbar[k];
  ck_assert(fabs(sum - (96 + 97 + 98 + 99) * 1e-2) < 1e-12);
  ck_assert_int_eq(granula_front_position(c, 100, pos, m, 3, 0.01, &xf), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_front_position(c, 100, pos, m, 0, 1.0, &xf), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

START_TEST(profile_hand_made) {
  granula_ctx *c = gr_ctx();
  /* a triangle of contact points z = 0.1 - x on x in [0, 0.1), one wall
   * contact higher up (ignored) and one point outside the range */
  int64_t ids[2 * 102];
  double data[102 * GRANULA_CONTACT_DATA] = {0};
  for (int i = 0; i < 100; i++) {
    ids[2 * i] = i, ids[2 * i + 1] = i + 1;
    data[i * GRANULA_CONTACT_DATA + 0] = (i + 0.5) * 1e-3;
    data[i * GRANULA_CONTACT_DATA + 2] = 0.1 - (i + 0.5) * 1e-3;
  }
  ids[200] = 3, ids[201] = -1;
  data[100 * GRANULA_CONTACT_DATA + 0] = 0.05;
  data[100 * GRANULA_CONTACT_DATA + 2] = 5.0;
  ids[202] = 4, ids[203] = 9;
  data[101 * GRANULA_CONTACT_DATA + 0] = 0.5;
  data[101 * GRANULA_CONTACT_DATA + 2] = 7.0;
  double h[12];
  GR_OK(c, granula_profile_from_contacts(c, 102, ids, data, 0, 2, 0.0, 0.12, 12, h));
  for (int b = 0; b < 10; b++) ck_assert_msg(fabs(h[b] - (0.1 - (b * 10 + 0.5) * 1e-3)) < 1e-15, "bin %d: %g", b, h[b]);
  ck_assert(isnan(h[10]) && isnan(h[11]));
  ck_assert_int_eq(granula_profile_from_contacts(c, 102, ids, data, 2, 2, 0, 1, 2, h), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

START_TEST(energies_hand_made) {
  granula_ctx *c = gr_ctx();
  double pos[6] = {0, 0, 0.1, 1, 2, 0.3}, vel[6] = {1, 0, 0, 0, 3, 4}, om[6] = {0, 10, 0, 0, 0, 0};
  double m[2] = {2, 1}, r[2] = {0.01, 0.02}, g[3] = {0, 0, -9.81}, ref[3] = {0, 0, 0.1}, e[GRANULA_ENERGY_COUNT];
  GR_OK(c, granula_energies(c, 2, pos, vel, om, m, r, g, ref, 0.4, e));
  ck_assert(gr_reldiff(e[GRANULA_ENERGY_E0], 0.5 * 3 * 9.81 * 0.4) < 1e-14);
  ck_assert(gr_reldiff(e[GRANULA_ENERGY_EP], 1 * 9.81 * 0.2) < 1e-14);
  ck_assert(gr_reldiff(e[GRANULA_ENERGY_EK_TRANS], 0.5 * 2 * 1 + 0.5 * 1 * 25) < 1e-14);
  ck_assert(gr_reldiff(e[GRANULA_ENERGY_EK_ROT], 0.5 * 0.4 * 2 * 1e-4 * 100) < 1e-14);
  ck_assert(gr_reldiff(e[GRANULA_ENERGY_DISS], e[0] - e[1] - e[2] - e[3]) < 1e-14);
  /* gravity along x: heights are -x */
  double gx[3] = {-2, 0, 0}, ref0[3] = {0, 0, 0};
  GR_OK(c, granula_energies(c, 2, pos, vel, NULL, m, r, gx, ref0, 0.0, e));
  ck_assert(gr_reldiff(e[GRANULA_ENERGY_EP], 1 * 2 * 1.0) < 1e-14);
  ck_assert(e[GRANULA_ENERGY_EK_ROT] == 0);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

START_TEST(section_flux_hand_made) {
  granula_ctx *c = gr_ctx();
  /* three particles: two cross x = 0.05 forwards (at heights 0.005 and
   * 0.015), one crosses back; one stays behind. */
  double xb[4] = {0.04, 0.049, 0.06, 0.0};
  double pos[12] = {0.051, 0, 0.005, 0.05, 0, 0.015, 0.049, 0, 0.005, 0.01, 0, 0.0};
  double vel[12] = {2, 0, -1, 1, 0, 0, -1, 0, 0, 5, 0, 0};
  double m[4] = {1e-3, 2e-3, 1e-3, 1e-3}, rad[4] = {1e-3, 1e-3, 1e-3, 1e-3};
  double out[3 * GRANULA_FLUX_COUNT];
  const double M = 0.5, H = 0.1, g = 9.81, dt = 1e-3;
  GR_OK(c, granula_section_flux(c, 4, xb, pos, vel, NULL, m, rad, 0, 0.05, 2, 0.0, 0.02, 2, dt, M, H, g, out));
  double dE = 0.5 * 1e-3 * 5 + 0.5 * 2e-3 * 1 - 0.5 * 1e-3 * 1;
  double dpx = 1e-3 * 2 + 2e-3 * 1 - 1e-3 * (-1), dpz = -1e-3, dm = 1e-3 + 2e-3 - 1e-3;
  ck_assert(gr_reldiff(out[GRANULA_FLUX_P], dE / dt * 2 / (M * sqrt(g * g * g * H))) < 1e-13);
  ck_assert(gr_reldiff(out[GRANULA_FLUX_FX], dpx / dt / (M * g)) < 1e-13);
  ck_assert(gr_reldiff(out[GRANULA_FLUX_FZ], dpz / dt / (M * g)) < 1e-13);
  ck_assert(out[GRANULA_FLUX_FY] == 0);
  ck_assert(gr_reldiff(out[GRANULA_FLUX_MASS], dm / M / (dt / sqrt(H / g))) < 1e-13);
  /* layers: bottom layer holds particles 0 and 2, top layer particle 1 */
  double dm0 = 0, dm1 = 2e-3;
  ck_assert(fabs(out[GRANULA_FLUX_COUNT + GRANULA_FLUX_MASS] - dm0) < 1e-15);
  ck_assert(gr_reldiff(out[2 * GRANULA_FLUX_COUNT + GRANULA_FLUX_MASS], dm1 / M / (dt / sqrt(H / g))) < 1e-13);
  ck_assert_int_eq(granula_section_flux(c, 4, xb, pos, vel, NULL, m, rad, 0, 0.05, 0, 0.0, 0.02, 2, dt, M, H, g, out),
                   GRANULA_E_INVALID);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST


/* ============================================ with the DEM engine */

static granula_particles *mk_ps(granula_ctx *c, int *mat) {
  granula_particles *ps;
  GR_OK(c, granula_particles_create(c, &ps));
  GR_OK(c, granula_particles_add_material(ps, mat));
  return ps;
}

/* Rough floor: a hexagonal layer resting on z = 0, fixed, no overlaps
 * (also across the periodic y faces); a deposit on it settles, and at rest
 * the floor and its wall carry the deposit's weight (to 1%: the residual
 * kinetic energy threshold allows accelerations of 1e-3 g). */
START_TEST(floor_and_deposit) {
  granula_ctx *c = gr_ctx();
  int mat;
  granula_particles *ps = mk_ps(c, &mat);
  const double Lx = 0.03, Ly = 0.012;
  const double blo[3] = {-0.005, 0, -0.005}, bhi[3] = {Lx + 0.005, Ly, 0.1};
  const int per[3] = {0, 1, 0};
  GR_OK(c, granula_particles_set_box(ps, blo, bhi, per));
  granula_psd *psd;
  GR_OK(c, granula_psd_create_uniform(c, 1.8e-3, 3.6e-3, 3, &psd));
  const double flo[2] = {0, 0}, fhi[2] = {Lx, Ly};
  const int fper[2] = {0, 1};
  int64_t first, nf;
  GR_OK(c, granula_scene_add_floor(ps, psd, flo, fhi, fper, 0.0, mat, &first, &nf));
  ck_assert_int_eq(first, 0);
  /* 7 columns of spacing 3.6 mm fit in 30 mm; 2 rows tile the periodic 12 mm */
  ck_assert_int_eq(nf, 14);
  double *x = malloc(3 * nf * sizeof *x), *r = malloc(nf * sizeof *r), *fx = malloc(nf * sizeof *fx);
  GR_OK(c, granula_particles_get(ps, GRANULA_P_POSITION, 0, nf, x));
  GR_OK(c, granula_particles_get(ps, GRANULA_P_RADIUS, 0, nf, r));
  GR_OK(c, granula_particles_get(ps, GRANULA_P_FIXED, 0, nf, fx));
  double len[3] = {Lx, Ly, 1};
  const int pper[3] = {0, 1, 0};
  ck_assert(min_gap((size_t)nf, x, r, len, pper) >= 0);
  for (int64_t i = 0; i < nf; i++) {
    ck_assert(fx[i] == 1.0);
    ck_assert(fabs(x[3 * i + 2] - r[i]) < 1e-15);
    ck_assert(x[3 * i] - r[i] >= 0 && x[3 * i] + r[i] <= Lx);
  }
  int wall;
  const double o[3] = {0, 0, 0}, up[3] = {0, 0, 1};
  GR_OK(c, granula_particles_add_wall(ps, o, up, mat, &wall));
  int side;
  const double xr[3] = {Lx, 0, 0}, nl[3] = {1, 0, 0}, nr[3] = {-1, 0, 0};
  GR_OK(c, granula_particles_add_wall(ps, o, nl, mat, &side));
  GR_OK(c, granula_particles_add_wall(ps, xr, nr, mat, &side));
  /* 150 grains dropped from a loose cloud, damped to settle fast */
  GR_OK(c, granula_particles_set_material(ps, mat, GRANULA_MAT_DAMPING_NORMAL, 0.5));
  GR_OK(c, granula_particles_set_material(ps, mat, GRANULA_MAT_DAMPING_TANGENTIAL, 0.5));
  const size_t n = 150;
  double *px = malloc(3 * n * sizeof *px), *pr = malloc(n * sizeof *pr);
  int *pm = malloc(n * sizeof *pm);
  size_t placed;
  const double clo[3] = {0, 0, 0.004}, chi[3] = {Lx, Ly, 0.04};
  GR_OK(c, granula_pack_random(psd, 9, clo, chi, per, n, 100, 0.0, px, pr, &placed, NULL));
  for (size_t i = 0; i < placed; i++) pm[i] = mat;
  GR_OK(c, granula_particles_add(ps, placed, px, NULL, pr, pm, NULL));
  const double g[3] = {0, 0, -981};
  GR_OK(c, granula_particles_set_gravity(ps, g));
  GR_OK(c, granula_particles_set_timestep(ps, 1e-7));
  double W = 0;
  for (size_t i = 0; i < placed; i++) W += 2650 * 4.0 / 3.0 * PI * pr[i] * pr[i] * pr[i] * 981;
  /* at rest: translational kinetic energy below 1e-5 of W times a grain size */
  int settled;
  double por;
  const double mlo[3] = {0.004, 0, 0.004}, mhi[3] = {Lx - 0.004, Ly, 0.008};
  GR_OK(c, granula_scene_deposit(ps, 1e-5 * W * 2.7e-3, 0.1, 2000, mlo, mhi, &por, &settled));
  ck_assert_msg(settled, "deposit did not settle");
  double lost;
  GR_OK(c, granula_particles_measure(ps, GRANULA_M_LOST, &lost));
  ck_assert(lost == 0);
  ck_assert_msg(por > 0.3 && por < 0.6, "porosity %g", por);
  /* weight carried by the floor grains and the wall (the side walls are
   * vertical: friction on them could carry some; it is included) */
  double fw[3], Ffloor = 0;
  GR_OK(c, granula_particles_wall_force(ps, wall, fw));
  double *ff = malloc(3 * nf * sizeof *ff);
  GR_OK(c, granula_particles_get(ps, GRANULA_P_FORCE, 0, nf, ff));
  for (int64_t i = 0; i < nf; i++) Ffloor += ff[3 * i + 2];
  double m_floor = 0;
  for (int64_t i = 0; i < nf; i++) m_floor += 2650 * 4.0 / 3.0 * PI * r[i] * r[i] * r[i];
  /* the floor grains' force excludes their own (ignored) weight only if the
   * engine skips gravity on fixed grains; accept either */
  double fs1[3], fs2[3];
  GR_OK(c, granula_particles_wall_force(ps, side - 1, fs1));
  GR_OK(c, granula_particles_wall_force(ps, side, fs2));
  double carried = -(Ffloor + fw[2] + fs1[2] + fs2[2]);
  /* Newton: what the floor and walls carry is the weight plus the free
   * grains' net force, carried = W + sum F_z (exact, whatever the motion);
   * at rest the net force is small: below 3% of W (measured 1.4% at the
   * kinetic-energy threshold used here) */
  double *fr = malloc(3 * placed * sizeof *fr), Fnet = 0;
  GR_OK(c, granula_particles_get(ps, GRANULA_P_FORCE, nf, (int64_t)placed, fr));
  for (size_t i = 0; i < placed; i++) Fnet += fr[3 * i + 2];
  free(fr);
  double e1 = fabs(carried - (W + Fnet)) / W, e2 = fabs(carried - m_floor * 981 - (W + Fnet)) / W;
  fprintf(stderr, "deposit: %zu grains, porosity %.3f, carried %.5g N, W + net %.5g N (balance %.2g), net/W %.2g\n",
          placed, por, carried, W + Fnet, fmin(e1, e2), Fnet / W);
  ck_assert_msg(fmin(e1, e2) < 1e-6, "momentum balance off: carried %g N, W + net force %g N", carried, W + Fnet);
  ck_assert_msg(fabs(Fnet) < 0.03 * W, "net force on the deposit %g N is not small against its weight %g N", Fnet, W);
  free(x), free(r), free(fx), free(px), free(pr), free(pm), free(ff);
  granula_psd_destroy(psd);
  granula_particles_destroy(ps);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

/* Coordination of a simple cubic lattice, every neighbour pair overlapping
 * by 1e-6 d: 6 for the interior particles, and the counts by
 * GRANULA_P_COORDINATION agree. */
START_TEST(coordination_lattice) {
  granula_ctx *c = gr_ctx();
  int mat;
  granula_particles *ps = mk_ps(c, &mat);
  const int k = 6;
  const double d = 2e-3, a = d * (1 - 1e-6);
  double x[3 * 216], r[216];
  int m[216];
  int n = 0;
  for (int i = 0; i < k; i++)
    for (int j = 0; j < k; j++)
      for (int l = 0; l < k; l++) {
        x[3 * n] = i * a, x[3 * n + 1] = j * a, x[3 * n + 2] = l * a;
        r[n] = d / 2, m[n] = mat, n++;
      }
  GR_OK(c, granula_particles_add(ps, (size_t)n, x, NULL, r, m, NULL));
  GR_OK(c, granula_particles_set_timestep(ps, 1e-8));
  GR_OK(c, granula_particles_step(ps, 1));
  double cn;
  int64_t np;
  const double lo[3] = {0.5 * a, 0.5 * a, 0.5 * a}, hi[3] = {(k - 1.5) * a, (k - 1.5) * a, (k - 1.5) * a};
  GR_OK(c, granula_measure_coordination(ps, lo, hi, 0, &cn, &np));
  ck_assert_int_eq(np, (k - 2) * (k - 2) * (k - 2));
  ck_assert_msg(cn == 6.0, "interior coordination %g", cn);
  /* whole lattice: 3 k^2 (k - 1) contacts, each counted twice */
  const double lo2[3] = {-1, -1, -1}, hi2[3] = {1, 1, 1};
  GR_OK(c, granula_measure_coordination(ps, lo2, hi2, 1, &cn, &np));
  ck_assert(fabs(cn - 6.0 * k * k * (k - 1) / (k * k * k)) < 1e-12);
  granula_particles_destroy(ps);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

/* The load the fluid carries, from hand-set fluid forces: a grain given
 * the hydrostatic buoyancy alone carries nothing on the fluid, one given
 * its whole weight as an upward external force is carried entirely, a
 * grain outside the box and a fixed one do not count; the gravity may
 * point anywhere (here along -x). */
START_TEST(fluid_load_hand_made) {
  granula_ctx *c = gr_ctx();
  int mat;
  granula_particles *ps = mk_ps(c, &mat);
  const double rf = 1000, r0 = 1e-3, V = 4.0 / 3.0 * 3.14159265358979323846 * r0 * r0 * r0, gz = 9.81;
  double x[12] = {0, 0, 0, 5e-3, 0, 0, 0.1, 0, 0, 0, 5e-3, 0}, r[4] = {r0, r0, r0, r0};
  int m[4] = {mat, mat, mat, mat};
  int64_t ids[4];
  GR_OK(c, granula_particles_add(ps, 4, x, NULL, r, m, ids));
  GR_OK(c, granula_particles_set_fixed(ps, 1, ids + 3, 1));
  const double g[3] = {-gz, 0, 0};
  GR_OK(c, granula_particles_set_gravity(ps, g));
  double mass[4];
  GR_OK(c, granula_particles_get(ps, GRANULA_P_MASS, 0, 4, mass));
  const double Wb = (mass[0] - rf * V) * gz;
  /* upward is +x: grain 0 buoyancy only, 1 its whole weight, 2 (outside) and 3 (fixed) anything */
  double fe[12] = {rf * V * gz, 0, 0, mass[1] * gz, 0, 0, 5, 0, 0, 7, 0, 0};
  GR_OK(c, granula_particles_set(ps, GRANULA_P_EXTERNAL_FORCE, 0, 4, fe));
  GR_OK(c, granula_particles_set_timestep(ps, 1e-7));
  GR_OK(c, granula_particles_step(ps, 1));
  const double lo[3] = {-0.01, -0.01, -0.01}, hi[3] = {0.01, 0.01, 0.01};
  double out[GRANULA_LOAD_COUNT];
  GR_OK(c, granula_measure_fluid_load(ps, rf, lo, hi, out));
  ck_assert_double_eq(out[GRANULA_LOAD_PARTICLES], 2);
  ck_assert_double_le(fabs(out[GRANULA_LOAD_FORCE] - Wb), 1e-12 * Wb);
  ck_assert_double_le(fabs(out[GRANULA_LOAD_WEIGHT] - 2 * Wb), 1e-12 * Wb);
  ck_assert_double_le(fabs(out[GRANULA_LOAD_SHARE] - 0.5), 1e-12);
  /* rho_f = 0: the load is the whole fluid force along the vertical */
  GR_OK(c, granula_measure_fluid_load(ps, 0, lo, hi, out));
  ck_assert_double_le(fabs(out[GRANULA_LOAD_FORCE] - (rf * V + mass[1]) * gz), 1e-12 * Wb);
  /* an empty box: zeros */
  const double elo[3] = {1, 1, 1}, ehi[3] = {2, 2, 2};
  GR_OK(c, granula_measure_fluid_load(ps, rf, elo, ehi, out));
  ck_assert(out[0] == 0 && out[1] == 0 && out[2] == 0 && out[3] == 0);
  /* bad input: a status and a message, out unchanged */
  double keep[GRANULA_LOAD_COUNT] = {-1, -2, -3, -4};
  const double inf3[3] = {-INFINITY, 0, 0};
  memcpy(out, keep, sizeof out);
  ck_assert_int_eq(granula_measure_fluid_load(NULL, rf, lo, hi, out), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_measure_fluid_load(ps, rf, NULL, hi, out), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_measure_fluid_load(ps, rf, lo, NULL, out), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_measure_fluid_load(ps, rf, lo, hi, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_measure_fluid_load(ps, -1, lo, hi, out), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_measure_fluid_load(ps, NAN, lo, hi, out), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_measure_fluid_load(ps, rf, inf3, hi, out), GRANULA_E_INVALID);
  char msg[256];
  granula_ctx_last_error(c, msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "granula_measure_fluid_load"));
  const double g0[3] = {0, 0, 0};
  GR_OK(c, granula_particles_set_gravity(ps, g0));
  ck_assert_int_eq(granula_measure_fluid_load(ps, rf, lo, hi, out), GRANULA_E_STATE);
  ck_assert(memcmp(out, keep, sizeof out) == 0);
  granula_particles_destroy(ps);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

/* A grain released from rest in a still fluid (hydrostatic buoyancy as its
 * external force, a linear drag c toward u = 0): its velocity relaxes as
 * v(t) = v_t (1 - exp(-c t / m)), so the drag carries the share
 * 1 - exp(-c t / m) of its buoyant weight: 1/2 at t = (m / c) ln 2, 1 once
 * it settles at v_t.  The engine integrates the drag exactly, so the
 * share matches to rounding: tolerance 1e-9 at the half-way time and when
 * settled (measured: below 1e-12). */
START_TEST(fluid_load_settling_grain) {
  granula_ctx *c = gr_ctx();
  int mat;
  granula_particles *ps = mk_ps(c, &mat);
  const double rf = 1000, r0 = 1e-3, V = 4.0 / 3.0 * 3.14159265358979323846 * r0 * r0 * r0, gz = 9.81;
  double x[3] = {0, 0, 0}, r[1] = {r0};
  int m[1] = {mat};
  GR_OK(c, granula_particles_add(ps, 1, x, NULL, r, m, NULL));
  const double g[3] = {0, 0, -gz};
  GR_OK(c, granula_particles_set_gravity(ps, g));
  double mass;
  GR_OK(c, granula_particles_get(ps, GRANULA_P_MASS, 0, 1, &mass));
  /* a drag strong enough that its relaxation time is 1000 steps below the contacts' critical step */
  const double dt = 5e-7, tau = 1000 * dt, cd = mass / tau, fe[3] = {0, 0, rf * V * gz}, u[3] = {0, 0, 0};
  GR_OK(c, granula_particles_set(ps, GRANULA_P_EXTERNAL_FORCE, 0, 1, fe));
  GR_OK(c, granula_particles_set(ps, GRANULA_P_DRAG_COEFF, 0, 1, &cd));
  GR_OK(c, granula_particles_set(ps, GRANULA_P_DRAG_VELOCITY, 0, 1, u));
  GR_OK(c, granula_particles_set_timestep(ps, dt));
  const int64_t nhalf = (int64_t)llround(log(2.0) * tau / dt);
  GR_OK(c, granula_particles_step(ps, nhalf));
  const double lo[3] = {-1e3, -1e3, -1e3}, hi[3] = {1e3, 1e3, 1e3};
  double out[GRANULA_LOAD_COUNT];
  GR_OK(c, granula_measure_fluid_load(ps, rf, lo, hi, out));
  const double t = (double)nhalf * dt, want = 1 - exp(-t / tau);
  ck_assert_msg(fabs(out[GRANULA_LOAD_SHARE] - want) < 1e-9, "share %.6f at t = %.4g tau, expected %.6f",
                out[GRANULA_LOAD_SHARE], t / tau, want);
  GR_OK(c, granula_particles_step(ps, (int64_t)(40 * tau / dt)));
  GR_OK(c, granula_measure_fluid_load(ps, rf, lo, hi, out));
  ck_assert_msg(fabs(out[GRANULA_LOAD_SHARE] - 1) < 1e-9, "settled share %.12f", out[GRANULA_LOAD_SHARE]);
  granula_particles_destroy(ps);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

/* Free flight: particles on a line at x_i = i dx all moving at +u cross
 * x = xs in time T exactly when xs - u T <= x_i < xs; the tracker's
 * normalised fluxes then follow from the count (Eqs. 5.14, 5.16). */
START_TEST(section_tracker_free_flight) {
  granula_ctx *c = gr_ctx();
  int mat;
  granula_particles *ps = mk_ps(c, &mat);
  const int n = 40;
  const double dx = 0.01, u = 2.0, rad = 1e-3;
  double x[3 * 40], v[3 * 40], r[40];
  int m[40];
  for (int i = 0; i < n; i++) {
    x[3 * i] = i * dx + 0.003, x[3 * i + 1] = 0, x[3 * i + 2] = (i % 2) ? 0.015 : 0.005;
    v[3 * i] = u, v[3 * i + 1] = 0, v[3 * i + 2] = 0;
    r[i] = rad, m[i] = mat;
  }
  GR_OK(c, granula_particles_add(ps, n, x, v, r, m, NULL));
  GR_OK(c, granula_particles_set_timestep(ps, 5e-7));
  const double M = 1.0, H = 0.1, g = 9.81, xs = 0.2;
  granula_section *sec;
  GR_OK(c, granula_section_create(ps, 0, xs, 2, 0.0, 0.02, 2, M, H, g, &sec));
  GR_OK(c, granula_particles_step(ps, 50000)); /* T = 0.025 s: 0.05 m, 5 particles */
  double out[3 * GRANULA_FLUX_COUNT], T;
  GR_OK(c, granula_particles_measure(ps, GRANULA_M_TIME, &T));
  GR_OK(c, granula_section_sample(sec, out));
  int cross = 0, cross_hi = 0;
  for (int i = 0; i < n; i++) {
    double x0 = i * dx + 0.003;
    if (x0 < xs && x0 + u * T >= xs) cross++, cross_hi += i % 2;
  }
  ck_assert_int_eq(cross, 5);
  double mp = 2650 * 4.0 / 3.0 * PI * rad * rad * rad;
  double Pexp = cross * 0.5 * mp * u * u / T * 2 / (M * sqrt(g * g * g * H));
  double Fexp = cross * mp * u / T / (M * g);
  ck_assert_msg(gr_reldiff(out[GRANULA_FLUX_P], Pexp) < 1e-9, "P %g vs %g", out[GRANULA_FLUX_P], Pexp);
  ck_assert(gr_reldiff(out[GRANULA_FLUX_FX], Fexp) < 1e-9);
  ck_assert(gr_reldiff(out[2 * GRANULA_FLUX_COUNT + GRANULA_FLUX_FX], Fexp * cross_hi / cross) < 1e-9);
  /* nothing crosses in an interval with the particles stopped */
  GR_OK(c, granula_particles_set(ps, GRANULA_P_VELOCITY, 0, n, (double[120]){0}));
  GR_OK(c, granula_particles_step(ps, 10));
  GR_OK(c, granula_section_sample(sec, out));
  ck_assert(out[GRANULA_FLUX_P] == 0 && out[GRANULA_FLUX_MASS] == 0);
  ck_assert_int_eq(granula_section_sample(sec, out), GRANULA_E_STATE);
  /* energies and front through the handle agree with the array forms */
  double e[GRANULA_ENERGY_COUNT], gv[3] = {0, 0, -9.81}, ref[3] = {0, 0, 0}, xf;
  GR_OK(c, granula_measure_energies(ps, gv, ref, 0.1, e));
  ck_assert(gr_reldiff(e[GRANULA_ENERGY_E0], 0.5 * n * mp * 9.81 * 0.1) < 1e-12);
  ck_assert(e[GRANULA_ENERGY_EK_TRANS] == 0);
  GR_OK(c, granula_measure_front(ps, 0, 0.01, &xf));
  ck_assert(fabs(xf - ((n - 1) * dx + 0.003 + u * 0.025)) < 1e-6);
  granula_section_destroy(sec);
  granula_particles_destroy(ps);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

/* Short drained triaxial run (about 300 particles, mass-scaled): after
 * isotropic compression the Love-Weber stress of the whole sample agrees
 * with the wall stresses (the wall contacts are the sample's boundary
 * tractions; 3% allows the residual dynamics of an undamped sample), and
 * during shear the servo holds the mean lateral stress within 10% of the
 * target at every sample and within 3% on average (the noise of a
 * 300-grain sample at inertial number 5e-3 is about 5%). */
START_TEST(triaxial_servo_short) {
  granula_ctx *c = gr_ctx();
  int sand, wm;
  granula_particles *ps = mk_ps(c, &sand);
  GR_OK(c, granula_particles_set_material(ps, sand, GRANULA_MAT_DENSITY, 2.65e12));
  GR_OK(c, granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.3));
  GR_OK(c, granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_TANGENTIAL, 0.3));
  GR_OK(c, granula_particles_add_material(ps, &wm));
  GR_OK(c, granula_particles_set_material(ps, wm, GRANULA_MAT_FRICTION, 0.0));
  granula_psd *psd;
  GR_OK(c, granula_psd_create_table(c, 5, SIEVE_D, SIEVE_P, GRANULA_PSD_BY_MASS, 4, &psd));
  const size_t N = 300;
  double vm;
  GR_OK(c, granula_psd_mean_volume(psd, &vm));
  double L = cbrt(N * vm / 0.32);
  const double lo[3] = {0, 0, 0}, hi[3] = {L, L, L};
  double *x = malloc(3 * N * sizeof *x), *r = malloc(N * sizeof *r);
  int *m = malloc(N * sizeof *m);
  size_t placed;
  GR_OK(c, granula_pack_random(psd, 4, lo, hi, NULL, N, 200, 0.0, x, r, &placed, NULL));
  for (size_t i = 0; i < placed; i++) m[i] = sand;
  GR_OK(c, granula_particles_add(ps, placed, x, NULL, r, m, NULL));
  double dtc;
  GR_OK(c, granula_particles_critical_timestep(ps, &dtc));
  GR_OK(c, granula_particles_set_timestep(ps, 0.2 * dtc));
  granula_triaxial *tx;
  GR_OK(c, granula_triaxial_create(ps, lo, hi, wm, 3e7, &tx));
  const double p0 = 5e4;
  int ok;
  GR_OK(c, granula_triaxial_compress(tx, p0, 0.03, 1e-7 * p0 * L * L * L, 150000, &ok));
  double s[GRANULA_TX_STATE];
  GR_OK(c, granula_triaxial_state(tx, s));
  for (int k = 0; k < 3; k++) ck_assert_msg(fabs(s[k] - p0) < 0.05 * p0, "wall stress %d: %g", k, s[k]);
  /* Love-Weber over a box holding the whole sample vs the walls */
  const double big_lo[3] = {-L, -L, -L}, big_hi[3] = {2 * L, 2 * L, 2 * L};
  double sig[9];
  GR_OK(c, granula_measure_stress(ps, big_lo, big_hi, sig));
  double Vbig = 27 * L * L * L, V = s[GRANULA_TX_VOLUME];
  for (int k = 0; k < 3; k++) {
    double lw = sig[4 * k] * Vbig / V; /* the same sum over the sample's own volume */
    fprintf(stderr, "triaxial: wall stress %d = %.4g Pa, Love-Weber %.4g Pa\n", k, s[k], lw);
    ck_assert_msg(gr_reldiff(lw, s[k]) < 0.03, "axis %d: Love-Weber %g vs wall %g", k, lw, s[k]);
  }
  GR_OK(c, granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.0));
  GR_OK(c, granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_TANGENTIAL, 0.0));
  double rate = 5e-3 / (2.5e-3 * sqrt(2.65e12 / p0));
  GR_OK(c, granula_triaxial_set_servo(tx, 0.5, 2, 0));
  GR_OK(c, granula_triaxial_start_shear(tx, rate, p0));
  int64_t chunk = (int64_t)(0.001 / rate / (0.2 * dtc));
  double worst = 0, mean = 0;
  int ns = 0;
  for (int k = 0; k < 20; k++) {
    GR_OK(c, granula_triaxial_step(tx, chunk));
    GR_OK(c, granula_triaxial_state(tx, s));
    if (k < 5) continue; /* the servo's start-up (first 0.5% strain) */
    double lat = 0.5 * (s[GRANULA_TX_SXX] + s[GRANULA_TX_SYY]);
    double e = fabs(lat - p0) / p0;
    if (e > worst) worst = e;
    mean += lat;
    ns++;
  }
  mean /= ns;
  fprintf(stderr, "triaxial: eps_a %.4f, q %.4g Pa, lateral mean %.4g Pa (err %.2g), worst %.2g\n",
          s[GRANULA_TX_EPS_AXIAL], s[GRANULA_TX_Q], mean, fabs(mean - p0) / p0, worst);
  ck_assert(fabs(s[GRANULA_TX_EPS_AXIAL] - 0.02) < 0.002);
  ck_assert(s[GRANULA_TX_Q] > 0.3 * p0);
  ck_assert_msg(worst < 0.10, "lateral stress off by %g", worst);
  ck_assert_msg(fabs(mean - p0) < 0.03 * p0, "mean lateral %g", mean);
  granula_triaxial_destroy(tx);
  granula_psd_destroy(psd);
  granula_particles_destroy(ps);
  free(x), free(r), free(m);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

/* The thesis's dense and loose preparations (Ch. 4.3.1.1) and the start
 * of the drained shear, at 300 grains and 4% axial strain (the
 * validation program runs 1000 grains to 25%; tests/validate/
 * triaxial_validate.c).  Checked, with margins larger than the scatter of
 * such a small sample:
 *  - the dense protocol (frictionless compression, then the real
 *    friction) packs the interior (one d50 inside the walls, point
 *    counting) below porosity 0.39 -- random close packing of this PSD is
 *    about 0.36, the thesis's dense sample 0.37 -- and at least 0.03 below
 *    the loose protocol;
 *  - the dense sample is stronger: its peak friction angle over the first
 *    4% exceeds the loose sample's by at least 2 deg (thesis Fig. 4-4:
 *    dense peaks early, loose rises slowly);
 *  - the dense sample dilates (eps_v < -0.3% at 4% strain, compression
 *    positive) and the loose one much less (its eps_v at least 0.5%
 *    above the dense one's: it contracts first, thesis Fig. 4-4). */
START_TEST(triaxial_dense_vs_loose) {
  sc_tx_params p = sc_tx_defaults();
  p.n = 300, p.eps_max = 0.04, p.inertial = 5e-3, p.seed = 3;
  sc_tx_result d, l;
  ck_assert_int_eq(sc_triaxial(&p, &d), 0);
  p.dense = 0;
  ck_assert_int_eq(sc_triaxial(&p, &l), 0);
  fprintf(stderr,
          "triaxial 300 grains: dense interior porosity %.3f (cell %.3f), phi_peak %.1f, eps_v %.4f; loose %.3f (%.3f), "
          "%.1f, %.4f; %.0f + %.0f s\n",
          d.n_interior, d.n_prep, d.phi_peak, d.eps_v_final, l.n_interior, l.n_prep, l.phi_peak, l.eps_v_final, d.wall,
          l.wall);
  ck_assert_msg(d.n_interior < 0.39, "dense interior porosity %g", d.n_interior);
  ck_assert_msg(l.n_interior > d.n_interior + 0.03, "loose %g vs dense %g", l.n_interior, d.n_interior);
  ck_assert_msg(d.phi_peak > l.phi_peak + 2, "phi_peak dense %g loose %g", d.phi_peak, l.phi_peak);
  ck_assert_msg(d.eps_v_final < -0.003, "dense eps_v %g", d.eps_v_final);
  ck_assert_msg(l.eps_v_final > d.eps_v_final + 0.005, "loose eps_v %g dense %g", l.eps_v_final, d.eps_v_final);
}
END_TEST

/* Every handle-reading helper under an allocator failing after k
 * allocations: GRANULA_E_NOMEM or success, nothing leaked, the particle
 * system still usable. */
START_TEST(measure_fault_injection) {
  gr_fail_alloc a = {-1, 0, 0};
  granula_ctx *c = NULL;
  ck_assert_int_eq(granula_ctx_create(gr_fail_alloc_fn, &a, &c), GRANULA_OK);
  int mat;
  granula_particles *ps = mk_ps(c, &mat);
  double x[3 * 27], r[27];
  int m[27];
  for (int i = 0; i < 27; i++) {
    x[3 * i] = (i % 3) * 2e-3 * (1 - 1e-6), x[3 * i + 1] = ((i / 3) % 3) * 2e-3 * (1 - 1e-6),
              x[3 * i + 2] = (i / 9) * 2e-3 * (1 - 1e-6);
    r[i] = 1e-3, m[i] = mat;
  }
  GR_OK(c, granula_particles_add(ps, 27, x, NULL, r, m, NULL));
  GR_OK(c, granula_particles_set_timestep(ps, 1e-8));
  GR_OK(c, granula_particles_step(ps, 1));
  const double lo[3] = {-1e-2, -1e-2, -1e-2}, hi[3] = {1e-2, 1e-2, 1e-2};
  const double gdown[3] = {0, 0, -9.81};
  GR_OK(c, granula_particles_set_gravity(ps, gdown)); /* the fluid load needs a vertical */
  for (int which = 0; which < 9; which++) {
    int done = 0;
    for (long k = 0; k < 40 && !done; k++) {
      long live0 = a.live;
      a.budget = a.count + k;
      double sig[9], por, cn, xf, e[GRANULA_ENERGY_COUNT], h[4], g[3] = {0, 0, -9.81}, o[3] = {0, 0, 0},
             fl[GRANULA_LOAD_COUNT];
      int st;
      granula_section *sec = NULL;
      granula_triaxial *tx = NULL;
      switch (which) {
      case 0: st = granula_measure_stress(ps, lo, hi, sig); break;
      case 1: st = granula_measure_porosity(ps, lo, hi, &por, NULL); break;
      case 2: st = granula_measure_coordination(ps, lo, hi, 1, &cn, NULL); break;
      case 3: st = granula_measure_front(ps, 0, 0.01, &xf); break;
      case 4: st = granula_measure_energies(ps, g, o, 0.01, e); break;
      case 5: st = granula_measure_profile(ps, 0, 2, -0.01, 0.01, 4, h); break;
      case 6: st = granula_section_create(ps, 0, 0.001, 2, 0, 0.01, 2, 1, 1, 1, &sec); break;
      case 7: st = granula_measure_fluid_load(ps, 1000, lo, hi, fl); break;
      default: st = granula_triaxial_create(ps, lo, hi, mat, 3e7, &tx); break;
      }
      a.budget = -1;
      if (st == GRANULA_OK) {
        done = 1;
        if (sec) granula_section_destroy(sec);
        if (tx) {
          int w[6];
          GR_OK(c, granula_triaxial_walls(tx, w));
          granula_triaxial_destroy(tx);
          for (int q = 5; q >= 0; q--) GR_OK(c, granula_particles_wall_remove(ps, w[q]));
        }
      } else {
        ck_assert_msg(st == GRANULA_E_NOMEM, "helper %d, k = %ld: %s", which, k, granula_status_name(st));
      }
      /* (a failed triaxial_create removes the walls it added, but the
       * engine may keep the wall array it grew: checked at the end) */
      if (!done && which != 8) ck_assert_msg(a.live == live0, "helper %d leaked at k = %ld", which, k);
    }
    ck_assert_msg(done, "helper %d never succeeded", which);
  }
  GR_OK(c, granula_particles_step(ps, 1));
  granula_particles_destroy(ps);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
  ck_assert_int_eq(a.live, 0);
}
END_TEST

Suite *granula_suite_scene(void) {
  Suite *s = suite_create("scene");
  TCase *t = tcase_create("arrays");
  tcase_set_timeout(t, 60);
  tcase_add_test(t, psd_uniform_ks_and_seed);
  tcase_add_test(t, psd_mass_curve_reproduced);
  tcase_add_test(t, psd_errors);
  tcase_add_test(t, pack_no_overlap_reproducible);
  tcase_add_test(t, pack_and_psd_fault_injection);
  tcase_add_test(t, stress_cubic_lattice);
  tcase_add_test(t, stress_column_on_wall);
  tcase_add_test(t, principal_values_known);
  tcase_add_test(t, porosity_lattices);
  tcase_add_test(t, front_hand_made);
  tcase_add_test(t, profile_hand_made);
  tcase_add_test(t, energies_hand_made);
  tcase_add_test(t, section_flux_hand_made);
  suite_add_tcase(s, t);
  TCase *e = tcase_create("engine");
  tcase_set_timeout(e, 300);
  tcase_add_test(e, floor_and_deposit);
  tcase_add_test(e, coordination_lattice);
  tcase_add_test(e, fluid_load_hand_made);
  tcase_add_test(e, fluid_load_settling_grain);
  tcase_add_test(e, section_tracker_free_flight);
  tcase_add_test(e, triaxial_servo_short);
  tcase_add_test(e, triaxial_dense_vs_loose);
  tcase_add_test(e, measure_fault_injection);
  suite_add_tcase(s, e);
  return s;
}
