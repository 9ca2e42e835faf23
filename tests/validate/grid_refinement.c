/* Refinement studies of the fluid grid (make validate): observed order of
 * accuracy for plane Poiseuille (body-force driven, periodic) and the
 * Darcy-Brinkman channel (l H = 8), ny = 8 .. 128.  Pass: observed order
 * within 0.15 of 2 on the two finest pairs. */
#include "granula.h"
#include "report.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static granula_ctx *ctx;
#define CHECK(x)                                                             \
  do {                                                                       \
    int st_ = (x);                                                           \
    if (st_) {                                                               \
      char m_[512];                                                          \
      granula_ctx_last_error(ctx, m_, sizeof m_);                            \
      fprintf(stderr, "%s: %s (%s)\n", #x, granula_status_name(st_), m_);   \
      exit(2);                                                               \
    }                                                                        \
  } while (0)

/* kind 0: Poiseuille, 1: Darcy-Brinkman.  Returns max error / scale. */
static double channel(int kind, int ny) {
  granula_ctx_create(NULL, NULL, &ctx);
  granula_grid *g;
  int64_t n[3] = {2, ny, 1};
  double lo[3] = {0, 0, 0}, hi[3] = {2.0, 1.0, 1.0 / ny};
  CHECK(granula_grid_create(ctx, n, lo, hi, &g));
  for (int f = 0; f < 6; f += (f == 1 ? 3 : 1))
    if (f != 2 && f != 3) CHECK(granula_grid_set_bc(g, f, GRANULA_BC_PERIODIC, NULL));
  double mu = 0.1, G = 2.0, por = 0.4, l = 8.0, beta = l * l * por * mu;
  CHECK(granula_grid_set_fluid(g, 1.0, mu));
  int64_t m = 2 * ny;
  double *a = calloc((size_t)(3 * m), sizeof(double)), *b = calloc((size_t)(3 * m), sizeof(double));
  for (int64_t q = 0; q < m; q++) a[3 * q] = G;
  CHECK(granula_grid_set(g, GRANULA_G_SOURCE, a));
  if (kind == 1) {
    for (int64_t q = 0; q < m; q++) a[q] = por;
    CHECK(granula_grid_set(g, GRANULA_G_POROSITY, a));
    for (int64_t q = 0; q < m; q++) a[q] = beta;
    CHECK(granula_grid_set(g, GRANULA_G_EXCHANGE, a));
  }
  /* implicit viscous terms allow a large step; it is held to a viscous number
   * nu dt / h^2 <= 40, where 2 PISO correctors are verified stable */
  double h = 1.0 / ny, dt = fmin(0.2, 40.0 * h * h / mu);
  CHECK(granula_grid_set_timestep(g, dt));
  CHECK(granula_grid_set_param(g, GRANULA_GP_MOMENTUM_MAXITER, 2000));
  memset(a, 0, sizeof(double) * (size_t)(3 * m));
  for (int it = 0; it < 20000; it++) {
    CHECK(granula_grid_step(g, 10));
    CHECK(granula_grid_get(g, GRANULA_G_VELOCITY, b));
    double dmax = 0, umax = 0;
    for (int64_t q = 0; q < 3 * m; q++) {
      dmax = fmax(dmax, fabs(b[q] - a[q]));
      umax = fmax(umax, fabs(b[q]));
    }
    memcpy(a, b, sizeof(double) * (size_t)(3 * m));
    if (dmax < 1e-13 * umax) break;
  }
  double err = 0, scale = kind == 0 ? G / (8 * mu) : G / beta;
  for (int j = 0; j < ny; j++) {
    double y = (j + 0.5) / ny, ex;
    if (kind == 0)
      ex = G * y * (1 - y) / (2 * mu);
    else
      ex = G / beta * (1 - cosh(l * (y - 0.5)) / cosh(l * 0.5));
    err = fmax(err, fabs(b[3 * 2 * j] - ex));
  }
  free(a);
  free(b);
  granula_grid_destroy(g);
  granula_ctx_destroy(ctx);
  return err / scale;
}

int main(void) {
  int fail = 0;
  vr_report r;
  vr_open(&r, "grid_refinement");
  const char *E = "Fluid grid: refinement studies";
  vr_text(&r, E,
          "Steady laminar channels between no-slip walls, one cell deep, periodic along the flow, driven by a "
          "uniform body force G; ny = 8 to 128 cells across. Plane Poiseuille u = G y (1 - y) / (2 mu) and the "
          "Darcy-Brinkman channel (porosity 0.4, exchange beta = l^2 n mu, l H = 8, Brinkman 1947) with its cosh "
          "profile. The finite-volume MAC scheme is second order (docs/theory-fluid.md), so the observed order "
          "log2(e(h) / e(h/2)) on the finest pair must lie within 0.15 of 2.");
  const char *name[2] = {"plane Poiseuille", "Darcy-Brinkman (l H = 8, n = 0.4)"};
  char path[512];
  FILE *csv = fopen(vr_csv_path(path, sizeof path, "grid_refinement"), "w");
  if (csv) fprintf(csv, "# ny err_poiseuille err_brinkman\n");
  double errs[2][5];
  for (int kind = 0; kind < 2; kind++) {
    double t0 = vr_now();
    printf("%s: max |u - u_exact| / scale\n", name[kind]);
    double prev = 0, order = 0;
    int k = 0;
    for (int ny = 8; ny <= 128; ny *= 2, k++) {
      double e = channel(kind, ny);
      errs[kind][k] = e;
      if (k) order = log2(prev / e);
      printf("  ny = %4d  error %.4e", ny, e);
      if (k) printf("  observed order %.3f", order);
      printf("\n");
      prev = e;
    }
    int ok = fabs(order - 2.0) <= 0.15;
    fail |= !ok;
    char ours[64], err[64], q[128];
    snprintf(ours, sizeof ours, "%.3f", order);
    snprintf(err, sizeof err, "%+.3f", order - 2.0);
    snprintf(q, sizeof q, "%s: observed order (ny 64 -> 128)", name[kind]);
    vr_row(&r, E, q, ours, "—", "2 (scheme order)", err, vr_now() - t0, ok ? VR_PASS : VR_FAIL,
           "tolerance 0.15");
    snprintf(ours, sizeof ours, "%.2e", errs[kind][4]);
    snprintf(q, sizeof q, "%s: max error / scale at ny = 128", name[kind]);
    vr_row(&r, E, q, ours, "—", "0 (analytic)", "—", 0, VR_INFO, "");
  }
  if (csv) {
    for (int k = 0, ny = 8; k < 5; k++, ny *= 2) fprintf(csv, "%d %.6e %.6e\n", ny, errs[0][k], errs[1][k]);
    fclose(csv);
    vr_plot(&r, E, "grid_refinement", "Max velocity error against cells across the channel, with slope 2");
  }
  int rc = vr_close(&r);
  printf(fail ? "FAIL\n" : "PASS\n");
  return fail | rc;
}
