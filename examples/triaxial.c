/* Drained triaxial test (Zhao thesis Ch. 4.3.1): a polydisperse sample in
 * six smooth servo walls is compressed isotropically to p0, then sheared
 * at a constant axial strain rate under constant lateral stress.  Density
 * is scaled to 2.65e12 kg/m^3 (ERRATA 13: a quasi-static device; without
 * gravity it only rescales time, the inertial number I = rate d
 * sqrt(rho / p0) is what must stay small).  Dense samples are made as in
 * the thesis: compression with zero friction and rolling resistance, then
 * the real values and compression again.
 * Usage: triaxial [loose|dense] [p0_kPa] [N] [eps_max] [csv] [theta_deg] [eta] [I]
 *   defaults: dense 100 1500 0.25 triaxial.csv 30 0.1 2e-3
 * Prints phi_peak and phi_cv (sin phi = (s1 - s3) / (s1 + s3)); the thesis
 * reports 41.4 and 32.6 deg for theta = 30 deg, beta = 1, eta = 0.1
 * (Table 4-2; Tables 4-2 and 4-3 for other theta and eta). */
#define _POSIX_C_SOURCE 200809L
#include <granula.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define CHECK(call)                                                    \
  do {                                                                 \
    int st_ = (call);                                                  \
    if (st_) {                                                         \
      char m_[512];                                                    \
      granula_ctx_last_error(ctx, m_, sizeof m_);                      \
      fprintf(stderr, "%s: %s\n", #call, m_);                          \
      return 1;                                                        \
    }                                                                  \
  } while (0)

static const double DEG = 180.0 / 3.14159265358979323846;

/* Fraction of the m^3 cell-centre points of the box [lo, hi] that lie in
 * no grain (brute force over the grains: fine for a few thousand). */
static double interior_porosity(granula_particles *ps, const double lo[3], const double hi[3], int m) {
  int64_t n;
  granula_particles_count(ps, &n);
  double *x = malloc(3 * (size_t)n * sizeof *x), *r = malloc((size_t)n * sizeof *r);
  if (!x || !r) return free(x), free(r), NAN;
  granula_particles_get(ps, GRANULA_P_POSITION, 0, n, x);
  granula_particles_get(ps, GRANULA_P_RADIUS, 0, n, r);
  long solid = 0;
  for (int iz = 0; iz < m; iz++)
    for (int iy = 0; iy < m; iy++)
      for (int ix = 0; ix < m; ix++) {
        double q[3] = {lo[0] + (ix + 0.5) * (hi[0] - lo[0]) / m, lo[1] + (iy + 0.5) * (hi[1] - lo[1]) / m,
                       lo[2] + (iz + 0.5) * (hi[2] - lo[2]) / m};
        for (int64_t i = 0; i < n; i++) {
          double dx = q[0] - x[3 * i], dy = q[1] - x[3 * i + 1], dz = q[2] - x[3 * i + 2];
          if (dx * dx + dy * dy + dz * dz < r[i] * r[i]) {
            solid++;
            break;
          }
        }
      }
  free(x), free(r);
  return 1.0 - (double)solid / ((double)m * m * m);
}

int main(int argc, char **argv) {
  int dense = argc > 1 ? strcmp(argv[1], "loose") != 0 : 1;
  double p0 = (argc > 2 ? atof(argv[2]) : 100.0) * 1e3;
  size_t N = argc > 3 ? (size_t)atol(argv[3]) : 1500;
  double eps_max = argc > 4 ? atof(argv[4]) : 0.25;
  const char *csvname = argc > 5 ? argv[5] : "triaxial.csv";
  const double theta = argc > 6 ? atof(argv[6]) : 30.0, eta = argc > 7 ? atof(argv[7]) : 0.1;
  const double inertial = argc > 8 ? atof(argv[8]) : 2e-3;
  const double rho = 2.65e12, kn = 3e7, ks = 2.7e7, mu = tan(theta / DEG), beta = 1.0;
  struct timespec t0;
  clock_gettime(CLOCK_MONOTONIC, &t0);

  granula_ctx *ctx;
  if (granula_ctx_create(NULL, NULL, &ctx)) return 1;
  granula_particles *ps;
  CHECK(granula_particles_create(ctx, &ps));
  int sand, wallm;
  CHECK(granula_particles_add_material(ps, &sand));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_DENSITY, rho));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_KN, kn));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_KS, ks));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_FRICTION, dense ? 0.0 : mu));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_ROLLING_BETA, beta));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_ROLLING_ETA, dense ? 0.0 : eta));
  CHECK(granula_particles_add_material(ps, &wallm)); /* smooth walls */
  CHECK(granula_particles_set_material(ps, wallm, GRANULA_MAT_KN, kn));
  CHECK(granula_particles_set_material(ps, wallm, GRANULA_MAT_FRICTION, 0.0));
  CHECK(granula_particles_set_material(ps, wallm, GRANULA_MAT_ROLLING_ETA, 0.0));

  /* the thesis's narrow PSD (D10 = 2 mm, dmax / dmin = 2; a reconstruction
   * of the red curve of Fig. 4-1, by mass) */
  const double d[5] = {1.8e-3, 2.0e-3, 2.4e-3, 3.0e-3, 3.6e-3}, P[5] = {0, 10, 50, 85, 100};
  granula_psd *psd;
  CHECK(granula_psd_create_table(ctx, 5, d, P, GRANULA_PSD_BY_MASS, 2024, &psd));
  double vmean;
  CHECK(granula_psd_mean_volume(psd, &vmean));
  double L = cbrt((double)N * vmean / 0.32); /* loose cloud, porosity 0.68 */
  const double lo[3] = {0, 0, 0}, hi[3] = {L, L, L};
  double *x = malloc(3 * N * sizeof *x), *r = malloc(N * sizeof *r);
  int *m = malloc(N * sizeof *m);
  size_t placed;
  double phi0;
  CHECK(granula_pack_random(psd, 7, lo, hi, NULL, N, 200, 0.0, x, r, &placed, &phi0));
  for (size_t i = 0; i < placed; i++) m[i] = sand;
  CHECK(granula_particles_add(ps, placed, x, NULL, r, m, NULL));
  double dtc;
  CHECK(granula_particles_critical_timestep(ps, &dtc));
  CHECK(granula_particles_set_timestep(ps, 0.2 * dtc));

  granula_triaxial *tx;
  CHECK(granula_triaxial_create(ps, lo, hi, wallm, kn, &tx));
  /* sample preparation only: contact damping (30% of critical) settles the
   * compressed sample; the shear itself runs undamped as in the thesis */
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.3));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_TANGENTIAL, 0.3));
  /* at rest: kinetic energy below 3e-5 p0 V (what is left is rattlers and
   * the servo's own motion) */
  double ke_thr = 3e-5 * p0 * L * L * L;
  int ok;
  CHECK(granula_triaxial_compress(tx, p0, 0.02, ke_thr, 150000, &ok));
  if (dense) { /* thesis 4.3.1.1 (ii)-(iii) */
    CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_FRICTION, mu));
    CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_ROLLING_ETA, eta));
    CHECK(granula_triaxial_compress(tx, p0, 0.02, ke_thr, 150000, &ok));
  }
  double s[GRANULA_TX_STATE];
  CHECK(granula_triaxial_state(tx, s));
  /* porosity of the interior, one d50 away from the walls (the layer next
   * to a flat wall is looser than the bulk), by counting which of 40^3
   * grid points fall inside a grain */
  double ilo[3], ihi[3];
  for (int k = 0; k < 3; k++) ilo[k] = s[GRANULA_TX_LO + k] + 2.4e-3, ihi[k] = s[GRANULA_TX_HI + k] - 2.4e-3;
  double nint = interior_porosity(ps, ilo, ihi, 40);
  printf("%s sample, %zu particles, theta = %g, eta = %g, p0 = %g kPa: porosity after compression %.3f (interior %.3f; thesis: %s)%s\n",
         dense ? "dense" : "loose", placed, theta, eta, p0 / 1e3, s[GRANULA_TX_POROSITY], nint, dense ? "0.37" : "0.45",
         ok ? "" : " (compression not converged)");

  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.0));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_TANGENTIAL, 0.0));
  /* shear at inertial number I = rate d50 sqrt(rho / p0) (2e-3: the
   * thesis's 1e-4 /s gives 1.2e-3 at 100 kPa) */
  double d50 = 2.4e-3, rate = inertial / (d50 * sqrt(rho / p0));
  CHECK(granula_triaxial_start_shear(tx, rate, p0));
  FILE *csv = fopen(csvname, "w");
  if (!csv) return 1;
  fprintf(csv, "eps_axial,eps_vol,q_kPa,p_kPa,sxx_kPa,syy_kPa,szz_kPa,sin_phi,porosity\n");
  double dt;
  CHECK(granula_particles_critical_timestep(ps, &dt));
  dt *= 0.2;
  int64_t chunk = (int64_t)(0.0025 / rate / dt); /* one row per 0.25% strain */
  if (chunk < 10) chunk = 10;
  double peak = 0, cv_sum = 0, lat_err = 0;
  int cv_n = 0;
  for (;;) {
    CHECK(granula_triaxial_step(tx, chunk));
    CHECK(granula_triaxial_state(tx, s));
    double e = s[GRANULA_TX_EPS_AXIAL];
    fprintf(csv, "%.5f,%.5f,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f\n", e, s[GRANULA_TX_EPS_VOL], s[GRANULA_TX_Q] / 1e3,
            s[GRANULA_TX_P] / 1e3, s[GRANULA_TX_SXX] / 1e3, s[GRANULA_TX_SYY] / 1e3, s[GRANULA_TX_SZZ] / 1e3,
            s[GRANULA_TX_SIN_PHI], s[GRANULA_TX_POROSITY]);
    if (s[GRANULA_TX_SIN_PHI] > peak) peak = s[GRANULA_TX_SIN_PHI];
    if (e > 0.8 * eps_max) cv_sum += s[GRANULA_TX_SIN_PHI], cv_n++;
    double le = fabs(0.5 * (s[GRANULA_TX_SXX] + s[GRANULA_TX_SYY]) - p0) / p0;
    if (e > 0.01 && le > lat_err) lat_err = le;
    if (e >= eps_max) break;
  }
  fclose(csv);
  struct timespec t1;
  clock_gettime(CLOCK_MONOTONIC, &t1);
  double wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
  double phi_peak = asin(peak) * DEG, phi_cv = cv_n ? asin(cv_sum / cv_n) * DEG : NAN;
  printf("phi_peak = %.1f deg (thesis 41.4 dense), phi_cv = %.1f deg (thesis 32.6), over eps_a > %.2f\n", phi_peak,
         phi_cv, 0.8 * eps_max);
  printf("final porosity %.3f (thesis critical state 0.454); lateral stress held within %.1f%% after 1%% strain\n",
         s[GRANULA_TX_POROSITY], 100 * lat_err);
  printf("wall time %.0f s; wrote %s\n", wall, csvname);
  granula_triaxial_destroy(tx);
  granula_psd_destroy(psd);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  free(x), free(r), free(m);
  return 0;
}
