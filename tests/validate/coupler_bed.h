/* Fixed porous beds of Zhao thesis Ch. 6.1 for the coupler's permeameter runs
 * (tests/validate/coupler_permeameter.c and the reduced check in tests/test_coupler_validation.c).
 *   sample A: D = 2 mm, n = 0.64;  sample B: D uniform (by number) in [1.8, 3.8] mm, n = 0.47.
 * The spheres are fixed (they neither move nor touch: fixed spheres have no mutual contacts, so
 * they may overlap).  Water flows down under a hydraulic gradient i between a pressure inlet on
 * top and an outlet at the bottom; the sides are periodic.  The superficial velocity V is the
 * outlet flux over rho_f S once steady. */
#ifndef COUPLER_BED_H
#define COUPLER_BED_H

#include "coupler_common.h"

typedef struct {
  double L;          /* cube edge, m */
  int nc;            /* cells per edge */
  int np;
  double *pos, *rad; /* np */
  double n;          /* porosity (solid volume / box volume) */
  double s1, s2, s3; /* sums of d, d^2, d^3 */
} cp_bed;

static inline void cp_bed_free(cp_bed *b) {
  free(b->pos), free(b->rad);
  memset(b, 0, sizeof *b);
}

static inline void cp_bed_sums(cp_bed *b) {
  b->s1 = b->s2 = b->s3 = 0;
  double vs = 0;
  for (int i = 0; i < b->np; i++) {
    double d = 2 * b->rad[i];
    b->s1 += d, b->s2 += d * d, b->s3 += d * d * d, vs += CP_PI / 6 * d * d * d;
  }
  b->n = 1 - vs / (b->L * b->L * b->L);
}

/* sample A on a simple cubic lattice of M^3 spheres, spacing a with n = 0.64, M a = L */
static inline int cp_bed_lattice(cp_bed *b, int M, int nc) {
  memset(b, 0, sizeof *b);
  const double D = 2e-3, a = D * cbrt(CP_PI / (6 * 0.36));
  b->L = M * a, b->nc = nc, b->np = M * M * M;
  b->pos = malloc(sizeof(double) * 3 * (size_t)b->np), b->rad = malloc(sizeof(double) * (size_t)b->np);
  if (!b->pos || !b->rad) return GRANULA_E_NOMEM;
  int p = 0;
  for (int k = 0; k < M; k++)
    for (int j = 0; j < M; j++)
      for (int i = 0; i < M; i++, p++) {
        b->pos[3 * p] = (i + 0.5) * a, b->pos[3 * p + 1] = (j + 0.5) * a, b->pos[3 * p + 2] = (k + 0.5) * a;
        b->rad[p] = D / 2;
      }
  cp_bed_sums(b);
  return GRANULA_OK;
}

/* Sample B: nc^3 cells of edge h, diameters drawn uniformly in [1.8, 3.8] mm until the solid
 * volume is (1 - n) L^3.
 *   uniform = 1: each cell gets solid volume (1 - n) h^3 exactly: the diameters are dealt to the
 *     cells largest first, each to the emptiest cell (LPT), then scaled per cell to the exact
 *     volume (by < 2%); every sphere lies wholly inside its cell (jittered about the centre),
 *     so the overlap porosity is uniform: a test of the drag sums for a polydisperse bed.
 *   uniform = 0: the same diameters at independent uniform random positions (a Poisson bed:
 *     the cell porosity then scatters, as in a random packing at the scale of 2 grains). */
static inline int cp_bed_sample_b(cp_bed *b, int nc, double h, int uniform, unsigned long long seed) {
  memset(b, 0, sizeof *b);
  const double L = nc * h, target = 0.53 * L * L * L, vcell = 0.53 * h * h * h;
  const int ncell = nc * nc * nc;
  int cap = (int)(target / (CP_PI / 6 * 1.8e-9 * 5.832)) + 16, np = 0;
  double *d = malloc(sizeof(double) * (size_t)cap), vs = 0;
  if (!d) return GRANULA_E_NOMEM;
  while (vs < target && np < cap) {
    double di = 1e-3 * (1.8 + 2.0 * cp_urand(&seed));
    if (vs + CP_PI / 6 * di * di * di > target + 0.5 * CP_PI / 6 * di * di * di) break;
    d[np++] = di, vs += CP_PI / 6 * di * di * di;
  }
  b->L = L, b->nc = nc, b->np = np;
  b->pos = malloc(sizeof(double) * 3 * (size_t)np), b->rad = malloc(sizeof(double) * (size_t)np);
  int *cell = malloc(sizeof(int) * (size_t)np);
  double *cv = calloc((size_t)ncell, sizeof(double));
  if (!b->pos || !b->rad || !cell || !cv) return free(d), free(cell), free(cv), GRANULA_E_NOMEM;
  qsort(d, (size_t)np, sizeof(double), cp_dcmp);
  for (int q = np - 1; q >= 0; q--) { /* largest first into the emptiest cell */
    int best = 0;
    for (int c = 1; c < ncell; c++)
      if (cv[c] < cv[best]) best = c;
    cell[q] = best, cv[best] += CP_PI / 6 * d[q] * d[q] * d[q];
  }
  for (int q = 0; q < np; q++) {
    const int c = cell[q], ci = c % nc, cj = (c / nc) % nc, ck = c / (nc * nc);
    double r = 0.5 * d[q];
    if (uniform) r *= cbrt(vcell / cv[c]);
    b->rad[q] = r;
    if (uniform) {
      const double jit = 0.5 * h - r;
      b->pos[3 * q] = (ci + 0.5) * h + jit * (2 * cp_urand(&seed) - 1);
      b->pos[3 * q + 1] = (cj + 0.5) * h + jit * (2 * cp_urand(&seed) - 1);
      b->pos[3 * q + 2] = (ck + 0.5) * h + jit * (2 * cp_urand(&seed) - 1);
    } else {
      b->pos[3 * q] = L * cp_urand(&seed), b->pos[3 * q + 1] = L * cp_urand(&seed);
      b->pos[3 * q + 2] = r + (L - 2 * r) * cp_urand(&seed);
    }
  }
  free(d), free(cell), free(cv);
  cp_bed_sums(b);
  return GRANULA_OK;
}

typedef struct {
  double V;        /* superficial velocity, m/s */
  double nmin, nmax; /* cell porosity range */
  double dt_f;     /* fluid step used */
  int exchanges;
} cp_flow;

/* Steady flow through bed b under hydraulic gradient i: superficial velocity and porosity range.
 * One DEM step per exchange (the spheres are fixed, so the DEM step is free: no free particle
 * sets a critical step); the fluid step is dt_f, stopped when the flux changes by < 1e-6
 * relative over 50 steps (or after t_max). */
static inline int cp_bed_flow(const cp_bed *b, int drag, int method, double smoothing, double i_grad, double dt_f,
                              double t_max, cp_flow *out) {
  const double RHO = 1000, G = 9.81, L = b->L;
  granula_ctx *ctx;
  granula_particles *ps;
  granula_grid *g;
  granula_coupler *c;
  int mat, st = granula_ctx_create(NULL, NULL, &ctx);
  if (st) return st;
  const int64_t n[3] = {b->nc, b->nc, b->nc};
  const double lo[3] = {0, 0, 0}, hi[3] = {L, L, L};
  const int per[3] = {1, 1, 0};
  CP_TRY(ctx, granula_particles_create(ctx, &ps));
  CP_TRY(ctx, granula_particles_add_material(ps, &mat));
  CP_TRY(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, 2650));
  CP_TRY(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 1e3));
  CP_TRY(ctx, granula_particles_set_timestep(ps, dt_f));
  CP_TRY(ctx, granula_particles_set_box(ps, lo, hi, per));
  int *mats = malloc(sizeof(int) * (size_t)b->np);
  int64_t *ids = malloc(sizeof(int64_t) * (size_t)b->np);
  if (!mats || !ids) return free(mats), free(ids), GRANULA_E_NOMEM;
  for (int i = 0; i < b->np; i++) mats[i] = mat;
  st = granula_particles_add(ps, (size_t)b->np, b->pos, NULL, b->rad, mats, ids);
  if (!st) st = granula_particles_set_fixed(ps, (size_t)b->np, ids, 1);
  free(mats), free(ids);
  CP_TRY(ctx, st);
  CP_TRY(ctx, granula_grid_create(ctx, n, lo, hi, &g));
  for (int f = 0; f < 4; f++) CP_TRY(ctx, granula_grid_set_bc(g, f, GRANULA_BC_PERIODIC, NULL));
  const double pin[3] = {RHO * G * L * i_grad, 0, 0}, pout[3] = {0, 0, 0};
  CP_TRY(ctx, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, pin));
  CP_TRY(ctx, granula_grid_set_bc(g, 4, GRANULA_BC_PRESSURE, pout));
  CP_TRY(ctx, granula_coupler_create(ctx, ps, g, &c));
  CP_TRY(ctx, granula_coupler_set_drag(c, drag));
  CP_TRY(ctx, granula_coupler_set_porosity(c, method, smoothing, 0.05));
  CP_TRY(ctx, granula_coupler_set_substeps(c, 1));
  double flux = 0, prev = 1e300;
  int ex = 0;
  while (ex * dt_f < t_max) {
    CP_TRY(ctx, granula_coupler_step(c, 50));
    ex += 50;
    CP_TRY(ctx, granula_grid_boundary_flux(g, 4, &flux));
    if (fabs(flux - prev) <= 1e-6 * fabs(flux)) break;
    prev = flux;
  }
  double por[2];
  CP_TRY(ctx, granula_coupler_diagnostics(c, GRANULA_CDIAG_POROSITY_RANGE, por));
  out->V = fabs(flux) / (RHO * L * L), out->nmin = por[0], out->nmax = por[1], out->dt_f = dt_f, out->exchanges = ex;
  granula_coupler_destroy(c);
  granula_grid_destroy(g);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  return GRANULA_OK;
}

/* Darcy permeability k = n^2 rho_f g V_tot / sum c_i (Zhao thesis Eq. 6.6 with F = c (u - v),
 * u = V / n) of a bed of uniform porosity in the Stokes limit, for each drag model:
 *   thesis Di Felice  c = 3 pi mu d n^-3.7       -> k = n^5.7 rho g S3 / (18 mu (1 - n) S1)
 *   Di Felice (1994)  c = 3 pi mu d n^-1.7       -> n^-2 times that
 *   Ergun / Wen-Yu    c = 25 pi (1 - n) mu d / n -> k = n^3 rho g S3 / (150 mu (1 - n)^2 S1)
 * (S_k = sum d^k; Eq. 6.11 and Kozeny-Carman, Eq. 6.2, with d^2 = S3/S1) */
static inline double cp_bed_k(const cp_bed *b, int drag) {
  const double n = b->n, RHO = 1000, G = 9.81, MU = 1e-3, d2 = b->s3 / b->s1;
  if (drag == GRANULA_DRAG_ERGUN_WENYU) return n * n * n * RHO * G * d2 / (150 * MU * (1 - n) * (1 - n));
  double k = pow(n, 5.7) * RHO * G * d2 / (18 * MU * (1 - n));
  return drag == GRANULA_DRAG_DIFELICE ? k / (n * n) : k;
}

/* Ergun (1952), thesis Eq. 6.3, and Trussell & Chang (1999), Eq. 6.4 (a = 128.5, b = 1.5): the
 * hydraulic gradient at superficial velocity V for grain diameter dv (viscous term) and di
 * (inertial term); the usual form has dv = di = d. */
static inline double cp_ergun(double n, double V, double dv, double di, double a, double bb) {
  const double RHO = 1000, G = 9.81, MU = 1e-3;
  return (1 - n) / (RHO * G * n * n * n) * (a * (1 - n) * MU * V / (dv * dv) + bb * RHO * V * V / di);
}

#endif
