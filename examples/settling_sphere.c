/* settling_sphere: one sand grain (D = 2 mm, 2650 kg/m^3) released from rest in a water
 * column, coupled DEM-CFD, against the settling ODE of the Zhao thesis (Eq. 6.20, Brown-Lawler
 * drag coefficient; terminal velocity 0.2815 m/s).
 *
 * Build (as `make check` does): cc settling_sphere.c $(pkg-config --cflags --libs granula) -lm */
#include <granula.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define CHECK(call)                                                                   \
  do {                                                                                \
    int st_ = (call);                                                                 \
    if (st_ != GRANULA_OK) {                                                          \
      char msg_[512];                                                                 \
      granula_ctx_last_error(ctx, msg_, sizeof msg_);                                 \
      fprintf(stderr, "%s: %s (%s)\n", #call, granula_status_name(st_), msg_);        \
      return EXIT_FAILURE;                                                            \
    }                                                                                 \
  } while (0)

/* dU/dt = (1 - rho_f/rho_s) g - 3 rho_f C_d U^2 / (8 r rho_s)  (Eq. 6.20), one RK4 step */
static double rhs(double u) {
  const double r = 1e-3, rs = 2650, rf = 1000, mu = 1e-3, g = 9.81;
  double re = rf * 2 * r * u / mu, cd = 0;
  if (re > 0) granula_drag_coefficient(NULL, GRANULA_CD_BROWN_LAWLER, re, &cd);
  return (1 - rf / rs) * g - 3 * rf * cd * u * u / (8 * r * rs);
}

int main(void) {
  granula_ctx *ctx = NULL;
  granula_particles *ps = NULL;
  granula_grid *grid = NULL;
  granula_coupler *cpl = NULL;
  if (granula_ctx_create(NULL, NULL, &ctx) != GRANULA_OK) return EXIT_FAILURE;

  /* a closed 45 x 45 x 240 mm column of 15 mm cells with an open top; gravity along -z */
  const int64_t cells[3] = {3, 3, 16};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.045, 0.045, 0.24}, g[3] = {0, 0, -9.81};
  const double open_top[3] = {0, 0, 0};
  CHECK(granula_grid_create(ctx, cells, lo, hi, &grid));
  CHECK(granula_grid_set_fluid(grid, 1000.0, 1.0e-3)); /* water */
  CHECK(granula_grid_set_gravity(grid, g));
  CHECK(granula_grid_set_bc(grid, 5, GRANULA_BC_PRESSURE, open_top));

  /* the grain; it never touches anything, so a soft contact stiffness is fine */
  int mat;
  const double pos[3] = {0.0225, 0.0225, 0.2}, radius = 1e-3;
  CHECK(granula_particles_create(ctx, &ps));
  CHECK(granula_particles_add_material(ps, &mat));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, 2650.0));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 10.0));
  CHECK(granula_particles_set_timestep(ps, 1e-5));
  CHECK(granula_particles_set_gravity(ps, g));
  CHECK(granula_particles_add(ps, 1, pos, NULL, &radius, &mat, NULL));

  /* the coupler: 10 DEM steps per fluid step (fluid dt = 1e-4 s), thesis drag */
  CHECK(granula_coupler_create(ctx, ps, grid, &cpl));
  CHECK(granula_coupler_set_substeps(cpl, 10));
  CHECK(granula_coupler_set_drag(cpl, GRANULA_DRAG_DIFELICE_THESIS));
  CHECK(granula_coupler_set_cd(cpl, GRANULA_CD_BROWN_LAWLER));

  printf("   t (s)   slip (m/s)   ODE Eq. 6.20   rel. diff\n");
  double u_ode = 0, t = 0;
  const double h = 1e-5;
  for (int k = 1; k <= 10; k++) {
    CHECK(granula_coupler_step(cpl, 250)); /* 0.025 s */
    for (int i = 0; i < 2500; i++) {
      double k1 = rhs(u_ode), k2 = rhs(u_ode + 0.5 * h * k1), k3 = rhs(u_ode + 0.5 * h * k2), k4 = rhs(u_ode + h * k3);
      u_ode += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    t += 0.025;
    double v[3], u[3];
    CHECK(granula_particles_get(ps, GRANULA_P_VELOCITY, 0, 1, v));
    CHECK(granula_particles_get(ps, GRANULA_P_DRAG_VELOCITY, 0, 1, u)); /* fluid velocity at the grain */
    double slip = u[2] - v[2];
    printf("  %6.3f   %9.5f   %12.5f   %+9.2e\n", t, slip, u_ode, (slip - u_ode) / u_ode);
  }
  double re[2], ratio;
  CHECK(granula_coupler_diagnostics(cpl, GRANULA_CDIAG_REYNOLDS_RANGE, re));
  CHECK(granula_coupler_diagnostics(cpl, GRANULA_CDIAG_VOLUME_RATIO, &ratio));
  printf("particle Reynolds number %.0f, cell/particle volume ratio %.0f\n", re[1], ratio);

  granula_coupler_destroy(cpl);
  granula_grid_destroy(grid);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  return EXIT_SUCCESS;
}
