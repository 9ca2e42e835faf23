/* channel_flow.c -- water through a channel with a porous plug.
 *
 * A 2-D channel (1 m long, 0.1 m high, one cell deep and periodic in z) is
 * fed at x = 0 with a uniform inflow of 1 cm/s and open to a fixed pressure
 * at x = 1 m.  The middle fifth of the channel is a packed bed of 1 mm
 * grains with porosity 0.4, represented the unresolved way: the fluid fills
 * the fraction n = 0.4 of those cells and feels the linear (Darcy) part of
 * the Ergun resistance, -beta u, with
 *     beta = 150 mu (1 - n)^2 / (n d^2)      (u = interstitial velocity).
 * At steady state the pressure drop across the plug should be Ergun's,
 *     dp = 150 mu (1 - n)^2 / (n^3 d^2) * q * L_plug,   q = n u (superficial).
 *
 * Build (against an installed granula):
 *   cc -std=c11 channel_flow.c $(pkg-config --cflags --libs granula) -lm
 */
#include <granula.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* Print the library's message and stop if a call fails. */
static void check(granula_ctx *ctx, int status, const char *what) {
  if (status == GRANULA_OK) return;
  char msg[512];
  granula_ctx_last_error(ctx, msg, sizeof msg);
  fprintf(stderr, "%s failed: %s (%s)\n", what, granula_status_name(status), msg);
  exit(1);
}

int main(void) {
  granula_ctx *ctx = NULL;
  check(ctx, granula_ctx_create(NULL, NULL, &ctx), "granula_ctx_create");

  /* 100 x 10 x 1 cells of 1 cm */
  const int64_t nx = 100, ny = 10, nz = 1;
  const int64_t n[3] = {nx, ny, nz};
  const double lo[3] = {0.0, 0.0, 0.0}, hi[3] = {1.0, 0.1, 0.01};
  granula_grid *g = NULL;
  check(ctx, granula_grid_create(ctx, n, lo, hi, &g), "granula_grid_create");

  const double rho = 1000.0, mu = 1.0e-3; /* water */
  check(ctx, granula_grid_set_fluid(g, rho, mu), "set_fluid");

  /* boundaries: inflow at x-, fixed pressure at x+, walls at y-, y+, periodic z */
  const double inflow[3] = {0.01, 0.0, 0.0}, p_out[3] = {0.0, 0.0, 0.0};
  check(ctx, granula_grid_set_bc(g, 0, GRANULA_BC_VELOCITY, inflow), "bc x-");
  check(ctx, granula_grid_set_bc(g, 1, GRANULA_BC_PRESSURE, p_out), "bc x+");
  check(ctx, granula_grid_set_bc(g, 2, GRANULA_BC_NOSLIP, NULL), "bc y-");
  check(ctx, granula_grid_set_bc(g, 3, GRANULA_BC_NOSLIP, NULL), "bc y+");
  check(ctx, granula_grid_set_bc(g, 4, GRANULA_BC_PERIODIC, NULL), "bc z-");
  check(ctx, granula_grid_set_bc(g, 5, GRANULA_BC_PERIODIC, NULL), "bc z+");

  /* the porous plug 0.4 m <= x < 0.6 m: porosity and Darcy resistance */
  const double n_bed = 0.4, d = 1.0e-3;
  const double beta_bed = 150.0 * mu * (1 - n_bed) * (1 - n_bed) / (n_bed * d * d);
  const int64_t ncell = nx * ny * nz;
  double *por = malloc(sizeof(double) * ncell), *beta = malloc(sizeof(double) * ncell);
  double *vel = malloc(sizeof(double) * 3 * ncell), *p = malloc(sizeof(double) * ncell);
  for (int64_t c = 0; c < ncell; c++) { /* cell c = i + nx (j + ny k): x varies fastest */
    double x = (c % nx + 0.5) * 0.01;
    int in_bed = x >= 0.4 && x < 0.6;
    por[c] = in_bed ? n_bed : 1.0;
    beta[c] = in_bed ? beta_bed : 0.0;
  }
  check(ctx, granula_grid_set(g, GRANULA_G_POROSITY, por), "set porosity");
  check(ctx, granula_grid_set(g, GRANULA_G_EXCHANGE, beta), "set beta");

  /* march to steady state: Courant number u dt / dx = 0.025 (inside the bed) */
  check(ctx, granula_grid_set_timestep(g, 0.01), "set_timestep");
  for (int block = 1; block <= 10; block++) {
    check(ctx, granula_grid_step(g, 100), "step");
    double t, div, iters;
    granula_grid_measure(g, GRANULA_GM_TIME, &t);
    granula_grid_measure(g, GRANULA_GM_DIVERGENCE, &div);
    granula_grid_measure(g, GRANULA_GM_PRESSURE_ITERS, &iters);
    printf("t = %5.1f s   dt*|div(n u) + dn/dt| = %.1e   pressure iterations %g\n", t, div, iters);
  }

  /* the pressure drop across the plug on the centre line, against Ergun */
  check(ctx, granula_grid_get(g, GRANULA_G_PRESSURE, p), "get pressure");
  check(ctx, granula_grid_get(g, GRANULA_G_VELOCITY, vel), "get velocity");
  int64_t j = ny / 2, i_in = 39, i_out = 60; /* the cells just outside the plug */
  double dp = p[i_in + nx * j] - p[i_out + nx * j];
  double q = 0.01; /* superficial velocity in the plug = inflow */
  double dp_ergun = 150.0 * mu * (1 - n_bed) * (1 - n_bed) / (n_bed * n_bed * n_bed * d * d) * q * 0.2;
  printf("\npressure drop across the plug: %.1f Pa (Ergun, linear term: %.1f Pa)\n", dp, dp_ergun);
  printf("interstitial speed in the plug %.4f m/s = inflow / n = %.4f m/s\n", vel[3 * (50 + nx * j)], q / n_bed);

  double mass_in, mass_out;
  granula_grid_boundary_flux(g, 0, &mass_in);
  granula_grid_boundary_flux(g, 1, &mass_out);
  printf("mass flux in %.6f kg/s, out %.6f kg/s\n", -mass_in, mass_out);

  printf("\nvelocity profile at x = 0.3 m (upstream of the plug):\n");
  for (int64_t jj = 0; jj < ny; jj++) printf("  y = %.3f m   u = %.5f m/s\n", (jj + 0.5) * 0.01, vel[3 * (30 + nx * jj)]);

  free(por);
  free(beta);
  free(vel);
  free(p);
  granula_grid_destroy(g);
  granula_ctx_destroy(ctx);
  return 0;
}
