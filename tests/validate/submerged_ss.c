/* Submerged column collapse against the dry one at the same aspect ratio, by
 * the same program (Zhao thesis Ch. 7.4-7.5, Appendix C SS2 vs SD2, a = 3.3):
 * the submerged runout is shorter, the deposit height nearly the same
 * (Fig. 7-6), and the excess pore pressure stays small, 0.04 p0 at most
 * (Ch. 7.5.4, Fig. 7-18), p0 = (1 - n)(rho_s - rho_f) g H_i; the effective
 * stress at the base before release is close to p0 (Fig. 7-21: 0.92).
 * SS1 (the same set-up over the aspect ratio, Fig. 7-6) at a = 1 and 6.
 * Reduced size: see the vr_text below.
 *
 * Usage: submerged_ss [seed]; environment (all optional):
 *   SS_CASE      all (default: SS2 and SS1) | ss2 | ss1 | study (one submerged SS2 run, no dry one,
 *                with the variant below; its rows go to <out>/submerged_ss_study_<tag>.tsv)
 *   SS_CELLS     fluid cells across the slice (1: h = W = 5.4 D10)
 *   SS_SUBSTEPS  DEM steps per exchange = fluid step / DEM step (100: 1e-5 s)
 *   SS_SMOOTH    porosity smoothing length in units of the SS_CELLS = 1 cell (0.5)
 *   SS_TMAX      end of the submerged run, T = t (g/H0)^(1/2) (14)
 *   SS_DT        DEM step, s (1e-7)
 *   SS_SEED      the seed (instead of the argument)
 *   SS_L0        study: the column width, mm (21.6; the thesis's SS2 column is 50)
 *   SS_DRAG      study: the drag model GRANULA_DRAG_* (3, the thesis's Di Felice; 4: Di Felice (1994),
 *                5: Ergun / Wen-Yu), i.e. the bed's permeability at the same grains
 *   SS_MU        study: the fluid viscosity, Pa s (0.01: Re = 85, Eq. 7.4; 0.1: Re = 8.5)
 * The prepared dry column is cached in <out>/submerged_ss_prep_<seed>_<L0>_<a>.chk (the study runs
 * of one seed share it; delete it after changing the preparation). */
#include "report.h"
#include "submerged_common.h"

static double env_d(const char *k, double dflt) {
  const char *v = getenv(k);
  return v && *v ? atof(v) : dflt;
}

static char prep_path[8][512];

static sm_params ss_params(int fluid, uint64_t seed, const char *csv, double a, double L0, int slot) {
  sm_params P;
  memset(&P, 0, sizeof P);
  P.name = fluid ? "SS submerged" : "SD dry";
  P.psd_table = 1, P.dscale = 2e-3;                     /* thesis sand, D10 = 2 mm */
  P.rho_s = 2650, P.kn = 3e7, P.ks = 2.7e7, P.theta_deg = 30, P.beta = 1, P.eta = 0.1;
  P.g = 981;                                            /* Appendix C: 100 g (ERRATA 8) */
  P.ny_pitch = 3;                                       /* W = 3 dmax = 10.8 mm, plane strain */
  P.L0 = L0;                                            /* SS2: 2 cells of h = W: 21.6 mm */
  P.a = a, P.xmax_factor = a > 4 ? 12 : 8, P.seed = seed;
  P.dt = env_d("SS_DT", 1e-7), P.dt_prep = 2.5e-7;      /* thesis DEM step; the damped preparation coarser */
  P.fluid = fluid, P.rho_f = 1000, P.mu = 0.01, P.cg = 1; /* SS: Re = 85 (Eq. 7.4) */
  P.substeps = (int)env_d("SS_SUBSTEPS", 100);          /* fluid step 1e-5 s as the thesis */
  P.cells_y = (int)env_d("SS_CELLS", 1), P.depth_factor = 1.3;
  P.smoothing = env_d("SS_SMOOTH", 0.5) * P.cells_y;    /* in units of the cell: the same length in metres */
  P.T_min = 4, P.T_max = fluid ? env_d("SS_TMAX", 14) : 10, P.T_sample = 0.1;
  P.csv = csv, P.verbose = 1;
  /* the prepared column does not depend on the fluid: one cache per seed and geometry */
  snprintf(prep_path[slot], sizeof prep_path[slot], "%s/submerged_ss_prep_%llu_%.4g_%.3g.chk", vr_outdir(),
           (unsigned long long)seed, 1e3 * L0, a);
  P.prep_cache = prep_path[slot];
  return P;
}

/* the time- and space-resolved excess pore pressure rows of one submerged run */

/* The grains' speed relative to the water against the terminal speed of each grain alone (thesis Fig. 7-17: in
 * SS2 the relative speeds stay below half of the single-grain settling speed, which the thesis gives as the
 * reason the small columns cannot build a large excess pore pressure, Ch. 7.5.3). */
static void ss_slip_row(vr_report *r, const char *E, const sm_result *S) {
  char a[160], n[600];
  snprintf(a, sizeof a, "99th percentile %.2f (at T = %.1f), largest grain %.2f; up to %.1f%% of the grains above 0.5",
           S->slip_p99, S->slip_p99T, S->slip_max, 100 * S->slip_frac);
  snprintf(n, sizeof n,
           "|v - u| of each free grain (u: the fluid velocity the coupler interpolates to its centre) over the terminal "
           "speed of the same grain settling alone in the fluid (drag of Eqs. 3.13-3.15 as the coupler, the balance of "
           "Eq. 6.20; %.3f m/s for a D10 grain at g = 981), at every 0.1 T sample after release; the 99th percentile over "
           "the grains, its largest over the samples. Pass if <= 0.5: the thesis colours each of ~10^4 grains, so its "
           "top 1%% cannot be read off the figure",
           S->slip_wt10);
  vr_row(r, E, "grain-fluid relative speed / single-grain terminal speed", a, "< 0.5 (Fig. 7-17)", "—", "—", S->wall,
         S->slip_p99 <= 0.5 ? VR_PASS : VR_FAIL, n);
  snprintf(a, sizeof a, "%.2f (%.2f m/s at T = %.1f)", S->vmax / S->slip_wt10, S->vmax, S->vmaxT);
  vr_row(r, E, "largest grain speed / terminal speed of a D10 grain", a, "up to 2.0 (Ch. 7.5.1, Fig. 7-15)", "—", "—",
         S->wall, VR_INFO,
         "|v| of the fastest free grain at the 0.1 T samples after release, over w_t of a D10 grain (as the thesis "
         "normalises, Eq. 6.21). The thesis quotes v0 = 0.28 m/s, the terminal speed of a D10 grain in water at 1 g "
         "(Ch. 6.2.1); at SS2's 100 g and 0.01 Pa s (the same Re, velocities 10 times larger) it is the w_t here");
}

/* The thesis's reading of Fig. 7-17 (relative speeds below half the single-grain terminal speed, so no grain
 * settles steadily and the excess stays small, Ch. 7.5.3) against hindered settling: the relative speed at which
 * the water carries a D10 grain's whole buoyant weight in a suspension of porosity n (sm_settling), over w_t. */
static void ss_hindered_row(vr_report *r, const char *E, const sm_result *S, const sm_params *P) {
  const double nn[3] = {0.45, 0.5, 0.6};
  double w[3] = {0, 0, 0};
  for (int k = 0; k < 3; k++)
    if (sm_settling(P->rho_s, P->rho_f, P->mu, P->g, P->dscale, nn[k], &w[k])) return; /* dscale: D10 */
  char a[96];
  snprintf(a, sizeof a, "%.2f / %.2f / %.2f", w[0] / S->slip_wt10, w[1] / S->slip_wt10, w[2] / S->slip_wt10);
  vr_row(r, E, "relative speed that puts a D10 grain's whole weight on the water, n = 0.45 / 0.5 / 0.6, over w_t", a,
         "not steady settling below 0.5 (Ch. 7.5.3)", "—", "—", 0.0, VR_INFO,
         "settling speed in a uniform suspension of porosity n under the coupler's drag (Eqs. 3.13-3.15): the drag "
         "carries n of the buoyant weight, the excess-pressure gradient the rest. Below 0.5: inside the mass "
         "(n <= 0.6) a grain slower than half of w_t already hands its whole weight to the water, so the thesis's "
         "bound on the relative speeds (Fig. 7-17) does not bound the excess pressure");
}

static void pressure_rows(vr_report *r, const char *E, const char *tag, const sm_result *S, const sm_params *P) {
  char q[160], a[128], n[600];
  snprintf(q, sizeof q, "%sexcess u_e/p0 max / min, every exchange, cells with grains", tag);
  snprintf(a, sizeof a, "%+.3f / %+.3f", S->ex_max, S->ex_min);
  snprintf(n, sizeof n,
           "all %lld fluid steps (dt_f = %.2g s); max at T = %.2f, x = %.2f L0, z = %.2f H0, cell n = %.2f; min at T = "
           "%.2f, x = %.2f L0, z = %.2f H0, n = %.2f",
           (long long)S->nexch, P->dt * P->substeps, S->at_max[0], S->at_max[1], S->at_max[2], S->at_max[3],
           S->at_min[0], S->at_min[1], S->at_min[2], S->at_min[3]);
  vr_row(r, E, q, a, "≤ 0.04 (Fig. 7-18)", "—", "—", S->wall, VR_INFO, n);
  snprintf(q, sizeof q, "%sexcess u_e/p0 max / min, every exchange, interior cells", tag);
  snprintf(a, sizeof a, "%+.3f / %+.3f", S->exi_max, S->exi_min);
  vr_row(r, E, q, a, "≤ 0.04 (Fig. 7-18)", "—", "—", S->wall, VR_INFO,
         "cells of porosity <= 0.6, inside the soil mass (Ch. 7.5.4: the pressure reflects the deformation only there)");
  snprintf(q, sizeof q, "%sexcess u_e/p0 max / min, field averaged over each 0.1 T", tag);
  snprintf(a, sizeof a, "%+.3f / %+.3f (interior %+.3f / %+.3f)", S->avg_max, S->avg_min, S->avgi_max, S->avgi_min);
  snprintf(n, sizeof n, "mean of the %lld fluid steps of each sampling interval, cell by cell; cells with grains (interval-mean porosity <= 0.9) and interior",
           (long long)(S->nexch / (S->T_end / 0.1 > 1 ? (int64_t)(S->T_end / 0.1 + 0.5) : 1)));
  vr_row(r, E, q, a, "≤ 0.04 (Fig. 7-18)", "—", "—", S->wall, VR_INFO, n);
  snprintf(q, sizeof q, "%sexcess u_e/p0 max / min at the snapshots T = 1, 2, 3, ...", tag);
  snprintf(a, sizeof a, "%+.3f / %+.3f (%.0f%% of the 0.1 T instants exceed 0.04)", S->snap_max, S->snap_min,
           100 * S->frac_over);
  vr_row(r, E, q, a, "≤ 0.04 (Fig. 7-18)", "—", "—", S->wall, VR_INFO,
         "cells with grains; a sampling as coarse as the thesis's handful of snapshots (Fig. 7-18)");
  snprintf(q, sizeof q, "%sload the water carries: share of the free grains' buoyant weight, largest 0.1 T mean", tag);
  snprintf(a, sizeof a, "%.3f (T = %.1f); footprint %.3f p0 against base-row excess %.3f p0", S->wl_all, S->wl_allT,
           S->wl_col, S->wl_base);
  snprintf(n, sizeof n,
           "sum over the free grains of the vertical fluid force beyond the hydrostatic buoyancy rho_f V g (drag and "
           "excess-pressure gradient, Eq. 6.24) over their buoyant weight, every exchange, averaged over each 0.1 T; "
           "footprint: the same force on the grains above x < L0 per footprint area / p0 (T = %.1f), next to the mean "
           "excess of the bottom row under the column (T = %.1f; they differ by up to %.3f p0 over the intervals: the "
           "water spreads the load sideways)",
           S->wl_colT, S->wl_baseT, S->wl_diff);
  vr_row(r, E, q, a, "—", "—", "—", S->wall, VR_INFO, n);
  snprintf(q, sizeof q, "%shydrostatic reference: largest |u_e|/p0 at release", tag);
  snprintf(a, sizeof a, "%.4f", S->ref0);
  vr_row(r, E, q, a, "0 (Fig. 7-18, T = 0)", "—", "—", S->wall, S->ref0 <= 0.01 ? VR_PASS : VR_FAIL,
         "cells with grains, column at rest after the immersion; p_h = rho_f g (z_top - z) of the open top; pass if <= 0.01 p0");
}

static void ss2_case(vr_report *rp, uint64_t seed) {
  const char *E = "Submerged column collapse (Ch. 7.4-7.5, SS2 against SD2)";
  char pd[512], pw[512];
  snprintf(pd, sizeof pd, "%s/submerged_ss_dry.dat", vr_outdir());
  snprintf(pw, sizeof pw, "%s/submerged_ss_wet.dat", vr_outdir());
  sm_params Pd = ss_params(0, seed, pd, 3.3, 0.0216, 0), Pw = ss_params(1, seed, pw, 3.3, 0.0216, 0);
  sm_result D, S;
  if (sm_run(&Pd, &D) || sm_run(&Pw, &S)) {
    vr_row(rp, E, "run", "failed", "—", "—", "—", D.wall + S.wall, VR_FAIL, "a stepping call failed (stderr)");
    return;
  }
  /* plot data: block 0 dry, block 1 submerged */
  sm_join_blocks("submerged_ss", pd, pw);

  vr_text(rp, E,
          "One column, prepared by deposition (dense, n0 = %.3f measured in its interior against the thesis's 0.43), "
          "collapsed once in air and once in water by the same program (tests/validate/submerged_common.h). "
          "Kept from SS2/SD2 (Appendix C): the thesis sand (D10 = 2 mm, by mass), rho_s = 2650, K_n = 3e7 N/m, "
          "K_s = 2.7e7 N/m, tan 30, beta = 1, eta = 0.1, undamped contacts, g = 981 m/s^2, DEM step 1e-7 s, fluid "
          "1000 kg/m^3 and 0.01 Pa s, fluid step 1e-5 s (coupling interval 100), a = 3.3, slip side walls, no-slip "
          "floor, open top, y periodic. Hence [rho] = 2.65, Re = %.1f (Eq. 7.4; thesis 85), a, n, theta, beta, eta "
          "are the thesis's. Reduced: the column L0 = %.1f mm instead of 50 mm (H0 = %.1f mm), so [S] = H0/D10 = %.0f "
          "instead of 82 and [eps] = %.2g instead of 1e-5 (Eq. 7.5; the thesis's own SS1 runs span 3e-6 to 3e-5 and "
          "its Fig. 7-13 finds the deposit insensitive to [eps]); the slice is W = %.1f mm (3 largest grains) "
          "instead of the thesis's wider prism (plane strain either way); %lld grains (+ %lld fixed floor grains) "
          "instead of ~10^4. [S] is the group this reduction does not keep: the thesis finds the submerged mobility "
          "growing with [S] (Fig. 7-8), so our runouts are expected lower than its curves at the same a. Fluid "
          "cells are cubes of h = W = %.1f mm = %.1f D10 (%lld x %lld x %lld), the thesis's converged mesh ratio "
          "(Fig. 6-9: D_mesh/D >= 5), i.e. only 2 cells across the column, with the exact-overlap porosity "
          "smoothed over 0.5 h; the fluid starts hydrostatic and every grain (the floor grains, the largest 15%% of "
          "the size range, included) exists before it. The probe is the bottom row of cells under the initial column; the extremes are "
          "also taken over every cell holding grains (porosity <= 0.9). Seed %llu.",
          S.n0, S.re_micro, 1e3 * S.H0 / Pw.a, 1e3 * S.H0, S.S, S.eps_char, 1e3 * S.W, (long long)S.ngrains,
          (long long)S.nfloor, 1e3 * S.h, S.h / 2e-3, (long long)S.ncells[0], (long long)S.ncells[1],
          (long long)S.ncells[2], (unsigned long long)seed);
  char a[64], b[64], e[64];
  double ratio = S.runout / D.runout;
  snprintf(a, sizeof a, "%.2f (%.2f / %.2f)", ratio, S.runout, D.runout);
  vr_row(rp, E, "runout submerged / dry, (L_f-L0)/L0", a, "< 1 (Fig. 7-6)", "—", "—", D.wall + S.wall,
         ratio < 1 ? VR_PASS : VR_FAIL, "pass if < 1");
  double hr = S.height / D.height;
  snprintf(a, sizeof a, "%.2f (%.2f / %.2f)", hr, S.height, D.height);
  vr_row(rp, E, "deposit height submerged / dry, H_f/L0", a, "≈ 1 (Fig. 7-6)", "—", vr_relerr(e, sizeof e, hr, 1.0),
         D.wall + S.wall, fabs(hr - 1) <= 0.2 ? VR_PASS : VR_FAIL, "pass within 20% (deposit surface from contact points)");
  ss_slip_row(rp, E, &S);
  ss_hindered_row(rp, E, &S, &Pw);
  double um = fmax(fabs(S.mass_max), fabs(S.mass_min));
  snprintf(a, sizeof a, "%+.3f / %+.3f", S.mass_max, S.mass_min);
  snprintf(b, sizeof b, "%.0fx", um / 0.04);
  vr_row(rp, E, "max / min excess pore pressure u_e/p0, cells with grains, at the samples", a, "≤ 0.04 (Fig. 7-18)", "—", b,
         S.wall, VR_INFO,
         "instantaneous cell values every 0.1 T: they grow as the fluid step or the cells shrink (docs/submerged.md), so "
         "the criterion is on the interval mean below");
  um = fmax(fabs(S.avg_max), fabs(S.avg_min));
  snprintf(a, sizeof a, "%+.3f / %+.3f", S.avg_max, S.avg_min);
  snprintf(b, sizeof b, "%.1fx", um / 0.04);
  vr_row(rp, E, "max / min excess u_e/p0, field averaged over each 0.1 T, cells with grains", a, "≤ 0.04 (Fig. 7-18)", "—",
         b, S.wall, um <= 0.08 ? VR_PASS : VR_FAIL,
         "the mean of each cell over the ~100 fluid steps of a sampling interval: independent of the fluid step and of "
         "the cell size to ~20% (docs/submerged.md); pass if |u_e| <= 2 x 0.04 p0");
  snprintf(a, sizeof a, "%+.3f / %+.3f", S.base_max, S.base_min);
  vr_row(rp, E, "max / min excess at the base row under the column", a, "small (Fig. 7-18)", "—", "—", S.wall, VR_INFO,
         "bottom cell row, x in [0, L0]");
  snprintf(a, sizeof a, "%+.3f / %+.3f", S.base_smooth_max, S.base_smooth_min);
  vr_row(rp, E, "base-row mean excess, 0.5 T running mean, max / min", a, "≤ 0.04 (Fig. 7-18)", "—", "—", S.wall, VR_INFO,
         "the sample-to-sample scatter (a few exchanges) averaged out; not a criterion");
  snprintf(a, sizeof a, "%.3f", S.sig_base0);
  vr_row(rp, E, "effective sigma'_zz at the base before release / p0", a, "0.92 (Fig. 7-21)", "1 (buoyant weight)",
         vr_relerr(e, sizeof e, S.sig_base0, 1.0), S.wall, fabs(S.sig_base0 - 1) <= 0.2 ? VR_PASS : VR_FAIL,
         "Love-Weber stress over the bottom 0.2 H0 of the column (its mean, so below the base value); pass within 20% of 1");
  snprintf(a, sizeof a, "%.2f", D.runout);
  snprintf(b, sizeof b, "%.2f", 1.9 * pow(Pd.a, 2.0 / 3.0));
  vr_row(rp, E, "dry runout (L_f-L0)/L0 (same column)", a, "—", b, vr_relerr(e, sizeof e, D.runout, 1.9 * pow(Pd.a, 2.0 / 3.0)),
         D.wall, VR_INFO, "Lube et al. (2005) 1.9 a^(2/3); the dry validation is the column-collapse program's");
  snprintf(a, sizeof a, "%.2f", S.runout);
  vr_row(rp, E, "submerged runout (L_f-L0)/L0", a, "below the dry curve (Fig. 7-6)", "—", "—", S.wall, VR_INFO, "");
  snprintf(a, sizeof a, "%.1f / %.1f", D.T_end, S.T_end);
  vr_row(rp, E, "duration T = t (g/H0)^(1/2), dry / submerged", a, "—", "—", "—", D.wall + S.wall, VR_INFO,
         "stopped when E_k < 1% of its peak (after T = 4) or at T = 10 / 14");
  snprintf(a, sizeof a, "%.0f s wall, %.0f s CPU", D.wall + S.wall, S.cpu);
  vr_row(rp, E, "cost of both runs (preparation included)", a, "—", "—", "—", D.wall + S.wall, VR_INFO,
         "one thread; wall time on the shared machine (other jobs running), CPU time of this process");
  snprintf(a, sizeof a, "%.0f / %.0f / %.0f s", S.timing[0], S.timing[1], S.timing[2]);
  vr_row(rp, E, "submerged wall split DEM / fluid / coupling", a, "—", "—", "—", S.wall, VR_INFO,
         "the coupler's own clock; preparation not included");
  vr_plot(rp, E, "submerged_ss",
          "Left: runout against time, dry and submerged, same column. Middle: excess pore pressure over p0 in the "
          "submerged run (base row under the column: mean and largest cell; all grain-filled cells: extremes). "
          "Right: the weight the grains hand to the water (fluid force beyond the hydrostatic buoyancy), as a share "
          "of their buoyant weight and over the column's footprint, against the base-row excess under the column.");
  printf("submerged_ss: dry runout %.3f height %.3f (%.0f s); submerged runout %.3f height %.3f excess [%.3f, %.3f] "
         "p0 base [%.3f, %.3f] (%.0f s)\n",
         D.runout, D.height, D.wall, S.runout, S.height, S.mass_min, S.mass_max, S.base_min, S.base_max, S.wall);
  pressure_rows(rp, E, "", &S, &Pw);
}

/* SS1 (Appendix C; Fig. 7-6): the same column at other aspect ratios, dry and submerged */
static void ss1_case(vr_report *r, uint64_t seed) {
  const char *E = "Submerged column collapse over the aspect ratio (Ch. 7.4.2, SS1 against SD1)";
  const double as[2] = {1.0, 6.0}, L0s[2] = {0.0216, 0.0108};
  char pd[512], pw[512], a[96], e[64], q[128];
  double wall = 0;
  sm_result D[2], S[2];
  sm_params Pw[2];
  for (int k = 0; k < 2; k++) {
    snprintf(pd, sizeof pd, "%s/submerged_ss1_dry_%d.dat", vr_outdir(), k);
    snprintf(pw, sizeof pw, "%s/submerged_ss1_wet_%d.dat", vr_outdir(), k);
    sm_params Pd = ss_params(0, seed, pd, as[k], L0s[k], 1 + 2 * k);
    Pw[k] = ss_params(1, seed, pw, as[k], L0s[k], 2 + 2 * k);
    Pw[k].T_max = 14;
    if (sm_run(&Pd, &D[k]) || sm_run(&Pw[k], &S[k])) {
      snprintf(q, sizeof q, "a = %.1f run", as[k]);
      vr_row(r, E, q, "failed", "—", "—", "—", D[k].wall + S[k].wall, VR_FAIL, "a stepping call failed (stderr)");
      return;
    }
    wall += D[k].wall + S[k].wall;
    char nm[64];
    snprintf(nm, sizeof nm, "submerged_ss1_%d", k);
    sm_join_blocks(nm, pd, pw);
  }
  vr_text(r, E,
          "SS1 of Appendix C is SS2's set-up over the aspect ratio a = 1-10 ([eps] 3e-6 to 3e-5, Re = 85). Run here at "
          "a = %.1f (L0 = %.1f mm, %lld grains, [S] = %.0f) and a = %.1f (L0 = %.1f mm, %lld grains, [S] = %.0f, the "
          "column one fluid cell wide), dry and submerged from the same prepared column, everything else as in SS2 "
          "above; the thesis's own points span a = 0.94-5.91 (Fig. 7-4). Its Fig. 7-6 gives the trends only in the "
          "text: the submerged runout below the dry one at every a, the deposit heights almost equal. Seed %llu.",
          as[0], 1e3 * L0s[0], (long long)S[0].ngrains, S[0].S, as[1], 1e3 * L0s[1], (long long)S[1].ngrains, S[1].S,
          (unsigned long long)seed);
  for (int k = 0; k < 2; k++) {
    double ratio = S[k].runout / D[k].runout, hr = S[k].height / D[k].height;
    snprintf(q, sizeof q, "a = %.1f: runout submerged / dry, (L_f-L0)/L0", as[k]);
    snprintf(a, sizeof a, "%.2f (%.2f / %.2f)", ratio, S[k].runout, D[k].runout);
    vr_row(r, E, q, a, "< 1 (Fig. 7-6)", "—", "—", D[k].wall + S[k].wall, ratio < 1 ? VR_PASS : VR_FAIL, "pass if < 1");
    snprintf(q, sizeof q, "a = %.1f: deposit height submerged / dry, H_f/L0", as[k]);
    snprintf(a, sizeof a, "%.2f (%.2f / %.2f)", hr, S[k].height, D[k].height);
    vr_row(r, E, q, a, "≈ 1 (Fig. 7-6)", "—", vr_relerr(e, sizeof e, hr, 1.0), D[k].wall + S[k].wall,
           fabs(hr - 1) <= 0.2 ? VR_PASS : VR_FAIL, "pass within 20% (deposit surface from contact points)");
    snprintf(q, sizeof q, "a = %.1f: dry runout (L_f-L0)/L0 against Lube et al. (2005)", as[k]);
    double lube = as[k] < 1.8 ? 1.2 * as[k] : 1.9 * pow(as[k], 2.0 / 3.0);
    snprintf(a, sizeof a, "%.2f", D[k].runout);
    snprintf(pd, sizeof pd, "%.2f", lube);
    vr_row(r, E, q, a, "—", pd, vr_relerr(e, sizeof e, D[k].runout, lube), D[k].wall, VR_INFO,
           "Lube 1.2 a (a < 1.8) or 1.9 a^(2/3); the dry validation is the column-collapse program's");
    snprintf(q, sizeof q, "a = %.1f: ", as[k]);
    snprintf(a, sizeof a, "%+.3f / %+.3f", S[k].mass_max, S[k].mass_min);
    snprintf(pd, sizeof pd, "%sexcess u_e/p0 max / min at the samples, cells with grains", q);
    vr_row(r, E, pd, a, "< 0.04 (Ch. 7.7)", "—", "—", S[k].wall, VR_INFO, "instantaneous cell values every 0.1 T");
    pressure_rows(r, E, q, &S[k], &Pw[k]);
    snprintf(q, sizeof q, "a = %.1f: duration T = t (g/H0)^(1/2), dry / submerged", as[k]);
    snprintf(a, sizeof a, "%.1f / %.1f", D[k].T_end, S[k].T_end);
    vr_row(r, E, q, a, "—", "—", "—", D[k].wall + S[k].wall, VR_INFO, "stopped when E_k < 1% of its peak (after T = 4) or at T = 10 / 14");
  }
  snprintf(a, sizeof a, "%.0f s wall", wall);
  vr_row(r, E, "cost of the four runs (preparation included)", a, "—", "—", "—", wall, VR_INFO, "one thread, shared machine");
  vr_plot(r, E, "submerged_ss1", "Runout against time, dry and submerged, at a = 1 (left) and a = 6 (right).");
}

/* one submerged SS2 run with the variant of the environment (no dry run), for the resolution study */
static int study_case(uint64_t seed) {
  char tag[160], prog[200], pw[512];
  int cells = (int)env_d("SS_CELLS", 1), sub = (int)env_d("SS_SUBSTEPS", 100);
  const double L0 = 1e-3 * env_d("SS_L0", 21.6);
  snprintf(tag, sizeof tag, "c%d_k%d_s%.3g_dt%.3g_T%.3g_seed%llu", cells, sub, env_d("SS_SMOOTH", 0.5),
           env_d("SS_DT", 1e-7), env_d("SS_TMAX", 14), (unsigned long long)seed);
  if (L0 != 0.0216) {
    size_t k = strlen(tag);
    snprintf(tag + k, sizeof tag - k, "_L0%.3gmm", 1e3 * L0);
  }
  const int drag = (int)env_d("SS_DRAG", 0);
  if (drag) {
    size_t k = strlen(tag);
    snprintf(tag + k, sizeof tag - k, "_drag%d", drag);
  }
  const double mu = env_d("SS_MU", 0.01);
  if (mu != 0.01) {
    size_t k = strlen(tag);
    snprintf(tag + k, sizeof tag - k, "_mu%.3g", mu);
  }
  snprintf(prog, sizeof prog, "submerged_ss_study_%s", tag);
  snprintf(pw, sizeof pw, "%s/%s.dat", vr_outdir(), prog);
  vr_report r;
  vr_open(&r, prog);
  char E[256];
  snprintf(E, sizeof E, "SS2 pore-pressure study (docs/submerged.md): %s", tag);
  sm_params P = ss_params(1, seed, pw, 3.3, L0, 0);
  P.drag = drag, P.mu = mu;
  sm_result S;
  if (sm_run(&P, &S)) {
    vr_row(&r, E, "run", "failed", "—", "—", "—", S.wall, VR_FAIL, "a stepping call failed (stderr)");
    return vr_close(&r);
  }
  const char *dn = drag == GRANULA_DRAG_NONE                  ? "none"
                   : drag == GRANULA_DRAG_STOKES              ? "Stokes"
                   : drag == GRANULA_DRAG_DIFELICE            ? "Di Felice (1994), n^2 weaker than the thesis's"
                   : drag == GRANULA_DRAG_ERGUN_WENYU         ? "Ergun / Wen-Yu"
                                                              : "the thesis's Di Felice (Eqs. 3.13-3.15)";
  vr_text(&r, E, "SS2 submerged only, L0 = %.1f mm (%lld grains, [S] = %.0f), h = %.2f mm (%lld x %lld x %lld cells), smoothing %.2f mm, fluid step %.2g s, DEM step %.2g s, drag %s, viscosity %.3g Pa s (Re = %.1f).",
          1e3 * L0, (long long)S.ngrains, S.S, 1e3 * S.h, (long long)S.ncells[0], (long long)S.ncells[1],
          (long long)S.ncells[2], 1e3 * P.smoothing * S.h, P.dt * P.substeps, P.dt, dn, mu, S.re_micro);
  char a[96];
  snprintf(a, sizeof a, "%+.3f / %+.3f", S.mass_max, S.mass_min);
  vr_row(&r, E, "excess u_e/p0 max / min at the samples (0.1 T), cells with grains", a, "≤ 0.04", "—", "—", S.wall, VR_INFO, "");
  snprintf(a, sizeof a, "%+.3f / %+.3f", S.inti_max, S.inti_min);
  vr_row(&r, E, "excess u_e/p0 max / min at the samples (0.1 T), interior cells", a, "≤ 0.04", "—", "—", S.wall, VR_INFO, "");
  pressure_rows(&r, E, "", &S, &P);
  ss_slip_row(&r, E, &S);
  snprintf(a, sizeof a, "%.2f / %.2f", S.runout, S.height);
  vr_row(&r, E, "submerged runout / height", a, "—", "—", "—", S.wall, VR_INFO, "");
  printf("study %s: samples [%+.3f, %+.3f] interior-samples [%+.3f, %+.3f] exch [%+.3f, %+.3f] (max T %.2f x %.2f z %.2f "
         "n %.2f; min T %.2f x %.2f z %.2f n %.2f) exch-int [%+.3f, %+.3f] avg [%+.3f, %+.3f] avg-int [%+.3f, %+.3f] "
         "snap [%+.3f, %+.3f] over %.2f ref0 %.4f runout %.3f height %.3f T_end %.2f wall %.0f s (DEM/fluid/coupling %.0f/%.0f/%.0f) cpu %.0f\n",
         tag, S.mass_min, S.mass_max, S.inti_min, S.inti_max, S.ex_min, S.ex_max, S.at_max[0], S.at_max[1], S.at_max[2],
         S.at_max[3], S.at_min[0], S.at_min[1], S.at_min[2], S.at_min[3], S.exi_min, S.exi_max, S.avg_min, S.avg_max,
         S.avgi_min, S.avgi_max, S.snap_min, S.snap_max, S.frac_over, S.ref0, S.runout, S.height, S.T_end, S.wall, S.timing[0], S.timing[1], S.timing[2],
         S.cpu);
  printf("study %s: water load (interval means) all-grain share max %.3f (T %.1f); footprint %.3f p0 (T %.1f, weight share "
         "%.2f) base row %.3f p0 (T %.1f); largest |footprint - base| %.3f p0\n",
         tag, S.wl_all, S.wl_allT, S.wl_col, S.wl_colT, S.wl_colw, S.wl_base, S.wl_baseT, S.wl_diff);
  return vr_close(&r);
}

int main(int argc, char **argv) {
  uint64_t seed = argc > 1 ? (uint64_t)atoll(argv[1]) : 7;
  if (getenv("SS_SEED")) seed = (uint64_t)atoll(getenv("SS_SEED"));
  const char *c = getenv("SS_CASE");
  if (c && !strcmp(c, "study")) return study_case(seed);
  vr_report r;
  vr_open(&r, "submerged_ss");
  if (!c || !*c || !strcmp(c, "all") || !strcmp(c, "ss2")) ss2_case(&r, seed);
  if (!c || !*c || !strcmp(c, "all") || !strcmp(c, "ss1")) ss1_case(&r, seed);
  return vr_close(&r);
}
