/* The coupler handle against the real particle and grid engines:
 * single-sphere settling against the ODE of Zhao thesis Eq. 6.20, the fixed
 * porous bed of Ch. 6.1 (sample A) against the closed-form permeability of
 * each drag law, momentum conservation, the alpha = 1000 coarse-grained
 * parcel at a DEM step far above its drag relaxation time, sequential vs
 * concurrent, error paths and allocation failures. */
#include "check_util.h"

#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846

static const double RHO = 1000.0, MU = 1e-3, G = 9.81;

typedef struct {
  granula_ctx *ctx;
  granula_particles *ps;
  granula_grid *g;
  granula_coupler *c;
  int mat;
} scene;

static void scene_free(scene *s) {
  granula_coupler_destroy(s->c);
  granula_grid_destroy(s->g);
  granula_particles_destroy(s->ps);
  ck_assert_int_eq(granula_ctx_destroy(s->ctx), GRANULA_OK);
}

/* particles with one material (density rho_s, stiffness kn), gravity -z; grid with water */
static void scene_make(scene *s, const int64_t n[3], const double lo[3], const double hi[3], double rho_s, double kn,
                       double dt, const int periodic[3], double gz) {
  memset(s, 0, sizeof *s);
  s->ctx = gr_ctx();
  granula_ctx *ctx = s->ctx;
  GR_OK(ctx, granula_particles_create(ctx, &s->ps));
  GR_OK(ctx, granula_particles_add_material(s->ps, &s->mat));
  GR_OK(ctx, granula_particles_set_material(s->ps, s->mat, GRANULA_MAT_DENSITY, rho_s));
  GR_OK(ctx, granula_particles_set_material(s->ps, s->mat, GRANULA_MAT_KN, kn));
  GR_OK(ctx, granula_particles_set_material(s->ps, s->mat, GRANULA_MAT_KS, 0.9 * kn));
  GR_OK(ctx, granula_particles_set_timestep(s->ps, dt));
  double g3[3] = {0, 0, gz};
  GR_OK(ctx, granula_particles_set_gravity(s->ps, g3));
  GR_OK(ctx, granula_particles_set_box(s->ps, lo, hi, periodic));
  GR_OK(ctx, granula_grid_create(ctx, n, lo, hi, &s->g));
  GR_OK(ctx, granula_grid_set_fluid(s->g, RHO, MU));
  GR_OK(ctx, granula_grid_set_gravity(s->g, g3));
  for (int d = 0; d < 3; d++)
    if (periodic[d]) {
      GR_OK(ctx, granula_grid_set_bc(s->g, 2 * d, GRANULA_BC_PERIODIC, NULL));
      GR_OK(ctx, granula_grid_set_bc(s->g, 2 * d + 1, GRANULA_BC_PERIODIC, NULL));
    }
  GR_OK(ctx, granula_coupler_create(ctx, s->ps, s->g, &s->c));
  GR_OK(ctx, granula_coupler_set_fluid(s->c, RHO, MU));
  GR_OK(ctx, granula_coupler_set_periodic(s->c, periodic));
}

/* ---------------------------------------------------------------- settling */

/* Zhao thesis Eq. 6.20: dU/dt = (1 - rho_f/rho_s) g - 3 rho_f / (8 r rho_s) C_d(U) U^2, Brown-Lawler */
static double ode_rhs(double u, double r, double rho_s) {
  double re = RHO * 2 * r * fabs(u) / MU, cd = 0;
  if (re > 0) granula_drag_coefficient(NULL, GRANULA_CD_BROWN_LAWLER, re, &cd);
  return (1 - RHO / rho_s) * G - 3 * RHO / (8 * r * rho_s) * cd * u * fabs(u);
}

static double ode_velocity(double t, double r, double rho_s) {
  const int n = 20000;
  double u = 0, h = t / n;
  for (int i = 0; i < n; i++) { /* RK4 */
    double k1 = ode_rhs(u, r, rho_s), k2 = ode_rhs(u + 0.5 * h * k1, r, rho_s);
    double k3 = ode_rhs(u + 0.5 * h * k2, r, rho_s), k4 = ode_rhs(u + h * k3, r, rho_s);
    u += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return u;
}

/* Ch. 6.2.1: D = 2 mm, rho_s = 2650, water; cells of 15 mm (D_mesh / D = 7.5, cell porosity
 * 0.9988), closed column with an open top.  Returns the worst relative error of the
 * slip velocity against the ODE over t in [0.02, 0.25] s and the final slip. */
static void settle(int mode, double *worst, double *final_slip) {
  const int64_t n[3] = {3, 3, 16};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.045, 0.045, 0.24};
  const int per[3] = {0, 0, 0};
  scene s;
  /* no contacts here: a soft K_n keeps the DEM's critical step above dt */
  scene_make(&s, n, lo, hi, 2650, 10.0, 1e-5, per, -G);
  double top[3] = {0, 0, 0};
  GR_OK(s.ctx, granula_grid_set_bc(s.g, 5, GRANULA_BC_PRESSURE, top));
  const double pos[3] = {0.0225, 0.0225, 0.2}, r = 1e-3;
  GR_OK(s.ctx, granula_particles_add(s.ps, 1, pos, NULL, &r, &s.mat, NULL));
  GR_OK(s.ctx, granula_coupler_set_substeps(s.c, 10));
  GR_OK(s.ctx, granula_coupler_set_mode(s.c, mode));
  *worst = 0;
  double t = 0;
  for (int k = 1; k <= 25; k++) {
    GR_OK(s.ctx, granula_coupler_step(s.c, 100)); /* 0.01 s */
    t += 0.01;
    double v[3], uf[3];
    GR_OK(s.ctx, granula_particles_get(s.ps, GRANULA_P_VELOCITY, 0, 1, v));
    GR_OK(s.ctx, granula_particles_get(s.ps, GRANULA_P_DRAG_VELOCITY, 0, 1, uf));
    double slip = uf[2] - v[2], ref = ode_velocity(t, r, 2650);
    if (t >= 0.02 - 1e-12) *worst = fmax(*worst, gr_reldiff(slip, ref));
    *final_slip = slip;
  }
  double tc;
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_TIME, &tc));
  ck_assert_double_eq_tol(tc, 0.25, 1e-9);
  scene_free(&s);
}

/* A read callback for an empty stream. */
static size_t empty_read(void *user, void *buf, size_t n) {
  (void)user;
  (void)buf;
  (void)n;
  return 0;
}

START_TEST(single_sphere_settling) {
  double worst, slip;
  settle(GRANULA_COUPLE_SEQUENTIAL, &worst, &slip);
  fprintf(stderr, "settling (sequential): slip %.5f m/s at 0.25 s (ODE terminal 0.2815), worst history error %.3g\n",
          slip, worst);
  /* tolerance 1% (the issue's): the ODE has no voidage factor (n = 0.9988 here costs 0.2%),
   * and the drag coefficient is held over each 1e-4 s exchange */
  ck_assert_msg(gr_reldiff(slip, 0.2815) < 0.01, "terminal slip %g", slip);
  ck_assert_msg(worst < 0.02, "history error %g", worst);
}
END_TEST

START_TEST(single_sphere_settling_concurrent) {
  double worst_s, slip_s, worst_c, slip_c;
  settle(GRANULA_COUPLE_SEQUENTIAL, &worst_s, &slip_s);
  settle(GRANULA_COUPLE_CONCURRENT, &worst_c, &slip_c);
  fprintf(stderr, "settling (concurrent): slip %.5f m/s, worst history error %.3g; vs sequential %.2e\n", slip_c,
          worst_c, gr_reldiff(slip_c, slip_s));
  /* the lag of one exchange (1e-4 s) against a response time of ~0.03 s: below 1% */
  ck_assert_msg(gr_reldiff(slip_c, slip_s) < 0.01, "concurrent %g sequential %g", slip_c, slip_s);
  ck_assert_msg(gr_reldiff(slip_c, 0.2815) < 0.01, "terminal slip %g", slip_c);
}
END_TEST

/* ---------------------------------------------------------------- fixed bed */

/* Sample A of Ch. 6.1 on a simple cubic lattice (D = 2 mm, n = 0.64: spacing
 * D (pi / (6 * 0.36))^(1/3)), two lattice spacings per cell so that the
 * overlap porosity is uniform; fixed spheres, lateral periodic, pressure
 * drop top to bottom at Re ~ 1e-3 (Darcy).  k = n u / i, i = dp / (rho g H). */
static double bed_permeability(int drag, double *nmean) {
  const double D = 2e-3, a = D * cbrt(PI / (6 * 0.36)), h = 2 * a;
  const int64_t n[3] = {2, 2, 6};
  const double lo[3] = {0, 0, 0}, hi[3] = {2 * h, 2 * h, 6 * h};
  const int per[3] = {1, 1, 0};
  scene s;
  /* fixed spheres: the DEM step only sets the exchange interval (3e-3 s); the fluid relaxes to
   * Darcy flow on rho n / beta = 0.076 s (0.18 s with the n^2 weaker Di Felice 1994 drag),
   * so 1.8 s leaves below e^-10 of the transient */
  scene_make(&s, n, lo, hi, 2650, 1e-3, 1e-4, per, 0.0);
  const int m = 4;
  double pos[3 * 4 * 4 * 12], rad[4 * 4 * 12];
  int mats[4 * 4 * 12];
  int np = 0;
  for (int k = 0; k < 3 * m; k++)
    for (int j = 0; j < m; j++)
      for (int i = 0; i < m; i++) {
        pos[3 * np] = (i + 0.5) * a, pos[3 * np + 1] = (j + 0.5) * a, pos[3 * np + 2] = (k + 0.5) * a;
        rad[np] = D / 2, mats[np] = s.mat, np++;
      }
  int64_t ids[4 * 4 * 12];
  GR_OK(s.ctx, granula_particles_add(s.ps, (size_t)np, pos, NULL, rad, mats, ids));
  GR_OK(s.ctx, granula_particles_set_fixed(s.ps, (size_t)np, ids, 1));
  const double H = 6 * h, i_grad = 1e-6, dp = RHO * G * H * i_grad;
  double pin[3] = {dp, 0, 0}, pout[3] = {0, 0, 0};
  GR_OK(s.ctx, granula_grid_set_bc(s.g, 5, GRANULA_BC_PRESSURE, pin));
  GR_OK(s.ctx, granula_grid_set_bc(s.g, 4, GRANULA_BC_PRESSURE, pout));
  GR_OK(s.ctx, granula_coupler_set_drag(s.c, drag));
  GR_OK(s.ctx, granula_coupler_set_substeps(s.c, 30));
  GR_OK(s.ctx, granula_coupler_step(s.c, 600));
  double por[2];
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_POROSITY_RANGE, por));
  ck_assert_double_eq_tol(por[0], por[1], 1e-12); /* uniform */
  *nmean = por[0];
  double u[3 * 24];
  GR_OK(s.ctx, granula_grid_get(s.g, GRANULA_G_VELOCITY, u));
  double uz = 0;
  for (int c = 0; c < 24; c++) uz += u[3 * c + 2] / 24;
  scene_free(&s);
  return -por[0] * uz / i_grad; /* flow is downward */
}

START_TEST(fixed_bed_permeability_sample_a) {
  double n1, n2, n3;
  double k1 = bed_permeability(GRANULA_DRAG_DIFELICE_THESIS, &n1);
  double k2 = bed_permeability(GRANULA_DRAG_DIFELICE, &n2);
  double k3 = bed_permeability(GRANULA_DRAG_ERGUN_WENYU, &n3);
  const double D = 2e-3, n = n1;
  double ka = D * D * pow(n, 5.7) * RHO * G / (18 * MU * (1 - n));  /* Eq. 6.11 */
  double kc = D * D * n * n * n * RHO * G / (150 * MU * (1 - n) * (1 - n)); /* Eq. 6.2, ERRATA 12 */
  fprintf(stderr, "fixed bed n = %.4f: k thesis-DiFelice %.4f (analytic %.4f, thesis sim 0.48), DiFelice-1994 %.4f "
                  "(analytic %.4f), Ergun %.4f (Kozeny-Carman %.4f)\n",
          n, k1, ka, k2, ka / (n * n), k3, kc);
  /* tolerance 1%: Re ~ 8e-4 makes phi - 1 ~ 1e-3, and the discrete Darcy balance is exact
   * for uniform porosity up to the fluid solver's tolerance */
  ck_assert_double_eq_tol(n, 0.64, 1e-3);
  ck_assert_msg(gr_reldiff(k1, ka) < 0.01, "k1 %g", k1);
  ck_assert_msg(gr_reldiff(k1, 0.48) < 0.015, "k1 %g vs thesis 0.48", k1);
  ck_assert_msg(gr_reldiff(k2, ka / (n * n)) < 0.01, "k2 %g", k2);
  ck_assert_msg(gr_reldiff(k3, kc) < 0.01, "k3 %g", k3);
}
END_TEST

/* dense bed, n = 0.36: FCC lattice (4 spheres per cube of side D (4 pi / (6 * 0.64))^(1/3),
 * nearest neighbours 1.14 D apart), one cube per cell, uniform overlap porosity */
static double fcc_permeability(int drag, double *nout) {
  const double D = 2e-3, a = D * cbrt(4 * PI / (6 * 0.64));
  const int64_t n[3] = {2, 2, 6};
  const double lo[3] = {0, 0, 0}, hi[3] = {2 * a, 2 * a, 6 * a};
  const int per[3] = {1, 1, 0};
  const double basis[4][3] = {{0.25, 0.25, 0.25}, {0.75, 0.75, 0.25}, {0.75, 0.25, 0.75}, {0.25, 0.75, 0.75}};
  scene s;
  scene_make(&s, n, lo, hi, 2650, 1e-3, 1e-4, per, 0.0);
  double pos[3 * 96], rad[96];
  int mats[96], np = 0;
  int64_t ids[96];
  for (int k = 0; k < 6; k++)
    for (int j = 0; j < 2; j++)
      for (int i = 0; i < 2; i++)
        for (int b = 0; b < 4; b++) {
          pos[3 * np] = (i + basis[b][0]) * a, pos[3 * np + 1] = (j + basis[b][1]) * a;
          pos[3 * np + 2] = (k + basis[b][2]) * a, rad[np] = D / 2, mats[np] = s.mat, np++;
        }
  GR_OK(s.ctx, granula_particles_add(s.ps, (size_t)np, pos, NULL, rad, mats, ids));
  GR_OK(s.ctx, granula_particles_set_fixed(s.ps, (size_t)np, ids, 1));
  const double H = 6 * a, i_grad = 1e-6, dp = RHO * G * H * i_grad;
  double pin[3] = {dp, 0, 0}, pout[3] = {0, 0, 0};
  GR_OK(s.ctx, granula_grid_set_bc(s.g, 5, GRANULA_BC_PRESSURE, pin));
  GR_OK(s.ctx, granula_grid_set_bc(s.g, 4, GRANULA_BC_PRESSURE, pout));
  GR_OK(s.ctx, granula_coupler_set_drag(s.c, drag));
  /* rho n / beta is 4e-3 s (Ergun) here: 0.3 s is far past the transient */
  GR_OK(s.ctx, granula_coupler_set_substeps(s.c, 10));
  GR_OK(s.ctx, granula_coupler_step(s.c, 300));
  double por[2], u[3 * 24], uz = 0;
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_POROSITY_RANGE, por));
  ck_assert_double_eq_tol(por[0], por[1], 1e-12);
  *nout = por[0];
  GR_OK(s.ctx, granula_grid_get(s.g, GRANULA_G_VELOCITY, u));
  for (int c = 0; c < 24; c++) uz += u[3 * c + 2] / 24;
  scene_free(&s);
  return -por[0] * uz / i_grad;
}

START_TEST(dense_bed_n036) {
  double n, n2;
  double ke = fcc_permeability(GRANULA_DRAG_ERGUN_WENYU, &n);
  double kd = fcc_permeability(GRANULA_DRAG_DIFELICE_THESIS, &n2);
  const double D = 2e-3;
  double kc = D * D * n * n * n * RHO * G / (150 * MU * (1 - n) * (1 - n));
  double ka = D * D * pow(n, 5.7) * RHO * G / (18 * MU * (1 - n));
  fprintf(stderr, "dense bed n = %.4f: Ergun %.5f (Kozeny-Carman %.5f), thesis Di Felice %.5f (Eq. 6.11 %.5f)\n", n,
          ke, kc, kd, ka);
  ck_assert_double_eq_tol(n, 0.36, 1e-3);
  /* tolerance 1% as for sample A */
  ck_assert_msg(gr_reldiff(ke, kc) < 0.01, "Ergun %g vs %g", ke, kc);
  ck_assert_msg(gr_reldiff(kd, ka) < 0.01, "Di Felice %g vs %g", kd, ka);
}
END_TEST

/* a particle larger than a cell (D = 3 h) settling: without smoothing its own cells are nearly
 * solid and the voidage factor inflates its drag; smoothing over 3 D spreads the volume,
 * conserves it exactly, and brings the settling velocity back toward the isolated sphere's. */
static double big_settle(double smoothing, double *nmin, double *solid_err) {
  const int64_t n[3] = {8, 8, 24};
  const double h = 1e-3, lo[3] = {0, 0, 0}, hi[3] = {8 * h, 8 * h, 24 * h};
  const int per[3] = {1, 1, 0};
  scene s;
  scene_make(&s, n, lo, hi, 2650, 10.0, 1e-5, per, -G);
  double top[3] = {0, 0, 0};
  GR_OK(s.ctx, granula_grid_set_bc(s.g, 5, GRANULA_BC_PRESSURE, top));
  const double pos[3] = {4.3 * h, 3.8 * h, 18 * h}, r = 1.5 * h;
  GR_OK(s.ctx, granula_particles_add(s.ps, 1, pos, NULL, &r, &s.mat, NULL));
  GR_OK(s.ctx, granula_coupler_set_porosity(s.c, GRANULA_POROSITY_OVERLAP, smoothing, 0.05));
  GR_OK(s.ctx, granula_coupler_set_substeps(s.c, 2));
  GR_OK(s.ctx, granula_coupler_step(s.c, 1000)); /* 0.02 s */
  double por[2], sv[2], v[3];
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_POROSITY_RANGE, por));
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_SOLID_VOLUME, sv));
  GR_OK(s.ctx, granula_particles_get(s.ps, GRANULA_P_VELOCITY, 0, 1, v));
  *nmin = por[0];
  *solid_err = fabs(sv[0] - sv[1]) / sv[1];
  scene_free(&s);
  return -v[2];
}

START_TEST(particle_larger_than_cell) {
  double n0, n1, e0, e1;
  double v0 = big_settle(0.0, &n0, &e0), v1 = big_settle(4.5e-3, &n1, &e1);
  double ode = ode_velocity(0.02, 1.5e-3, 2650);
  fprintf(stderr, "D = 3 cells: settling speed at 0.02 s %.4f m/s (min porosity %.3f) without smoothing, %.4f (%.3f) "
                  "with; isolated-sphere ODE %.4f\n",
          v0, n0, v1, n1, ode);
  ck_assert(e0 < 1e-12 && e1 < 1e-12); /* volume conserved either way */
  ck_assert(n1 > n0 + 0.3);            /* smoothing spreads the solid */
  ck_assert(isfinite(v0) && isfinite(v1) && v1 > v0 && v0 > 0);
  /* with smoothing within 5% of the isolated sphere (measured 2%: the return flow in the
   * 8 mm periodic cross-section and the voidage factor at n = 0.935 remain); without it the
   * clamped porosity of its own cells slows it by more than 15% */
  ck_assert_msg(gr_reldiff(v1, ode) < 0.05, "smoothed %g vs ODE %g", v1, ode);
  ck_assert_msg(gr_reldiff(v0, ode) > 0.15, "unsmoothed %g vs ODE %g", v0, ode);
}
END_TEST

/* ---------------------------------------------------------------- momentum */

static void momentum_run(int mode, double *worst_out, double *mass_out);

START_TEST(momentum_conservation) {
  double worst, mass;
  momentum_run(GRANULA_COUPLE_SEQUENTIAL, &worst, &mass);
  ck_assert_msg(worst < 1e-3, "momentum drift %g of the initial momentum", worst);
  fprintf(stderr, "fluid mass drift %.3g relative\n", mass);
  ck_assert_msg(mass < 1e-12, "fluid mass drift %g", mass);
  /* concurrent: the same, counting the impulse still in transit to the fluid */
  momentum_run(GRANULA_COUPLE_CONCURRENT, &worst, &mass);
  ck_assert_msg(worst < 1e-3, "concurrent momentum drift %g of the initial momentum", worst);
}
END_TEST

static void momentum_run(int mode, double *worst_out, double *mass_out) {
  /* fully periodic box, no gravity: particles launched through fluid at rest.  Fluid plus
   * particle momentum must stay constant (no external force).  The drag impulse the DEM
   * applied is handed to the fluid exactly; the only defect is the implicit stabilisation
   * beta (u_old - u_new) of each fluid step, tiny when the fluid responds slowly. */
  const int64_t n[3] = {4, 4, 4};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.02, 0.02, 0.02};
  const int per[3] = {1, 1, 1};
  scene s;
  scene_make(&s, n, lo, hi, 2650, 1e3, 1e-5, per, 0.0);
  double pos[3 * 8], vel[3 * 8], rad[8];
  int mats[8];
  for (int p = 0; p < 8; p++) {
    pos[3 * p] = 0.0025 + 0.005 * (p & 1) * 2 + 0.001 * p;
    pos[3 * p + 1] = 0.0025 + 0.01 * ((p >> 1) & 1);
    pos[3 * p + 2] = 0.0025 + 0.01 * ((p >> 2) & 1);
    vel[3 * p] = 0.05 * (1 + p % 3), vel[3 * p + 1] = -0.02 * (p % 2), vel[3 * p + 2] = 0.03;
    rad[p] = 1e-3, mats[p] = s.mat;
  }
  GR_OK(s.ctx, granula_particles_add(s.ps, 8, pos, vel, rad, mats, NULL));
  GR_OK(s.ctx, granula_coupler_set_substeps(s.c, 10));
  GR_OK(s.ctx, granula_coupler_set_mode(s.c, mode));
  double p0[3], f0[3];
  GR_OK(s.ctx, granula_particles_measure(s.ps, GRANULA_M_MOMENTUM, p0));
  GR_OK(s.ctx, granula_grid_measure(s.g, GRANULA_GM_MOMENTUM, f0));
  double P0 = sqrt(p0[0] * p0[0] + p0[1] * p0[1] + p0[2] * p0[2]);
  double worst = 0, m0, worst_mass = 0;
  GR_OK(s.ctx, granula_coupler_update(s.c));
  GR_OK(s.ctx, granula_grid_measure(s.g, GRANULA_GM_MASS, &m0));
  for (int k = 0; k < 10; k++) {
    GR_OK(s.ctx, granula_coupler_step(s.c, 20));
    double p1[3], f1[3], pend[3];
    GR_OK(s.ctx, granula_particles_measure(s.ps, GRANULA_M_MOMENTUM, p1));
    GR_OK(s.ctx, granula_grid_measure(s.g, GRANULA_GM_MOMENTUM, f1));
    GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_PENDING_MOMENTUM, pend));
    for (int d = 0; d < 3; d++) worst = fmax(worst, fabs(p1[d] + f1[d] + pend[d] - p0[d] - f0[d]) / P0);
    /* fluid mass with moving porosity (particles cross cells and the periodic x faces, cells
     * empty and refill): sum rho n V = rho (V_box - V_particles), exact since the deposit is */
    double m1;
    GR_OK(s.ctx, granula_grid_measure(s.g, GRANULA_GM_MASS, &m1));
    worst_mass = fmax(worst_mass, fabs(m1 - m0) / m0);
    if (k == 9) {
      double pp = sqrt(p1[0] * p1[0] + p1[1] * p1[1] + p1[2] * p1[2]);
      fprintf(stderr, "momentum (%s): particles kept %.3f of theirs, worst total drift %.3g of P0\n",
              mode == GRANULA_COUPLE_SEQUENTIAL ? "sequential" : "concurrent", pp / P0, worst);
      ck_assert(pp < 0.9 * P0); /* the exchange really happened */
    }
  }
  ck_assert_double_eq_tol(m0, RHO * (8e-6 - 8 * 4.0 / 3.0 * PI * 1e-9), 1e-12 * m0);
  *worst_out = worst;
  *mass_out = worst_mass;
  scene_free(&s);
}

/* ---------------------------------------------------------------- coarse graining */

START_TEST(coarse_grained_alpha_1000_stable) {
  /* a parcel of D = 2 mm with alpha = 1000 stands for 1e9 grains of d = 2 um: its drag
   * relaxation time is tau = rho_s d^2 / (18 mu) = 5.9e-7 s.  The DEM runs at 1e-5 s, 17
   * times tau (an explicit drag update is unstable above 2 tau); the exact relaxation must
   * stay stable and give the Stokes velocity of the real grains, g d^2 (rho_s - rho_f)/(18 mu). */
  const int64_t n[3] = {3, 3, 6};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.03, 0.03, 0.06};
  const int per[3] = {0, 0, 0};
  scene s;
  scene_make(&s, n, lo, hi, 2650, 10.0, 1e-5, per, -G);
  double top[3] = {0, 0, 0};
  GR_OK(s.ctx, granula_grid_set_bc(s.g, 5, GRANULA_BC_PRESSURE, top));
  GR_OK(s.ctx, granula_particles_set_material(s.ps, s.mat, GRANULA_MAT_CG_FACTOR, 1000.0));
  const double pos[3] = {0.015, 0.015, 0.03}, r = 1e-3, v0[3] = {0, 0, -0.1};
  GR_OK(s.ctx, granula_particles_add(s.ps, 1, pos, v0, &r, &s.mat, NULL));
  GR_OK(s.ctx, granula_coupler_set_substeps(s.c, 10));
  GR_OK(s.ctx, granula_coupler_step(s.c, 50));
  /* the slip against the drag velocity the DEM used during the last interval (the fluid
   * around a parcel of 1e9 grains is itself accelerated, so the velocity gathered after the
   * fluid step is a different one) */
  double v[3], uf[3], tau, ratio;
  GR_OK(s.ctx, granula_particles_get(s.ps, GRANULA_P_DRAG_VELOCITY, 0, 1, uf));
  GR_OK(s.ctx, granula_coupler_step(s.c, 1));
  GR_OK(s.ctx, granula_particles_get(s.ps, GRANULA_P_VELOCITY, 0, 1, v));
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_MIN_RESPONSE_TIME, &tau));
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_RESPONSE_RATIO, &ratio));
  const double d = 2e-6, vs = G * d * d * (2650 - RHO) / (18 * MU);
  double slip = uf[2] - v[2];
  fprintf(stderr, "alpha = 1000: tau = %.3g s (Stokes %.3g), dt_f / tau = %.3g, slip %.4g m/s (Stokes %.4g)\n", tau,
          2650 * d * d / (18 * MU), ratio, slip, vs);
  /* tau is shortened by the voidage factor n^3.7 of the parcel's cells (n ~ 0.997): 2% */
  ck_assert_msg(gr_reldiff(tau, 2650 * d * d / (18 * MU)) < 0.02, "tau %g", tau);
  ck_assert(ratio > 100);
  /* tolerance 2%: the same voidage factor, and the buoyancy of the disturbed pressure field */
  ck_assert_msg(gr_reldiff(slip, vs) < 0.02, "slip %g vs %g", slip, vs);
  scene_free(&s);
}
END_TEST

/* ---------------------------------------------------------------- API */

START_TEST(api_errors_and_diagnostics) {
  const int64_t n[3] = {4, 4, 4};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.04, 0.04, 0.04};
  const int per[3] = {1, 0, 0};
  scene s;
  scene_make(&s, n, lo, hi, 2650, 1e3, 1e-5, per, -G);
  granula_coupler *c2 = (granula_coupler *)1;
  ck_assert_int_eq(granula_coupler_create(s.ctx, NULL, s.g, &c2), GRANULA_E_INVALID);
  ck_assert_ptr_null(c2);
  ck_assert_int_eq(granula_coupler_set_drag(s.c, 0), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_coupler_set_cd(s.c, 7), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_coupler_set_porosity(s.c, 3, 0, 0.1), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_coupler_set_porosity(s.c, 1, -1, 0.1), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_coupler_set_porosity(s.c, 1, 0, 1.0), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_coupler_set_substeps(s.c, 0), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_coupler_set_mode(s.c, 5), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_coupler_set_fluid(s.c, -1, 1e-3), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_coupler_step(s.c, -1), GRANULA_E_INVALID);
  double out[2];
  ck_assert_int_eq(granula_coupler_diagnostics(s.c, GRANULA_CDIAG_POROSITY_RANGE, out), GRANULA_E_STATE);
  /* particles crossing the periodic x faces and sticking out of the bounded ones */
  double pos[6] = {0.0395, 0.02, 0.02, 0.02, 0.0395, 0.001}, rad[2] = {3e-3, 2.5e-3};
  int mats[2] = {s.mat, s.mat};
  GR_OK(s.ctx, granula_particles_add(s.ps, 2, pos, NULL, rad, mats, NULL));
  GR_OK(s.ctx, granula_coupler_update(s.c));
  ck_assert_int_eq(granula_coupler_diagnostics(s.c, 99, out), GRANULA_E_INVALID);
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_SOLID_VOLUME, out));
  ck_assert_double_eq_tol(out[0], out[1], 1e-12 * out[1]);
  ck_assert_double_eq_tol(out[1], 4.0 / 3.0 * PI * (27e-9 + 15.625e-9), 1e-20);
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_VOLUME_RATIO, out));
  ck_assert_double_eq_tol(out[0], 1e-6 / (4.0 / 3.0 * PI * 27e-9), 1e-9);
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_POROSITY_RANGE, out));
  ck_assert(out[0] > 0.05 && out[0] < 1 && out[1] == 1.0);
  /* concurrent mode refuses a context with a thread pool */
  GR_OK(s.ctx, granula_ctx_set_threads(s.ctx, 2));
  GR_OK(s.ctx, granula_coupler_set_mode(s.c, GRANULA_COUPLE_CONCURRENT));
  ck_assert_int_eq(granula_coupler_step(s.c, 1), GRANULA_E_STATE);
  /* the particle system cannot be destroyed while the coupler borrows it */
  ck_assert_int_eq(granula_particles_destroy(s.ps), GRANULA_E_STATE);
  /* nor the grid, and neither can be replaced by a checkpoint load */
  ck_assert_int_eq(granula_grid_destroy(s.g), GRANULA_E_STATE);
  ck_assert_int_eq(granula_grid_load(s.g, empty_read, NULL), GRANULA_E_STATE);
  ck_assert_int_eq(granula_particles_load(s.ps, empty_read, NULL), GRANULA_E_STATE);
  /* destroying the coupler hands the particles back without fluid forces */
  GR_OK(s.ctx, granula_coupler_destroy(s.c));
  s.c = NULL;
  double cc[2];
  GR_OK(s.ctx, granula_particles_get(s.ps, GRANULA_P_DRAG_COEFF, 0, 2, cc));
  ck_assert(cc[0] == 0 && cc[1] == 0);
  scene_free(&s);
}
END_TEST

START_TEST(empty_and_lost_particles) {
  /* no particles at all: the fluid still steps; then a particle leaves the non-periodic box
   * during an interval (the DEM removes it): the reaction matches the survivors by id */
  const int64_t n[3] = {3, 3, 6};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.03, 0.03, 0.06};
  const int per[3] = {0, 0, 0};
  scene s;
  scene_make(&s, n, lo, hi, 2650, 10, 1e-5, per, -G);
  double top[3] = {0, 0, 0};
  GR_OK(s.ctx, granula_grid_set_bc(s.g, 5, GRANULA_BC_PRESSURE, top));
  GR_OK(s.ctx, granula_coupler_set_substeps(s.c, 10));
  GR_OK(s.ctx, granula_coupler_step(s.c, 3));
  double out[2];
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_SOLID_VOLUME, out));
  ck_assert(out[0] == 0 && out[1] == 0);
  double pos[6] = {0.015, 0.015, 0.03, 0.012, 0.017, 0.0585}, vel[6] = {0, 0, 0, 0, 0, 2.0}, rad[2] = {1e-3, 1e-3};
  int mats[2] = {s.mat, s.mat};
  GR_OK(s.ctx, granula_particles_add(s.ps, 2, pos, vel, rad, mats, NULL));
  GR_OK(s.ctx, granula_coupler_step(s.c, 20));
  int64_t np;
  GR_OK(s.ctx, granula_particles_count(s.ps, &np));
  ck_assert_int_eq(np, 1);
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_SOLID_VOLUME, out));
  ck_assert_double_eq_tol(out[0], 4.0 / 3.0 * PI * 1e-9, 1e-21);
  scene_free(&s);
}
END_TEST


/* Concurrent pipeline: the forces of each interval are computed by the fluid thread from the
 * snapshot of the exchange before (see src/coupler/coupler.c).  Checked here:
 *  - deterministic: the same run twice gives the same bits;
 *  - resumable: 30 exchanges in one call equal 7 + 11 + 12 in three calls and 30 calls of one,
 *    bit for bit (the pending reaction and the drag fields carry the pipeline across calls);
 *  - a grain removed by the DEM mid-pipeline (it leaves the open top) takes its forces with it:
 *    each survivor's drag coefficient is that of its own diameter (within 10%), not of the next
 *    grain in the list (twice the diameter: > 2x the coefficient). */
static void pipeline_run(scene *s, const int64_t *calls, int ncalls, int check_removal) {
  const int64_t n[3] = {3, 3, 6};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.03, 0.03, 0.06};
  const int per[3] = {0, 0, 0};
  scene_make(s, n, lo, hi, 2650, 10, 1e-5, per, -G);
  double top[3] = {0, 0, 0};
  GR_OK(s->ctx, granula_grid_set_bc(s->g, 5, GRANULA_BC_PRESSURE, top));
  GR_OK(s->ctx, granula_coupler_set_substeps(s->c, 10));
  GR_OK(s->ctx, granula_coupler_set_mode(s->c, GRANULA_COUPLE_CONCURRENT));
  double pos[9] = {0.015, 0.015, 0.03, 0.012, 0.017, 0.0585, 0.008, 0.02, 0.015}, vel[9] = {0, 0, 0, 0, 0, 2.0, 0.01, 0, 0};
  double rad[3] = {0.5e-3, 1.5e-3, 1e-3};
  int mats[3] = {s->mat, s->mat, s->mat};
  GR_OK(s->ctx, granula_particles_add(s->ps, 3, pos, vel, rad, mats, NULL));
  int64_t np = 3;
  int checked = 0;
  for (int k = 0; k < ncalls; k++) {
    GR_OK(s->ctx, granula_coupler_step(s->c, calls[k]));
    if (!check_removal || np == 2) continue;
    GR_OK(s->ctx, granula_particles_count(s->ps, &np));
    if (np == 3) continue;
    /* the exchange that lost the grain: the forces now in the drag fields were computed (one
     * exchange ago) for three grains and given to the two survivors by id.  Each must be the law
     * of its own diameter at the slip of that snapshot (within 10%: the slip has changed by
     * ~g 10^-4 s = 1 mm/s of ~1-2 cm/s since; n = 1 to 5e-4); the next grain in the old list
     * has another diameter (> 2x the coefficient) */
    ck_assert_int_eq(np, 2);
    double v[6], u[6], cc[2];
    const double d[2] = {1e-3, 2e-3}; /* ids ascending: the 0.5 mm grain, then the 1 mm one */
    GR_OK(s->ctx, granula_particles_get(s->ps, GRANULA_P_VELOCITY, 0, 2, v));
    GR_OK(s->ctx, granula_particles_get(s->ps, GRANULA_P_DRAG_VELOCITY, 0, 2, u));
    GR_OK(s->ctx, granula_particles_get(s->ps, GRANULA_P_DRAG_COEFF, 0, 2, cc));
    for (int p = 0; p < 2; p++) {
      double w = 0, cref = 0;
      for (int q = 0; q < 3; q++) w += (u[3 * p + q] - v[3 * p + q]) * (u[3 * p + q] - v[3 * p + q]);
      GR_OK(s->ctx, granula_drag_particle(s->ctx, GRANULA_DRAG_DIFELICE_THESIS, GRANULA_CD_BROWN_LAWLER, RHO, MU, d[p], 1.0,
                                          sqrt(w), &cref));
      fprintf(stderr, "pipeline: after call %d (the grain left), survivor %d drag coefficient %.4f of its own law's\n", k,
              p, cc[p] / cref);
      ck_assert_msg(fabs(cc[p] / cref - 1.0) < 0.1, "survivor %d: c = %g, its own law %g", p, cc[p], cref);
    }
    checked = 1;
  }
  if (check_removal) ck_assert_msg(checked, "the fast grain never left");
}

static void pipeline_state(const scene *s, double *out /* 20 + 4 x 54 + 3 */) {
  GR_OK(s->ctx, granula_particles_get(s->ps, GRANULA_P_POSITION, 0, 2, out));
  GR_OK(s->ctx, granula_particles_get(s->ps, GRANULA_P_VELOCITY, 0, 2, out + 6));
  GR_OK(s->ctx, granula_particles_get(s->ps, GRANULA_P_DRAG_COEFF, 0, 2, out + 12));
  GR_OK(s->ctx, granula_particles_get(s->ps, GRANULA_P_DRAG_VELOCITY, 0, 2, out + 14));
  GR_OK(s->ctx, granula_grid_get(s->g, GRANULA_G_VELOCITY, out + 20));
  GR_OK(s->ctx, granula_grid_get(s->g, GRANULA_G_PRESSURE, out + 20 + 162));
  GR_OK(s->ctx, granula_coupler_diagnostics(s->c, GRANULA_CDIAG_PENDING_MOMENTUM, out + 20 + 216));
}

START_TEST(concurrent_pipeline_resumable_deterministic) {
  enum { NS = 20 + 216 + 3 };
  static double a[NS], b[NS], c[NS], e[NS];
  int64_t one[1] = {30}, three[3] = {7, 11, 12}, singles[30];
  for (int k = 0; k < 30; k++) singles[k] = 1;
  scene x, y, z, q;
  pipeline_run(&x, one, 1, 0);
  pipeline_run(&y, one, 1, 0);
  pipeline_run(&z, three, 3, 0);
  pipeline_run(&q, singles, 30, 1);
  int64_t np;
  GR_OK(x.ctx, granula_particles_count(x.ps, &np));
  ck_assert_int_eq(np, 2); /* the fast grain left through the top */
  pipeline_state(&x, a);
  pipeline_state(&y, b);
  pipeline_state(&z, c);
  pipeline_state(&q, e);
  ck_assert_msg(memcmp(a, b, sizeof a) == 0, "concurrent mode is not deterministic");
  ck_assert_msg(memcmp(a, c, sizeof a) == 0, "30 exchanges in one call differ from 7 + 11 + 12");
  ck_assert_msg(memcmp(a, e, sizeof a) == 0, "30 exchanges in one call differ from 30 calls of one");
  ck_assert_msg(a[NS - 1] != 0.0, "no reaction pending at the end of a concurrent call");
  scene_free(&x);
  scene_free(&y);
  scene_free(&z);
  scene_free(&q);
}
END_TEST

START_TEST(coupler_nomem) {
  /* every allocation failure in create/update/step gives GRANULA_E_NOMEM, leaks nothing and
   * leaves the handles usable */
  for (long k = 0; k < 400; k++) {
    gr_fail_alloc fa = {-1, 0, 0};
    granula_ctx *ctx = NULL;
    ck_assert_int_eq(granula_ctx_create(gr_fail_alloc_fn, &fa, &ctx), GRANULA_OK);
    granula_particles *ps;
    granula_grid *g;
    int mat;
    const int64_t n[3] = {3, 3, 3};
    const double lo[3] = {0, 0, 0}, hi[3] = {0.03, 0.03, 0.03};
    GR_OK(ctx, granula_particles_create(ctx, &ps));
    GR_OK(ctx, granula_particles_add_material(ps, &mat));
    GR_OK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 10));
    GR_OK(ctx, granula_particles_set_timestep(ps, 1e-5));
    double pos[6] = {0.01, 0.01, 0.01, 0.02, 0.015, 0.02}, rad[2] = {2e-3, 6e-3};
    int mats[2] = {mat, mat};
    GR_OK(ctx, granula_particles_add(ps, 2, pos, NULL, rad, mats, NULL));
    GR_OK(ctx, granula_grid_create(ctx, n, lo, hi, &g));
    double top[3] = {0, 0, 0};
    GR_OK(ctx, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, top));
    fa.budget = fa.count + k;
    granula_coupler *c = NULL;
    int st = granula_coupler_create(ctx, ps, g, &c);
    if (st == GRANULA_OK) {
      granula_coupler_set_substeps(c, 2);
      st = granula_coupler_step(c, 2);
    }
    ck_assert_msg(st == GRANULA_OK || st == GRANULA_E_NOMEM, "k = %ld: %s", k, granula_status_name(st));
    fa.budget = -1;
    if (c) { /* still usable */
      GR_OK(ctx, granula_coupler_step(c, 1));
      GR_OK(ctx, granula_coupler_destroy(c));
    }
    GR_OK(ctx, granula_grid_destroy(g));
    GR_OK(ctx, granula_particles_destroy(ps));
    GR_OK(ctx, granula_ctx_destroy(ctx));
    ck_assert_int_eq(fa.live, 0);
    if (st == GRANULA_OK) return;
  }
  ck_abort_msg("never succeeded");
}
END_TEST

/* The coupler takes the fluid from the grid and the periodic axes from the particle box and the
 * grid (granula_grid_get_fluid / _get_bc, granula_particles_get_box); the deprecated setters are
 * checked no-ops that warn; a periodicity mismatch is refused at create and at step. */
static void count_warn(void *user, int level, const char *msg) {
  (void)msg;
  if (level == GRANULA_LOG_WARN) ++*(int *)user;
}

START_TEST(engine_configuration) {
  const int64_t n[3] = {3, 3, 3};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.03, 0.03, 0.03};
  const int per[3] = {1, 1, 0};
  scene s;
  scene_make(&s, n, lo, hi, 2650, 10, 1e-5, per, 0);
  int warns = 0;
  GR_OK(s.ctx, granula_ctx_set_log(s.ctx, GRANULA_LOG_WARN, count_warn, &warns));
  double pos[3] = {0.015, 0.015, 0.015}, r = 1e-3, cc = 0;
  GR_OK(s.ctx, granula_particles_add(s.ps, 1, pos, NULL, &r, &s.mat, NULL));
  GR_OK(s.ctx, granula_coupler_set_drag(s.c, GRANULA_DRAG_STOKES)); /* c = 3 pi mu d exactly */
  GR_OK(s.ctx, granula_coupler_update(s.c));
  GR_OK(s.ctx, granula_particles_get(s.ps, GRANULA_P_DRAG_COEFF, 0, 1, &cc));
  ck_assert_double_eq_tol(cc, 3 * PI * MU * 2e-3, 1e-15 * cc);
  /* a new grid viscosity is followed at the next update; the deprecated setter cannot override it */
  GR_OK(s.ctx, granula_grid_set_fluid(s.g, 1260, 1.4));
  GR_OK(s.ctx, granula_coupler_set_fluid(s.c, RHO, MU));
  ck_assert_int_eq(warns, 1);
  GR_OK(s.ctx, granula_coupler_set_fluid(s.c, 1260, 1.4)); /* agrees: silent */
  ck_assert_int_eq(warns, 1);
  ck_assert_int_eq(granula_coupler_set_fluid(s.c, 1260, NAN), GRANULA_E_INVALID);
  GR_OK(s.ctx, granula_coupler_update(s.c));
  GR_OK(s.ctx, granula_particles_get(s.ps, GRANULA_P_DRAG_COEFF, 0, 1, &cc));
  ck_assert_double_eq_tol(cc, 3 * PI * 1.4 * 2e-3, 1e-15 * cc);
  /* set_periodic: agreeing flags are silent, others warn and change nothing */
  const int other[3] = {0, 0, 1};
  GR_OK(s.ctx, granula_coupler_set_periodic(s.c, per));
  ck_assert_int_eq(warns, 1);
  GR_OK(s.ctx, granula_coupler_set_periodic(s.c, other));
  ck_assert_int_eq(warns, 2);
  ck_assert_int_eq(granula_coupler_set_periodic(s.c, NULL), GRANULA_E_INVALID);
  /* the deposit still wraps across the periodic x face (the ignored flags did not reach it) */
  double edge[3] = {0.0299, 0.015, 0.015}, out[2];
  GR_OK(s.ctx, granula_particles_add(s.ps, 1, edge, NULL, &r, &s.mat, NULL));
  GR_OK(s.ctx, granula_coupler_set_porosity(s.c, GRANULA_POROSITY_OVERLAP, 0, 0.05));
  GR_OK(s.ctx, granula_coupler_update(s.c));
  double por[27];
  GR_OK(s.ctx, granula_grid_get(s.g, GRANULA_G_POROSITY, por));
  ck_assert(por[0 + 3 * (1 + 3 * 1)] < 1.0); /* cell (0,1,1) holds the image of the x+ overhang */
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_SOLID_VOLUME, out));
  ck_assert_double_eq_tol(out[0], out[1], 1e-12 * out[1]);
  /* the grid's y axis made non-periodic after create: the next step is refused, nothing moves */
  GR_OK(s.ctx, granula_grid_set_bc(s.g, 2, GRANULA_BC_NOSLIP, NULL));
  GR_OK(s.ctx, granula_grid_set_bc(s.g, 3, GRANULA_BC_NOSLIP, NULL));
  ck_assert_int_eq(granula_coupler_step(s.c, 1), GRANULA_E_STATE);
  ck_assert_int_eq(granula_ctx_last_error(s.ctx, NULL, 0), GRANULA_E_STATE);
  GR_OK(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_EXCHANGES, out));
  ck_assert(out[0] == 0);
  /* a second coupler on the mismatched pair is refused at create */
  granula_coupler *c2 = (granula_coupler *)1;
  ck_assert_int_eq(granula_coupler_create(s.ctx, s.ps, s.g, &c2), GRANULA_E_INVALID);
  ck_assert_ptr_null(c2);
  /* agreement restored: it steps */
  GR_OK(s.ctx, granula_grid_set_bc(s.g, 2, GRANULA_BC_PERIODIC, NULL));
  GR_OK(s.ctx, granula_grid_set_bc(s.g, 3, GRANULA_BC_PERIODIC, NULL));
  GR_OK(s.ctx, granula_coupler_set_substeps(s.c, 2));
  GR_OK(s.ctx, granula_coupler_step(s.c, 1));
  scene_free(&s);
}
END_TEST

/* The fluid thread of concurrent mode: one per coupler, started at the first concurrent exchange,
 * kept across exchanges and calls, joined by granula_coupler_destroy.  Counted from the kernel's
 * thread count of the process (/proc/self/status, Linux; the test checks nothing elsewhere). */
static int thread_count(void) {
  FILE *f = fopen("/proc/self/status", "r");
  if (!f) return -1;
  char line[256];
  int n = -1;
  while (fgets(line, sizeof line, f))
    if (sscanf(line, "Threads: %d", &n) == 1) break;
  fclose(f);
  return n;
}

START_TEST(fluid_thread_lifetime) {
  const int64_t n[3] = {2, 2, 4};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.02, 0.02, 0.04};
  const int per[3] = {1, 1, 0};
  const int base = thread_count();
  for (int round = 0; round < 3; round++) {
    scene s;
    scene_make(&s, n, lo, hi, 2650, 10, 1e-5, per, -G);
    const double pos[6] = {0.005, 0.005, 0.03, 0.015, 0.015, 0.02}, rad[2] = {1e-3, 1e-3};
    const int mats[2] = {s.mat, s.mat};
    GR_OK(s.ctx, granula_particles_add(s.ps, 2, pos, NULL, rad, mats, NULL));
    GR_OK(s.ctx, granula_coupler_set_substeps(s.c, 5));
    GR_OK(s.ctx, granula_coupler_step(s.c, 2)); /* sequential: no thread */
    if (base > 0) ck_assert_int_eq(thread_count(), base);
    GR_OK(s.ctx, granula_coupler_set_mode(s.c, GRANULA_COUPLE_CONCURRENT));
    GR_OK(s.ctx, granula_coupler_step(s.c, 4));
    if (base > 0) ck_assert_int_eq(thread_count(), base + 1);
    for (int k = 0; k < 5; k++) GR_OK(s.ctx, granula_coupler_step(s.c, 1)); /* the same thread */
    if (base > 0) ck_assert_int_eq(thread_count(), base + 1);
    GR_OK(s.ctx, granula_coupler_set_mode(s.c, GRANULA_COUPLE_SEQUENTIAL));
    GR_OK(s.ctx, granula_coupler_step(s.c, 2)); /* idle thread, sequential exchanges */
    GR_OK(s.ctx, granula_coupler_destroy(s.c));
    s.c = NULL;
    if (base > 0) ck_assert_int_eq(thread_count(), base); /* joined */
    scene_free(&s);
  }
}
END_TEST

Suite *granula_suite_coupler(void);
Suite *granula_suite_coupler(void) {
  Suite *s = suite_create("coupler");
  TCase *tc = tcase_create("physics");
  tcase_set_timeout(tc, 300);
  tcase_add_test(tc, single_sphere_settling);
  tcase_add_test(tc, single_sphere_settling_concurrent);
  tcase_add_test(tc, fixed_bed_permeability_sample_a);
  tcase_add_test(tc, momentum_conservation);
  tcase_add_test(tc, coarse_grained_alpha_1000_stable);
  tcase_add_test(tc, dense_bed_n036);
  tcase_add_test(tc, particle_larger_than_cell);
  suite_add_tcase(s, tc);
  TCase *ta = tcase_create("api");
  tcase_set_timeout(ta, 120);
  tcase_add_test(ta, api_errors_and_diagnostics);
  tcase_add_test(ta, empty_and_lost_particles);
  tcase_add_test(ta, fluid_thread_lifetime);
  tcase_add_test(ta, concurrent_pipeline_resumable_deterministic);
  tcase_add_test(ta, coupler_nomem);
  tcase_add_test(ta, engine_configuration);
  suite_add_tcase(s, ta);
  return s;
}
