/* Excess pore pressure (src/coupler/measure_pore.c) and a reduced submerged
 * column collapse (Zhao thesis Ch. 7.4-7.5; the full runs are
 * tests/validate/submerged_ss.c and submerged_ls.c). */
#include "check_util.h"

#include "validate/submerged_common.h"

#include <stdio.h>
#include <string.h>

/* p = hydrostatic + f(x): the excess must be f to rounding, and the box
 * statistics its min / max / mean over the selected cells. */
START_TEST(excess_of_a_known_field) {
  granula_ctx *ctx = gr_ctx();
  granula_grid *g;
  const int64_t n[3] = {4, 3, 5};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.4, 0.3, 1.0}, grav[3] = {0.5, 0, -9.81};
  GR_OK(ctx, granula_grid_create(ctx, n, lo, hi, &g));
  GR_OK(ctx, granula_grid_set_fluid(g, 1025.0, 1e-3));
  GR_OK(ctx, granula_grid_set_gravity(g, grav));
  const double datum[3] = {0.1, 0.0, 1.0}, pd = 1234.5;
  double p[60], por[60], f[60], e[60];
  int m = 0;
  for (int k = 0; k < 5; k++)
    for (int j = 0; j < 3; j++)
      for (int i = 0; i < 4; i++, m++) {
        double x = 0.05 + 0.1 * i, y = 0.05 + 0.1 * j, z = 0.1 + 0.2 * k;
        f[m] = 100.0 * sin(3 * x + 2 * y) - 50 * z;
        p[m] = pd + 1025.0 * (grav[0] * (x - datum[0]) + grav[2] * (z - datum[2])) + f[m];
        por[m] = k == 0 ? 0.4 : 1.0;
      }
  GR_OK(ctx, granula_grid_set(g, GRANULA_G_PRESSURE, p));
  GR_OK(ctx, granula_grid_set(g, GRANULA_G_POROSITY, por));
  GR_OK(ctx, granula_excess_pressure_field(g, datum, pd, e));
  for (int q = 0; q < 60; q++) ck_assert_double_le(fabs(e[q] - f[q]), 1e-9 * 1025 * 9.81); /* rounding of p ~ 1e4 Pa */
  /* bottom row (porosity 0.4) only, through the porosity filter and through the box */
  double out[GRANULA_PORE_COUNT], out2[GRANULA_PORE_COUNT];
  GR_OK(ctx, granula_measure_excess_pressure(g, datum, pd, lo, hi, 0.5, out));
  const double blo[3] = {0, 0, 0}, bhi[3] = {0.4, 0.3, 0.2};
  GR_OK(ctx, granula_measure_excess_pressure(g, datum, pd, blo, bhi, 1.0, out2));
  double mn = 1e300, mx = -1e300, s = 0;
  for (int q = 0; q < 12; q++) mn = fmin(mn, f[q]), mx = fmax(mx, f[q]), s += f[q] / 12;
  ck_assert_double_eq(out[GRANULA_PORE_CELLS], 12);
  for (int q = 0; q < 3; q++) ck_assert_double_le(fabs(out[q] - out2[q]), 1e-12 * 1e4);
  ck_assert_double_le(fabs(out[GRANULA_PORE_MIN] - mn), 1e-6);
  ck_assert_double_le(fabs(out[GRANULA_PORE_MAX] - mx), 1e-6);
  ck_assert_double_le(fabs(out[GRANULA_PORE_MEAN] - s), 1e-6);
  /* no qualifying cell: zeros */
  GR_OK(ctx, granula_measure_excess_pressure(g, datum, pd, lo, hi, 0.1, out));
  ck_assert_double_eq(out[GRANULA_PORE_CELLS], 0);
  ck_assert_double_eq(out[GRANULA_PORE_MAX], 0);
  /* bad arguments change nothing and say so */
  const double nan3[3] = {NAN, 0, 0}, bad_hi[3] = {0.4, 0.3, -1};
  ck_assert_int_eq(granula_excess_pressure_field(g, NULL, pd, e), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_excess_pressure_field(g, nan3, pd, e), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_excess_pressure_field(g, datum, INFINITY, e), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_excess_pressure_field(g, datum, pd, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_excess_pressure_field(NULL, datum, pd, e), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_measure_excess_pressure(g, datum, pd, lo, bad_hi, 1.0, out), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_measure_excess_pressure(g, datum, pd, lo, hi, 0.0, out), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_measure_excess_pressure(g, datum, pd, lo, hi, 1.5, out), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_measure_excess_pressure(g, datum, pd, NULL, hi, 1.0, out), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_measure_excess_pressure(g, datum, pd, lo, hi, 1.0, NULL), GRANULA_E_INVALID);
  char msg[256];
  granula_ctx_last_error(ctx, msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "granula_measure_excess_pressure"));
  GR_OK(ctx, granula_grid_destroy(g));
  granula_ctx_destroy(ctx);
}
END_TEST

/* The grid's pressure contains the hydrostatic part: a fluid at rest under
 * an open top at p_top, through a porous bed, has zero excess everywhere
 * (the solver's hydrostatics are exact to ~1e-10 rho g H, docs/theory-fluid.md;
 * tolerance 1e-8 rho g H). */
START_TEST(excess_is_zero_at_rest) {
  granula_ctx *ctx = gr_ctx();
  granula_grid *g;
  const int64_t n[3] = {3, 2, 8};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.3, 0.2, 0.8}, grav[3] = {0, 0, -981};
  GR_OK(ctx, granula_grid_create(ctx, n, lo, hi, &g));
  GR_OK(ctx, granula_grid_set_fluid(g, 1000, 0.01));
  GR_OK(ctx, granula_grid_set_gravity(g, grav));
  const double ptop[3] = {2.0e3, 0, 0};
  GR_OK(ctx, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, ptop));
  double por[48], e[48];
  for (int q = 0; q < 48; q++) por[q] = q < 18 ? 0.4 + 0.01 * (q % 5) : 1.0;
  GR_OK(ctx, granula_grid_set(g, GRANULA_G_POROSITY, por));
  GR_OK(ctx, granula_grid_set_timestep(g, 1e-4));
  GR_OK(ctx, granula_grid_step(g, 5));
  const double datum[3] = {0, 0, 0.8};
  GR_OK(ctx, granula_excess_pressure_field(g, datum, ptop[0], e));
  for (int q = 0; q < 48; q++) ck_assert_double_le(fabs(e[q]), 1e-8 * 1000 * 981 * 0.8);
  /* and the pressure itself is far from zero: the hydrostatic part is in it */
  double p[48];
  GR_OK(ctx, granula_grid_get(g, GRANULA_G_PRESSURE, p));
  ck_assert_double_gt(p[0], ptop[0] + 0.9 * 1000 * 981 * 0.75);
  GR_OK(ctx, granula_grid_destroy(g));
  granula_ctx_destroy(ctx);
}
END_TEST

/* A small column (a = 1, L0 = 11 D10 = 2 cells, plane strain) collapsing in the
 * thesis's SS fluid (mu = 0.01 Pa s at g = 981 m/s^2: Re = 85, Eq. 7.4) and
 * in air by the same code: the submerged runout must be shorter (thesis
 * Ch. 7.4.2, Fig. 7-6; measured 0.51 against 1.20) and the excess pore
 * pressure bounded.  The bound 0.8 p0 is loose on purpose: the thesis
 * reports 0.04 p0 for its SS2 column; ours (2 cells across the column, as
 * tests/validate/submerged_ss.c) scatters cell by cell and exchange by
 * exchange, here between -0.45 and +0.21 p0 (single cells, single
 * samples); a broken pressure coupling (a porosity jump within one fluid
 * step, e.g. floor grains added after the fluid) gave 1.5 p0 at this size. */
START_TEST(small_submerged_collapse_runs_shorter) {
  sm_params P;
  memset(&P, 0, sizeof P);
  P.name = "check";
  P.psd_table = 1, P.dscale = 2e-3, P.rho_s = 2650, P.kn = 3e7, P.ks = 2.7e7, P.theta_deg = 30, P.beta = 1;
  P.eta = 0.1, P.g = 981, P.L0 = 0.0216, P.a = 1.0, P.ny_pitch = 3, P.xmax_factor = 5, P.seed = 11, P.dt = 2e-7,
  P.dt_prep = 4e-7;
  P.rho_f = 1000, P.mu = 0.01, P.cg = 1, P.substeps = 50, P.cells_y = 1, P.depth_factor = 1.5, P.smoothing = 0.5;
  P.T_min = 3, P.T_max = 4, P.T_sample = 0.25;
  sm_result dry, wet;
  P.fluid = 0;
  ck_assert_int_eq(sm_run(&P, &dry), 0);
  P.fluid = 1;
  ck_assert_int_eq(sm_run(&P, &wet), 0);
  fprintf(stderr,
          "submerged check: %lld grains, runout dry %.3f wet %.3f, height dry %.3f wet %.3f, excess [%.3f, %.3f] p0, "
          "sigma'_zz base %.3f p0, wall %.1f + %.1f s\n",
          (long long)wet.ngrains, dry.runout, wet.runout, dry.height, wet.height, wet.mass_min, wet.mass_max,
          wet.sig_base0, dry.wall, wet.wall);
  /* the hydrostatic reference of the excess: the immersed column resting just before release has
   * |u_e| <= 0.05 p0 in every cell with grains (measured 0.02 p0 here, 4e-4 p0 for SS2 at its finer
   * DEM step: one fluid step's value carries the fluctuation of the grains' contact vibration,
   * docs/submerged.md); a wrong datum or density would show the hydrostatic gradient itself,
   * ~rho_f g h / p0 ~ 0.5 here */
  ck_assert_double_lt(wet.ref0, 0.05);
  ck_assert_double_gt(dry.runout, 0.3);
  ck_assert_double_lt(wet.runout, dry.runout);
  ck_assert_double_lt(fabs(wet.mass_max), 0.8);
  ck_assert_double_lt(fabs(wet.mass_min), 0.8);
  /* buoyancy: before release the effective stress at the base is the buoyant weight, about p0
   * (a 0.2 H0 = 1.6 grain thick probe: its mean is ~0.9 p0 with a few grains' scatter, and p0
   * uses the porosity of a small interior box; tolerance 40%; without buoyancy it would be
   * rho_s / (rho_s - rho_f) = 1.6 times more) */
  ck_assert_double_gt(wet.sig_base0, 0.55);
  ck_assert_double_lt(wet.sig_base0, 1.3);
  /* the weight the grains hand to the water while they collapse (drag plus excess-pressure gradient beyond
   * the hydrostatic buoyancy, largest sample-interval mean as a share of their buoyant weight; SS2: 0.28-0.32,
   * docs/submerged.md): positive and well below the whole weight.  A force that left out the pressure
   * gradient would read about -rho_f / (rho_s - rho_f) = -0.6, a buoyancy subtracted with the wrong sign
   * +1.2; no coupler (the dry run) reads 0 */
  fprintf(stderr, "submerged check: water carries %.3f of the buoyant weight (T = %.2f), footprint %.3f p0, base row %.3f p0\n",
          wet.wl_all, wet.wl_allT, wet.wl_col, wet.wl_base);
  ck_assert_double_gt(wet.wl_all, 0.02);
  ck_assert_double_lt(wet.wl_all, 0.8);
  ck_assert_double_eq(dry.wl_all, 0);
}
END_TEST

Suite *granula_suite_submerged(void);
Suite *granula_suite_submerged(void) {
  Suite *s = suite_create("submerged");
  TCase *tc = tcase_create("pore");
  tcase_add_test(tc, excess_of_a_known_field);
  tcase_add_test(tc, excess_is_zero_at_rest);
  suite_add_tcase(s, tc);
  TCase *tr = tcase_create("collapse");
  tcase_set_timeout(tr, 300);
  tcase_add_test(tr, small_submerged_collapse_runs_shorter);
  suite_add_tcase(s, tr);
  return s;
}
