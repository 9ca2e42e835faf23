/* k-epsilon turbulent channel (make validate): friction coefficient
 * against Dean (1978), Cf = 0.073 Re_m^-1/4, for Re_tau = 1000 .. 10000 on
 * 20 and 40 cells across the channel, and the log-law deviation of the
 * mean profile.  Pass: |Cf/Cf_Dean - 1| < 0.10 wherever the first cell lies
 * in the log layer (y+ > 30, the range the wall functions of thesis Eqs.
 * 3.56-3.59 are made for). */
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

int main(void) {
  int fail = 0;
  double Rets[4] = {1000, 2000, 5000, 10000};
  int nys[2] = {20, 40};
  vr_report r;
  vr_open(&r, "grid_k_epsilon");
  const char *E = "Fluid grid: k-epsilon channel";
  vr_text(&r, E,
          "Fully developed turbulent channel (half height delta = 1, u_tau = 1, one cell in x and z, periodic), "
          "standard k-epsilon with the log-law wall functions of Zhao thesis Eqs. 3.56-3.59, 4000 steps from "
          "plug flow. The friction coefficient Cf = 2 u_tau^2 / U_m^2 is compared with Dean (1978), "
          "Cf = 0.073 Re_m^-1/4 (Re_m = 2 delta U_m / nu), where the first cell centre lies in the log layer "
          "(y1+ > 30); tolerance 10%%, the scatter of the channel-flow data Dean fitted. Rows with y1+ < 30 are "
          "outside the range wall functions are made for and are reported only.");
  char path[512];
  FILE *csv = fopen(vr_csv_path(path, sizeof path, "grid_k_epsilon"), "w");
  if (csv) fprintf(csv, "# Re_tau ny y1+ Re_m Cf Cf_Dean\n");
  printf("  Re_tau   ny  y1+     Re_m     Cf/Cf_Dean  max log-law dev (y+>30, y<0.3 delta)\n");
  for (int a = 0; a < 4; a++)
    for (int b = 0; b < 2; b++) {
      double t0 = vr_now();
      double Ret = Rets[a], delta = 1, ut = 1, nu = 1 / Ret;
      int ny = nys[b];
      granula_ctx_create(NULL, NULL, &ctx);
      granula_grid *g;
      int64_t n[3] = {1, ny, 1};
      double lo[3] = {0, 0, 0}, hi[3] = {20, 2, 20};
      CHECK(granula_grid_create(ctx, n, lo, hi, &g));
      int per[4] = {0, 1, 4, 5};
      for (int f = 0; f < 4; f++) CHECK(granula_grid_set_bc(g, per[f], GRANULA_BC_PERIODIC, NULL));
      CHECK(granula_grid_set_fluid(g, 1.0, nu));
      double *u = calloc((size_t)(3 * ny), sizeof(double)), *f = calloc((size_t)(3 * ny), sizeof(double));
      for (int j = 0; j < ny; j++) {
        f[3 * j] = ut * ut / delta;
        u[3 * j] = 15;
      }
      CHECK(granula_grid_set(g, GRANULA_G_SOURCE, f));
      CHECK(granula_grid_set(g, GRANULA_G_VELOCITY, u));
      CHECK(granula_grid_set_turbulence(g, GRANULA_TURB_K_EPSILON));
      CHECK(granula_grid_set_timestep(g, 0.25 * 20.0 / ny));
      CHECK(granula_grid_step(g, 4000));
      CHECK(granula_grid_get(g, GRANULA_G_VELOCITY, u));
      double Um = 0, dev = 0;
      for (int j = 0; j < ny; j++) Um += u[3 * j] / ny;
      for (int j = 0; j < ny / 2; j++) {
        double y = (j + 0.5) * 2 / ny, yp = y / nu, ll = log(9.8 * yp) / 0.41;
        if (yp > 30 && y < 0.3) dev = fmax(dev, fabs(u[3 * j] - ll) / ll);
      }
      double Rem = Um * 2 / nu, ratio = (2 / (Um * Um)) / (0.073 * pow(Rem, -0.25)), y1 = 1.0 / ny / nu;
      printf("  %6.0f  %3d  %6.1f  %8.0f  %.4f      %.4f\n", Ret, ny, y1, Rem, ratio, dev);
      int bad = y1 > 30 && fabs(ratio - 1) > 0.10;
      fail |= bad;
      double cf = 2 / (Um * Um), cfd = 0.073 * pow(Rem, -0.25);
      if (csv) fprintf(csv, "%.0f %d %.2f %.1f %.6e %.6e\n", Ret, ny, y1, Rem, cf, cfd);
      char q[128], ours[64], ref[64], err[64], note[128];
      snprintf(q, sizeof q, "Cf at Re_tau = %.0f, %d cells (y1+ = %.0f)", Ret, ny, y1);
      snprintf(ours, sizeof ours, "%.3e", cf);
      snprintf(ref, sizeof ref, "%.3e (Dean 1978)", cfd);
      snprintf(note, sizeof note, "max log-law deviation %.1f%%", 100 * dev);
      vr_row(&r, E, q, ours, "—", ref, vr_relerr(err, sizeof err, cf, cfd), vr_now() - t0,
             y1 > 30 ? (bad ? VR_FAIL : VR_PASS) : VR_INFO, note);
      free(u);
      free(f);
      granula_grid_destroy(g);
      granula_ctx_destroy(ctx);
    }
  if (csv) {
    fclose(csv);
    vr_plot(&r, E, "grid_k_epsilon", "Friction coefficient of the k-epsilon channel against Dean's correlation");
  }
  int rc = vr_close(&r);
  printf(fail ? "FAIL\n" : "PASS\n");
  return fail | rc;
}
