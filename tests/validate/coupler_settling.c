/* Single-sphere settling (Zhao thesis Ch. 6.2.1): the effect of the mesh-to-particle size ratio
 * D_mesh / D on the terminal slip velocity (thesis Fig. 6-9: converged above ~5), for both
 * porosity methods, with the terminal velocity of Eq. 6.20 (0.2815 m/s, Brown-Lawler) as the
 * reference.  Fails (exit 1) if a case with D_mesh / D >= 5 is off by more than 1.5%, or one
 * with D_mesh / D >= 7.5 by more than 1% (the voidage factor n^-chi of the particle's own cell,
 * absent from Eq. 6.20, costs 0.7% at D_mesh / D = 5 (n = 0.996) and 0.2% at 7.5).
 * Interval 50 DEM steps per fluid step (fluid step 5e-4 s): the slip after 0.2 s changes by
 * < 1e-4 relative between intervals 10 and 100 (coupler_modes), and 50 costs a fifth of 10.
 * Usage: coupler_settling */
#include "coupler_common.h"
#include "report.h"

#define EXP "Single-sphere settling, mesh ratio (Ch. 6.2.1, Fig. 6-9)"
#define CHECK(ctx, call) CP_DIE(ctx, call)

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
  CHECK(ctx, granula_coupler_set_porosity(c, method, 0, 0.05));
  CHECK(ctx, granula_coupler_set_substeps(c, 50));
  double uf[3], v[3], por[2];
  CHECK(ctx, granula_coupler_step(c, 400)); /* 0.2 s: fallen ~5 cm */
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
  setvbuf(stdout, NULL, _IOLBF, 0);
  const double ratios[] = {1.25, 2.0, 2.5, 3.75, 5.0, 7.5, 10.0, 12.5};
  const double ref = 0.2815;
  vr_report r;
  vr_open(&r, "coupler_settling");
  vr_text(&r, EXP,
          "One sphere, D = 2 mm, 2650 kg/m^3, in water, released 2 cm below the open top of a lateral periodic column "
          "(~45 mm wide, 120 mm tall) of cubic cells of edge D_mesh; DEM step 1e-5 s (no contacts), 50 DEM steps per "
          "fluid step; the slip velocity after 0.2 s (fallen ~5 cm, terminal to 0.2%%) over the terminal velocity of "
          "Eq. 6.20 with Brown-Lawler (0.2815 m/s; the thesis reports 0.28). Tolerance: 1.5%% for D_mesh/D >= 5, 1%% "
          "for >= 7.5 (the voidage factor n^-chi of the grain's own cell, absent from Eq. 6.20, costs 0.7%% at 5, where "
          "n = 0.996, and 0.2%% at 7.5); smaller ratios are information, the mesh dependence the thesis shows in Fig. 6-9.");
  char path[512], q[96], o[64], e[64], note[256];
  FILE *csv = fopen(vr_csv_path(path, sizeof path, "coupler_settling"), "w");
  if (csv) fprintf(csv, "# Dmesh_over_D slip_over_ref_centroid slip_over_ref_overlap nmin_centroid nmin_overlap\n");
  for (size_t i = 0; i < sizeof ratios / sizeof *ratios; i++) {
    double nm[2], sl[2];
    for (int m = 0; m < 2; m++) {
      double t0 = vr_now();
      sl[m] = terminal_slip(ratios[i], m + 1, &nm[m]);
      const double tol = ratios[i] >= 7.5 ? 0.01 : 0.015;
      snprintf(q, sizeof q, "D_mesh/D = %.2f, %s", ratios[i], m ? "overlap" : "centroid");
      snprintf(o, sizeof o, "%.4f", sl[m] / ref);
      snprintf(note, sizeof note, "slip %.4f m/s over 0.2815; min cell porosity %.4f", sl[m], nm[m]);
      vr_row(&r, EXP, q, o, ratios[i] >= 5 ? "1 (converged above 5)" : "< 1", "1 (Eq. 6.20)",
             vr_relerr(e, sizeof e, sl[m] / ref, 1.0), vr_now() - t0,
             ratios[i] >= 5 ? (fabs(sl[m] / ref - 1) <= tol ? VR_PASS : VR_FAIL) : VR_INFO, note);
    }
    if (csv) fprintf(csv, "%.3f %.5f %.5f %.4f %.4f\n", ratios[i], sl[0] / ref, sl[1] / ref, nm[0], nm[1]);
  }
  if (csv) fclose(csv);
  vr_plot(&r, EXP, "coupler_settling",
          "Terminal slip of a 2 mm sphere over Eq. 6.20's 0.2815 m/s against the mesh-to-particle size ratio (thesis Fig. 6-9), "
          "centroid and overlap porosity");
  return vr_close(&r);
}
