/* Determinism at a larger size (make validate): a 3-D scene of ~1.2e5
 * cells with inflow, outflow, open top, gravity, a porous sphere and
 * k-epsilon, run on 1 and 2 threads, must give bitwise identical fields. */
#include "granula.h"
#include "report.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void run(int threads, double *u, double *p, double *k) {
  granula_ctx *ctx;
  granula_ctx_create(NULL, NULL, &ctx);
  granula_ctx_set_threads(ctx, threads);
  int64_t n[3] = {64, 40, 48};
  double lo[3] = {0, 0, 0}, hi[3] = {0.64, 0.4, 0.48};
  granula_grid *g;
  granula_grid_create(ctx, n, lo, hi, &g);
  double vin[3] = {0.2, 0, 0}, grav[3] = {0, 0, -9.81};
  granula_grid_set_bc(g, 0, GRANULA_BC_VELOCITY, vin);
  granula_grid_set_bc(g, 1, GRANULA_BC_OUTFLOW, NULL);
  granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, NULL);
  granula_grid_set_bc(g, 2, GRANULA_BC_PERIODIC, NULL);
  granula_grid_set_bc(g, 3, GRANULA_BC_PERIODIC, NULL);
  granula_grid_set_gravity(g, grav);
  int64_t m = 64 * 40 * 48;
  double *a = malloc(sizeof(double) * (size_t)m);
  for (int64_t q = 0; q < m; q++) {
    double x = (q % 64 + 0.5) * 0.01 - 0.3, y = ((q / 64) % 40 + 0.5) * 0.01 - 0.2, z = (q / 2560 + 0.5) * 0.01 - 0.2;
    a[q] = x * x + y * y + z * z < 0.01 ? 0.4 : 1.0;
  }
  granula_grid_set(g, GRANULA_G_POROSITY, a);
  for (int64_t q = 0; q < m; q++) a[q] = a[q] < 1 ? 500.0 : 0.0;
  granula_grid_set(g, GRANULA_G_EXCHANGE, a);
  granula_grid_set_turbulence(g, GRANULA_TURB_K_EPSILON);
  granula_grid_set_timestep(g, 0.004);
  int st = granula_grid_step(g, 10);
  if (st) {
    char msg[256];
    granula_ctx_last_error(ctx, msg, sizeof msg);
    fprintf(stderr, "step: %s\n", msg);
    exit(2);
  }
  granula_grid_get(g, GRANULA_G_VELOCITY, u);
  granula_grid_get(g, GRANULA_G_PRESSURE, p);
  granula_grid_get(g, GRANULA_G_K, k);
  free(a);
  granula_grid_destroy(g);
  granula_ctx_destroy(ctx);
}

int main(void) {
  size_t m = 64 * 40 * 48;
  double *u1 = malloc(3 * m * sizeof(double)), *u2 = malloc(3 * m * sizeof(double));
  double *p1 = malloc(m * sizeof(double)), *p2 = malloc(m * sizeof(double));
  double *k1 = malloc(m * sizeof(double)), *k2 = malloc(m * sizeof(double));
  double t0 = vr_now();
  run(1, u1, p1, k1);
  run(2, u2, p2, k2);
  int same = !memcmp(u1, u2, 3 * m * sizeof(double)) && !memcmp(p1, p2, m * sizeof(double)) &&
             !memcmp(k1, k2, m * sizeof(double));
  printf("1 vs 2 threads, %zu cells, 10 PISO + k-epsilon steps: %s\n", m, same ? "bitwise identical" : "DIFFERENT");
  vr_report r;
  vr_open(&r, "grid_threads");
  const char *E = "Fluid grid: thread-count invariance";
  vr_text(&r, E,
          "A 64 x 40 x 48 grid (1.2e5 cells) with velocity inflow, outflow, an open top, gravity, a porous sphere "
          "and k-epsilon, 10 PISO steps on 1 and on 2 threads; velocity, pressure and k must agree bit for bit.");
  vr_row(&r, E, "1 vs 2 threads, u, p, k", same ? "bitwise identical" : "DIFFERENT", "—", "bitwise identical",
         "—", vr_now() - t0, same ? VR_PASS : VR_FAIL, "");
  vr_close(&r);
  printf(same ? "PASS\n" : "FAIL\n");
  return !same;
}
