/* Batch sedimentation (Zhao thesis Ch. 6.2.2), every phase, in a reduced prism.
 *
 * The thesis: 6000 spheres D uniform in [1.8, 3.8] mm, 2650 kg/m^3, in a 0.025 x 0.025 x 1 m
 * water column (lateral periodic, open top), initial porosity 0.89, 5 x 5 x 200 cells, Table 6-3
 * contacts (K_n = 3e7 N/m), DEM 1e-7 s, interval 100; ~5 s of simulated time (5e7 DEM steps of
 * 6000 grains: days here).  Reduced case (see vr_text below for the reasons): the same W, PSD,
 * porosity, cells, contact law and interval, a prism of H = 0.1 m (600 grains, 5 x 5 x 20
 * cells), K_n scaled with H (3e6 N/m) and the DEM step scaled with sqrt(1/K_n) at the same
 * fraction of sqrt(m_min/K_n) as the full-height first-phase run (2e-7 s at 3e7: lambda = 0.38).
 *
 * Measured against the thesis: the peak base excess pore pressure (intercept of the linear
 * dissipation line, thesis point A: 0.178; analytic (1-n)(rho_s-rho_f)/rho_f H_s/H), the
 * linearity of the dissipation phase and its rate against Kynch's (1952) theory, the constant
 * total base stress (Eq. 6.24), the dissipated fraction of the initial potential energy (thesis
 * ~80%) and the peak kinetic energy (thesis ~1%), segregation of coarse grains to the base.
 * Usage: coupler_sedimentation [H = 0.1 m] [t_end = 0.7 s] [interval = 100] */
#include "coupler_common.h"
#include "report.h"

#define EXP "Batch sedimentation (Ch. 6.2.2)"

int main(int argc, char **argv) {
  const double H = argc > 1 ? atof(argv[1]) : 0.1, t_end = argc > 2 ? atof(argv[2]) : 0.7;
  setvbuf(stdout, NULL, _IOLBF, 0);
  vr_report r;
  vr_open(&r, "coupler_sedimentation");
  double wall0 = vr_now();
  cp_sed_config cf = {0.025, H, 3e7 * H, 0, 100, GRANULA_COUPLE_SEQUENTIAL, GRANULA_POROSITY_OVERLAP, 2024};
  /* the DEM step at the fraction lambda = 0.38 of sqrt(m_min / K_n) of the full-height first-phase run */
  const double mmin = 2650 * CP_PI / 6 * 1.8e-3 * 1.8e-3 * 1.8e-3, lam = 2e-7 / sqrt(mmin / 3e7);
  cf.dt = floor(lam * sqrt(mmin / cf.kn) * 1e8) / 1e8;
  if (argc > 3) cf.interval = atoi(argv[3]);
  cp_sed s;
  if (cp_sed_make(&s, &cf)) return 2;
  const double e0 = s.e0, dtf = cf.dt * cf.interval;
  vr_text(&r, EXP,
          "Reduced case: prism 0.025 x 0.025 x %.2f m (thesis 1 m), %d grains (6000), %d x %d x %d cells of 5 mm "
          "(5 x 5 x 200), the thesis's PSD (D uniform in [1.8, 3.8] mm), initial porosity %.3f (0.89), contacts of Table 6-3 "
          "with K_n = K_s/0.9 = %.3g N/m (3e7), DEM step %.2g s (1e-7), interval %d (100), fluid step %.2g s (1e-5), "
          "sequential, overlap porosity. Why these reductions preserve the physics: the normalised base excess "
          "(1-n)(rho_s-rho_f)/rho_f does not depend on H; the phases last H/v_h (v_h the hindered settling velocity, "
          "unchanged: same grains, fluid and porosity), so the whole history maps onto the thesis's by t v_h/H; the "
          "contact stiffness enters only through the overlap under the deposit's weight, delta/D = (1-n)(rho_s-rho_f) g H "
          "D / K_n, kept the same by K_n proportional to H (here delta/D ~ 1e-7 statically, ~3e-4 at impact: rigid "
          "grains either way); undamped linear springs restitute e = 1 for any K_n, and the collision time (%.1e s) "
          "stays far below the drag response time (~0.1 s); the DEM step keeps the thesis run's ratio to the critical "
          "step (lambda = %.2f of sqrt(m_min/K_n), Eq. 4.1). What a 10x shorter prism does change: the grains' "
          "acceleration to v_h (~0.05 s) is a larger fraction of the shorter history, so the measured peak sits further "
          "below the analytic value and the peak is read, as in the thesis, from the intercept of the linear "
          "dissipation line; segregation is measured over %d grains instead of 6000.",
          H, s.n, s.ncell[0], s.ncell[1], s.ncell[2], s.n0, cf.kn, cf.dt, cf.interval, dtf,
          CP_PI * sqrt(2650 * CP_PI / 6 * 8e-9 / 2 / cf.kn), lam, s.n);
  cp_sed_layers L0, L1;
  if (cp_sed_layers_measure(&s, &L0)) return 2;

  char path[512];
  FILE *csv = fopen(vr_csv_path(path, sizeof path, "coupler_sedimentation"), "w");
  if (csv) fprintf(csv, "# t_s excess_floor excess_cell floor_contact total vz_settling n_settling ek ep dissipated e0=%.5f\n", e0);
  printf("batch sedimentation: H = %.3f m, %d grains, n0 = %.4f, analytic excess %.4f, dt %.3g s\n", H, s.n, s.n0, e0, cf.dt);
  cp_sed_row *rows = NULL;
  int nr = 0;
  CP_DIE(s.ctx, cp_sed_run(&s, t_end, 0.0025, csv, 1, &rows, &nr));
  if (csv) fclose(csv);
  if (cp_sed_layers_measure(&s, &L1)) return 2;
  const double wall_s = vr_now() - wall0;
  cp_sed_fit F;
  cp_sed_analyse(rows, nr, e0, s.n, &F);
  const int ip = F.ip, ix = F.ix, nf = F.nf;
  const double slope = F.slope, icpt = F.icpt, r2 = F.r2, vh = F.vh, tmean = F.tmean, tdev = F.tdev, ekmax = F.ekmax;
  /* Kynch (1952): the suspension (solid fraction c0) meets the sediment (c_b) after
   * t_K = H_s (1 - c0/c_b) / v_h, the excess falling linearly from e0 to ~0 meanwhile */
  const double c0 = 1 - s.n0, cb = L1.solid_fraction, tK = vh > 0 ? s.hs * (1 - c0 / cb) / vh : 0;
  const double slopeK = tK > 0 ? -e0 / tK : 0;
  const cp_sed_row *last = nr ? &rows[nr - 1] : NULL;
  const double diss = F.diss;

  char o[64], rf[64], e[64], note[512];
  /* 1. peak */
  snprintf(o, sizeof o, "%.4f at %.3f s", F.peak, rows[ip].t);
  snprintf(rf, sizeof rf, "%.4f (analytic)", e0);
  snprintf(note, sizeof note,
           "largest value of the smoothed history (5 samples of 2.5 ms); tolerance 0.75..0.95 of the analytic value: "
           "the thesis's own peak is 0.94 of it (0.17 / 0.18), and in a 10x shorter prism the grains that reach the "
           "floor during the ~0.05 s acceleration (v_h t_a / H_s ~ 10%%) and the weight still going into momentum "
           "lower it further (expected ~0.85)");
  vr_row(&r, EXP, "peak base excess / (rho_f g H)", o, "0.17", rf, vr_relerr(e, sizeof e, F.peak, e0), wall_s,
         F.peak >= 0.75 * e0 && F.peak <= 0.95 * e0 ? VR_PASS : VR_FAIL, note);
  snprintf(o, sizeof o, "%.4f", icpt);
  vr_row(&r, EXP, "intercept of the dissipation line (point A)", o, "0.178", rf, vr_relerr(e, sizeof e, icpt, e0), 0,
         VR_INFO,
         "the least-squares line through the dissipation phase extrapolated to t = 0, the thesis's estimate of the "
         "peak; here the plateau before the decline is relatively longer (acceleration), which tilts the line up");
  /* 2. linear phase */
  snprintf(o, sizeof o, "R^2 = %.3f", r2);
  snprintf(note, sizeof note, "least-squares line through the smoothed history over %.3f .. %.3f s (%d samples, from "
           "the peak until the excess falls below 0.15 e0); tolerance R^2 >= 0.9 (the smoothed samples still scatter "
           "by ~0.01 with the floor impacts)", rows[ip].t, rows[ix].t, nf);
  vr_row(&r, EXP, "linear dissipation phase", o, "linear", "Kynch (1952): linear", "—", 0, r2 >= 0.9 ? VR_PASS : VR_FAIL,
         note);
  snprintf(o, sizeof o, "%.3f /s", slope);
  snprintf(rf, sizeof rf, "%.3f /s (Kynch)", slopeK);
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
         "Stokes time unit, a scale this reduced case does not preserve since the acceleration time is H-independent)");
  /* 3. total base stress */
  snprintf(o, sizeof o, "%.4f (max dev %.1f%%)", tmean, 100 * tdev);
  vr_row(&r, EXP, "total base stress (u + F/S) / analytic", o, "constant", "1 (weight)", vr_relerr(e, sizeof e, tmean, 1.0), 0,
         fabs(tmean - 1) <= 0.05 ? VR_PASS : VR_FAIL,
         "Eq. 6.24 less the hydrostatic part, over 1 = the buoyant weight of all grains per area; mean over t >= t_peak "
         "(tolerance 5%), and the largest deviation of the smoothed history (information: the grains are undamped, "
         "e = 1, so impacts on the floor and elastic waves in the young deposit make the contact force swing)");
  /* 4. energy */
  snprintf(o, sizeof o, "%.3f", diss);
  snprintf(note, sizeof note,
           "1 - (E_p + E_k)/E_0 at t = %.3f s with E_0 = sum m g z (Eq. 6.25); tolerance +-0.05: for a deposit the "
           "fraction is 1 - z_cm,final/z_cm,initial = 1 - %.4f/%.4f, set by the deposit's solid fraction %.3f",
           last ? last->t : 0, L1.zcm, s.zcm0, cb);
  vr_row(&r, EXP, "dissipated fraction of E_0", o, "~0.80", "—", vr_relerr(e, sizeof e, diss, 0.80), 0,
         fabs(diss - 0.80) <= 0.05 ? VR_PASS : VR_FAIL, note);
  snprintf(o, sizeof o, "%.4f (%.4f at H = 1 m)", ekmax, ekmax * H);
  vr_row(&r, EXP, "peak kinetic energy / E_0", o, "~0.01", "—", vr_relerr(e, sizeof e, ekmax * H, 0.01), 0, VR_INFO,
         "the largest 2.5 ms sample of (translational + rotational) kinetic energy over E_0; the grains' kinetic "
         "energy (~v_h^2) does not depend on H while E_0 does (~H), so the ratio is also given scaled to the thesis's "
         "1 m prism (times H / 1 m); the error column compares that");
  /* 5. segregation */
  double corr = 0;
  CP_DIE(s.ctx, cp_sed_rank_corr(&s, &corr));
  snprintf(o, sizeof o, "%.3f", corr);
  snprintf(rf, sizeof rf, "< %.3f (3 sigma)", -3 / sqrt((double)s.n));
  snprintf(note, sizeof note,
           "correlation between a grain's diameter and the change of its height rank from the start (negative: coarse "
           "grains end lower than they started); without segregation it is 0 +- 1/sqrt(N) = %.3f; tolerance: below "
           "-3/sqrt(N)", 1 / sqrt((double)s.n));
  vr_row(&r, EXP, "segregation: coarse grains to the base", o, "coarse to the base, fines on top", rf, "—", 0,
         corr < -3 / sqrt((double)s.n) ? VR_PASS : VR_FAIL, note);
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
  FILE *fit = fopen(vr_csv_path(path, sizeof path, "coupler_sedimentation_fit"), "w");
  if (fit) {
    fprintf(fit, "# t_s fitted_excess analytic\n0 %.5f %.5f\n%.5f %.5f %.5f\n", icpt, e0, rows[ix].t, icpt + slope * rows[ix].t, e0);
    fclose(fit);
  }
  vr_plot(&r, EXP, "coupler_sedimentation",
          "Base excess pore pressure, floor contact stress and their sum (total base stress, Eq. 6.24) over rho_f g H, "
          "against time (2.5 ms averages); the analytic excess and the fitted dissipation line");
  double tm[3];
  CP_DIE(s.ctx, granula_coupler_diagnostics(s.c, GRANULA_CDIAG_TIMING, tm));
  printf("wall %.0f s (DEM %.1f, fluid %.1f, coupling %.1f)\n", wall_s, tm[0], tm[1], tm[2]);
  free(rows);
  cp_sed_free(&s);
  return vr_close(&r);
}
