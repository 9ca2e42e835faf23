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

#include <float.h>

#include "validate/coupler_bed.h"
#include "grid/grid_internal.h" /* the face velocities of the viscous term in momentum_balance */

#define PI_ CP_PI

START_TEST(fixed_bed_sample_b_reduced) {
  cp_bed B;
  ck_assert_int_eq(cp_bed_sample_b(&B, 4, 0.005, 1, 11), GRANULA_OK);
  ck_assert(fabs(B.n - 0.47) < 2e-3);
  const int models[3] = {GRANULA_DRAG_DIFELICE_THESIS, GRANULA_DRAG_DIFELICE, GRANULA_DRAG_ERGUN_WENYU};
  for (int m = 0; m < 3; m++) {
    cp_flow f;
    ck_assert_int_eq(cp_bed_flow(&B, models[m], GRANULA_POROSITY_OVERLAP, 0, 1e-6, 1e-3, 4.0, &f), GRANULA_OK);
    const double k = f.V / 1e-6, kref = cp_bed_k(&B, models[m]);
    printf("sample B, drag %d: k %.5f vs %.5f m/s (%+.4f%%; tolerance 1%%)\n", models[m], k, kref, 100 * (k / kref - 1));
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
  printf("sample B, Ergun/Wen-Yu, Re %.0f: i 8 vs Ergun %.5f (%+.4f%%; tolerance 0.5%%)\n", 1000 * (B.s3 / B.s2) * f.V / 1e-3, ex,
         100 * (8.0 / ex - 1));
  ck_assert_msg(fabs(8.0 / ex - 1) < 0.005, "i 8 vs Ergun %g (V %g)", ex, f.V);
  ck_assert(1000 * (B.s3 / B.s2) * f.V / 1e-3 > 300);
  cp_bed_free(&B);
  /* sample A (D = 2 mm, n = 0.64), 8^3 lattice on 4^3 cells, Re ~ 900 */
  cp_bed A;
  ck_assert_int_eq(cp_bed_lattice(&A, 8, 4), GRANULA_OK);
  ck_assert_int_eq(cp_bed_flow(&A, GRANULA_DRAG_ERGUN_WENYU, GRANULA_POROSITY_OVERLAP, 0, 25.0, 1e-3, 4.0, &f), GRANULA_OK);
  const double ea = cp_ergun(A.n, f.V, 2e-3, 2e-3, 150, 1.75);
  printf("sample A, Ergun/Wen-Yu, Re %.0f: i 25 vs Ergun %.5f (%+.4f%%; tolerance 0.5%%)\n", 1000 * 2e-3 * f.V / 1e-3, ea,
         100 * (25.0 / ea - 1));
  fflush(stdout);
  ck_assert_msg(fabs(25.0 / ea - 1) < 0.005, "A: i 25 vs Ergun %g", ea);
  ck_assert(1000 * 2e-3 * f.V / 1e-3 > 600);
  cp_bed_free(&A);
}
END_TEST

static void sed_small_seed(cp_sed *s, int mode, unsigned long long seed) {
  /* K_n scaled with H (the overlap under the deposit's weight over D unchanged), the DEM step at
   * the thesis run's fraction of sqrt(m_min / K_n), as tests/validate/coupler_sedimentation.c */
  cp_sed_config cf = {0.015, 0.05, 3e7 * 0.05, 0, 100, mode, GRANULA_POROSITY_OVERLAP, seed};
  const double mmin = 2650 * CP_PI / 6 * 1.8e-3 * 1.8e-3 * 1.8e-3, lam = 2e-7 / sqrt(mmin / 3e7);
  cf.dt = floor(lam * sqrt(mmin / cf.kn) * 1e8) / 1e8;
  ck_assert_int_eq(cp_sed_make(s, &cf), GRANULA_OK);
}

static void sed_small(cp_sed *s, int mode) { sed_small_seed(s, mode, 2024); }

/* mean and standard error (sd / sqrt(n)) of n values */
static void mean_se(const double *x, int n, double *m, double *se) {
  double a = 0, b = 0;
  for (int i = 0; i < n; i++) a += x[i] / n;
  for (int i = 0; i < n; i++) b += (x[i] - a) * (x[i] - a);
  *m = a, *se = n > 1 ? sqrt(b / (n - 1) / n) : 0;
}

/* The reduced batch sedimentation pooled over SED_SEEDS independent prisms (seeds 1..6: the
 * initial random sequential addition differs).  One 108-grain prism is a chaotic system: its
 * statistics move by a seed-to-seed standard deviation (measured over seeds 1..11: peak 0.028
 * e0, R^2 0.05, total base stress 0.036, dissipated fraction 0.011, segregation correlation
 * 0.046) with any rounding-level change of the arithmetic, so every check is on the mean over
 * the seeds, whose standard error SE (sd / sqrt(6), printed) each margin is stated against.
 * ~4 s per prism on one core. */
#define SED_SEEDS 6
START_TEST(sedimentation_reduced) {
  double peak[SED_SEEDS], r2[SED_SEEDS], tot[SED_SEEDS], diss[SED_SEEDS], corr[SED_SEEDS];
  double *d[SED_SEEDS], *dr[SED_SEEDS];
  int n[SED_SEEDS];
  for (int k = 0; k < SED_SEEDS; k++) {
    cp_sed s;
    sed_small_seed(&s, GRANULA_COUPLE_SEQUENTIAL, (unsigned long long)(k + 1));
    cp_sed_row *rows = NULL;
    int nr = 0;
    ck_assert_int_eq(cp_sed_run(&s, 0.45, 0.005, NULL, 0, &rows, &nr), GRANULA_OK);
    cp_sed_fit F;
    cp_sed_analyse(rows, nr, s.e0, s.n, &F);
    n[k] = s.n, d[k] = malloc(sizeof(double) * (size_t)s.n), dr[k] = malloc(sizeof(double) * (size_t)s.n);
    ck_assert(d[k] && dr[k]);
    ck_assert_int_eq(cp_sed_rank_change(&s, d[k], dr[k]), GRANULA_OK);
    peak[k] = F.peak / s.e0, r2[k] = F.r2, tot[k] = F.tmean, diss[k] = F.diss, corr[k] = cp_pearson(d[k], dr[k], s.n);
    printf("sedimentation seed %d (%d grains, H %.2f m): peak %.4f e0 (e0 %.4f), R^2 %.4f, total %.4f, dissipated %.4f, "
           "segregation correlation %.4f, t_end %.3f s\n",
           k + 1, s.n, s.H, peak[k], s.e0, r2[k], tot[k], diss[k], corr[k], rows[nr - 1].t);
    fflush(stdout);
    free(rows);
    cp_sed_free(&s);
  }
  double m, se;
  /* 1. peak base excess over the analytic (1-n)(rho_s-rho_f)/rho_f H_s/H: between 0.65 and 0.97.
   * Upper: the thesis's own peak is 0.94 of it at H = 1 m; lower: in this 0.05 m prism the grains
   * deposited during the ~0.05 s acceleration (~20% of them) and the weight still going into
   * momentum lower it (seeds 1..11: 0.72..0.82) */
  mean_se(peak, SED_SEEDS, &m, &se);
  printf("margins (in standard errors of the %d-seed mean):\n  peak %.4f +- %.4f e0: %.1f SE above 0.65, %.1f below 0.97\n",
         SED_SEEDS, m, se, (m - 0.65) / se, (0.97 - m) / se);
  ck_assert_msg(m > 0.65 && m < 0.97, "peak %g of the analytic excess", m);
  /* 2. linear dissipation phase: R^2 of the least-squares line through the smoothed history (5 ms
   * samples over 25 ms) > 0.8; single prisms of 108 grains on 3 x 3 cells give 0.79..0.97 */
  mean_se(r2, SED_SEEDS, &m, &se);
  printf("  R^2 %.4f +- %.4f: %.1f SE above 0.8\n", m, se, (m - 0.8) / se);
  ck_assert_msg(m > 0.8, "dissipation phase not linear: mean R^2 %g", m);
  /* 3. total base stress (u + F/S) over the buoyant weight, mean over t >= t_peak, within 15%:
   * while the deposit forms, the floor also stops the grains' momentum: the total exceeds the
   * weight by ~v_h / (g' T_dep) ~ 10% in this short prism (g' = g (1 - rho_f/rho_s), T_dep ~ 0.3 s) */
  mean_se(tot, SED_SEEDS, &m, &se);
  printf("  total base stress %.4f +- %.4f: %.1f SE inside +-0.15\n", m, se, (0.15 - fabs(m - 1)) / se);
  ck_assert_msg(fabs(m - 1) < 0.15, "total base stress %g of the weight", m);
  /* 4. dissipated fraction of E0 = sum m g z: 0.80 +- 0.05 (thesis ~0.8; for a deposit it is
   * 1 - z_cm,end / z_cm,0, set by the deposit's solid fraction) */
  mean_se(diss, SED_SEEDS, &m, &se);
  printf("  dissipated %.4f +- %.4f: %.1f SE inside 0.80 +- 0.05\n", m, se, (0.05 - fabs(m - 0.8)) / se);
  ck_assert_msg(fabs(m - 0.80) < 0.05, "dissipated fraction %g", m);
  /* 5. segregation: the mean over the seeds of the diameter / height-rank-change correlation must
   * lie below the 0.1% quantile of its null distribution, built by shuffling the diameters among
   * the grains of each prism (4000 permutations; coarse grains do not end lower than fine ones
   * more often than chance).  The null's standard deviation is 1/sqrt(6 x 107) = 0.039, its 0.1%
   * quantile ~ -0.12; seeds 1..11 give -0.24..-0.38 per prism */
  cp_seg_null z;
  ck_assert_int_eq(cp_seg_pooled(SED_SEEDS, n, d, dr, 4000, 0.001, &z), GRANULA_OK);
  mean_se(corr, SED_SEEDS, &m, &se);
  printf("  segregation correlation %.4f +- %.4f (null: mean %.4f, sd %.4f, 0.1%% quantile %.4f; p = %.4f): "
         "%.1f SE below the quantile, %.1f null sd\n",
         z.obs, se, z.null_mean, z.null_sd, z.null_q, z.p, (z.null_q - z.obs) / se, (z.null_mean - z.obs) / z.null_sd);
  fflush(stdout);
  ck_assert(fabs(z.obs - m) < 1e-12);
  /* the permutation null is centred and has the exact spread 1 / sqrt(S (N - 1)) to 5%
   * (4000 permutations: the sd estimate scatters by 1.1%) */
  ck_assert_msg(fabs(z.null_mean) < 0.1 * z.null_sd, "null mean %g", z.null_mean);
  ck_assert_msg(fabs(z.null_sd * sqrt(SED_SEEDS * (n[0] - 1.0)) - 1) < 0.05, "null sd %g", z.null_sd);
  ck_assert_msg(z.obs < z.null_q, "no segregation: pooled correlation %g, null 0.1%% quantile %g", z.obs, z.null_q);
  for (int k = 0; k < SED_SEEDS; k++) free(d[k]), free(dr[k]);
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
    /* the mean vertical velocity of all grains (the mean over the "settling" grains, v_z < -0.02
     * m/s, jumps by ~1/N when one grain crosses that threshold: seed 2024 had 101 vs 99 of them) */
    int64_t np;
    ck_assert_int_eq(granula_particles_count(s.ps, &np), GRANULA_OK);
    ck_assert_int_eq(granula_particles_get(s.ps, GRANULA_P_VELOCITY, 0, np, s.vel), GRANULA_OK);
    vz[k] = 0;
    for (int64_t i = 0; i < np; i++) vz[k] += s.vel[3 * i + 2] / (double)np;
    ex[k] = 0;
    for (int i = nr / 2; i < nr; i++) ex[k] += rows[i].ex / (nr - nr / 2);
    free(rows);
    cp_sed_free(&s);
  }
  /* the lag of one exchange (8.9e-5 s) against a response time ~0.1 s: a 2% tolerance on the
   * aggregates covers it and the divergence of the (chaotic) grain collisions; over seeds 1..7 and
   * 2024 the differences were at most 0.50% (v_z) and 0.49% (excess), typically 0.1% */
  printf("concurrent vs sequential, 30 ms: v_z %+.4f%%, base excess %+.4f%% (tolerance 2%%)\n", 100 * (vz[1] / vz[0] - 1),
         100 * (ex[1] / ex[0] - 1));
  fflush(stdout);
  ck_assert_msg(fabs(vz[1] / vz[0] - 1) < 0.02, "v_z %g vs %g", vz[1], vz[0]);
  ck_assert_msg(fabs(ex[1] / ex[0] - 1) < 0.02, "excess %g vs %g", ex[1], ex[0]);
}
END_TEST

/* ---------------------------------------------------------------- conservation */

/* Momentum of fluid plus particles against the external impulses: gravity and a wall.
 * A fully periodic box (0.02 m, 4^3 cells of 5 mm) of water with 12 grains (D 1.6..2 mm)
 * launched toward a DEM floor wall at z = 4 mm (a wall of the particles only: the fluid has no
 * walls), gravity g = (1.5, -0.8, -9.81) m/s^2 tilted so all three components are tested,
 * friction 0.5 so the wall also takes tangential impulse.  One DEM step per exchange, so the
 * wall impulse is read exactly: velocity Verlet kicks half a step with the force at each end
 * (src/particles/integrate.c), so J = sum dt (F_k-1 + F_k) / 2 with F_k the force the wall
 * exerts at the end of step k (minus granula_particles_wall_force).  m_f = the fluid mass whose
 * weight the grid applies: the whole fluid (GRANULA_GM_MASS: the fluid free-falls through the
 * periodic box and through the grains held on the wall) or none (grid gravity 0: the fluid's
 * weight balanced by a mean pressure gradient, the usual periodic sedimentation set-up).
 *
 * The discrete budget closes exactly (docs/theory-coupling.md Sec. 5 and 9):
 *   P_p(t) + P_f(t) + P_pending - P(0) = (M_p + m_f) g t + J(t) + R_x + R_p + R_v + R_d,
 * every term computed independently of the momenta:
 *   R_x = sum_steps dt V sum_c beta_c (u_c^old - u_c^new), the semi-implicit exchange's
 *         stabilisation -beta_f (u_f^new - u_f^old) on the faces, beta_f = (beta_W + beta_E)/2
 *         (src/grid/momentum.c, coupled mode), whose face sum on periodic axes is exactly this
 *         sum over the cell-centred velocities (the mean of the two faces) of granula_grid_get.
 *         It vanishes wherever u is steady and does not accumulate (by parts it is
 *         dt V sum_c [beta^1 u^0 - beta^N u^N + sum_k<N (beta^k+1 - beta^k) u^k], beta^k of step k);
 *   R_p = dt sum_p (F_ext,p(0) - F_ext,p(t)): the pressure force -V_p grad p of the next interval,
 *         which the fluid has already received (its -n_f grad p on the faces and the particles'
 *         -(1 - n_c) grad p of the same time level sum to sum_f (p_E - p_W) = 0);
 *   R_v = sum_steps dt V sum_f n_f mu lap(u)_f: the fluid's viscous term n mu lap u (Zhao thesis
 *         Eq. 3.42) is not in divergence form where n varies; the particle model (Eq. 3.9: drag and
 *         -V_p grad p) takes no viscous share (the face velocities are read from grid_internal.h);
 *   R_d = sum_steps sum_p [m_p dv_p - c_p (u_p dt - dx_p) - F_ext,p dt - m_p g dt] - dJ: the DEM's
 *         exact drag relaxation kicks the contact forces with (1 - e^-x)/x, x = c dt/(2m), instead
 *         of 1, so during impacts the displacement-based impulse c (u dt - dx) that the coupler
 *         hands the fluid differs slightly from the grain's momentum change (src/particles).
 * Before the fix of the exchange term (the coupler added beta_c u_c^old in the cells while the
 * grid took beta_f = n_f^2 (beta_W/n_W^2 + beta_E/n_E^2)/2 implicitly) the budget had a further
 * term ~ sum (beta_mean - beta_f) u, 3% of the exchanged impulse with the fluid weight on.
 * Tolerance of the closure: rounding, 2000 eps S, S = |P_f| + |P_p| + (M_p + m_f)|g| t + |J| +
 * sum |R| (every momentum and every R is updated in <= 2000 steps, each rounding at most ~eps of
 * S; measured <= 1.8e-13 S = 0.4 of it), plus 1e-9 |I_fp| for the PISO splitting error (the last
 * corrector leaves the neighbour values one iterate behind, docs/theory-fluid.md Sec. 2), which
 * arises when the fluid starts moving (measured 4e-11 |I_fp| at 2 ms, then constant).  I_fp is
 * the exchanged impulse, the particles' momentum change less gravity and wall (what a lost fluid
 * reaction would leave in the balance).  The tolerance is > 2000 times below the smallest R
 * (R_d ~ 2e-6 |I_fp|): leaving out any term of the budget fails the check.  Returns, over 10
 * checkpoints and the three components, the worst |closure| / tolerance, the worst |residual|
 * (without the four R) over |I_fp| and over M_p |g| t, the largest |R| of each kind over |I_fp|,
 * and the smallest |I_fp| / tolerance. */
typedef struct {
  double closure, raw, rg, rx, rp, rv, rd, ifp_over_tol;
} mbal;

static void momentum_balance(int mode, int fluid_weight, mbal *out) {
  granula_ctx *ctx = gr_ctx();
  granula_particles *ps;
  granula_grid *g;
  granula_coupler *c;
  int mat, wall;
  const int64_t nc[3] = {4, 4, 4};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.02, 0.02, 0.02}, g3[3] = {1.5, -0.8, -9.81}, g0[3] = {0, 0, 0};
  const double dt = 1e-5, vcell = 0.005 * 0.005 * 0.005, L = 0.02;
  const int per[3] = {1, 1, 1}, NP = 12, NC = 64;
  GR_OK(ctx, granula_particles_create(ctx, &ps));
  GR_OK(ctx, granula_particles_add_material(ps, &mat));
  GR_OK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, 2650));
  /* soft contacts: sqrt(m_min / K_n) = 7.5e-5 s, dt = 0.13 of it */
  GR_OK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 1e3));
  GR_OK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_KS, 0.9e3));
  GR_OK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_FRICTION, 0.5));
  GR_OK(ctx, granula_particles_set_timestep(ps, dt));
  GR_OK(ctx, granula_particles_set_gravity(ps, g3));
  GR_OK(ctx, granula_particles_set_box(ps, lo, hi, per));
  const double wp[3] = {0, 0, 0.004}, wn[3] = {0, 0, 1};
  GR_OK(ctx, granula_particles_add_wall(ps, wp, wn, mat, &wall));
  GR_OK(ctx, granula_grid_create(ctx, nc, lo, hi, &g));
  GR_OK(ctx, granula_grid_set_fluid(g, 1000, 1e-3));
  GR_OK(ctx, granula_grid_set_gravity(g, fluid_weight ? g3 : g0));
  for (int f = 0; f < 6; f++) GR_OK(ctx, granula_grid_set_bc(g, f, GRANULA_BC_PERIODIC, NULL));
  double pos[3 * 12], vel[3 * 12], rad[12], mass[12], mp = 0;
  int mats[12];
  for (int p = 0; p < NP; p++) {
    pos[3 * p] = 0.0025 + 0.005 * (p % 4) + 0.0007 * p;
    pos[3 * p + 1] = 0.004 + 0.012 * ((p / 4) % 2) + 0.0003 * p;
    pos[3 * p + 2] = 0.0055 + 0.004 * (p / 8) + 0.0002 * (p % 3);
    vel[3 * p] = 0.03 * (1 + p % 3), vel[3 * p + 1] = -0.02 * (p % 2), vel[3 * p + 2] = -0.05 - 0.01 * (p % 4);
    rad[p] = 0.8e-3 + 0.05e-3 * (p % 5), mats[p] = mat;
    mass[p] = 2650 * 4.0 / 3.0 * PI_ * rad[p] * rad[p] * rad[p];
    mp += mass[p];
  }
  GR_OK(ctx, granula_particles_add(ps, (size_t)NP, pos, vel, rad, mats, NULL));
  GR_OK(ctx, granula_coupler_create(ctx, ps, g, &c));
  GR_OK(ctx, granula_coupler_set_substeps(c, 1));
  GR_OK(ctx, granula_coupler_set_mode(c, mode));
  double p0[3], f0[3], mf, uo[3 * 64], un[3 * 64], be[64];
  GR_OK(ctx, granula_coupler_update(c));
  GR_OK(ctx, granula_particles_measure(ps, GRANULA_M_MOMENTUM, p0));
  GR_OK(ctx, granula_grid_measure(g, GRANULA_GM_MOMENTUM, f0));
  GR_OK(ctx, granula_grid_measure(g, GRANULA_GM_MASS, &mf));
  if (!fluid_weight) mf = 0;
  /* per-particle state before a step: drag coefficient, drag velocity, position, velocity, F_ext */
  double cb[12], ub[36], xb[36], vb[36], fb[36], xa[36], va[36], fe0[3] = {0, 0, 0};
  GR_OK(ctx, granula_particles_get(ps, GRANULA_P_EXTERNAL_FORCE, 0, NP, fb));
  for (int p = 0; p < NP; p++)
    for (int d = 0; d < 3; d++) fe0[d] += fb[3 * p + d];
  double J[3] = {0, 0, 0}, fprev[3] = {0, 0, 0}, Rx[3] = {0, 0, 0}, Rv[3] = {0, 0, 0}, Rd[3] = {0, 0, 0}, t = 0;
  memset(out, 0, sizeof *out);
  out->ifp_over_tol = 1e300;
  GR_OK(ctx, granula_grid_get(g, GRANULA_G_VELOCITY, uo));
  const int nsteps = 2000;
  for (int k = 1; k <= nsteps; k++) {
    GR_OK(ctx, granula_particles_get(ps, GRANULA_P_DRAG_COEFF, 0, NP, cb));
    GR_OK(ctx, granula_particles_get(ps, GRANULA_P_DRAG_VELOCITY, 0, NP, ub));
    GR_OK(ctx, granula_particles_get(ps, GRANULA_P_POSITION, 0, NP, xb));
    GR_OK(ctx, granula_particles_get(ps, GRANULA_P_VELOCITY, 0, NP, vb));
    GR_OK(ctx, granula_particles_get(ps, GRANULA_P_EXTERNAL_FORCE, 0, NP, fb));
    GR_OK(ctx, granula_coupler_step(c, 1));
    double fw[3];
    GR_OK(ctx, granula_particles_wall_force(ps, wall, fw));
    GR_OK(ctx, granula_particles_get(ps, GRANULA_P_POSITION, 0, NP, xa));
    GR_OK(ctx, granula_particles_get(ps, GRANULA_P_VELOCITY, 0, NP, va));
    for (int d = 0; d < 3; d++) {
      double dj = -0.5 * dt * (fw[d] + fprev[d]), rd = -dj;
      for (int p = 0; p < NP; p++) {
        double dx = xa[3 * p + d] - xb[3 * p + d];
        dx -= L * floor(dx / L + 0.5); /* a crossing of the periodic face */
        rd += mass[p] * (va[3 * p + d] - vb[3 * p + d]) - cb[p] * (ub[3 * p + d] * dt - dx) - fb[3 * p + d] * dt -
              mass[p] * g3[d] * dt;
      }
      Rd[d] += rd;
      J[d] += dj, fprev[d] = fw[d];
    }
    t += dt;
    GR_OK(ctx, granula_grid_get(g, GRANULA_G_VELOCITY, un));
    GR_OK(ctx, granula_grid_get(g, GRANULA_G_EXCHANGE, be));
    for (int d = 0; d < 3; d++)
      for (int q = 0; q < NC; q++) Rx[d] += dt * vcell * be[q] * (uo[3 * q + d] - un[3 * q + d]);
    memcpy(uo, un, sizeof un);
    /* the grid's laminar viscous force n_f mu lap(u) on every (periodic: interior) face */
    for (int d = 0; d < 3; d++)
      for (int64_t kk = 1; kk <= nc[2]; kk++)
        for (int64_t jj = 1; jj <= nc[1]; jj++)
          for (int64_t ii = 1; ii <= nc[0]; ii++) {
            const int64_t q = grid_idx(g, ii, jj, kk);
            const double *u = g->u[d], nf = 0.5 * (g->por[q] + g->por[q - g->s[d]]);
            double lap = 0;
            for (int e = 0; e < 3; e++) lap += (u[q + g->s[e]] + u[q - g->s[e]] - 2 * u[q]) / (g->h[e] * g->h[e]);
            Rv[d] += dt * vcell * nf * g->mu * lap;
          }
    if (k % (nsteps / 10)) continue;
    double p1[3], f1[3], pend[3], fe1[3] = {0, 0, 0};
    GR_OK(ctx, granula_particles_measure(ps, GRANULA_M_MOMENTUM, p1));
    GR_OK(ctx, granula_grid_measure(g, GRANULA_GM_MOMENTUM, f1));
    GR_OK(ctx, granula_coupler_diagnostics(c, GRANULA_CDIAG_PENDING_MOMENTUM, pend));
    GR_OK(ctx, granula_particles_get(ps, GRANULA_P_EXTERNAL_FORCE, 0, NP, fb));
    for (int p = 0; p < NP; p++)
      for (int d = 0; d < 3; d++) fe1[d] += fb[3 * p + d];
    double ifp = 0; /* |I_fp|, what the fluid gave the particles */
    for (int d = 0; d < 3; d++) ifp += (p1[d] - p0[d] - mp * g3[d] * t - J[d]) * (p1[d] - p0[d] - mp * g3[d] * t - J[d]);
    ifp = sqrt(ifp);
    for (int d = 0; d < 3; d++) {
      const double res = p1[d] + f1[d] + pend[d] - p0[d] - f0[d] - (mp + mf) * g3[d] * t - J[d];
      const double rp = dt * (fe0[d] - fe1[d]);
      const double S = fabs(f1[d]) + fabs(p1[d]) + (mp + mf) * 9.81 * t + fabs(J[d]) + fabs(Rx[d]) + fabs(rp) +
                       fabs(Rv[d]) + fabs(Rd[d]);
      const double tol = nsteps * DBL_EPSILON * S + 1e-9 * ifp;
      out->closure = fmax(out->closure, fabs(res - Rx[d] - rp - Rv[d] - Rd[d]) / tol);
      out->raw = fmax(out->raw, fabs(res) / ifp), out->rg = fmax(out->rg, fabs(res) / (mp * 9.81 * t));
      out->rx = fmax(out->rx, fabs(Rx[d]) / ifp), out->rp = fmax(out->rp, fabs(rp) / ifp);
      out->rv = fmax(out->rv, fabs(Rv[d]) / ifp), out->rd = fmax(out->rd, fabs(Rd[d]) / ifp);
      out->ifp_over_tol = fmin(out->ifp_over_tol, ifp / tol);
    }
  }
  double j2[3] = {J[0], J[1], J[2]};
  /* the wall really took impulse: ~0.9 M_p g t normal to it by the end, and tangential friction */
  ck_assert(j2[2] > 0.01 * mp * 9.81 * t && fabs(j2[0]) > 1e-3 * mp * 9.81 * t);
  granula_coupler_destroy(c);
  granula_grid_destroy(g);
  granula_particles_destroy(ps);
  ck_assert_int_eq(granula_ctx_destroy(ctx), GRANULA_OK);
}

START_TEST(momentum_balance_gravity_wall) {
  static const char *name[3] = {"weightless fluid, sequential", "weightless fluid, concurrent",
                                "fluid weight on (free fall through the held grains), sequential"};
  for (int m = 0; m < 3; m++) {
    mbal b;
    momentum_balance(m == 1 ? GRANULA_COUPLE_CONCURRENT : GRANULA_COUPLE_SEQUENTIAL, m == 2, &b);
    printf("momentum balance, %s: closure %.3g of its tolerance; residual %.3g of the exchanged impulse |I_fp| (%.3g "
           "of M_p g t), the terms: exchange lag %.3g, pressure lag %.3g, viscous %.3g, DEM relaxation %.3g; |I_fp| "
           "%.3g tolerances\n",
           name[m], b.closure, b.raw, b.rg, b.rx, b.rp, b.rv, b.rd, b.ifp_over_tol);
    fflush(stdout);
    ck_assert_msg(b.closure <= 1, "%s: momentum budget off by %g of its rounding tolerance", name[m], b.closure);
    /* a lost or doubled fluid reaction would leave I_fp in the residual: the test sees it */
    ck_assert_msg(b.ifp_over_tol > 1e3, "%s: exchanged impulse only %g of the tolerance", name[m], b.ifp_over_tol);
  }
}
END_TEST

/* Fluid mass with moving porosity, a real balance: a sedimentation prism (0.015 x 0.015 x 0.05 m,
 * 108 grains, open top) for 400 exchanges; 5 grains are removed at exchange 100 and 5 added at
 * exchange 200 (random free places), so sum rho n V jumps by +-rho V_grains and the fluid must
 * flow in or out through the open top within that fluid step.  Per exchange the change of
 * GRANULA_GM_MASS plus dt_f times the outward top flux must vanish (the pressure solve's
 * continuity, dn/dt + div(n u) = 0 summed over the cells); tolerance: the grid's reported
 * per-cell continuity residual summed over the cells, plus rounding (1e-14 of the mass).
 * The total change must equal rho (V_removed - V_added) to 1e-12 of the mass. */
START_TEST(fluid_mass_balance_moving_porosity) {
  cp_sed s;
  sed_small_seed(&s, GRANULA_COUPLE_SEQUENTIAL, 7);
  granula_ctx *ctx = s.ctx;
  double dts;
  GR_OK(ctx, granula_particles_get_timestep(s.ps, &dts));
  const double dtf = 100 * dts;
  double m0, mprev, worst = 0, vrem = 0, vadd = 0, wdiv = 0;
  GR_OK(ctx, granula_coupler_update(s.c));
  GR_OK(ctx, granula_grid_measure(s.g, GRANULA_GM_MASS, &m0));
  mprev = m0;
  for (int k = 1; k <= 400; k++) {
    if (k == 100) {
      int64_t ids[5];
      double r;
      for (int q = 0; q < 5; q++) {
        ids[q] = 10 + 17 * q;
        GR_OK(ctx, granula_particles_get(s.ps, GRANULA_P_RADIUS, ids[q], 1, &r)); /* ranks = ids before any removal */
        vrem += 4.0 / 3.0 * PI_ * r * r * r;
      }
      GR_OK(ctx, granula_particles_remove(s.ps, 5, ids));
    }
    if (k == 200) {
      int64_t np;
      GR_OK(ctx, granula_particles_count(s.ps, &np));
      GR_OK(ctx, granula_particles_get(s.ps, GRANULA_P_POSITION, 0, np, s.pos));
      GR_OK(ctx, granula_particles_get(s.ps, GRANULA_P_RADIUS, 0, np, s.rad));
      unsigned long long sd = 99;
      double xyz[15], rr[5];
      int mats[5] = {0, 0, 0, 0, 0}, got = 0;
      while (got < 5) { /* random sequential addition clear of every grain by 0.2 mm */
        const double r = 0.9e-3 + 0.1e-3 * got, x = s.W * cp_urand(&sd), y = s.W * cp_urand(&sd), z = 0.01 + 0.035 * cp_urand(&sd);
        int ok = 1;
        for (int64_t q = 0; q < np + got && ok; q++) {
          const double *o = q < np ? &s.pos[3 * q] : &xyz[3 * (q - np)], ro = q < np ? s.rad[q] : rr[q - np];
          double dx = x - o[0], dy = y - o[1], dz = z - o[2];
          dx -= s.W * floor(dx / s.W + 0.5), dy -= s.W * floor(dy / s.W + 0.5);
          if (dx * dx + dy * dy + dz * dz < (r + ro + 2e-4) * (r + ro + 2e-4)) ok = 0;
        }
        if (ok) xyz[3 * got] = x, xyz[3 * got + 1] = y, xyz[3 * got + 2] = z, rr[got] = r, vadd += 4.0 / 3.0 * PI_ * r * r * r, got++;
      }
      GR_OK(ctx, granula_particles_add(s.ps, 5, xyz, NULL, rr, mats, NULL));
    }
    GR_OK(ctx, granula_coupler_step(s.c, 1));
    double m1, fo, div;
    GR_OK(ctx, granula_grid_measure(s.g, GRANULA_GM_MASS, &m1));
    GR_OK(ctx, granula_grid_boundary_flux(s.g, 5, &fo));
    GR_OK(ctx, granula_grid_measure(s.g, GRANULA_GM_DIVERGENCE, &div));
    /* bound: the grid's own largest per-cell continuity residual |div(n u) + dn/dt| dt (a fraction
     * of a cell's volume) summed over the cells, i.e. times rho V_box, plus the rounding of the two
     * sums (cell masses ~5e-5 kg, fluxes of 9 faces): 1e-14 of the mass */
    const double res = m1 - mprev + dtf * fo, tol = 1000 * s.W * s.W * s.H * div + 1e-14 * m0;
    worst = fmax(worst, fabs(res) / tol), wdiv = fmax(wdiv, div);
    ck_assert_msg(fabs(res) <= tol, "exchange %d: mass change %g + outflow %g = %g", k, m1 - mprev, dtf * fo, res);
    if (k == 100 || k == 200) /* the jump really went through the top in that step */
      ck_assert_msg(fabs(m1 - mprev - 1000 * (k == 100 ? vrem : -vadd)) < 1e-12 * m0, "exchange %d: jump %g", k, m1 - mprev);
    mprev = m1;
  }
  printf("fluid mass balance: worst per-exchange residual %.3g of its tolerance, total change %.6e kg vs rho (V_rem - "
         "V_add) %.6e kg, max |div(n u) + dn/dt| dt %.2g\n",
         worst, mprev - m0, 1000 * (vrem - vadd), wdiv);
  fflush(stdout);
  ck_assert(fabs(mprev - m0 - 1000 * (vrem - vadd)) < 1e-12 * m0);
  /* the grid's own continuity residual (relative to 1 per step); the pressure solve's 1e-9 */
  ck_assert_msg(wdiv < 1e-9, "continuity residual %g", wdiv);
  cp_sed_free(&s);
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
  TCase *cons = tcase_create("conservation");
  tcase_set_timeout(cons, 120);
  tcase_add_test(cons, momentum_balance_gravity_wall);
  tcase_add_test(cons, fluid_mass_balance_moving_porosity);
  suite_add_tcase(s, cons);
  return s;
}
