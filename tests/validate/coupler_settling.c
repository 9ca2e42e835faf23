/* Single-sphere settling (Zhao thesis Ch. 6.2.1): the effect of the mesh-to-particle size ratio
 * D_mesh / D on the terminal slip velocity (thesis Fig. 6-9: converged above ~5), for both
 * porosity methods, with the terminal velocity of Eq. 6.20 (0.2815 m/s, Brown-Lawler) as the
 * reference.  Fails (exit 1) if a case with D_mesh / D >= 5 is off by more than 1.5%, or one
 * with D_mesh / D >= 7.5 by more than 1% (the voidage factor n^-chi of the particle's own cell,
 * absent from Eq. 6.20, costs 0.7% at D_mesh / D = 5 (n = 0.996) and 0.2% at 7.5).
 * Usage: coupler_settling */
#include "granula.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define CHECK(ctx, call)                                                                 \
  do {                                                                                   \
    int st_ = (call);                                                                    \
    if (st_) {                                                                           \
      char m_[512];                                                                      \
      granula_ctx_last_error(ctx, m_, sizeof m_);                                        \
      fprintf(stderr, "%s failed: %s (%s)\n", #call, granula_status_name(st_), m_);      \
      exit(1);                                                                           \
    }                                                                                    \
  } while (0)

static double terminal_slip(double ratio, int method, double *nmin) {
  const double D = 2e-3, h = ratio * D, W = 0.045, Hc = 0.12;
  int64_t nl = (int64_t)ceil(W / h);
  if (nl < 3) nl = 3;
  if (nl % 2 == 0) nl++; /* odd: the sphere starts at a cell centre */
  const int64_t n[3] = {nl, nl, (int64_t)ceil(Hc / h)};
  const double lo[3] = {0, 0, 0}, hi[3] = {nl * h, nl * h, n[2] * h}, g[3] = {0, 0, -9.81}, top[3] = {0, 0, 0};
  const int per[3] = {1, 1, 0};
  granula_ctx *ctx;
  granula_particles *ps;
  granula_grid *grid;
  granula_coupler *c;
  int mat;
  CHECK(NULL, granula_ctx_create(NULL, NULL, &ctx));
  CHECK(ctx, granula_grid_create(ctx, n, lo, hi, &grid));
  CHECK(ctx, granula_grid_set_gravity(grid, g));
  for (int f = 0; f < 4; f++) CHECK(ctx, granula_grid_set_bc(grid, f, GRANULA_BC_PERIODIC, NULL));
  CHECK(ctx, granula_grid_set_bc(grid, 5, GRANULA_BC_PRESSURE, top));
  CHECK(ctx, granula_particles_create(ctx, &ps));
  CHECK(ctx, granula_particles_add_material(ps, &mat));
  CHECK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, 2650));
  CHECK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 10));
  CHECK(ctx, granula_particles_set_timestep(ps, 1e-5));
  CHECK(ctx, granula_particles_set_gravity(ps, g));
  CHECK(ctx, granula_particles_set_box(ps, lo, hi, per));
  const double pos[3] = {0.5 * hi[0], 0.5 * hi[1], hi[2] - 0.02}, r = D / 2;
  CHECK(ctx, granula_particles_add(ps, 1, pos, NULL, &r, &mat, NULL));
  CHECK(ctx, granula_coupler_create(ctx, ps, grid, &c));
  CHECK(ctx, granula_coupler_set_periodic(c, per));
  CHECK(ctx, granula_coupler_set_porosity(c, method, 0, 0.05));
  CHECK(ctx, granula_coupler_set_substeps(c, 10));
  double uf[3], v[3], por[2];
  CHECK(ctx, granula_coupler_step(c, 2000)); /* 0.2 s: fallen ~5 cm */
  CHECK(ctx, granula_particles_get(ps, GRANULA_P_DRAG_VELOCITY, 0, 1, uf));
  CHECK(ctx, granula_coupler_step(c, 1));
  CHECK(ctx, granula_particles_get(ps, GRANULA_P_VELOCITY, 0, 1, v));
  CHECK(ctx, granula_coupler_diagnostics(c, GRANULA_CDIAG_POROSITY_RANGE, por));
  *nmin = por[0];
  granula_coupler_destroy(c);
  granula_grid_destroy(grid);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  return uf[2] - v[2];
}

int main(void) {
  const double ratios[] = {1.25, 2.0, 2.5, 3.75, 5.0, 7.5, 10.0, 12.5};
  const double ref = 0.2815;
  int bad = 0;
  printf("single-sphere settling: terminal slip / 0.2815 m/s (Eq. 6.20) vs D_mesh / D (thesis Fig. 6-9)\n");
  printf("  D_mesh/D   centroid (min n)     overlap (min n)\n");
  for (size_t i = 0; i < sizeof ratios / sizeof *ratios; i++) {
    double n1, n2;
    double s1 = terminal_slip(ratios[i], 1, &n1), s2 = terminal_slip(ratios[i], 2, &n2);
    printf("  %8.2f   %.4f (%.3f)       %.4f (%.3f)\n", ratios[i], s1 / ref, n1, s2 / ref, n2);
    fflush(stdout);
    double tol = ratios[i] >= 7.5 ? 0.01 : 0.015;
    if (ratios[i] >= 5.0 && (fabs(s1 / ref - 1) > tol || fabs(s2 / ref - 1) > tol)) bad = 1;
  }
  printf("%s: D_mesh/D >= 5 within 1.5%%, >= 7.5 within 1%% of 0.2815 m/s\n", bad ? "FAIL" : "PASS");
  return bad;
}
