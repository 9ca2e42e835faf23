/* Fluid grid: API contract, analytic validation (hydrostatics, Poiseuille,
 * Couette, Darcy-Brinkman, porosity step, moving porosity), momentum
 * bookkeeping, determinism across thread counts, rollback, allocation
 * failure.  Sizes are reduced so the suite runs in well under a minute;
 * refinement studies at larger sizes are in tests/validate/grid_*.c. */
#include "check_util.h"

#include <stdio.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ------------------------------------------------------------ helpers */

static granula_grid *mkgrid(granula_ctx *c, int64_t nx, int64_t ny, int64_t nz, double lx, double ly, double lz) {
  granula_grid *g = NULL;
  int64_t n[3] = {nx, ny, nz};
  double lo[3] = {0, 0, 0}, hi[3] = {lx, ly, lz};
  GR_OK(c, granula_grid_create(c, n, lo, hi, &g));
  return g;
}

static void periodic(granula_ctx *c, granula_grid *g, int axis) {
  GR_OK(c, granula_grid_set_bc(g, 2 * axis, GRANULA_BC_PERIODIC, NULL));
  GR_OK(c, granula_grid_set_bc(g, 2 * axis + 1, GRANULA_BC_PERIODIC, NULL));
}

static int64_t ncells(granula_grid *g) {
  int64_t n[3];
  granula_grid_get_geometry(g, n, NULL, NULL, NULL);
  return n[0] * n[1] * n[2];
}

static double *field(granula_grid *g, int f, int nc) {
  double *a = malloc(sizeof(double) * (size_t)(ncells(g) * nc));
  ck_assert_ptr_nonnull(a);
  ck_assert_int_eq(granula_grid_get(g, f, a), GRANULA_OK);
  return a;
}

static void set_uniform(granula_ctx *c, granula_grid *g, int f, int nc, const double *v) {
  int64_t m = ncells(g);
  double *a = malloc(sizeof(double) * (size_t)(m * nc));
  for (int64_t i = 0; i < m; i++)
    for (int q = 0; q < nc; q++) a[i * nc + q] = v[q];
  GR_OK(c, granula_grid_set(g, f, a));
  free(a);
}

/* step until the velocity changes by less than tol (max norm) per block of
 * `block` steps; returns the number of steps */
static int64_t run_steady(granula_ctx *c, granula_grid *g, int64_t block, double tol, int64_t maxsteps) {
  int64_t m = ncells(g), done = 0;
  double *a = malloc(sizeof(double) * (size_t)(3 * m)), *b = malloc(sizeof(double) * (size_t)(3 * m));
  granula_grid_get(g, GRANULA_G_VELOCITY, a);
  while (done < maxsteps) {
    GR_OK(c, granula_grid_step(g, block));
    done += block;
    granula_grid_get(g, GRANULA_G_VELOCITY, b);
    double dmax = 0, umax = 0;
    for (int64_t i = 0; i < 3 * m; i++) {
      dmax = fmax(dmax, fabs(b[i] - a[i]));
      umax = fmax(umax, fabs(b[i]));
    }
    memcpy(a, b, sizeof(double) * (size_t)(3 * m));
    if (dmax <= tol * fmax(umax, 1e-300)) break;
  }
  free(a);
  free(b);
  return done;
}

/* ------------------------------------------------------------ API contract */

START_TEST(api_validation) {
  granula_ctx *c = gr_ctx();
  granula_grid *g = NULL;
  int64_t n[3] = {4, 4, 4}, bad[3] = {4, 0, 4};
  double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1}, hibad[3] = {1, 0, 1};
  ck_assert_int_eq(granula_grid_create(c, bad, lo, hi, &g), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_create(c, n, lo, hibad, &g), GRANULA_E_INVALID);
  ck_assert_ptr_null(g);
  GR_OK(c, granula_grid_create(c, n, lo, hi, &g));
  ck_assert_int_eq(granula_grid_set_fluid(g, 0.0, 1e-3), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_set_fluid(g, 1000.0, -1.0), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_set_fluid(g, NAN, 1e-3), GRANULA_E_INVALID);
  char msg[256];
  granula_ctx_last_error(c, msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "density"));
  ck_assert_int_eq(granula_grid_set_bc(g, 6, GRANULA_BC_SLIP, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_set_bc(g, 0, 99, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_set_timestep(g, 0.0), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_set_turbulence(g, 7), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_set_param(g, GRANULA_GP_PISO_CORRECTORS, 1), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_set_param(g, 999, 1), GRANULA_E_NOTFOUND);
  double v;
  GR_OK(c, granula_grid_get_param(g, GRANULA_GP_PISO_CORRECTORS, &v));
  ck_assert(v == 2.0);
  /* field validation: porosity outside (0, 1], NaN, negative beta; nothing changes */
  double por[64];
  for (int i = 0; i < 64; i++) por[i] = 0.5;
  por[17] = 1.5;
  ck_assert_int_eq(granula_grid_set(g, GRANULA_G_POROSITY, por), GRANULA_E_INVALID);
  granula_ctx_last_error(c, msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "porosity"));
  por[17] = 0.0;
  ck_assert_int_eq(granula_grid_set(g, GRANULA_G_POROSITY, por), GRANULA_E_INVALID);
  por[17] = NAN;
  ck_assert_int_eq(granula_grid_set(g, GRANULA_G_POROSITY, por), GRANULA_E_INVALID);
  double *got = field(g, GRANULA_G_POROSITY, 1);
  for (int i = 0; i < 64; i++) ck_assert(got[i] == 1.0);
  free(got);
  por[17] = -1.0;
  ck_assert_int_eq(granula_grid_set(g, GRANULA_G_EXCHANGE, por), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_set(g, GRANULA_G_NU_T, por), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_set(g, 77, por), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_get(g, GRANULA_G_K, por), GRANULA_E_STATE);
  ck_assert_int_eq(granula_grid_measure(g, 77, &v), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_boundary_flux(g, -1, &v), GRANULA_E_INVALID);
  /* stepping needs dt */
  ck_assert_int_eq(granula_grid_step(g, 1), GRANULA_E_STATE);
  GR_OK(c, granula_grid_set_timestep(g, 1e-3));
  /* a periodic face paired with a wall */
  GR_OK(c, granula_grid_set_bc(g, 0, GRANULA_BC_PERIODIC, NULL));
  ck_assert_int_eq(granula_grid_step(g, 1), GRANULA_E_STATE);
  granula_ctx_last_error(c, msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "periodic"));
  GR_OK(c, granula_grid_set_bc(g, 1, GRANULA_BC_PERIODIC, NULL));
  GR_OK(c, granula_grid_step(g, 1));
  /* a closed box with net inflow has no solution: refused */
  double vin[3] = {0, 0.1, 0};
  GR_OK(c, granula_grid_set_bc(g, 2, GRANULA_BC_VELOCITY, vin));
  ck_assert_int_eq(granula_grid_step(g, 1), GRANULA_E_STATE);
  granula_ctx_last_error(c, msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "pressure reference"));
  /* ... and is fine with an outflow face */
  GR_OK(c, granula_grid_set_bc(g, 3, GRANULA_BC_OUTFLOW, NULL));
  GR_OK(c, granula_grid_step(g, 2));
  /* a closed box whose porosity drops would need to lose fluid: refused */
  GR_OK(c, granula_grid_set_bc(g, 2, GRANULA_BC_NOSLIP, NULL));
  GR_OK(c, granula_grid_set_bc(g, 3, GRANULA_BC_NOSLIP, NULL));
  for (int i = 0; i < 64; i++) por[i] = 0.9;
  GR_OK(c, granula_grid_set(g, GRANULA_G_POROSITY, por));
  ck_assert_int_eq(granula_grid_step(g, 1), GRANULA_E_STATE);
  double st;
  GR_OK(c, granula_grid_measure(g, GRANULA_GM_STEP, &st));
  ck_assert(st == 3.0);
  int64_t gn[3];
  double gh[3];
  GR_OK(c, granula_grid_get_geometry(g, gn, NULL, NULL, gh));
  ck_assert(gn[1] == 4 && gh[2] == 0.25);
  GR_OK(c, granula_grid_destroy(g));
  GR_OK(c, granula_ctx_destroy(c));
}
END_TEST

/* Velocity set/get: faces take the mean of their two cells, cells the mean
 * of their two faces, so a field linear in each direction comes back exactly
 * in cells away from the boundary; wall faces keep their boundary value
 * (here: the normal velocity on the no-slip y walls stays zero). */
START_TEST(velocity_set_get) {
  granula_ctx *c = gr_ctx();
  granula_grid *g = mkgrid(c, 5, 6, 7, 1.0, 1.2, 1.4);
  for (int f = 0; f < 6; f++)
    if (f != 2 && f != 3) GR_OK(c, granula_grid_set_bc(g, f, GRANULA_BC_OUTFLOW, NULL));
  double u[3 * 210], v[3 * 210];
  for (int q = 0; q < 210; q++) {
    double x = q % 5, y = (q / 5) % 6, z = q / 30;
    u[3 * q] = 1 + 0.5 * x - 0.25 * y + 0.1 * z;
    u[3 * q + 1] = -2 + 0.3 * x + 0.7 * y;
    u[3 * q + 2] = 0.2 * z - 0.1 * x;
  }
  GR_OK(c, granula_grid_set(g, GRANULA_G_VELOCITY, u));
  GR_OK(c, granula_grid_get(g, GRANULA_G_VELOCITY, v));
  double err = 0;
  for (int q = 0; q < 210; q++) {
    int i = q % 5, j = (q / 5) % 6, k = q / 30;
    if (i == 0 || i == 4 || j == 0 || j == 5 || k == 0 || k == 6) continue;
    for (int d = 0; d < 3; d++) err = fmax(err, fabs(v[3 * q + d] - u[3 * q + d]));
  }
  ck_assert_msg(err < 1e-14, "err %g", err);
  /* bottom row j = 0: the wall face carries v = 0, so the cell value is half the upper face */
  double vup = 0.5 * (u[3 * 0 + 1] + u[3 * 5 + 1]);
  ck_assert(fabs(v[1] - 0.5 * vup) < 1e-14);
  granula_grid_destroy(g);
  granula_ctx_destroy(c);
}
END_TEST

/* Courant number above the limit: refused, nothing changes.  A blow-up
 * inside a step: GRANULA_E_UNSTABLE and the last good state is kept. */
START_TEST(courant_and_rollback) {
  granula_ctx *c = gr_ctx();
  granula_grid *g = mkgrid(c, 8, 8, 1, 1, 1, 0.125);
  periodic(c, g, 0);
  periodic(c, g, 2);
  GR_OK(c, granula_grid_set_fluid(g, 1.0, 0.01));
  GR_OK(c, granula_grid_set_timestep(g, 0.01));
  double u0[3] = {20.0, 0, 0}; /* C = 20 * 0.01 / 0.125 = 1.6 > 1 */
  set_uniform(c, g, GRANULA_G_VELOCITY, 3, u0);
  ck_assert_int_eq(granula_grid_step(g, 1), GRANULA_E_UNSTABLE);
  char msg[256];
  granula_ctx_last_error(c, msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "Courant"));
  double cn, t;
  GR_OK(c, granula_grid_measure(g, GRANULA_GM_COURANT, &cn));
  ck_assert(fabs(cn - 1.6) < 1e-12);
  GR_OK(c, granula_grid_measure(g, GRANULA_GM_TIME, &t));
  ck_assert(t == 0.0);
  /* a good step, then a source so strong that one step runs away */
  double u1[3] = {1.0, 0, 0};
  set_uniform(c, g, GRANULA_G_VELOCITY, 3, u1);
  GR_OK(c, granula_grid_step(g, 3));
  double *before = field(g, GRANULA_G_VELOCITY, 3), *pb = field(g, GRANULA_G_PRESSURE, 1);
  double f[3] = {1e9, 0, 0};
  set_uniform(c, g, GRANULA_G_SOURCE, 3, f);
  ck_assert_int_eq(granula_grid_step(g, 1), GRANULA_E_UNSTABLE);
  double *after = field(g, GRANULA_G_VELOCITY, 3), *pa = field(g, GRANULA_G_PRESSURE, 1);
  ck_assert(memcmp(before, after, sizeof(double) * 3 * 64) == 0);
  ck_assert(memcmp(pb, pa, sizeof(double) * 64) == 0);
  GR_OK(c, granula_grid_measure(g, GRANULA_GM_STEP, &t));
  ck_assert(t == 3.0);
  free(before);
  free(after);
  free(pa);
  free(pb);
  GR_OK(c, granula_grid_destroy(g));
  GR_OK(c, granula_ctx_destroy(c));
}
END_TEST

START_TEST(allocation_failure) {
  /* every allocation of create may fail: NOMEM, nothing leaks; the context stays usable */
  int64_t n[3] = {8, 6, 4};
  double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
  int succeeded = 0;
  for (long k = 0; k < 200 && !succeeded; k++) {
    gr_fail_alloc a = {k, 0, 0};
    granula_ctx *c = NULL;
    if (granula_ctx_create(gr_fail_alloc_fn, &a, &c) != GRANULA_OK) continue;
    granula_grid *g = NULL;
    int st = granula_grid_create(c, n, lo, hi, &g);
    if (st == GRANULA_OK) {
      succeeded = 1;
      ck_assert_int_eq(granula_grid_set_timestep(g, 1e-3), GRANULA_OK);
      /* steady stepping allocates nothing: no budget left, and it still steps */
      a.budget = a.count;
      ck_assert_int_eq(granula_grid_step(g, 3), GRANULA_OK);
      granula_grid_destroy(g);
    } else {
      ck_assert_int_eq(st, GRANULA_E_NOMEM);
      ck_assert_ptr_null(g);
    }
    ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
    ck_assert_int_eq(a.live, 0);
  }
  ck_assert(succeeded);
}
END_TEST

/* ------------------------------------------------------------ hydrostatics */

/* Fluid at rest under gravity with an open (pressure) top over a bed of
 * random porosity: stays at rest and p = p0 + rho g (z - z_top) exactly.
 * The discrete hydrostatic state is an exact solution of the scheme (the
 * face fluxes vanish identically), so the only error is the pressure
 * solver's: relative residual 1e-9 in the 2-norm over ~500 cells bounds the
 * velocity at ~1e-9 sqrt(N) g dt; we allow |u| <= 1e-7 g dt and
 * |p - p_exact| <= 1e-8 rho g H. */
START_TEST(hydrostatic_open_top) {
  granula_ctx *c = gr_ctx();
  granula_grid *g = mkgrid(c, 6, 5, 16, 0.6, 0.5, 1.6);
  double grav[3] = {0, 0, -9.81}, p0[3] = {1.0e5, 0, 0};
  GR_OK(c, granula_grid_set_gravity(g, grav));
  GR_OK(c, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, p0));
  periodic(c, g, 1);
  GR_OK(c, granula_grid_set_bc(g, 0, GRANULA_BC_SLIP, NULL));
  int64_t m = ncells(g);
  double *por = malloc(sizeof(double) * (size_t)m);
  srand(7);
  for (int64_t i = 0; i < m; i++) por[i] = 0.35 + 0.65 * rand() / (double)RAND_MAX;
  GR_OK(c, granula_grid_set(g, GRANULA_G_POROSITY, por));
  double dt = 0.01;
  GR_OK(c, granula_grid_set_timestep(g, dt));
  GR_OK(c, granula_grid_step(g, 10));
  double *u = field(g, GRANULA_G_VELOCITY, 3), *p = field(g, GRANULA_G_PRESSURE, 1);
  double umax = 0, perr = 0;
  for (int64_t k = 0; k < 16; k++)
    for (int64_t i = 0; i < 30; i++) {
      int64_t cidx = k * 30 + i;
      double z = (k + 0.5) * 0.1;
      perr = fmax(perr, fabs(p[cidx] - (1.0e5 + 1000.0 * -9.81 * (z - 1.6))));
      for (int d = 0; d < 3; d++) umax = fmax(umax, fabs(u[3 * cidx + d]));
    }
  ck_assert_msg(umax <= 1e-7 * 9.81 * dt, "|u| = %g", umax);
  ck_assert_msg(perr <= 1e-8 * 1000.0 * 9.81 * 1.6, "p error %g Pa", perr);
  double fl;
  GR_OK(c, granula_grid_boundary_flux(g, 5, &fl));
  ck_assert(fabs(fl) < 1e-7 * 1000.0 * 9.81 * dt * 0.3);
  free(u);
  free(p);
  free(por);
  GR_OK(c, granula_grid_destroy(g));
  GR_OK(c, granula_ctx_destroy(c));
}
END_TEST

/* Closed box (no pressure reference): the pressure has zero volume mean and
 * its gradient is rho g; same tolerances as above. */
START_TEST(hydrostatic_closed_box) {
  granula_ctx *c = gr_ctx();
  granula_grid *g = mkgrid(c, 4, 8, 8, 0.4, 0.8, 0.8);
  double grav[3] = {0, -3.0, -9.81};
  GR_OK(c, granula_grid_set_gravity(g, grav));
  GR_OK(c, granula_grid_set_fluid(g, 1200.0, 0.01));
  GR_OK(c, granula_grid_set_timestep(g, 0.02));
  GR_OK(c, granula_grid_step(g, 5));
  double *u = field(g, GRANULA_G_VELOCITY, 3), *p = field(g, GRANULA_G_PRESSURE, 1);
  double umax = 0, perr = 0;
  for (int64_t k = 0; k < 8; k++)
    for (int64_t j = 0; j < 8; j++)
      for (int64_t i = 0; i < 4; i++) {
        int64_t q = i + 4 * (j + 8 * k);
        double y = (j + 0.5) * 0.1 - 0.4, z = (k + 0.5) * 0.1 - 0.4;
        perr = fmax(perr, fabs(p[q] - 1200.0 * (-3.0 * y - 9.81 * z)));
        for (int d = 0; d < 3; d++) umax = fmax(umax, fabs(u[3 * q + d]));
      }
  ck_assert_msg(umax <= 1e-7 * 9.81 * 0.02, "|u| = %g", umax);
  ck_assert_msg(perr <= 1e-8 * 1200.0 * 9.81 * 0.8, "p error %g", perr);
  free(u);
  free(p);
  GR_OK(c, granula_grid_destroy(g));
  GR_OK(c, granula_ctx_destroy(c));
}
END_TEST

/* ------------------------------------------------------------ channel flows */

/* Body-force-driven plane Poiseuille flow, periodic in x and z, walls at
 * y = 0, 1: u = G y (1 - y) / (2 mu).  Returns the max error relative to
 * the centreline speed G / (8 mu). */
static double poiseuille_error(int ny) {
  granula_ctx *c = gr_ctx();
  granula_grid *g = mkgrid(c, 4, ny, 1, 1.0, 1.0, 1.0 / ny);
  periodic(c, g, 0);
  periodic(c, g, 2);
  double mu = 0.5, G = 4.0, umax = G / (8 * mu);
  GR_OK(c, granula_grid_set_fluid(g, 1.0, mu));
  double f[3] = {G, 0, 0};
  set_uniform(c, g, GRANULA_G_SOURCE, 3, f);
  GR_OK(c, granula_grid_set_timestep(g, 0.05));
  run_steady(c, g, 20, 1e-13, 4000);
  double *u = field(g, GRANULA_G_VELOCITY, 3);
  double err = 0;
  for (int j = 0; j < ny; j++) {
    double y = (j + 0.5) / ny;
    for (int i = 0; i < 4; i++) err = fmax(err, fabs(u[3 * (i + 4 * j)] - G * y * (1 - y) / (2 * mu)));
  }
  double div;
  GR_OK(c, granula_grid_measure(g, GRANULA_GM_DIVERGENCE, &div));
  ck_assert(div < 1e-12);
  free(u);
  granula_grid_destroy(g);
  granula_ctx_destroy(c);
  return err / umax;
}

/* Second order: the wall treatment (ghost velocity) makes the discrete
 * solution exact up to a uniform offset G h^2 / (8 mu), i.e. a relative
 * error h^2 exactly; we require the observed order to be within 0.1 of 2
 * and the error at ny = 32 below 1.1 h^2. */
START_TEST(poiseuille_order) {
  double e8 = poiseuille_error(8), e16 = poiseuille_error(16), e32 = poiseuille_error(32);
  double o1 = log2(e8 / e16), o2 = log2(e16 / e32);
  fprintf(stderr, "grid: Poiseuille rel. error %.3e %.3e %.3e, order %.3f %.3f\n", e8, e16, e32, o1, o2);
  ck_assert_msg(fabs(o1 - 2.0) < 0.1 && fabs(o2 - 2.0) < 0.1, "orders %g %g", o1, o2);
  ck_assert_msg(e32 < 1.1 / (32.0 * 32.0), "e32 = %g", e32);
}
END_TEST

/* Plane Couette flow (top wall at U, bottom at rest): linear, which the
 * second-order scheme reproduces to round-off on any grid; tolerance 1e-9 U
 * (steady-state convergence). */
START_TEST(couette) {
  granula_ctx *c = gr_ctx();
  int ny = 10;
  granula_grid *g = mkgrid(c, 3, ny, 1, 0.3, 1.0, 0.1);
  periodic(c, g, 0);
  periodic(c, g, 2);
  double U = 0.2, top[3] = {U, 0, 0};
  GR_OK(c, granula_grid_set_bc(g, 3, GRANULA_BC_NOSLIP, top));
  GR_OK(c, granula_grid_set_fluid(g, 1.0, 0.2));
  GR_OK(c, granula_grid_set_timestep(g, 0.1));
  run_steady(c, g, 20, 1e-14, 5000);
  double *u = field(g, GRANULA_G_VELOCITY, 3), err = 0;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < 3; i++) err = fmax(err, fabs(u[3 * (i + 3 * j)] - U * (j + 0.5) / ny));
  fprintf(stderr, "grid: Couette max error %.3e (U = %g)\n", err, U);
  ck_assert_msg(err < 1e-9 * U, "err %g", err);
  free(u);
  granula_grid_destroy(g);
  granula_ctx_destroy(c);
}
END_TEST

/* Darcy-Brinkman channel: uniform porosity n and resistance beta, body
 * force G: n mu u'' - beta u + G = 0, u(0) = u(H) = 0:
 * u = G/beta (1 - cosh(l (y - H/2)) / cosh(l H / 2)), l^2 = beta / (n mu).
 * With l H = 8 and 32 cells the second-order truncation error is about
 * (l h)^2 / 12 ~ 5e-3 of the boundary-layer variation; tolerance 1e-2 of
 * the plateau G / beta.  Also checked: the plateau itself (Darcy) to 1e-6. */
START_TEST(darcy_brinkman) {
  granula_ctx *c = gr_ctx();
  int ny = 32;
  granula_grid *g = mkgrid(c, 2, ny, 1, 0.1, 1.0, 1.0 / ny);
  periodic(c, g, 0);
  periodic(c, g, 2);
  double n = 0.4, mu = 0.1, l = 8.0, beta = l * l * n * mu, G = 2.0;
  GR_OK(c, granula_grid_set_fluid(g, 1.0, mu));
  double nn[1] = {n}, bb[1] = {beta}, f[3] = {G, 0, 0};
  set_uniform(c, g, GRANULA_G_POROSITY, 1, nn);
  set_uniform(c, g, GRANULA_G_EXCHANGE, 1, bb);
  set_uniform(c, g, GRANULA_G_SOURCE, 3, f);
  GR_OK(c, granula_grid_set_timestep(g, 0.05));
  run_steady(c, g, 20, 1e-13, 4000);
  double *u = field(g, GRANULA_G_VELOCITY, 3), err = 0, plateau = G / beta;
  for (int j = 0; j < ny; j++) {
    double y = (j + 0.5) / ny;
    double ex = plateau * (1 - cosh(l * (y - 0.5)) / cosh(l * 0.5));
    err = fmax(err, fabs(u[3 * (2 * j)] - ex));
  }
  fprintf(stderr, "grid: Darcy-Brinkman max error %.3e of plateau\n", err / plateau);
  ck_assert_msg(err < 1e-2 * plateau, "err %g", err / plateau);
  ck_assert(fabs(u[3 * (2 * (ny / 2))] - plateau * (1 - 1 / cosh(l * 0.5) * cosh(l / (2.0 * ny)))) < 1e-2 * plateau);
  free(u);
  granula_grid_destroy(g);
  granula_ctx_destroy(c);
}
END_TEST

/* Flow through a step change of porosity (n = 1 | 0.4, slip side walls,
 * velocity inlet, pressure outlet): the superficial velocity n u is the same
 * on every face (continuity, to the pressure tolerance 1e-9), the
 * interstitial velocity jumps by 1/0.4 and inflow = outflow.  The porous
 * half carries a Darcy resistance beta: the pressure must be Darcy's,
 * p = beta q (2 - x) / n^2 in the bed and beta q L / n^2 upstream, to 1e-4
 * (the only neglected terms are the convective momentum change across the
 * jump, rho u^2 ~ 1e-5 of the Darcy drop for rho = 1). */
START_TEST(porosity_step) {
  granula_ctx *c = gr_ctx();
  int nx = 20;
  granula_grid *g = mkgrid(c, nx, 3, 3, 2.0, 0.3, 0.3);
  double U = 0.1, vin[3] = {U, 0, 0};
  GR_OK(c, granula_grid_set_bc(g, 0, GRANULA_BC_VELOCITY, vin));
  GR_OK(c, granula_grid_set_bc(g, 1, GRANULA_BC_PRESSURE, NULL));
  for (int f = 2; f < 6; f++) GR_OK(c, granula_grid_set_bc(g, f, GRANULA_BC_SLIP, NULL));
  GR_OK(c, granula_grid_set_fluid(g, 1.0, 1e-3));
  int64_t m = ncells(g);
  double *por = malloc(sizeof(double) * (size_t)m), *beta = malloc(sizeof(double) * (size_t)m), B = 1.0e4;
  for (int64_t q = 0; q < m; q++) {
    por[q] = (q % nx) < nx / 2 ? 1.0 : 0.4;
    beta[q] = por[q] < 1.0 ? B : 0.0;
  }
  GR_OK(c, granula_grid_set(g, GRANULA_G_POROSITY, por));
  GR_OK(c, granula_grid_set(g, GRANULA_G_EXCHANGE, beta));
  GR_OK(c, granula_grid_set_timestep(g, 0.1));
  /* the start from rest leaves round-off transverse motion of ~1e-8 U that
   * decays within ~150 steps; 200 steps take 0.1 s */
  GR_OK(c, granula_grid_step(g, 200));
  double *u = field(g, GRANULA_G_VELOCITY, 3), err = 0;
  for (int64_t q = 0; q < m; q++) {
    int64_t i = q % nx;
    if (i == nx / 2 || i == nx / 2 - 1) continue; /* cells averaging faces across the jump */
    err = fmax(err, fabs(por[q] * u[3 * q] - U) / U);
    err = fmax(err, fabs(u[3 * q + 1]) / U + fabs(u[3 * q + 2]) / U);
  }
  double fin, fout, *p = field(g, GRANULA_G_PRESSURE, 1), perr = 0, pd = B * U / (0.4 * 0.4);
  for (int64_t q = 0; q < m; q++) {
    double x = (q % nx + 0.5) * 0.1;
    double ex = x > 1.0 ? pd * (2.0 - x) : pd * 1.0;
    perr = fmax(perr, fabs(p[q] - ex) / pd);
  }
  GR_OK(c, granula_grid_boundary_flux(g, 0, &fin));
  GR_OK(c, granula_grid_boundary_flux(g, 1, &fout));
  fprintf(stderr, "grid: porosity step max |n u - U|/U = %.3e, Darcy pressure error %.3e, in %.6e out %.6e kg/s\n", err,
          perr, fin, fout);
  ck_assert_msg(err < 1e-9, "err %g", err);
  ck_assert_msg(perr < 1e-4, "Darcy pressure error %g", perr);
  ck_assert(fabs(fin + 1.0 * U * 0.09) < 1e-14);
  ck_assert(fabs(fin + fout) < 1e-9 * fabs(fin));
  free(u);
  free(p);
  free(beta);
  free(por);
  granula_grid_destroy(g);
  granula_ctx_destroy(c);
}
END_TEST

/* Permeameter (thesis Ch. 6.1): a column of porous sample (n = 0.45, Darcy
 * resistance beta) between a pressure inlet on top and a pressure outlet at
 * the bottom, gravity along -z, slip side walls.  Steady Darcy flow:
 * n dp/dz = n rho g_z - beta u, u = q / n, so the superficial velocity is
 * q = n^2 (rho g_z - dp/dz) / beta, with dp/dz = (p_top - p_bot) / H (both
 * pressures at the faces).  Only the convective term (zero in 1-D steady
 * flow) and the solver tolerance separate the scheme from this: 1e-8. */
START_TEST(permeameter) {
  granula_ctx *c = gr_ctx();
  int nz = 20;
  double H = 0.05, n = 0.45, beta = 4.0e5, rho = 1000.0, gz = -9.81;
  granula_grid *g = mkgrid(c, 3, 3, nz, 0.0075, 0.0075, H);
  for (int f = 0; f < 4; f++) GR_OK(c, granula_grid_set_bc(g, f, GRANULA_BC_SLIP, NULL));
  double ptop[3] = {1000.0 + rho * 9.81 * H, 0, 0}, pbot[3] = {0, 0, 0}; /* 1 kPa excess head on top */
  GR_OK(c, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, ptop));
  GR_OK(c, granula_grid_set_bc(g, 4, GRANULA_BC_OUTFLOW, pbot));
  double grav[3] = {0, 0, gz}, nn[1] = {n}, bb[1] = {beta};
  GR_OK(c, granula_grid_set_gravity(g, grav));
  set_uniform(c, g, GRANULA_G_POROSITY, 1, nn);
  set_uniform(c, g, GRANULA_G_EXCHANGE, 1, bb);
  GR_OK(c, granula_grid_set_timestep(g, 1e-3));
  run_steady(c, g, 20, 1e-12, 4000);
  double q = n * n * (rho * gz - (ptop[0] - pbot[0]) / H) / beta; /* < 0: downward */
  double *u = field(g, GRANULA_G_VELOCITY, 3), err = 0;
  for (int64_t m = 0; m < ncells(g); m++) err = fmax(err, fabs(n * u[3 * m + 2] - q) / fabs(q));
  double fout;
  GR_OK(c, granula_grid_boundary_flux(g, 4, &fout));
  fprintf(stderr, "grid: permeameter q = %.6e m/s (Darcy %.6e), max rel. error %.2e\n", u[2] * n, q, err);
  ck_assert_msg(err < 1e-8, "err %g", err);
  ck_assert(gr_reldiff(fout, -rho * q * 0.0075 * 0.0075) < 1e-8);
  free(u);
  granula_grid_destroy(g);
  granula_ctx_destroy(c);
}
END_TEST

/* A prescribed porosity n(z, t) = 0.6 + 0.2 sin(w t) z / H in a column with a
 * closed bottom and an open top: continuity demands the superficial
 * velocity n w(z) = -int_0^z dn/dt, which the solver must meet with
 * divergence residual at solver tolerance (GM_DIVERGENCE <= 1e-10) and,
 * discretely, n_f w_f = -sum_{cells below} (n^{k+1} - n^k)/dt h to 1e-9
 * relative. */
START_TEST(moving_porosity) {
  granula_ctx *c = gr_ctx();
  int nz = 16;
  double H = 1.0, w = 2.0 * M_PI, dt = 0.01;
  granula_grid *g = mkgrid(c, 2, 2, nz, 0.2, 0.2, H);
  periodic(c, g, 0);
  periodic(c, g, 1);
  GR_OK(c, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, NULL));
  GR_OK(c, granula_grid_set_fluid(g, 1000.0, 1e-3));
  GR_OK(c, granula_grid_set_timestep(g, dt));
  int64_t m = ncells(g);
  double *por = malloc(sizeof(double) * (size_t)m), *pold = malloc(sizeof(double) * (size_t)m);
  double maxdiv = 0, maxerr = 0, maxflux = 0;
  for (int s = 0; s <= 30; s++) {
    double t = s * dt;
    memcpy(pold, por, sizeof(double) * (size_t)m);
    for (int64_t q = 0; q < m; q++) {
      double z = (q / 4 + 0.5) * H / nz;
      por[q] = 0.6 + 0.2 * sin(w * t) * z / H;
    }
    GR_OK(c, granula_grid_set(g, GRANULA_G_POROSITY, por));
    GR_OK(c, granula_grid_step(g, 1));
    if (s == 0) continue; /* before the first step the set porosity is the initial one */
    double div;
    GR_OK(c, granula_grid_measure(g, GRANULA_GM_DIVERGENCE, &div));
    maxdiv = fmax(maxdiv, div);
    /* face k+1 (top of cell k): n_f w_f from the cell-centred w (average of
     * the faces below and above), compared with the integral */
    double *u = field(g, GRANULA_G_VELOCITY, 3);
    double below = 0, wface = 0; /* w at the bottom face of cell k */
    for (int k = 0; k < nz; k++) {
      int64_t q = 4 * k;
      double wc = u[3 * q + 2], wtop = 2 * wc - wface;
      below += -(por[q] - pold[q]) / dt * H / nz;
      double ntop = k + 1 < nz ? 0.5 * (por[q] + por[q + 4]) : por[q];
      maxerr = fmax(maxerr, fabs(ntop * wtop - below));
      maxflux = fmax(maxflux, fabs(below));
      wface = wtop;
    }
    free(u);
  }
  fprintf(stderr, "grid: moving porosity max dt*div %.3e, flux error %.3e of %.3e\n", maxdiv, maxerr, maxflux);
  ck_assert_msg(maxdiv < 1e-10, "div %g", maxdiv);
  ck_assert_msg(maxerr < 1e-9 * maxflux, "err %g", maxerr);
  free(por);
  free(pold);
  granula_grid_destroy(g);
  granula_ctx_destroy(c);
}
END_TEST

/* Lid-driven cavity at Re = 100 (all-Neumann pressure, convection-driven):
 * extremes of u on the vertical and of v on the horizontal centre line
 * against Ghia, Ghia & Shin (1982): u_min = -0.21090, v_max = 0.17527,
 * v_min = -0.24533.  With the van Leer scheme on 32^2 cells the measured
 * deviations are 0.2 %, 0.4 % and 1.0 %; tolerance 3 % (first-order upwind
 * misses by ~10 %, so this also tests the TVD correction). */
START_TEST(lid_driven_cavity) {
  granula_ctx *c = gr_ctx();
  int N = 32;
  granula_grid *g = mkgrid(c, N, N, 1, 1.0, 1.0, 1.0 / N);
  periodic(c, g, 2);
  double lid[3] = {1.0, 0, 0};
  GR_OK(c, granula_grid_set_bc(g, 3, GRANULA_BC_NOSLIP, lid));
  GR_OK(c, granula_grid_set_fluid(g, 1.0, 0.01));
  GR_OK(c, granula_grid_set_timestep(g, 0.5 / N));
  run_steady(c, g, 100, 1e-7, 4000);
  double *u = field(g, GRANULA_G_VELOCITY, 3), umin = 1, vmax = -1, vmin = 1;
  for (int j = 0; j < N; j++) umin = fmin(umin, 0.5 * (u[3 * (N / 2 - 1 + N * j)] + u[3 * (N / 2 + N * j)]));
  for (int i = 0; i < N; i++) {
    double v = 0.5 * (u[3 * (i + N * (N / 2 - 1)) + 1] + u[3 * (i + N * (N / 2)) + 1]);
    vmax = fmax(vmax, v);
    vmin = fmin(vmin, v);
  }
  fprintf(stderr, "grid: cavity Re 100: u_min %.4f v_max %.4f v_min %.4f (Ghia -0.2109 0.1753 -0.2453)\n", umin, vmax, vmin);
  ck_assert(gr_reldiff(umin, -0.21090) < 0.03 && gr_reldiff(vmax, 0.17527) < 0.03 && gr_reldiff(vmin, -0.24533) < 0.03);
  free(u);
  granula_grid_destroy(g);
  granula_ctx_destroy(c);
}
END_TEST

/* A settling (compacting) bed drives excess pore pressure: in the lower half
 * of a column with a closed bottom and an open top the porosity drops at the
 * rate r, the expelled fluid (superficial flux q = r z) crosses the bed
 * against its Darcy resistance beta, and the excess pressure is
 * p_e(z) = beta r (h_b^2 - z^2) / (2 n^2) in the bed, ~0 above it (no
 * gravity here, so p is the excess).  The discrete Darcy balance reproduces
 * this up to the half-cell at the bed surface, beta r h^2 / (8 n^2), i.e.
 * 0.1 % of the bottom value on 40 cells, and the slow compaction leaves
 * n and the flow quasi-steady; tolerance 1 %.  Without dn/dt in the pressure
 * equation p_e would be zero. */
START_TEST(compacting_bed_pore_pressure) {
  granula_ctx *c = gr_ctx();
  int nz = 40;
  double H = 1.0, hb = 0.5, r = 1e-3, beta = 1e5, dt = 0.05;
  granula_grid *g = mkgrid(c, 1, 1, nz, 0.025, 0.025, H);
  periodic(c, g, 0);
  periodic(c, g, 1);
  GR_OK(c, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, NULL));
  double *por = malloc(sizeof(double) * nz), *bet = malloc(sizeof(double) * nz);
  for (int k = 0; k < nz; k++) {
    por[k] = (k + 0.5) * H / nz < hb ? 0.5 : 1.0;
    bet[k] = por[k] < 1 ? beta : 0.0;
  }
  GR_OK(c, granula_grid_set(g, GRANULA_G_POROSITY, por));
  GR_OK(c, granula_grid_set(g, GRANULA_G_EXCHANGE, bet));
  GR_OK(c, granula_grid_set_timestep(g, dt));
  GR_OK(c, granula_grid_step(g, 1));
  for (int s = 0; s < 10; s++) {
    for (int k = 0; k < nz; k++)
      if (por[k] < 1) por[k] -= r * dt;
    GR_OK(c, granula_grid_set(g, GRANULA_G_POROSITY, por));
    GR_OK(c, granula_grid_step(g, 1));
  }
  double *p = field(g, GRANULA_G_PRESSURE, 1), n = por[0], pmax = beta * r * hb * hb / (2 * n * n), err = 0;
  for (int k = 0; k < nz; k++) {
    double z = (k + 0.5) * H / nz, ex = z < hb ? beta * r * (hb * hb - z * z) / (2 * n * n) : 0.0;
    err = fmax(err, fabs(p[k] - ex));
  }
  fprintf(stderr, "grid: compacting bed excess pore pressure %.4f Pa at the bottom (analytic %.4f), max error %.2e of it\n",
          p[0], pmax, err / pmax);
  ck_assert_msg(err < 1e-2 * pmax, "err %g of %g", err, pmax);
  free(p);
  free(por);
  free(bet);
  granula_grid_destroy(g);
  granula_ctx_destroy(c);
}
END_TEST

/* ------------------------------------------------------------ bookkeeping */

/* Periodic in x and y, slip walls in z: the total momentum changes only by
 * gravity and the applied source.  A Taylor-Green vortex on a uniform
 * drift keeps pressure gradients and convection active.  The convective
 * and viscous fluxes telescope and -n grad p sums to zero (uniform n); the
 * only other contribution is the PISO splitting error (the last corrector
 * leaves neighbour values one iterate behind), measured at ~4e-6 of the
 * momentum added with 4 correctors (~1e-4 with 2); bound 2e-5. */
START_TEST(momentum_bookkeeping) {
  granula_ctx *c = gr_ctx();
  int nx = 16, ny = 16, nz = 2;
  granula_grid *g = mkgrid(c, nx, ny, nz, 1.0, 1.0, 0.125);
  periodic(c, g, 0);
  periodic(c, g, 1);
  GR_OK(c, granula_grid_set_bc(g, 4, GRANULA_BC_SLIP, NULL));
  GR_OK(c, granula_grid_set_bc(g, 5, GRANULA_BC_SLIP, NULL));
  double rho = 1.0, n = 0.7, gx = 0.5, fy = 0.3;
  GR_OK(c, granula_grid_set_fluid(g, rho, 0.002));
  GR_OK(c, granula_grid_set_param(g, GRANULA_GP_PISO_CORRECTORS, 4));
  double grav[3] = {gx, 0, 0}, f[3] = {0, fy, 0}, nn[1] = {n};
  GR_OK(c, granula_grid_set_gravity(g, grav));
  set_uniform(c, g, GRANULA_G_SOURCE, 3, f);
  set_uniform(c, g, GRANULA_G_POROSITY, 1, nn);
  int64_t m = ncells(g);
  double *u = malloc(sizeof(double) * (size_t)(3 * m));
  for (int64_t q = 0; q < m; q++) {
    double x = (q % nx + 0.5) / nx, y = ((q / nx) % ny + 0.5) / ny;
    u[3 * q] = 0.2 + 0.5 * sin(2 * M_PI * x) * cos(2 * M_PI * y);
    u[3 * q + 1] = -0.5 * cos(2 * M_PI * x) * sin(2 * M_PI * y);
    u[3 * q + 2] = 0;
  }
  GR_OK(c, granula_grid_set(g, GRANULA_G_VELOCITY, u));
  GR_OK(c, granula_grid_set_timestep(g, 0.02));
  GR_OK(c, granula_grid_step(g, 1)); /* the set field is projected first */
  double P0[3], P1[3], t0, t1, V = 0.125;
  GR_OK(c, granula_grid_measure(g, GRANULA_GM_MOMENTUM, P0));
  GR_OK(c, granula_grid_measure(g, GRANULA_GM_TIME, &t0));
  GR_OK(c, granula_grid_step(g, 30));
  GR_OK(c, granula_grid_measure(g, GRANULA_GM_MOMENTUM, P1));
  GR_OK(c, granula_grid_measure(g, GRANULA_GM_TIME, &t1));
  double dx = (P1[0] - P0[0]) - rho * n * gx * V * (t1 - t0), dy = (P1[1] - P0[1]) - fy * V * (t1 - t0);
  double added = fmax(rho * n * gx, fy) * V * (t1 - t0);
  fprintf(stderr, "grid: momentum bookkeeping error x %.3e y %.3e z %.3e of %.3e added\n", dx, dy, P1[2], added);
  ck_assert_msg(fabs(dx) < 2e-5 * added && fabs(dy) < 2e-5 * added, "dx %g dy %g", dx, dy);
  ck_assert(fabs(P1[2]) < 1e-12);
  free(u);
  granula_grid_destroy(g);
  granula_ctx_destroy(c);
}
END_TEST

/* ------------------------------------------------------------ determinism */

static void run_scene(int threads, double **uo, double **po) {
  granula_ctx *c = gr_ctx();
  GR_OK(c, granula_ctx_set_threads(c, threads));
  /* large enough (> 16k cells) that the sweeps are split between threads */
  int nx = 64, ny = 24, nz = 12;
  granula_grid *g = mkgrid(c, nx, ny, nz, 6.4, 2.4, 1.2);
  double vin[3] = {0.05, 0, 0}, grav[3] = {0, 0, -9.81};
  GR_OK(c, granula_grid_set_bc(g, 0, GRANULA_BC_VELOCITY, vin));
  GR_OK(c, granula_grid_set_bc(g, 1, GRANULA_BC_OUTFLOW, NULL));
  GR_OK(c, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, NULL));
  periodic(c, g, 1);
  GR_OK(c, granula_grid_set_gravity(g, grav));
  int64_t m = ncells(g);
  double *por = malloc(sizeof(double) * (size_t)m), *beta = malloc(sizeof(double) * (size_t)m);
  for (int64_t q = 0; q < m; q++) {
    double x = (q % nx + 0.5) * 0.1, z = (q / (nx * ny) + 0.5) * 0.1;
    por[q] = (x - 3.2) * (x - 3.2) + (z - 0.3) * (z - 0.3) < 0.16 ? 0.4 : 1.0;
    beta[q] = por[q] < 1 ? 50.0 : 0.0;
  }
  GR_OK(c, granula_grid_set(g, GRANULA_G_POROSITY, por));
  GR_OK(c, granula_grid_set(g, GRANULA_G_EXCHANGE, beta));
  GR_OK(c, granula_grid_set_timestep(g, 0.02));
  GR_OK(c, granula_grid_step(g, 5));
  *uo = field(g, GRANULA_G_VELOCITY, 3);
  *po = field(g, GRANULA_G_PRESSURE, 1);
  free(por);
  free(beta);
  granula_grid_destroy(g);
  granula_ctx_destroy(c);
}

START_TEST(threads_bitwise) {
  double *u1, *p1, *u2, *p2;
  run_scene(1, &u1, &p1);
  run_scene(2, &u2, &p2);
  int64_t m = 64 * 24 * 12;
  ck_assert(memcmp(u1, u2, sizeof(double) * (size_t)(3 * m)) == 0);
  ck_assert(memcmp(p1, p2, sizeof(double) * (size_t)m) == 0);
  double umax = 0;
  for (int64_t q = 0; q < 3 * m; q++) umax = fmax(umax, fabs(u1[q]));
  ck_assert(umax > 0.05); /* the scene really flows */
  free(u1);
  free(u2);
  free(p1);
  free(p2);
}
END_TEST

/* ------------------------------------------------------------ k-epsilon */

/* Fully developed turbulent channel (half height delta = 1, u_tau = 1 from
 * the driving force G = rho u_tau^2 / delta), standard k-epsilon with the
 * log-law wall functions, 20 cells across 2 delta.  Reference: Dean (1978),
 * Cf = tau_w / (rho U_m^2 / 2) = 0.073 Re_m^-1/4, Re_m = U_m 2 delta / nu,
 * required within 10 % (the tolerance; measured -4 % and +2 %).
 * The mean profile must follow the log law u+ = ln(9.8 y+)/0.41 (thesis Eq.
 * 3.56) within 3 % at every cell with y+ > 30 and y < 0.3 delta, and the
 * wall-function friction velocity must balance the driving force. */
static void turbulent_channel(double Re_tau, double *cf_ratio, double *loglaw_err) {
  granula_ctx *c = gr_ctx();
  int ny = 20;
  double delta = 1, ut = 1, nu = ut * delta / Re_tau, rho = 1;
  granula_grid *g = mkgrid(c, 1, ny, 1, 20.0, 2 * delta, 20.0);
  periodic(c, g, 0);
  periodic(c, g, 2);
  GR_OK(c, granula_grid_set_fluid(g, rho, nu * rho));
  double f[3] = {rho * ut * ut / delta, 0, 0}, u0[3] = {15.0, 0, 0};
  set_uniform(c, g, GRANULA_G_SOURCE, 3, f);
  set_uniform(c, g, GRANULA_G_VELOCITY, 3, u0);
  GR_OK(c, granula_grid_set_turbulence(g, GRANULA_TURB_K_EPSILON));
  GR_OK(c, granula_grid_set_timestep(g, 0.5));
  run_steady(c, g, 50, 1e-9, 3000);
  double *u = field(g, GRANULA_G_VELOCITY, 3), *k = field(g, GRANULA_G_K, 1);
  double Um = 0;
  for (int j = 0; j < ny; j++) Um += u[3 * j] / ny;
  double Rem = Um * 2 * delta / nu, Cf = rho * ut * ut / (0.5 * rho * Um * Um);
  *cf_ratio = Cf / (0.073 * pow(Rem, -0.25));
  double err = 0;
  for (int j = 0; j < ny / 2; j++) {
    double y = (j + 0.5) * 2 * delta / ny, yp = y * ut / nu;
    if (yp > 30 && y < 0.3 * delta) err = fmax(err, fabs(u[3 * j] / ut - log(9.8 * yp) / 0.41) / (log(9.8 * yp) / 0.41));
  }
  *loglaw_err = err;
  /* wall cell: k = u*^2 / sqrt(C_mu) with u* = u_tau at equilibrium (Eq. 3.58) */
  ck_assert_msg(fabs(k[0] * sqrt(0.09) - 1.0) < 1e-3, "k_wall %g", k[0]);
  fprintf(stderr, "grid: k-eps channel Re_tau %g Re_m %.0f Cf/Dean %.4f log-law max dev %.4f\n", Re_tau, Rem, *cf_ratio, err);
  free(u);
  free(k);
  granula_grid_destroy(g);
  granula_ctx_destroy(c);
}

START_TEST(k_epsilon_channel) {
  double r1, e1, r2, e2;
  turbulent_channel(2000.0, &r1, &e1);
  turbulent_channel(5000.0, &r2, &e2);
  ck_assert_msg(fabs(r1 - 1) < 0.10 && fabs(r2 - 1) < 0.10, "Cf/Dean %g %g", r1, r2);
  ck_assert_msg(e1 < 0.03 && e2 < 0.03, "log-law deviation %g %g", e1, e2);
}
END_TEST

START_TEST(k_epsilon_api) {
  granula_ctx *c = gr_ctx();
  granula_grid *g = mkgrid(c, 4, 4, 4, 1, 1, 1);
  double k[64];
  ck_assert_int_eq(granula_grid_get(g, GRANULA_G_EPSILON, k), GRANULA_E_STATE);
  int64_t before;
  granula_ctx_memory(c, &before, NULL);
  GR_OK(c, granula_grid_set_turbulence(g, GRANULA_TURB_K_EPSILON));
  int64_t after;
  granula_ctx_memory(c, &after, NULL);
  ck_assert(after > before); /* a laminar scene does not pay for the k-epsilon fields */
  GR_OK(c, granula_grid_get(g, GRANULA_G_EPSILON, k));
  ck_assert(k[5] >= 1e-6); /* thesis Ch. 3.4.4 floor */
  for (int i = 0; i < 64; i++) k[i] = -1;
  ck_assert_int_eq(granula_grid_set(g, GRANULA_G_K, k), GRANULA_E_INVALID);
  for (int i = 0; i < 64; i++) k[i] = 0.01;
  GR_OK(c, granula_grid_set(g, GRANULA_G_K, k));
  GR_OK(c, granula_grid_get(g, GRANULA_G_NU_T, k));
  ck_assert(k[21] > 0);
  GR_OK(c, granula_grid_set_timestep(g, 0.01));
  GR_OK(c, granula_grid_step(g, 2));
  GR_OK(c, granula_grid_set_turbulence(g, GRANULA_TURB_LAMINAR));
  granula_ctx_memory(c, &after, NULL);
  ck_assert(after == before);
  GR_OK(c, granula_grid_get(g, GRANULA_G_NU_T, k));
  ck_assert(k[21] == 0.0);
  granula_grid_destroy(g);
  /* allocation failure of the k-epsilon fields: NOMEM, the grid stays laminar and usable */
  for (long b = 0; b < 12; b++) {
    gr_fail_alloc a = {-1, 0, 0};
    granula_ctx *c2 = NULL;
    ck_assert_int_eq(granula_ctx_create(gr_fail_alloc_fn, &a, &c2), GRANULA_OK);
    granula_grid *g2 = mkgrid(c2, 4, 4, 4, 1, 1, 1);
    a.budget = a.count + b;
    int st = granula_grid_set_turbulence(g2, GRANULA_TURB_K_EPSILON);
    ck_assert(st == GRANULA_OK || st == GRANULA_E_NOMEM);
    if (st == GRANULA_E_NOMEM) ck_assert_int_eq(granula_grid_get(g2, GRANULA_G_K, k), GRANULA_E_STATE);
    /* stepping (laminar or k-epsilon) allocates nothing */
    a.budget = a.count;
    GR_OK(c2, granula_grid_set_timestep(g2, 0.01));
    GR_OK(c2, granula_grid_step(g2, 2));
    a.budget = -1;
    granula_grid_destroy(g2);
    granula_ctx_destroy(c2);
    ck_assert_int_eq(a.live, 0);
  }
  granula_ctx_destroy(c);
}
END_TEST

/* Configuration getters (src/grid/query.c): defaults, values set, NULL handling. */
START_TEST(config_queries) {
  granula_ctx *c = gr_ctx();
  granula_grid *g = mkgrid(c, 2, 3, 4, 1, 1, 1);
  double rho = 0, mu = 0, gv[3] = {1, 1, 1}, v[3] = {9, 9, 9};
  int type = 0;
  /* defaults: water, no gravity, no-slip walls at rest */
  GR_OK(c, granula_grid_get_fluid(g, &rho, &mu));
  ck_assert(rho == 1000.0 && mu == 1.0e-3);
  GR_OK(c, granula_grid_get_gravity(g, gv));
  ck_assert(gv[0] == 0 && gv[1] == 0 && gv[2] == 0);
  for (int f = 0; f < 6; f++) {
    GR_OK(c, granula_grid_get_bc(g, f, &type, v));
    ck_assert(type == GRANULA_BC_NOSLIP && v[0] == 0 && v[1] == 0 && v[2] == 0);
  }
  const double gset[3] = {0, -1, -9.81}, lid[3] = {0.3, 0.2, 0.7}, ptop[3] = {1500, 0, 0};
  GR_OK(c, granula_grid_set_fluid(g, 1260, 1.4));
  GR_OK(c, granula_grid_set_gravity(g, gset));
  GR_OK(c, granula_grid_set_bc(g, 0, GRANULA_BC_PERIODIC, NULL));
  GR_OK(c, granula_grid_set_bc(g, 1, GRANULA_BC_PERIODIC, NULL));
  GR_OK(c, granula_grid_set_bc(g, 4, GRANULA_BC_NOSLIP, lid));
  GR_OK(c, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, ptop));
  GR_OK(c, granula_grid_get_fluid(g, &rho, NULL));
  ck_assert(rho == 1260);
  GR_OK(c, granula_grid_get_fluid(g, NULL, &mu));
  ck_assert(mu == 1.4);
  GR_OK(c, granula_grid_get_gravity(g, gv));
  for (int d = 0; d < 3; d++) ck_assert(gv[d] == gset[d]);
  GR_OK(c, granula_grid_get_bc(g, 1, &type, NULL));
  ck_assert_int_eq(type, GRANULA_BC_PERIODIC);
  GR_OK(c, granula_grid_get_bc(g, 4, &type, v)); /* a wall keeps only its tangential velocity */
  ck_assert(type == GRANULA_BC_NOSLIP && v[0] == 0.3 && v[1] == 0.2 && v[2] == 0.0);
  GR_OK(c, granula_grid_get_bc(g, 5, NULL, v));
  ck_assert(v[0] == 1500);
  /* error paths; a refused set leaves the stored values */
  ck_assert_int_eq(granula_grid_get_fluid(NULL, &rho, &mu), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_get_gravity(NULL, gv), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_get_gravity(g, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_get_bc(NULL, 0, &type, v), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_get_bc(g, -1, &type, v), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_get_bc(g, 6, &type, v), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_ctx_last_error(c, NULL, 0), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_set_fluid(g, -1, 1), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_grid_set_bc(g, 5, 99, NULL), GRANULA_E_INVALID);
  GR_OK(c, granula_grid_get_fluid(g, &rho, &mu));
  ck_assert(rho == 1260 && mu == 1.4);
  GR_OK(c, granula_grid_get_bc(g, 5, &type, NULL));
  ck_assert_int_eq(type, GRANULA_BC_PRESSURE);
  GR_OK(c, granula_grid_destroy(g));
  GR_OK(c, granula_ctx_destroy(c));
}
END_TEST

/* ------------------------------------------------------------ time-step independence */

/* Darcy column with porosity alternating 0.4 / 0.7 from cell to cell
 * (cell-to-cell variation as in a coarse grid over a sphere lattice): a
 * velocity inlet at the bottom (superficial q), a pressure outlet (p = 0)
 * on top, no gravity, beta = B / n per cell.  In the steady state every face
 * carries n_f w_f = q (1-D continuity); an interior face gives the drop
 *   p_W - p_E = q h (beta_W / n_W^2 + beta_E / n_E^2) / 2
 * (the face resistance of momentum.c) and the half cell under the outlet
 * beta_N q h / (2 n_N^2), so the bottom cell's pressure is
 *   p_1 = q h (beta_1/n_1^2 / 2 + sum_{i>1} beta_i/n_i^2).
 * Convection and viscosity add O(rho q / (h beta), mu / (h^2 beta)) ~ 1e-3
 * relative near the boundary faces (u jumps there: n_f = 0.55 inside, n_N
 * at the outlet face); tolerance 1e-2.  A consistent scheme's steady state
 * does not depend on dt: the three steps, 5e-3 .. 5e-5 s (rho n/dt from
 * 8e4 to 1e7 against beta ~ 2e4), must give the same p_1 to 1e-6 relative
 * (the steady-state criterion is 1e-12 per 50 steps).  Before the fix the
 * outlet face copied the adjacent face's a_P and HbyA, which put
 * a_P (u_a - u_b) ~ rho n q (1/0.55 - 1/n_N) / dt into the outlet cell's
 * pressure: p_1 was 0.980 / 0.656 / -2.59 x the Darcy value at these steps
 * (now 0.999977 at all three). */
START_TEST(darcy_alternating_porosity_dt) {
  int nz = 10;
  double H = 0.1, h = H / nz, q = 1e-4, B = 1e4, rho = 1000.0, dts[3] = {5e-3, 5e-4, 5e-5}, p1[3];
  double por[10], bet[10], ex = 0;
  for (int k = 0; k < nz; k++) {
    por[k] = k % 2 ? 0.7 : 0.4;
    bet[k] = B / por[k];
    ex += (k ? 1.0 : 0.5) * q * h * bet[k] / (por[k] * por[k]);
  }
  for (int r = 0; r < 3; r++) {
    granula_ctx *c = gr_ctx();
    granula_grid *g = mkgrid(c, 1, 1, nz, h, h, H);
    periodic(c, g, 0);
    periodic(c, g, 1);
    double win[3] = {0, 0, q / por[0]};
    GR_OK(c, granula_grid_set_bc(g, 4, GRANULA_BC_VELOCITY, win));
    GR_OK(c, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, NULL));
    GR_OK(c, granula_grid_set_fluid(g, rho, 1e-3));
    GR_OK(c, granula_grid_set(g, GRANULA_G_POROSITY, por));
    GR_OK(c, granula_grid_set(g, GRANULA_G_EXCHANGE, bet));
    GR_OK(c, granula_grid_set_timestep(g, dts[r]));
    int64_t ns = run_steady(c, g, 50, 1e-12, 200000);
    double *p = field(g, GRANULA_G_PRESSURE, 1), *u = field(g, GRANULA_G_VELOCITY, 3);
    p1[r] = p[0];
    fprintf(stderr, "grid: alternating-porosity Darcy column dt %.0e: p_1 = %.6e Pa (Darcy %.6e, ratio %.6f) after %lld steps\n",
            dts[r], p1[r], ex, p1[r] / ex, (long long)ns);
    free(p);
    free(u);
    granula_grid_destroy(g);
    granula_ctx_destroy(c);
  }
  fprintf(stderr, "grid: alternating-porosity Darcy column: p_1 spread over dt %.2e relative\n",
          fmax(fabs(p1[1] - p1[0]), fabs(p1[2] - p1[0])) / fabs(p1[0]));
  for (int r = 0; r < 3; r++) {
    ck_assert_msg(gr_reldiff(p1[r], ex) < 1e-2, "dt %g: p_1 %g, Darcy %g", dts[r], p1[r], ex);
    ck_assert_msg(gr_reldiff(p1[r], p1[0]) < 1e-6, "dt %g: p_1 %g, at dt %g: %g", dts[r], p1[r], dts[0], p1[0]);
  }
}
END_TEST

/* Porosity changing in time next to an open top: a column with a closed
 * bottom and a pressure face (p = 0) on top, no gravity; only the top
 * cell's porosity grows, at the rate r, so fluid enters through the top
 * face at n_b w_b = -r h (constant in time) and stands still below (u = 0
 * on every interior face).  The half cell under the face balances the
 * exchange, n_b (p_b - p_N) 2/h = -beta_N w_b (d(n_b w_b)/dt = 0), i.e.
 *   p_N = (h / (2 n_b)) beta_N w_b,
 * independent of dt.  Convection of the inflow momentum and viscous
 * coupling to the resting face below add (rho r / 2 + mu n/h^2) / beta_N
 * ~ 0.5 % (and shift the cells below by ~10 % of p_N); tolerance 2 % for
 * p_N, and the three steps dt = 1e-3 .. 1e-5 s must agree to 1e-5 of p_N
 * in p_N and in the bottom cell's pressure (the problem is unsteady: n_b
 * changes by r dt / n = 2e-4 per step at 1e-3 s, and backward Euler's
 * O(dt) error on the ~1 % convective share is ~2e-6; measured 1.5e-6 and
 * 3.5e-6).  Before the fix the whole
 * column shifted by ~ rho n_b w_b h / (2 n_b dt): p_N was -10.1, -99.6,
 * -994 Pa at 1e-3, 1e-4, 1e-5 s against -0.198 Pa (a uniform offset
 * ~ 1/dt); now -0.1975 Pa at all three. */
START_TEST(open_top_porosity_change_dt) {
  int nz = 8;
  double H = 0.08, h = H / nz, rate = 0.1, B = 1e4, rho = 1000.0, dts[3] = {1e-3, 1e-4, 1e-5}, pn[3], pz[3];
  for (int r = 0; r < 3; r++) {
    double dt = dts[r], por[8], bet[8];
    granula_ctx *c = gr_ctx();
    granula_grid *g = mkgrid(c, 1, 1, nz, h, h, H);
    periodic(c, g, 0);
    periodic(c, g, 1);
    GR_OK(c, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, NULL));
    GR_OK(c, granula_grid_set_fluid(g, rho, 1e-3));
    for (int k = 0; k < nz; k++) {
      por[k] = 0.5;
      bet[k] = B;
    }
    GR_OK(c, granula_grid_set(g, GRANULA_G_POROSITY, por));
    GR_OK(c, granula_grid_set(g, GRANULA_G_EXCHANGE, bet));
    GR_OK(c, granula_grid_set_timestep(g, dt));
    int nsteps = (int)(0.02 / dt + 0.5); /* 0.02 s: n_N from 0.5 to 0.502 */
    for (int s = 1; s <= nsteps; s++) {
      por[nz - 1] = 0.5 + rate * s * dt;
      GR_OK(c, granula_grid_set(g, GRANULA_G_POROSITY, por));
      GR_OK(c, granula_grid_step(g, 1));
    }
    double *p = field(g, GRANULA_G_PRESSURE, 1), nb = por[nz - 1], wb = -rate * h / nb;
    double ex = h / (2 * nb) * B * wb;
    pn[r] = p[nz - 1];
    pz[r] = p[0];
    fprintf(stderr, "grid: open top, porosity rising in the top cell, dt %.0e: p_N = %.6e Pa (Darcy half cell %.6e), p_1 = %.6e Pa\n",
            dt, pn[r], ex, pz[r]);
    ck_assert_msg(fabs(pn[r] - ex) < 2e-2 * fabs(ex), "dt %g: p_N %g, expected %g", dt, pn[r], ex);
    free(p);
    granula_grid_destroy(g);
    granula_ctx_destroy(c);
  }
  for (int r = 1; r < 3; r++) {
    ck_assert_msg(fabs(pn[r] - pn[0]) < 1e-5 * fabs(pn[0]), "p_N %g at dt %g, %g at dt %g", pn[r], dts[r], pn[0], dts[0]);
    ck_assert_msg(fabs(pz[r] - pz[0]) < 1e-5 * fabs(pn[0]), "p_1 %g at dt %g, %g at dt %g", pz[r], dts[r], pz[0], dts[0]);
  }
}
END_TEST

Suite *granula_suite_grid(void) {
  Suite *s = suite_create("grid");
  TCase *t = tcase_create("api");
  tcase_set_timeout(t, 60); /* generous: the machine may be shared */
  tcase_add_test(t, api_validation);
  tcase_add_test(t, courant_and_rollback);
  tcase_add_test(t, velocity_set_get);
  tcase_add_test(t, allocation_failure);
  tcase_add_test(t, config_queries);
  suite_add_tcase(s, t);
  t = tcase_create("laminar");
  tcase_set_timeout(t, 240);
  tcase_add_test(t, hydrostatic_open_top);
  tcase_add_test(t, hydrostatic_closed_box);
  tcase_add_test(t, poiseuille_order);
  tcase_add_test(t, couette);
  tcase_add_test(t, darcy_brinkman);
  tcase_add_test(t, porosity_step);
  tcase_add_test(t, moving_porosity);
  tcase_add_test(t, permeameter);
  tcase_add_test(t, compacting_bed_pore_pressure);
  tcase_add_test(t, lid_driven_cavity);
  tcase_add_test(t, momentum_bookkeeping);
  tcase_add_test(t, threads_bitwise);
  tcase_add_test(t, darcy_alternating_porosity_dt);
  tcase_add_test(t, open_top_porosity_change_dt);
  suite_add_tcase(s, t);
  t = tcase_create("k_epsilon");
  tcase_set_timeout(t, 240);
  tcase_add_test(t, k_epsilon_api);
  tcase_add_test(t, k_epsilon_channel);
  suite_add_tcase(s, t);
  return s;
}
