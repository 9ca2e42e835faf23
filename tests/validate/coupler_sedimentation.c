/* Batch sedimentation (Zhao thesis Ch. 6.2.2), every phase, in a prism of 0.3 m.
 *
 * The thesis: 6000 spheres D uniform in [1.8, 3.8] mm, 2650 kg/m^3, in a 0.025 x 0.025 x 1 m
 * water column (lateral periodic, open top), initial porosity 0.89, 5 x 5 x 200 cells, Table 6-3
 * contacts (K_n = 3e7 N/m), DEM 1e-7 s, interval 100; ~5 s of simulated time (5e7 DEM steps of
 * 6000 grains: ~3 h here).  This run keeps the thesis's cross-section, PSD, porosity, 5 mm cells,
 * contact law and stiffness (K_n = 3e7, unscaled) and interval, and shortens the prism to
 * H = 0.3 m (1800 grains, 5 x 5 x 60 cells) with the DEM step doubled to 2e-7 s (fluid step
 * 2e-5 s); tests/validate/coupler_sed_timestep.c shows that the doubling changes no result
 * (the 0.1 m prism at both steps).  See vr_text below for the reasons.
 *
 * Measured against the thesis: the peak base excess pore pressure (and the intercept of the
 * linear dissipation line, thesis point A: 0.178; analytic (1-n)(rho_s-rho_f)/rho_f H_s/H), the
 * linearity of the dissipation phase and its rate against Kynch's (1952) theory, the constant
 * total base stress (Eq. 6.24), the dissipated fraction of the initial potential energy (thesis
 * ~80%) and the peak kinetic energy (thesis ~1%), segregation of coarse grains to the base
 * (against the null distribution of shuffled diameters), and the fluid mass balance.
 * Usage: coupler_sedimentation [H = 0.3 m] [t_end = 1.2 s] [interval = 100] [K_n = 3e7 N/m]
 *                              [dt = 2e-7 s] [seed = 2024]
 * (H = 0.1 0.7 100 3e6 6.3e-7 reproduces the earlier reduced run: K_n and dt scaled with H).
 * H = 1 runs the thesis's prism (6000 grains; `coupler_sedimentation 1.0 4.0`, about an hour
 * here): its rows, data and plot are named coupler_sedimentation_1m, a report section of their
 * own beside the reduced run's. */
#include "coupler_common.h"
#include "report.h"

int main(int argc, char **argv) {
  const double H = argc > 1 ? atof(argv[1]) : 0.3, t_end = argc > 2 ? atof(argv[2]) : 1.2;
  /* at the thesis's height the rows, data and plot get names of their own (a report section
   * beside the reduced run's) */
  const int full = H > 0.999;
  const char *EXP = full ? "Batch sedimentation at the thesis's size (Ch. 6.2.2, H = 1 m)" : "Batch sedimentation (Ch. 6.2.2)";
  const char *name = full ? "coupler_sedimentation_1m" : "coupler_sedimentation";
  char name_fit[64];
  snprintf(name_fit, sizeof name_fit, "%s_fit", name);
  setvbuf(stdout, NULL, _IOLBF, 0);
  vr_report r;
  vr_open(&r, name);
  double wall0 = vr_now();
  cp_sed_config cf = {0.025, H, 3e7, 2e-7, 100, GRANULA_COUPLE_SEQUENTIAL, GRANULA_POROSITY_OVERLAP, 2024};
  if (argc > 3) cf.interval = atoi(argv[3]);
  if (argc > 4) cf.kn = atof(argv[4]);
  if (argc > 5) cf.dt = atof(argv[5]);
  if (argc > 6) cf.seed = strtoull(argv[6], NULL, 10);
  /* critical steps of the smallest grains (D = 1.8 mm, m_min) with these contacts: Eq. 4.1's
   * sqrt(m/K_n) (granula refuses a step above it); velocity Verlet on the contact oscillators of
   * a pair: normal 2 / sqrt(2 K_n / m) = 1.41 sqrt(m/K_n); tangential with the rolling of both
   * grains (K_s = 0.9 K_n, inverse effective mass 2 (1/m + R^2/I) = 7/m) 2 / sqrt(6.3 K_n / m) =
   * 0.80 sqrt(m/K_n), the most restrictive; rolling spring (K_r = beta K_s R^2 on 2/I)
   * 2 / sqrt(4.5 K_n / m) = 0.94 sqrt(m/K_n) */
  const double mmin = 2650 * CP_PI / 6 * 1.8e-3 * 1.8e-3 * 1.8e-3, tq = sqrt(mmin / cf.kn);
  const double lam = cf.dt / tq, dt_tan = 2 / sqrt(6.3) * tq, dt_norm = sqrt(2.0) * tq;
  const double tcoll = CP_PI * sqrt(mmin / 2 / cf.kn);
  cp_sed s;
  if (cp_sed_make(&s, &cf)) return 2;
  const double e0 = s.e0, dtf = cf.dt * cf.interval;
  char why_short[640] = "";
  if (!full)
    snprintf(why_short, sizeof why_short,
             " Why the shorter prism preserves the physics: the normalised base excess (1-n)(rho_s-rho_f)/rho_f does "
             "not depend on H; the phases last ~H/v_h (v_h the hindered settling velocity, unchanged: same grains, fluid "
             "and porosity), so the histories map onto the thesis's by t v_h/H; the ~0.05 s acceleration to v_h is a "
             "%.1fx larger part of the history than at 1 m, which lowers the measured peak below the analytic value (the "
             "thesis's own peak is 0.94 of it; the 0.1 m prism gave 0.86).",
             1.0 / H);
  vr_text(&r, EXP,
          "Run: prism 0.025 x 0.025 x %.2f m (thesis 1 m), %d grains (6000), %d x %d x %d cells of 5 mm (5 x 5 x 200), "
          "the thesis's PSD (D uniform in [1.8, 3.8] mm), initial porosity %.3f (0.89), contacts of Table 6-3 with "
          "K_n = %.3g N/m (3e7), K_s = 0.9 K_n, DEM step %.2g s (1e-7), interval %d (100), fluid step %.2g s (1e-5), "
          "sequential, overlap porosity, seed %llu.%s Why the "
          "doubled DEM step: with these contacts sqrt(m_min/K_n) = %.3g s for the smallest grain (Eq. 4.1; ERRATA 9), "
          "the step is lambda = %.2f of it (thesis 0.19); the velocity-Verlet stability limits of a pair of the "
          "smallest grains are %.3g s for the tangential spring acting with both grains' rotation (the most "
          "restrictive, 0.80 sqrt(m/K_n)) and %.3g s for the normal spring (1.41 sqrt(m/K_n)): the step is %.2f and "
          "%.2f of them, and resolves the shortest collision (%.3g s) in %.1f steps. The thesis chose 1e-7 s from "
          "undamped collisions at up to 1 m/s (its Fig. 4-2; docs/experiments.md: granula's energy drift there is "
          "1.3e-2 at 2e-7 s after 10 ms); here the impacts are at ~v_h = 0.2 m/s into water, and "
          "coupler_sed_timestep runs the 0.1 m prism at both steps: no result changes beyond the run-to-run scatter.",
          H, s.n, s.ncell[0], s.ncell[1], s.ncell[2], s.n0, cf.kn, cf.dt, cf.interval, dtf, cf.seed, why_short, tq, lam,
          dt_tan, dt_norm, cf.dt / dt_tan, cf.dt / dt_norm, tcoll, tcoll / cf.dt);
  cp_sed_layers L0, L1;
  if (cp_sed_layers_measure(&s, &L0)) return 2;

  char path[512];
  FILE *csv = fopen(vr_csv_path(path, sizeof path, name), "w");
  if (csv) fprintf(csv, "# t_s excess_floor excess_cell floor_contact total vz_settling n_settling ek ep dissipated e0=%.5f\n", e0);
  printf("batch sedimentation: H = %.3f m, %d grains, n0 = %.4f, analytic excess %.4f, dt %.3g s (lambda %.3f)\n", H, s.n,
         s.n0, e0, cf.dt, lam);
  cp_sed_row *rows = NULL;
  int nr = 0;
  CP_DIE(s.ctx, cp_sed_run(&s, t_end, 0.0025, csv, 1, &rows, &nr));
  if (csv) fclose(csv);
  if (cp_sed_layers_measure(&s, &L1)) return 2;
  const double wall_s = vr_now() - wall0;
  /* smoothing: 2 hw + 1 samples of 2.5 ms, hw = 2 at H = 0.1 m (12.5 ms) growing with H, a fixed
   * ~1/40 of the settling time H / v_h: single samples scatter by ~+-0.02 rho_f g H (undamped
   * grains bouncing on the floor and the deposit displace fluid at every impact), whatever H */
  const int hw = (int)lround(20 * H) > 2 ? (int)lround(20 * H) : 2;
  cp_sed_fit F;
  cp_sed_analyse_hw(rows, nr, e0, hw, &F);
  const int ip = F.ip, ix = F.ix, nf = F.nf;
  const double slope = F.slope, icpt = F.icpt, r2 = F.r2, vh = F.vh, tmean = F.tmean, tdev = F.tdev, ekmax = F.ekmax;
  /* Kynch (1952): the suspension (solid fraction c0) meets the sediment (c_b) after
   * t_K = H_s (1 - c0/c_b) / v_h, the excess falling linearly from e0 to ~0 meanwhile */
  const double c0 = 1 - s.n0, cb = L1.solid_fraction, tK = vh > 0 ? s.hs * (1 - c0 / cb) / vh : 0;
  const double slopeK = tK > 0 ? -e0 / tK : 0;
  const cp_sed_row *last = nr ? &rows[nr - 1] : NULL;
  const double diss = F.diss;

  char o[96], rf[96], e[64], note[1024];
  /* 1. peak */
  snprintf(o, sizeof o, "%.4f at %.3f s", F.peak, rows[ip].t);
  snprintf(rf, sizeof rf, "%.4f (analytic)", e0);
  snprintf(note, sizeof note,
           "largest value of the smoothed history (%d samples of 2.5 ms); ratio to the analytic value %.3f; tolerance "
           "0.85..1.00 of it. Lower: the thesis's own peak is 0.94 of it at H = 1 m and the 0.1 m prism gives 0.86; the "
           "deficit (grains deposited during the acceleration, weight still going into momentum) falls with H, "
           "~0.05 + 0.009 m / H by those two points, i.e. ~0.08 at 0.3 m. Upper: at most the buoyant weight of all "
           "grains can rest on the fluid; the maximum of the smoothed history is biased up by its remaining scatter "
           "(single samples +-0.02, i.e. ~0.03 e0 after smoothing)",
           2 * hw + 1, F.peak / e0);
  vr_row(&r, EXP, "peak base excess / (rho_f g H)", o, "0.17", rf, vr_relerr(e, sizeof e, F.peak, e0), wall_s,
         F.peak >= 0.85 * e0 && F.peak <= 1.0 * e0 ? VR_PASS : VR_FAIL, note);
  snprintf(o, sizeof o, "%.4f", icpt);
  vr_row(&r, EXP, "intercept of the dissipation line (point A)", o, "0.178", rf, vr_relerr(e, sizeof e, icpt, e0), 0,
         VR_INFO,
         "the least-squares line through the dissipation phase extrapolated to t = 0, the thesis's estimate of the "
         "peak; the plateau before the decline (acceleration) tilts the line up in a short prism");
  /* 2. linear phase */
  snprintf(o, sizeof o, "R^2 = %.4f", r2);
  snprintf(note, sizeof note, "least-squares line through the history smoothed over %d samples, %.3f .. %.3f s (%d "
           "samples, from the peak until the excess falls below 0.15 e0); tolerance R^2 >= 0.95 (the 0.1 m prism gave "
           "0.943 with 5-sample smoothing; single 2.5 ms samples scatter by ~0.02 with the floor impacts)",
           2 * hw + 1, rows[ip].t, rows[ix].t, nf);
  vr_row(&r, EXP, "linear dissipation phase", o, "linear", "Kynch (1952): linear", "—", 0, r2 >= 0.95 ? VR_PASS : VR_FAIL,
         note);
  snprintf(o, sizeof o, "%.4f /s", slope);
  snprintf(rf, sizeof rf, "%.4f /s (Kynch)", slopeK);
  snprintf(note, sizeof note,
           "Kynch for equal grains: -e0 / t_K, t_K = H_s (1 - c0/c_b) / v_h = %.3f s with the measured hindered velocity "
           "v_h = %.4f m/s (settling grains, first half of the phase) and deposit solid fraction c_b = %.3f; with the "
           "[1.8, 3.8] mm grains the coarse fraction deposits first and the decline is steeper and shorter, with a tail "
           "of fines (information); in units of t v_h / H the rate is %.3f (Kynch %.3f)",
           tK, vh, cb, slope * H / vh, slopeK * H / vh);
  vr_row(&r, EXP, "dissipation rate of base excess", o, "—", rf, vr_relerr(e, sizeof e, slope, slopeK), 0, VR_INFO, note);
  snprintf(o, sizeof o, "%.3f (%.3f s)", rows[ix].t * vh / s.hs, rows[ix].t);
  snprintf(rf, sizeof rf, "%.3f (Kynch)", 1 - c0 / cb);
  vr_row(&r, EXP, "end of linear phase, t v_h / H_s", o, "—", rf, vr_relerr(e, sizeof e, rows[ix].t * vh / s.hs, 1 - c0 / cb),
         0, VR_INFO,
         "time at which the smoothed excess falls below 0.15 e0 in units of H_s / v_h (thesis: [T] = 0.54 to 7.2 in its "
         "Stokes time unit, a scale this shorter prism does not preserve since the acceleration time is H-independent)");
  /* 3. total base stress */
  snprintf(o, sizeof o, "%.4f (max dev %.1f%%)", tmean, 100 * tdev);
  vr_row(&r, EXP, "total base stress (u + F/S) / analytic", o, "constant", "1 (weight)", vr_relerr(e, sizeof e, tmean, 1.0), 0,
         fabs(tmean - 1) <= 0.05 ? VR_PASS : VR_FAIL,
         "Eq. 6.24 less the hydrostatic part, over 1 = the buoyant weight of all grains per area; mean over t >= t_peak "
         "(tolerance 5%: while the deposit forms the floor also stops the grains' momentum, ~v_h / (g' T_dep)), and "
         "the largest deviation of the smoothed history (information: the grains are undamped, e = 1, so impacts on "
         "the floor and elastic waves in the young deposit make the contact force swing)");
  /* 4. energy */
  snprintf(o, sizeof o, "%.4f", diss);
  snprintf(note, sizeof note,
           "1 - (E_p + E_k)/E_0 at t = %.3f s with E_0 = sum m g z (Eq. 6.25) = %.4g J (thesis 0.896 J at 1 m); "
           "tolerance +-0.05: for a deposit the fraction is 1 - z_cm,final/z_cm,initial = 1 - %.4f/%.4f, set by the "
           "deposit's solid fraction %.3f",
           last ? last->t : 0, s.E0, L1.zcm, s.zcm0, cb);
  vr_row(&r, EXP, "dissipated fraction of E_0", o, "~0.80", "—", vr_relerr(e, sizeof e, diss, 0.80), 0,
         fabs(diss - 0.80) <= 0.05 ? VR_PASS : VR_FAIL, note);
  snprintf(o, sizeof o, "%.4f (%.4f at H = 1 m)", ekmax, ekmax * H);
  vr_row(&r, EXP, "peak kinetic energy / E_0", o, "~0.01", "—", vr_relerr(e, sizeof e, ekmax * H, 0.01), 0, VR_INFO,
         "the largest 2.5 ms sample of (translational + rotational) kinetic energy over E_0; the grains' kinetic "
         "energy (~v_h^2) does not depend on H while E_0 does (~H), so the ratio is also given scaled to the thesis's "
         "1 m prism (times H / 1 m); the error column compares that");
  /* 5. segregation, against the permutation null (diameters shuffled among the grains) */
  double *dd = malloc(sizeof(double) * (size_t)s.n), *dr = malloc(sizeof(double) * (size_t)s.n);
  if (!dd || !dr) return 2;
  CP_DIE(s.ctx, cp_sed_rank_change(&s, dd, dr));
  cp_seg_null z;
  CP_DIE(s.ctx, cp_seg_pooled(1, &s.n, &dd, &dr, 4000, 0.001, &z));
  snprintf(o, sizeof o, "%.4f", z.obs);
  snprintf(rf, sizeof rf, "< %.4f (null 0.1%% quantile)", z.null_q);
  snprintf(note, sizeof note,
           "correlation between a grain's diameter and the change of its height rank from the start (negative: coarse "
           "grains end lower than they started); its null distribution without segregation, from 4000 shufflings of "
           "the diameters among the grains: mean %.4f, sd %.4f (exact 1/sqrt(N-1) = %.4f), fraction at or below the "
           "observed value p = %.4f; tolerance: below the null's 0.1%% quantile (the run is %.1f null sd below 0)",
           z.null_mean, z.null_sd, 1 / sqrt(s.n - 1.0), z.p, -z.obs / z.null_sd);
  vr_row(&r, EXP, "segregation: coarse grains to the base", o, "coarse to the base, fines on top", rf, "—", 0,
         z.obs < z.null_q ? VR_PASS : VR_FAIL, note);
  free(dd), free(dr);
  snprintf(o, sizeof o, "%.3f / %.3f / %.3f mm", 1e3 * L1.d50[0], 1e3 * L1.d50[1], 1e3 * L1.d50[2]);
  snprintf(rf, sizeof rf, "%.3f mm (all)", 1e3 * L1.d50_all);
  snprintf(note, sizeof note,
           "median diameter of the base / middle / top thirds (equal counts, thesis Fig. 6-11) of the deposit; the same "
           "thirds of the initial suspension: %.3f / %.3f / %.3f mm; mean diameter of base / top against all: %+.1f%% / "
           "%+.1f%% (initially %+.1f%% / %+.1f%%)",
           1e3 * L0.d50[0], 1e3 * L0.d50[1], 1e3 * L0.d50[2], 100 * (L1.dmean[0] / L1.dmean_all - 1),
           100 * (L1.dmean[2] / L1.dmean_all - 1), 100 * (L0.dmean[0] / L0.dmean_all - 1),
           100 * (L0.dmean[2] / L0.dmean_all - 1));
  vr_row(&r, EXP, "segregation: D50 base / middle / top", o, "base coarser, top finer", rf, "—", 0, VR_INFO, note);
  /* 6. conservation: fluid mass with moving porosity, over every exchange of the run */
  snprintf(o, sizeof o, "%.2e (sum %.2e)", s.mass_res_max / s.mass0, s.mass_res_sum / s.mass0);
  snprintf(note, sizeof note,
           "per exchange, the change of the fluid mass sum rho n V plus dt_f times the outflow through the open top (the "
           "only open face), over the fluid mass %.5g kg; largest of %d exchanges and their sum; the top carried %.3g kg "
           "out and back (net %.2e kg); largest continuity residual |div(n u) + dn/dt| dt %.1e; tolerance 1e-12 "
           "(rounding of the cell sums; the pressure solve's rtol 1e-9 applies to the much smaller per-step flux)",
           s.mass0, s.mass_n, s.flux_out_sum, s.flux_out_sum, s.div_max);
  vr_row(&r, EXP, "fluid mass balance with moving porosity", o, "conserved", "0", "—", 0,
         s.mass_res_max <= 1e-12 * s.mass0 && fabs(s.mass_res_sum) <= 1e-12 * s.mass0 ? VR_PASS : VR_FAIL, note);
  double tm[3];
  CP_DIE(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_TIMING, tm));
  const double steps = (last ? last->t : t_end) / cf.dt;
  snprintf(o, sizeof o, "%.1f ns", 1e9 * wall_s / (steps * s.n));
  snprintf(note, sizeof note,
           "wall time %.0f s for %.3f s simulated (%.3g DEM steps of %d grains): DEM %.0f s, fluid %.0f s, coupling %.0f s; "
           "one core, under nice on the shared 2-core machine",
           wall_s, last ? last->t : 0, steps, s.n, tm[0], tm[1], tm[2]);
  vr_row(&r, EXP, "cost per particle-step (wall, all included)", o, "—", "—", "—", wall_s, VR_INFO, note);
  FILE *fit = fopen(vr_csv_path(path, sizeof path, name_fit), "w");
  if (fit) {
    fprintf(fit, "# t_s fitted_excess analytic\n0 %.5f %.5f\n%.5f %.5f %.5f\n", icpt, e0, rows[ix].t, icpt + slope * rows[ix].t, e0);
    fclose(fit);
  }
  vr_plot(&r, EXP, name,
          "Base excess pore pressure, floor contact stress and their sum (total base stress, Eq. 6.24) over rho_f g H, "
          "against time (2.5 ms averages); the analytic excess and the fitted dissipation line");
  printf("wall %.0f s (DEM %.1f, fluid %.1f, coupling %.1f)\n", wall_s, tm[0], tm[1], tm[2]);
  free(rows);
  cp_sed_free(&s);
  return vr_close(&r);
}
