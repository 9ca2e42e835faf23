/* Reduced versions of the coupler's `make validate` programs (tests/validate/coupler_*.c),
 * checking the same quantities on smaller scenes:
 *   - fixed bed sample B (Zhao thesis Ch. 6.1: D uniform in [1.8, 3.8] mm, n = 0.47) on 4^3
 *     cells: Darcy permeability of each drag model against its exact value for a bed of
 *     uniform porosity (Eq. 6.11 / Kozeny-Carman summed over the size distribution), and the
 *     hydraulic gradient at Re ~ 500 against Ergun (Eq. 6.3) for the Ergun/Wen-Yu drag;
 *     sample A's gradient at Re ~ 900 likewise;
 *   - batch sedimentation (Ch. 6.2.2) in a 0.015 x 0.015 x 0.05 m prism (108 grains): peak base
 *     excess against (1-n)(rho_s-rho_f)/rho_f H_s/H, the
 *     linear dissipation phase, the constant total base stress, the dissipated fraction of the
 *     initial potential energy (thesis ~0.8), coarse grains at the base;
 *   - concurrent against sequential mode on the first 30 ms of that scene. */
#include "check_util.h"

#include "validate/coupler_bed.h"

START_TEST(fixed_bed_sample_b_reduced) {
  cp_bed B;
  ck_assert_int_eq(cp_bed_sample_b(&B, 4, 0.005, 1, 11), GRANULA_OK);
  ck_assert(fabs(B.n - 0.47) < 2e-3);
  const int models[3] = {GRANULA_DRAG_DIFELICE_THESIS, GRANULA_DRAG_DIFELICE, GRANULA_DRAG_ERGUN_WENYU};
  for (int m = 0; m < 3; m++) {
    cp_flow f;
    ck_assert_int_eq(cp_bed_flow(&B, models[m], GRANULA_POROSITY_OVERLAP, 0, 1e-6, 1e-3, 4.0, &f), GRANULA_OK);
    const double k = f.V / 1e-6, kref = cp_bed_k(&B, models[m]);
    /* exact for uniform porosity (the cells hold equal solid volumes, every grain inside its cell):
     * 1% covers the outlet-flux convergence (1e-6) and the Re ~ 1e-3 inertia of the drag laws */
    ck_assert_msg(fabs(k / kref - 1) < 0.01, "model %d: k %g vs %g", models[m], k, kref);
    ck_assert(f.nmax - f.nmin < 1e-9);
  }
  /* Ergun/Wen-Yu at Re ~ 500 against Ergun with d^2 = S3/S1 (viscous) and d32 (inertial), the
   * grain sums of the Gidaspow form; 0.5% (steady flux to 1e-6; Ergun is exact for this drag) */
  cp_flow f;
  ck_assert_int_eq(cp_bed_flow(&B, GRANULA_DRAG_ERGUN_WENYU, GRANULA_POROSITY_OVERLAP, 0, 8.0, 1e-3, 4.0, &f), GRANULA_OK);
  const double ex = cp_ergun(B.n, f.V, sqrt(B.s3 / B.s1), B.s3 / B.s2, 150, 1.75);
  ck_assert_msg(fabs(8.0 / ex - 1) < 0.005, "i 8 vs Ergun %g (V %g)", ex, f.V);
  ck_assert(1000 * (B.s3 / B.s2) * f.V / 1e-3 > 300);
  cp_bed_free(&B);
  /* sample A (D = 2 mm, n = 0.64), 8^3 lattice on 4^3 cells, Re ~ 900 */
  cp_bed A;
  ck_assert_int_eq(cp_bed_lattice(&A, 8, 4), GRANULA_OK);
  ck_assert_int_eq(cp_bed_flow(&A, GRANULA_DRAG_ERGUN_WENYU, GRANULA_POROSITY_OVERLAP, 0, 25.0, 1e-3, 4.0, &f), GRANULA_OK);
  const double ea = cp_ergun(A.n, f.V, 2e-3, 2e-3, 150, 1.75);
  ck_assert_msg(fabs(25.0 / ea - 1) < 0.005, "A: i 25 vs Ergun %g", ea);
  ck_assert(1000 * 2e-3 * f.V / 1e-3 > 600);
  cp_bed_free(&A);
}
END_TEST

static void sed_small(cp_sed *s, int mode) {
  /* K_n scaled with H (the overlap under the deposit's weight over D unchanged), the DEM step at
   * the thesis run's fraction of sqrt(m_min / K_n), as tests/validate/coupler_sedimentation.c */
  cp_sed_config cf = {0.015, 0.05, 3e7 * 0.05, 0, 100, mode, GRANULA_POROSITY_OVERLAP, 2024};
  const double mmin = 2650 * CP_PI / 6 * 1.8e-3 * 1.8e-3 * 1.8e-3, lam = 2e-7 / sqrt(mmin / 3e7);
  cf.dt = floor(lam * sqrt(mmin / cf.kn) * 1e8) / 1e8;
  ck_assert_int_eq(cp_sed_make(s, &cf), GRANULA_OK);
}

START_TEST(sedimentation_reduced) {
  cp_sed s;
  sed_small(&s, GRANULA_COUPLE_SEQUENTIAL);
  cp_sed_row *rows = NULL;
  int nr = 0;
  ck_assert_int_eq(cp_sed_run(&s, 0.45, 0.005, NULL, 0, &rows, &nr), GRANULA_OK);
  cp_sed_fit F;
  cp_sed_analyse(rows, nr, s.e0, s.n, &F);
  cp_sed_layers L;
  ck_assert_int_eq(cp_sed_layers_measure(&s, &L), GRANULA_OK);
  printf("sedimentation (%d grains, H %.2f m): peak %.4f (intercept %.4f) vs %.4f, R^2 %.4f, total %.4f (max dev %.3f), "
         "dissipated %.4f, D50 base %.3f top %.3f all %.3f mm, t_end %.3f s\n",
         s.n, s.H, F.peak, F.icpt, s.e0, F.r2, F.tmean, F.tdev, F.diss, 1e3 * L.d50[0], 1e3 * L.d50[2], 1e3 * L.d50_all,
         rows[nr - 1].t);
  fflush(stdout);
  /* tolerances looser than the validate run's (600 grains): 108 grains, so the floor impacts and
   * the spread of arrival times weigh more */
  /* the peak sits below the analytic value by the grains deposited during the ~0.05 s acceleration
   * (in this 0.05 m prism ~20% of them) and the weight still going into momentum */
  ck_assert_msg(F.peak > 0.65 * s.e0 && F.peak < 0.97 * s.e0, "peak %g vs %g", F.peak, s.e0);
  /* 5 ms samples smoothed over 25 ms; 108 grains on 3 x 3 cells scatter more than the validate run's 600 */
  ck_assert_msg(F.r2 > 0.8, "dissipation phase not linear: R^2 %g", F.r2);
  /* while the deposit forms, the floor also stops the grains' momentum: the total exceeds the
   * weight by ~v_h / (g' T_dep) ~ 10% in this short prism (g' = g (1 - rho_f/rho_s), T_dep ~ 0.3 s) */
  ck_assert_msg(fabs(F.tmean - 1) < 0.15, "total base stress %g of the weight", F.tmean);
  ck_assert_msg(fabs(F.diss - 0.80) < 0.07, "dissipated fraction %g", F.diss);
  /* coarse grains end lower than they started: the diameter / rank-change correlation is
   * negative, here beyond 2 standard deviations of its no-segregation spread 1/sqrt(N) */
  double corr = 0;
  ck_assert_int_eq(cp_sed_rank_corr(&s, &corr), GRANULA_OK);
  printf("segregation: diameter / height-rank change correlation %.3f (1/sqrt(N) = %.3f)\n", corr, 1 / sqrt((double)s.n));
  fflush(stdout);
  ck_assert_msg(corr < -2 / sqrt((double)s.n), "no segregation: correlation %g", corr);
  free(rows);
  cp_sed_free(&s);
}
END_TEST

START_TEST(sedimentation_concurrent_vs_sequential) {
  double vz[2], ex[2];
  for (int k = 0; k < 2; k++) {
    cp_sed s;
    sed_small(&s, k ? GRANULA_COUPLE_CONCURRENT : GRANULA_COUPLE_SEQUENTIAL);
    cp_sed_row *rows = NULL;
    int nr = 0;
    ck_assert_int_eq(cp_sed_run(&s, 0.03, 0.005, NULL, 0, &rows, &nr), GRANULA_OK);
    vz[k] = rows[nr - 1].vz;
    ex[k] = 0;
    for (int i = nr / 2; i < nr; i++) ex[k] += rows[i].ex / (nr - nr / 2);
    free(rows);
    cp_sed_free(&s);
  }
  /* the lag of one exchange (8.9e-5 s) against a response time ~0.1 s: a 2% tolerance on the
   * aggregates covers it and the divergence of the (chaotic) grain collisions */
  ck_assert_msg(fabs(vz[1] / vz[0] - 1) < 0.02, "v_z %g vs %g", vz[1], vz[0]);
  ck_assert_msg(fabs(ex[1] / ex[0] - 1) < 0.02, "excess %g vs %g", ex[1], ex[0]);
}
END_TEST

Suite *granula_suite_coupler_validation(void);
Suite *granula_suite_coupler_validation(void) {
  Suite *s = suite_create("coupler_validation");
  TCase *tc = tcase_create("reduced");
  tcase_set_timeout(tc, 300);
  tcase_add_test(tc, fixed_bed_sample_b_reduced);
  tcase_add_test(tc, sedimentation_reduced);
  tcase_add_test(tc, sedimentation_concurrent_vs_sequential);
  suite_add_tcase(s, tc);
  return s;
}
