/* Submerged column collapse against the dry one at the same aspect ratio, by
 * the same program (Zhao thesis Ch. 7.4-7.5, Appendix C SS2 vs SD2, a = 3.3):
 * the submerged runout is shorter, the deposit height nearly the same
 * (Fig. 7-6), and the excess pore pressure stays small, 0.04 p0 at most
 * (Ch. 7.5.4, Fig. 7-18), p0 = (1 - n)(rho_s - rho_f) g H_i; the effective
 * stress at the base before release is close to p0 (Fig. 7-21: 0.92).
 * Reduced size: see the vr_text below.  Usage: submerged_ss [seed] */
#include "report.h"
#include "submerged_common.h"

static sm_params ss_params(int fluid, uint64_t seed, const char *csv) {
  sm_params P;
  memset(&P, 0, sizeof P);
  P.name = fluid ? "SS2 submerged" : "SD2 dry";
  P.psd_table = 1, P.dscale = 2e-3;                     /* thesis sand, D10 = 2 mm */
  P.rho_s = 2650, P.kn = 3e7, P.ks = 2.7e7, P.theta_deg = 30, P.beta = 1, P.eta = 0.1;
  P.g = 981;                                            /* Appendix C: 100 g (ERRATA 8) */
  P.ny_pitch = 3;                                       /* W = 3 dmax = 10.8 mm, plane strain */
  P.L0 = 2 * 3 * 3.6e-3;                                /* 2 cells of h = W: 21.6 mm */
  P.a = 3.3, P.xmax_factor = 8, P.seed = seed;
  P.dt = 1e-7, P.dt_prep = 2.5e-7;                      /* thesis DEM step; the damped preparation coarser */
  P.fluid = fluid, P.rho_f = 1000, P.mu = 0.01, P.cg = 1; /* SS: Re = 85 (Eq. 7.4) */
  P.substeps = 100;                                     /* fluid step 1e-5 s as the thesis */
  P.cells_y = 1, P.depth_factor = 1.3, P.smoothing = 0.5;
  P.T_min = 4, P.T_max = fluid ? 14 : 10, P.T_sample = 0.1;
  P.csv = csv, P.verbose = 1;
  return P;
}

int main(int argc, char **argv) {
  uint64_t seed = argc > 1 ? (uint64_t)atoll(argv[1]) : 7;
  vr_report r;
  vr_open(&r, "submerged_ss");
  const char *E = "Submerged column collapse (Ch. 7.4-7.5, SS2 against SD2)";
  char pd[512], pw[512];
  snprintf(pd, sizeof pd, "%s/submerged_ss_dry.dat", vr_outdir());
  snprintf(pw, sizeof pw, "%s/submerged_ss_wet.dat", vr_outdir());
  sm_params Pd = ss_params(0, seed, pd), Pw = ss_params(1, seed, pw);
  sm_result D, S;
  if (sm_run(&Pd, &D) || sm_run(&Pw, &S)) {
    vr_row(&r, E, "run", "failed", "—", "—", "—", D.wall + S.wall, VR_FAIL, "a stepping call failed (stderr)");
    return vr_close(&r);
  }
  /* plot data: block 0 dry, block 1 submerged */
  sm_join_blocks("submerged_ss", pd, pw);

  vr_text(&r, E,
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
  vr_row(&r, E, "runout submerged / dry, (L_f-L0)/L0", a, "< 1 (Fig. 7-6)", "—", "—", D.wall + S.wall,
         ratio < 1 ? VR_PASS : VR_FAIL, "pass if < 1");
  double hr = S.height / D.height;
  snprintf(a, sizeof a, "%.2f (%.2f / %.2f)", hr, S.height, D.height);
  vr_row(&r, E, "deposit height submerged / dry, H_f/L0", a, "≈ 1 (Fig. 7-6)", "—", vr_relerr(e, sizeof e, hr, 1.0),
         D.wall + S.wall, fabs(hr - 1) <= 0.2 ? VR_PASS : VR_FAIL, "pass within 20% (deposit surface from contact points)");
  double um = fmax(fabs(S.mass_max), fabs(S.mass_min));
  snprintf(a, sizeof a, "%+.3f / %+.3f", S.mass_max, S.mass_min);
  snprintf(b, sizeof b, "%.0fx", um / 0.04);
  vr_row(&r, E, "max / min excess pore pressure u_e/p0, cells with grains", a, "≤ 0.04 (Fig. 7-18)", "—", b, S.wall,
         um <= 0.08 ? VR_PASS : VR_FAIL, "instantaneous cell values every 0.1 T; pass if |u_e| <= 2 x 0.04 p0");
  snprintf(a, sizeof a, "%+.3f / %+.3f", S.base_max, S.base_min);
  vr_row(&r, E, "max / min excess at the base row under the column", a, "small (Fig. 7-18)", "—", "—", S.wall, VR_INFO,
         "bottom cell row, x in [0, L0]");
  snprintf(a, sizeof a, "%+.3f / %+.3f", S.base_smooth_max, S.base_smooth_min);
  vr_row(&r, E, "base-row mean excess, 0.5 T running mean, max / min", a, "≤ 0.04 (Fig. 7-18)", "—", "—", S.wall, VR_INFO,
         "the sample-to-sample scatter (a few exchanges) averaged out; not a criterion");
  snprintf(a, sizeof a, "%.3f", S.sig_base0);
  vr_row(&r, E, "effective sigma'_zz at the base before release / p0", a, "0.92 (Fig. 7-21)", "1 (buoyant weight)",
         vr_relerr(e, sizeof e, S.sig_base0, 1.0), S.wall, fabs(S.sig_base0 - 1) <= 0.2 ? VR_PASS : VR_FAIL,
         "Love-Weber stress over the bottom 0.2 H0 of the column (its mean, so below the base value); pass within 20% of 1");
  snprintf(a, sizeof a, "%.2f", D.runout);
  snprintf(b, sizeof b, "%.2f", 1.9 * pow(Pd.a, 2.0 / 3.0));
  vr_row(&r, E, "dry runout (L_f-L0)/L0 (same column)", a, "—", b, vr_relerr(e, sizeof e, D.runout, 1.9 * pow(Pd.a, 2.0 / 3.0)),
         D.wall, VR_INFO, "Lube et al. (2005) 1.9 a^(2/3); the dry validation is the column-collapse program's");
  snprintf(a, sizeof a, "%.2f", S.runout);
  vr_row(&r, E, "submerged runout (L_f-L0)/L0", a, "below the dry curve (Fig. 7-6)", "—", "—", S.wall, VR_INFO, "");
  snprintf(a, sizeof a, "%.1f / %.1f", D.T_end, S.T_end);
  vr_row(&r, E, "duration T = t (g/H0)^(1/2), dry / submerged", a, "—", "—", "—", D.wall + S.wall, VR_INFO,
         "stopped when E_k < 1% of its peak (after T = 4) or at T = 10 / 14");
  snprintf(a, sizeof a, "%.0f s wall, %.0f s CPU", D.wall + S.wall, S.cpu);
  vr_row(&r, E, "cost of both runs (preparation included)", a, "—", "—", "—", D.wall + S.wall, VR_INFO,
         "one thread; wall time on the shared machine (other jobs running), CPU time of this process");
  snprintf(a, sizeof a, "%.0f / %.0f / %.0f s", S.timing[0], S.timing[1], S.timing[2]);
  vr_row(&r, E, "submerged wall split DEM / fluid / coupling", a, "—", "—", "—", S.wall, VR_INFO,
         "the coupler's own clock; preparation not included");
  vr_plot(&r, E, "submerged_ss",
          "Left: runout against time, dry and submerged, same column. Right: excess pore pressure over p0 in the "
          "submerged run (base row under the column: mean and largest cell; all grain-filled cells: extremes).");
  printf("submerged_ss: dry runout %.3f height %.3f (%.0f s); submerged runout %.3f height %.3f excess [%.3f, %.3f] "
         "p0 base [%.3f, %.3f] (%.0f s)\n",
         D.runout, D.height, D.wall, S.runout, S.height, S.mass_min, S.mass_max, S.base_min, S.base_max, S.wall);
  return vr_close(&r);
}
