/* Shared set-up of the dry calibration experiments of Zhao thesis Ch. 4
 * for `make validate` (the examples/ programs are the readable versions). */
#ifndef SCENE_COMMON_H
#define SCENE_COMMON_H

#include "granula.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define SC_DEG (180.0 / 3.14159265358979323846)
#define SC_TRY(call)                                                                 \
  do {                                                                               \
    int st_ = (call);                                                                \
    if (st_) {                                                                       \
      char m_[512];                                                                  \
      granula_ctx_last_error(ctx, m_, sizeof m_);                                    \
      fprintf(stderr, "%s:%d %s: %s\n", __FILE__, __LINE__, #call, m_);              \
      return st_;                                                                    \
    }                                                                                \
  } while (0)

/* the thesis's narrow PSD (D10 = 2 mm, dmax / dmin = 2), by mass */
static const double SC_D[5] = {1.8e-3, 2.0e-3, 2.4e-3, 3.0e-3, 3.6e-3}, SC_P[5] = {0, 10, 50, 85, 100};

static inline double sc_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct {
  double phi_peak, phi_cv, n_after, n_interior, n_final, lat_err, wall;
  size_t n;
} sc_tx_result;

/* Drained triaxial test as examples/triaxial.c; CSV to csv (may be NULL). */
static inline int sc_triaxial(int dense, double p0, size_t N, double eps_max, uint64_t seed, const char *csv,
                              sc_tx_result *res) {
  const double rho = 2.65e12, kn = 3e7, mu = tan(30 / SC_DEG), eta = 0.1;
  double t0 = sc_now();
  granula_ctx *ctx;
  if (granula_ctx_create(NULL, NULL, &ctx)) return 1;
  granula_particles *ps;
  SC_TRY(granula_particles_create(ctx, &ps));
  int sand, wm;
  SC_TRY(granula_particles_add_material(ps, &sand));
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_DENSITY, rho));
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_FRICTION, dense ? 0.0 : mu));
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_ROLLING_BETA, 1.0));
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_ROLLING_ETA, dense ? 0.0 : eta));
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.3));
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_TANGENTIAL, 0.3));
  SC_TRY(granula_particles_add_material(ps, &wm));
  SC_TRY(granula_particles_set_material(ps, wm, GRANULA_MAT_FRICTION, 0.0));
  granula_psd *psd;
  SC_TRY(granula_psd_create_table(ctx, 5, SC_D, SC_P, GRANULA_PSD_BY_MASS, seed, &psd));
  double vm;
  SC_TRY(granula_psd_mean_volume(psd, &vm));
  double L = cbrt((double)N * vm / 0.32);
  const double lo[3] = {0, 0, 0}, hi[3] = {L, L, L};
  double *x = malloc(3 * N * sizeof *x), *r = malloc(N * sizeof *r);
  int *m = malloc(N * sizeof *m);
  size_t placed;
  SC_TRY(granula_pack_random(psd, seed + 1, lo, hi, NULL, N, 200, 0.0, x, r, &placed, NULL));
  for (size_t i = 0; i < placed; i++) m[i] = sand;
  SC_TRY(granula_particles_add(ps, placed, x, NULL, r, m, NULL));
  free(x), free(r), free(m);
  double dtc;
  SC_TRY(granula_particles_critical_timestep(ps, &dtc));
  double dt = 0.2 * dtc;
  SC_TRY(granula_particles_set_timestep(ps, dt));
  granula_triaxial *tx;
  SC_TRY(granula_triaxial_create(ps, lo, hi, wm, kn, &tx));
  double ke = 3e-5 * p0 * L * L * L;
  int ok;
  SC_TRY(granula_triaxial_compress(tx, p0, 0.02, ke, 150000, &ok));
  if (dense) {
    SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_FRICTION, mu));
    SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_ROLLING_ETA, eta));
    SC_TRY(granula_triaxial_compress(tx, p0, 0.02, ke, 150000, &ok));
  }
  double s[GRANULA_TX_STATE];
  SC_TRY(granula_triaxial_state(tx, s));
  res->n = placed;
  res->n_after = s[GRANULA_TX_POROSITY];
  double ilo[3], ihi[3];
  for (int k = 0; k < 3; k++) ilo[k] = s[GRANULA_TX_LO + k] + 3.6e-3, ihi[k] = s[GRANULA_TX_HI + k] - 3.6e-3;
  SC_TRY(granula_measure_porosity(ps, ilo, ihi, &res->n_interior, NULL));
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.0));
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_TANGENTIAL, 0.0));
  double rate = 2e-3 / (2.5e-3 * sqrt(rho / p0)); /* inertial number 2e-3 */
  SC_TRY(granula_triaxial_start_shear(tx, rate, p0));
  FILE *f = csv ? fopen(csv, "w") : NULL;
  if (f) fprintf(f, "eps_axial,eps_vol,q_kPa,p_kPa,sin_phi,porosity\n");
  int64_t chunk = (int64_t)(0.0025 / rate / dt);
  double peak = 0, cv = 0, lat = 0;
  int ncv = 0;
  for (;;) {
    SC_TRY(granula_triaxial_step(tx, chunk));
    SC_TRY(granula_triaxial_state(tx, s));
    double e = s[GRANULA_TX_EPS_AXIAL];
    if (f)
      fprintf(f, "%.5f,%.5f,%.4f,%.4f,%.5f,%.5f\n", e, s[GRANULA_TX_EPS_VOL], s[GRANULA_TX_Q] / 1e3,
              s[GRANULA_TX_P] / 1e3, s[GRANULA_TX_SIN_PHI], s[GRANULA_TX_POROSITY]);
    if (s[GRANULA_TX_SIN_PHI] > peak) peak = s[GRANULA_TX_SIN_PHI];
    if (e > 0.8 * eps_max) cv += s[GRANULA_TX_SIN_PHI], ncv++;
    double le = fabs(0.5 * (s[GRANULA_TX_SXX] + s[GRANULA_TX_SYY]) - p0) / p0;
    if (e > 0.01 && le > lat) lat = le;
    if (e >= eps_max) break;
  }
  if (f) fclose(f);
  res->phi_peak = asin(peak) * SC_DEG;
  res->phi_cv = asin(cv / ncv) * SC_DEG;
  res->n_final = s[GRANULA_TX_POROSITY];
  res->lat_err = lat;
  granula_triaxial_destroy(tx);
  granula_psd_destroy(psd);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  res->wall = sc_now() - t0;
  return 0;
}

typedef struct {
  double angle, mean_angle, height, front, wall;
  size_t n;
  int settled;
} sc_repose_result;

/* Angle of repose as examples/angle_of_repose.c (0.05 x 0.05 m column,
 * depth Ly periodic, rough floor, 100 g); profile CSV to csv. */
static inline int sc_repose(double eta, double Ly, uint64_t seed, const char *csv, sc_repose_result *res) {
  const double W = 0.05, H = 0.05, Lx = 0.20, g = 981.0;
  double t0 = sc_now();
  granula_ctx *ctx;
  if (granula_ctx_create(NULL, NULL, &ctx)) return 1;
  granula_particles *ps;
  SC_TRY(granula_particles_create(ctx, &ps));
  int sand, smooth;
  SC_TRY(granula_particles_add_material(ps, &sand));
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_ROLLING_BETA, 1.0));
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_ROLLING_ETA, eta));
  SC_TRY(granula_particles_add_material(ps, &smooth));
  SC_TRY(granula_particles_set_material(ps, smooth, GRANULA_MAT_FRICTION, 0.0));
  const double blo[3] = {-0.01, 0, -0.01}, bhi[3] = {Lx + 0.05, Ly, 0.3};
  const int per[3] = {0, 1, 0};
  SC_TRY(granula_particles_set_box(ps, blo, bhi, per));
  const double gv[3] = {0, 0, -g};
  SC_TRY(granula_particles_set_gravity(ps, gv));
  granula_psd *psd;
  SC_TRY(granula_psd_create_table(ctx, 5, SC_D, SC_P, GRANULA_PSD_BY_MASS, seed, &psd));
  const double flo[2] = {0, 0}, fhi[2] = {W, Ly}, flo2[2] = {W, 0}, fhi2[2] = {Lx, Ly};
  const int fper[2] = {0, 1};
  int64_t nf1, nf2;
  SC_TRY(granula_scene_add_floor(ps, psd, flo, fhi, fper, 0.0, sand, NULL, &nf1));
  SC_TRY(granula_scene_add_floor(ps, psd, flo2, fhi2, fper, 0.0, sand, NULL, &nf2));
  int w, back, gate;
  const double o[3] = {0, 0, 0}, up[3] = {0, 0, 1}, bn[3] = {1, 0, 0}, gp[3] = {W, 0, 0}, gn[3] = {-1, 0, 0};
  SC_TRY(granula_particles_add_wall(ps, o, up, smooth, &w));
  SC_TRY(granula_particles_add_wall(ps, o, bn, smooth, &back));
  SC_TRY(granula_particles_add_wall(ps, gp, gn, smooth, &gate));
  double vmean;
  SC_TRY(granula_psd_mean_volume(psd, &vmean));
  size_t N = (size_t)(W * Ly * H * 0.6 / vmean);
  const double clo[3] = {0, 0, 3.6e-3}, chi[3] = {W, Ly, 3.6e-3 + H * 0.6 / 0.35};
  double *x = malloc(3 * N * sizeof *x), *r = malloc(N * sizeof *r);
  int *m = malloc(N * sizeof *m);
  size_t placed;
  SC_TRY(granula_pack_random(psd, seed + 1, clo, chi, per, N, 200, 0.0, x, r, &placed, NULL));
  for (size_t i = 0; i < placed; i++) m[i] = sand;
  SC_TRY(granula_particles_add(ps, placed, x, NULL, r, m, NULL));
  double M = 0;
  for (size_t i = 0; i < placed; i++) M += 2650 * 4.0 / 3.0 * 3.14159265358979 * r[i] * r[i] * r[i];
  free(x), free(r), free(m);
  SC_TRY(granula_particles_set_timestep(ps, 1e-7));
  double ke = 1e-6 * M * g * H;
  int settled;
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.3));
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_TANGENTIAL, 0.3));
  SC_TRY(granula_scene_deposit(ps, ke, 0.05, 2000, NULL, NULL, NULL, &settled));
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.0));
  SC_TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_TANGENTIAL, 0.0));
  SC_TRY(granula_particles_wall_remove(ps, gate));
  SC_TRY(granula_scene_deposit(ps, ke, 0.12, 5000, NULL, NULL, NULL, &settled));
  enum { NB = 100 };
  double h[NB];
  SC_TRY(granula_measure_profile(ps, 0, 2, 0.0, Lx, NB, h));
  double hmax = 0;
  for (int b = 0; b < NB; b++)
    if (!isnan(h[b]) && h[b] > hmax) hmax = h[b];
  double ft = 3.6e-3, sx = 0, sz = 0, sxx = 0, sxz = 0;
  int nfit = 0;
  FILE *f = csv ? fopen(csv, "w") : NULL;
  if (f) fprintf(f, "x,height\n");
  for (int b = 0; b < NB; b++) {
    double xb = (b + 0.5) * Lx / NB;
    if (f) fprintf(f, "%.5f,%.6f\n", xb, h[b]);
    double rel = (h[b] - ft) / (hmax - ft);
    if (isnan(h[b]) || rel < 0.2 || rel > 0.8 || xb < 0.02) continue;
    sx += xb, sz += h[b], sxx += xb * xb, sxz += xb * h[b], nfit++;
  }
  if (f) fclose(f);
  double slope = nfit > 1 ? (nfit * sxz - sx * sz) / (nfit * sxx - sx * sx) : NAN;
  double steep = 0; /* steepest 10-bin least-squares slope, 10%..90% of the height */
  for (int b0 = 0; b0 + 10 <= NB; b0++) {
    double ax = 0, az = 0, axx = 0, axz = 0;
    int k = 0;
    for (int b = b0; b < b0 + 10; b++) {
      double xb = (b + 0.5) * Lx / NB, rel = (h[b] - ft) / (hmax - ft);
      if (isnan(h[b]) || rel < 0.1 || rel > 0.9) break;
      ax += xb, az += h[b], axx += xb * xb, axz += xb * h[b], k++;
    }
    if (k < 10) continue;
    double sl = -(k * axz - ax * az) / (k * axx - ax * ax);
    if (sl > steep) steep = sl;
  }
  res->angle = atan(steep) * SC_DEG;
  res->mean_angle = -atan(slope) * SC_DEG;
  res->height = hmax;
  SC_TRY(granula_measure_front(ps, 0, 0.01, &res->front));
  res->n = placed;
  res->settled = settled;
  granula_psd_destroy(psd);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  res->wall = sc_now() - t0;
  return 0;
}

#endif
