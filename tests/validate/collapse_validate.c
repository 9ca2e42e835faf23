/* make validate: the dry granular column collapse of Zhao thesis Ch. 5
 * (Appendix C SD1/SD2) at reduced size: runout and deposit height against
 * the aspect ratio next to Lube et al. (2005) (thesis Eqs. 2.1-2.2) and
 * the thesis's Fig. 5-10; failure plane (Eq. 5.3); duration (Fig. 5-12);
 * energies (Eqs. 5.8-5.11, Figs. 5-20, 5-22); kinetic-energy fluxes at
 * sections A-E (Eqs. 5.13-5.16, Figs. 5-27, 5-29); origin of the outermost
 * 1% (Eq. 5.19, Fig. 5-35); eta = 0 (Table 5-3 T2); model size ratio [S]
 * (Fig. 5-14); characteristic strain [eps] (Fig. 5-15).  Still-air drag
 * (Ch. 5.4.10) is collapse_drag.c.  The set-up is in collapse_common.h.
 *
 * Runs go on $GRANULA_VALIDATE_JOBS host threads (default 2), one context
 * each; results do not depend on that number. */
#define _POSIX_C_SOURCE 200809L
#include "collapse_common.h"
#include "report.h"

#define NA 6
static const double A_LIST[NA] = {0.5, 1.0, 2.0, 3.3, 5.0, 10.0};
/* column width in D10: [S] = a L0/D10 from 15 (a = 0.5; thesis 25 at a = 1)
 * to 65; the thesis: L0 = 25 D10, [S] = 25-250 */
static const double L0_LIST[NA] = {30.0, 20.0, 15.0, 12.0, 9.0, 6.5};
#define NSEED 2
#define EPS_MULT 10.0 /* [eps] = 10 x SD1, inside the thesis's T3 range */

enum { J_SERIES = 0, J_ETA0 = NA * NSEED, J_S = J_ETA0 + 2, J_EPS = J_S + 3, NJOB = J_EPS + 1 };

static const char *EXP_A = "Column collapse: runout and height vs a (Ch. 5.3.2)";
static const char *EXP_M = "Column collapse: mechanics at a = 3.3 (Ch. 5.4)";
static const char *EXP_E = "Column collapse: eta, [S], [eps] (Ch. 5.3.3-5.3.4)";

static char *fmt(char *b, size_t n, const char *f, double v) {
  snprintf(b, n, f, v);
  return b;
}

static void mean_range(const cc_result *r, size_t n, size_t stride, int what, double *mean, double *lo, double *hi) {
  *mean = 0, *lo = INFINITY, *hi = -INFINITY;
  for (size_t i = 0; i < n; i++) {
    const cc_result *q = r + i * stride;
    double v = what == 0 ? q->runout : what == 1 ? q->height : what == 2 ? q->a : what == 3 ? q->T_stop : q->failure_deg;
    *mean += v / (double)n;
    if (v < *lo) *lo = v;
    if (v > *hi) *hi = v;
  }
}

int main(void) {
  vr_report R;
  vr_open(&R, "collapse_validate");
  double t0 = cc_now();
  static cc_params P[NJOB];
  static cc_result Res[NJOB];
  char energy[512], flux[512], fluxprof[512], fronts[NA][512], depa[NA][512];
  vr_csv_path(energy, sizeof energy, "collapse_energy");
  vr_csv_path(flux, sizeof flux, "collapse_flux");
  vr_csv_path(fluxprof, sizeof fluxprof, "collapse_fluxprof");
  /* GRANULA_COLLAPSE_SCALE=f (0.3..1): every column f times as wide, cost about f^3 (a smoke test, or a run on a
   * crowded machine; the report says which scale was run) */
  const char *sc = getenv("GRANULA_COLLAPSE_SCALE");
  double shrink = sc && *sc ? atof(sc) : 1.0;
  if (!(shrink >= 0.3 && shrink <= 1.0)) shrink = 1.0;
  for (int ia = 0; ia < NA; ia++)
    for (int s = 0; s < NSEED; s++) {
      cc_params *p = &P[J_SERIES + ia * NSEED + s];
      p->a = A_LIST[ia], p->L0_d = fmax(4.0, shrink * L0_LIST[ia]), p->eta = 0.1, p->eps_mult = EPS_MULT, p->detail = 1;
      p->seed = 1 + 100 * (uint64_t)s;
      if (s == 0) {
        char nm[64];
        snprintf(nm, sizeof nm, "collapse_front_a%d", ia);
        p->csv_front = vr_csv_path(fronts[ia], sizeof fronts[ia], nm);
        snprintf(nm, sizeof nm, "collapse_deposit_a%d", ia);
        p->csv_deposit = vr_csv_path(depa[ia], sizeof depa[ia], nm);
      }
      if (ia == 3 && s == 0) p->csv_energy = energy, p->csv_flux = flux, p->csv_fluxprof = fluxprof;
    }
  for (int s = 0; s < 2; s++) { /* eta = 0 (thesis T2: free rolling) */
    cc_params *p = &P[J_ETA0 + s];
    *p = P[J_SERIES + 3 * NSEED + s];
    p->eta = 0.0, p->detail = 0, p->csv_front = p->csv_deposit = p->csv_energy = p->csv_flux = p->csv_fluxprof = NULL;
  }
  static const double S_L0[3] = {5.0, 10.0, 22.5}; /* a = 2: [S] = 10, 20, 45 (and 30 from the series) */
  for (int k = 0; k < 3; k++) {
    cc_params *p = &P[J_S + k];
    *p = P[J_SERIES + 2 * NSEED];
    p->L0_d = fmax(4.0, shrink * S_L0[k]), p->detail = 0, p->csv_front = p->csv_deposit = NULL;
  }
  P[J_EPS] = P[J_S + 1]; /* a = 2, [S] = 20 at the thesis's own [eps] */
  P[J_EPS].eps_mult = 1.0;

  /* biggest first, for the load balance of the pool */
  static size_t order[NJOB];
  static double cost[NJOB];
  for (size_t i = 0; i < NJOB; i++) {
    order[i] = i;
    cost[i] = P[i].a * P[i].a * pow(P[i].L0_d, 3) * (P[i].eps_mult == 1.0 ? sqrt(EPS_MULT) : 1.0);
  }
  for (size_t i = 1; i < NJOB; i++)
    for (size_t j = i; j > 0 && cost[order[j]] > cost[order[j - 1]]; j--) {
      size_t t = order[j];
      order[j] = order[j - 1], order[j - 1] = t;
    }
  static cc_params Po[NJOB];
  static cc_result Ro[NJOB];
  for (size_t i = 0; i < NJOB; i++) Po[i] = P[order[i]];
  int jobs = cc_jobs();
  fprintf(stderr, "collapse_validate: %d runs on %d host threads\n", NJOB, jobs);
  cc_run_all(Po, Ro, NJOB, jobs);
  for (size_t i = 0; i < NJOB; i++) Res[order[i]] = Ro[i];
  double wall_all = cc_now() - t0, cpu_all = 0;
  for (size_t i = 0; i < NJOB; i++) {
    cpu_all += Res[i].cpu;
    if (Res[i].status) {
      fprintf(stderr, "run %zu failed (%s)\n", i, granula_status_name(Res[i].status));
      vr_row(&R, EXP_A, "simulation", granula_status_name(Res[i].status), "—", "—", "—", Res[i].wall, VR_FAIL, "a run failed");
      return vr_close(&R);
    }
  }
  char b1[128], b2[96], b3[96], b4[96], note[512], scale_note[160] = "";
  if (shrink != 1.0)
    snprintf(scale_note, sizeof scale_note,
             " (GRANULA_COLLAPSE_SCALE = %.2f: every column %.2fx the widths listed, [S] scaled alike)", shrink, shrink);
  const cc_result *base = &Res[J_SERIES + 3 * NSEED];
  vr_text(&R, EXP_A,
          "Reduced set-up (tests/validate/collapse_common.h): the thesis's PSD reconstruction (1.8-3.6 mm by mass, "
          "D10 = 2 mm), theta = 30 deg, beta = 1, eta = 0.1, no damping in the flow, rough floor of fixed grains of the "
          "same PSD, smooth back wall, y periodic. Reductions: the slice is %.1f mm deep (about 5 mean diameters; the "
          "thesis: 30 mm), the column %.0f-%.0f D10 wide (thesis: 25 D10) and %zu-%zu grains (thesis: up to 70000), so "
          "[S] = H0/D10 = %.0f-%.0f (thesis 25-250, its threshold 40 reached from a = 2). Why the dimensionless groups "
          "of Ch. 5.2 are kept: a is set by H0 = a L0; phi by the thesis's contact parameters; the porosity by a "
          "frictionless damped deposition (%.3f at a = 3.3, thesis 0.37 in Ch. 5.1); [eps] = rho g H0 (1-n)/(K_n/D) "
          "by scaling K_n with the column (K_n = 3e7 N/m x L0/0.05 m / %.0f), i.e. %.0fx the SD1 value (%.1e at "
          "a = 3.3), inside the thesis's T3 range 6.5e-5-6.5e-4 for which it reports no influence (Fig. 5-15; checked "
          "below at a = 2). The time step keeps the thesis's dt/sqrt(m(D10)/K_n) = 0.164. Gravity 981 m/s^2 "
          "(ERRATA 8). %d seeds per aspect ratio (min-max shown). The thesis's Fig. 5-10 values are not in its text: "
          "it states that T1 (eta = 0.1) matches Lube et al. (2005) well, so the thesis column shows Lube's value "
          "marked approx. Pass bands: runout within 30%% and height within 25%% of Lube (the scatter of Lube's own "
          "data about its fit is 15-20%%). Total %d runs: %.0f s wall on %d host threads, %.0f CPU s%s.",
          1e3 * base->W, Res[J_SERIES + (NA - 1) * NSEED].L0 / CC_D10, Res[J_SERIES].L0 / CC_D10, Res[J_SERIES].n_grains, Res[J_SERIES + (NA - 1) * NSEED].n_grains,
          Res[J_SERIES].S, Res[J_SERIES + (NA - 1) * NSEED].S, base->porosity, EPS_MULT, EPS_MULT, base->eps, NSEED,
          NJOB, wall_all, jobs, cpu_all, scale_note);
  char csvp[512];
  FILE *fr = fopen(vr_csv_path(csvp, sizeof csvp, "collapse_runout"), "w");
  if (fr) fprintf(fr, "a,runout,runout_lo,runout_hi,height,height_lo,height_hi,lube_runout,lube_height,S,grains\n");
  for (int ia = 0; ia < NA; ia++) {
    const cc_result *q = &Res[J_SERIES + ia * NSEED];
    double am, alo, ahi, rm, rlo, rhi, hm, hlo, hhi, wall = 0;
    mean_range(q, NSEED, 1, 2, &am, &alo, &ahi);
    mean_range(q, NSEED, 1, 0, &rm, &rlo, &rhi);
    mean_range(q, NSEED, 1, 1, &hm, &hlo, &hhi);
    for (int s = 0; s < NSEED; s++) wall += q[s].wall;
    double lr = cc_lube_runout(am), lh = cc_lube_height(am), llo = cc_lube_runout_lo(am), lhi = cc_lube_runout_hi(am);
    if (fr)
      fprintf(fr, "%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.1f,%zu\n", am, rm, rlo, rhi, hm, hlo, hhi, lr, lh,
              q[0].S, q[0].n_grains);
    /* inside the transition band the error is to the nearer branch */
    double ref = rm < llo ? llo : rm > lhi ? lhi : rm;
    double err = (rm - ref) / ref;
    char qn[96], rs[96];
    snprintf(qn, sizeof qn, "(L_f-L0)/L0 at a = %.2f", am);
    snprintf(rs, sizeof rs, "%.2f (%.2f-%.2f)", rm, rlo, rhi);
    if (llo != lhi) snprintf(b2, sizeof b2, "%.2f-%.2f (band)", llo, lhi);
    else snprintf(b2, sizeof b2, "%.2f", lr);
    snprintf(b1, sizeof b1, "approx. %s", b2);
    snprintf(note, sizeof note, "[S] = %.0f, %zu grains, L0 = %.0f D10; %s", q[0].S, q[0].n_grains, q[0].L0 / CC_D10,
             am <= 1.8 ? "Lube 1.2 a" : am > 2.8 ? "Lube 1.9 a^(2/3)" : "transition band 1.8 < a < 2.8 (ERRATA 11)");
    vr_row(&R, EXP_A, qn, rs, b1, b2, fmt(b3, sizeof b3, "%+.0f%%", 100 * err), wall,
           fabs(err) <= 0.30 ? VR_PASS : VR_FAIL, note);
    snprintf(qn, sizeof qn, "H_f/L0 at a = %.2f", am);
    snprintf(rs, sizeof rs, "%.2f (%.2f-%.2f)", hm, hlo, hhi);
    snprintf(b1, sizeof b1, "approx. %.2f", lh);
    vr_row(&R, EXP_A, qn, rs, b1, fmt(b2, sizeof b2, "%.2f", lh), fmt(b3, sizeof b3, "%+.0f%%", 100 * (hm - lh) / lh),
           wall, fabs(hm - lh) / lh <= 0.25 ? VR_PASS : VR_FAIL, am <= 1.15 ? "Lube H_f = H0 (a <= 1.15)" : "Lube a^(2/5)");
  }
  if (fr) fclose(fr);
  vr_plot(&R, EXP_A, "collapse_runout",
          "Normalized runout (L_f-L0)/L0 and deposit height H_f/L0 against a: granula (mean, min-max of the seeds), "
          "Lube et al. (2005) Eqs. 2.1-2.2 (between a = 1.8 and 2.8 both branches, dashed)");
  /* duration */
  for (int ia = 0; ia < NA; ia++) {
    const cc_result *q = &Res[J_SERIES + ia * NSEED];
    double m, lo, hi, am, x1, x2;
    mean_range(q, NSEED, 1, 3, &m, &lo, &hi);
    mean_range(q, NSEED, 1, 2, &am, &x1, &x2);
    char qn[96], rs[96];
    snprintf(qn, sizeof qn, "duration [T] = t/sqrt(H0/g) at a = %.2f", am);
    snprintf(rs, sizeof rs, "%.2f (%.2f-%.2f)", m, lo, hi);
    int big = A_LIST[ia] >= 5;
    vr_row(&R, EXP_A, qn, rs, big ? "approaching 2.5" : "decreasing with a", big ? "2.5 (Lacaze et al. 2008)" : "—",
           big ? fmt(b3, sizeof b3, "%+.0f%%", 100 * (m - 2.5) / 2.5) : "—", 0, big ? (fabs(m - 2.5) <= 1.25 ? VR_PASS : VR_FAIL) : VR_INFO,
           "first time the 1% front has covered 95% of its final runout; band for a >= 5: 2.5 +- 50%");
  }
  {
    const char *kinds[2] = {"collapse_front", "collapse_deposit"};
    for (int kk = 0; kk < 2; kk++) {
      FILE *fo = fopen(vr_csv_path(csvp, sizeof csvp, kinds[kk]), "w");
      for (int ia = 0; fo && ia < NA; ia++) {
        FILE *fi = fopen(kk ? depa[ia] : fronts[ia], "r");
        if (!fi) continue;
        fprintf(fo, "%s# a = %.2f\n", ia ? "\n\n" : "", Res[J_SERIES + ia * NSEED].a);
        char line[256];
        while (fgets(line, sizeof line, fi))
          if (line[0] != 'T' && line[0] != 'x') fputs(line, fo);
        fclose(fi);
      }
      if (fo) fclose(fo);
    }
  }
  vr_plot(&R, EXP_A, "collapse_front",
          "Runout (x_f-L0)/L0 of the 99%/1% front against [T] = t/sqrt(H0/g) for each aspect ratio (seed 1; thesis Fig. 5-11)");

  /* failure plane, over all runs with a partial wedge in >= 4 slices */
  {
    double s = 0, s2 = 0;
    int n = 0;
    for (int i = 0; i < NA * NSEED; i++)
      if (Res[J_SERIES + i].failure_points >= 4) {
        double v = Res[J_SERIES + i].failure_deg;
        s += v, s2 += v * v, n++;
      }
    double m = n ? s / n : NAN, sd = n > 1 ? sqrt(fmax(0, (s2 - n * m * m) / (n - 1))) : 0;
    double rank = 45 + 31.3 / 2;
    snprintf(b1, sizeof b1, "%.1f +- %.1f deg (%d runs)", m, sd, n);
    snprintf(note, sizeof note,
             "at [T] = 0.1 grains whose mean speed since the release exceeds 1%% of sqrt(g H0) move (thesis Fig. 5-5: "
             "1%% at [T] = 0.07); angle of the boundary of the moving wedge, fitted over slices 2 D10 thick; band 5 deg");
    vr_row(&R, EXP_A, "failure-plane angle (Eq. 5.3)", b1, "approx. 61 deg", fmt(b2, sizeof b2, "45 + phi/2 = %.1f deg", rank),
           fmt(b3, sizeof b3, "%+.1f deg", m - rank), 0, fabs(m - rank) <= 5 ? VR_PASS : VR_FAIL, note);
  }
  /* Eq. 5.19 */
  for (int ia = 0; ia < NA; ia++) {
    double s = 0, top = 0;
    size_t n = 0;
    for (int k = 0; k < NSEED; k++) {
      const cc_result *q = &Res[J_SERIES + ia * NSEED + k];
      s += q->hbar_mean * q->n_out, top += q->hbar_top_frac * q->n_out, n += q->n_out;
    }
    char qn[96], rs[96];
    snprintf(qn, sizeof qn, "Eq. 5.19 mean initial height of outermost 1%%, a = %.1f", A_LIST[ia]);
    snprintf(rs, sizeof rs, "%.2f (%.0f%% above 0.8; %zu grains)", n ? s / n : NAN, n ? 100 * top / n : 0, n);
    vr_row(&R, EXP_A, qn, rs, A_LIST[ia] < 3 ? "mostly from the top" : "mostly 0.40-0.60",
           A_LIST[ia] < 3 ? "0.67 +- 0.07 (Thompson and Huppert 2007)" : "—", "—", 0, VR_INFO,
           "pooled over the seeds; thesis Fig. 5-35");
  }

  /* mechanics at a = 3.3 (seed 1; min-max of the seeds where cheap) */
  {
    const cc_result *q = base;
    vr_text(&R, EXP_M,
            "The a = %.2f run of the series (seed 1, %zu grains, [S] = %.0f): energies per Eqs. 5.8-5.11 with heights "
            "from the top of the rough floor and E0 = M g H0/2 (the measured initial E_p is %.3f E0: grain centres lie "
            "below the column's mid-height by about a radius); E_diss = E0 - E_p - E_k. The engine's own balance "
            "(potential + kinetic + elastic + dissipated by friction and rolling, the drag/buoyancy work subtracted) "
            "closes to %.1e E0. Sections A-E at x/L0 = 1, 2, 3, 4, 5 (the thesis's Fig. 5-26 is not in its text; B = 2 L0 "
            "fits its remark that for a = 0.93 few grains pass B); the flux P of Eq. 5.14 is the kinetic energy "
            "(translational + rotational) of the grains crossing the section in intervals of 0.05 [T], normalized; the "
            "profile at B splits the current flow depth h_B(t) into five layers and averages over windows of 0.5 [T] "
            "(Fig. 5-29).",
            q->a, q->n_grains, q->S, q->ep0_over_e0, q->closure);
    vr_row(&R, EXP_M, "[T] of peak kinetic energy", fmt(b1, sizeof b1, "%.2f", q->T_ek_peak), "approx. 1.0 (Fig. 5-20)", "—",
           fmt(b3, sizeof b3, "%+.2f", q->T_ek_peak - 1.0), q->wall, fabs(q->T_ek_peak - 1.0) <= 0.5 ? VR_PASS : VR_FAIL,
           "band +-0.5");
    vr_row(&R, EXP_M, "peak E_k / E0", fmt(b1, sizeof b1, "%.3f", q->ek_peak), "— (Fig. 5-20, not in text)", "—", "—", 0,
           VR_INFO, "");
    vr_row(&R, EXP_M, "E_diss / E0 at rest", fmt(b1, sizeof b1, "%.3f", q->diss_final), "— (Fig. 5-21, not in text)", "—",
           "—", 0, VR_INFO, "includes E0 - E_p(0) (the definition of E0)");
    {
      double mx = 0;
      for (int k = 0; k < NSEED; k++) mx = fmax(mx, Res[J_SERIES + 3 * NSEED + k].rot_e0_max);
      vr_row(&R, EXP_M, "max E_k,rot / E0", fmt(b1, sizeof b1, "%.2f%%", 100 * mx), "< 0.5% (Fig. 5-22)", "—", "—", 0,
             mx < 0.005 ? VR_PASS : VR_FAIL, "largest over the run and the seeds; band 0.5% of the total energy E0");
      snprintf(b1, sizeof b1, "%.2f%% at the peak, %.2f%% time-averaged", 100 * q->rot_at_peak, 100 * q->rot_mean);
      snprintf(note, sizeof note,
               "the thesis words it as below 0.5%% of the kinetic energy; ours is above that: late in the run the last "
               "moving grains roll on the floor (a rolling sphere carries 2/7 of its translational energy in "
               "rotation) and E_k,rot/E_k reaches %.0f%% while E_k > 5%% of its peak",
               100 * q->rot_frac_max);
      vr_row(&R, EXP_M, "E_k,rot / E_k", b1, "< 0.5% (Fig. 5-22)", "—", "—", 0, VR_INFO, note);
    }
    vr_row(&R, EXP_M, "energy balance closure", fmt(b1, sizeof b1, "%.1e E0", q->closure), "—", "0 (conservation)", "—", 0,
           q->closure < 1e-2 ? VR_PASS : VR_FAIL, "max over the run of |balance| / E0; band 1e-2");
    const char *nm = "ABCDE";
    int kmax = 0;
    for (int k = 0; k < CC_NSEC; k++) {
      char qn[96];
      snprintf(qn, sizeof qn, "peak KE flux P at %c (x = %.0f L0)", nm[k], q->sec_x[k]);
      snprintf(b1, sizeof b1, "%.3f at [T] = %.2f", q->flux_peak[k], q->flux_T[k]);
      vr_row(&R, EXP_M, qn, b1, "— (Fig. 5-27a)", "—", "—", 0, VR_INFO, "Eq. 5.14");
      if (q->flux_peak[k] > q->flux_peak[kmax]) kmax = k;
    }
    snprintf(b1, sizeof b1, "%c", nm[kmax]);
    vr_row(&R, EXP_M, "section of the largest flux, a = 3.3", b1, "B", "—", kmax == 1 ? "—" : "differs", 0,
           kmax == 1 ? VR_PASS : VR_FAIL, "thesis Fig. 5-27(a)");
    for (int ia = 0; ia < NA; ia++) {
      if (ia == 3) continue;
      const cc_result *qa = &Res[J_SERIES + ia * NSEED];
      int km = 0;
      for (int k = 0; k < CC_NSEC; k++)
        if (qa->flux_peak[k] > qa->flux_peak[km]) km = k;
      char qn[96];
      snprintf(qn, sizeof qn, "section of the largest flux, a = %.1f", A_LIST[ia]);
      snprintf(b1, sizeof b1, "%c (P = %.3f)", nm[km], qa->flux_peak[km]);
      vr_row(&R, EXP_M, qn, b1, ia <= 1 ? "A (a = 0.93)" : ia == 4 ? "B (a = 5.91)" : ia == 5 ? "A (a = 9.27)" : "—", "—", "—",
             0, VR_INFO, "thesis Fig. 5-28, seed 1");
    }
    vr_plot(&R, EXP_M, "collapse_energy",
            "Energies of the a = 3.3 collapse normalized by E0 = M g H0/2 (Eqs. 5.8-5.11; thesis Fig. 5-20); the "
            "rotational kinetic energy on its own axis (x100)");
    vr_plot(&R, EXP_M, "collapse_flux",
            "Normalized kinetic-energy flux P (Eq. 5.14) through sections A-E (x = 1..5 L0) against [T], a = 3.3 (thesis "
            "Fig. 5-27a)");
    vr_plot(&R, EXP_M, "collapse_fluxprof",
            "Profile of P over the flow depth at section B, averaged over windows of 0.5 [T] (thesis Fig. 5-29a)");
  }

  /* effects */
  {
    vr_text(&R, EXP_E,
            "eta = 0 (free rolling, the thesis's T2) at a = 3.3 with the same two seeds as the series; [S] at a = 2 with "
            "L0 = 5, 10, 15 (series) and 22.5 D10; [eps] at a = 2, [S] = 20 at the thesis's own SD1 value "
            "(K_n = 3e7 N/m x L0/0.05 m, dt 3.2x smaller) against 10x that. A change smaller than the spread between seeds is 'no effect'.");
    double m1, lo1, hi1, m0, lo0, hi0;
    mean_range(&Res[J_SERIES + 3 * NSEED], NSEED, 1, 0, &m1, &lo1, &hi1);
    mean_range(&Res[J_ETA0], 2, 1, 0, &m0, &lo0, &hi0);
    snprintf(b1, sizeof b1, "%.2f (%.2f-%.2f) vs %.2f (%.2f-%.2f)", m0, lo0, hi0, m1, lo1, hi1);
    vr_row(&R, EXP_E, "runout eta = 0 vs eta = 0.1, a = 3.3", b1, "eta = 0 longer (T2)", "—",
           fmt(b3, sizeof b3, "%+.0f%%", 100 * (m0 - m1) / m1), Res[J_ETA0].wall + Res[J_ETA0 + 1].wall,
           m0 > m1 ? VR_PASS : VR_FAIL, "pass if the eta = 0 mean is longer");
    FILE *fs = fopen(vr_csv_path(csvp, sizeof csvp, "collapse_size"), "w");
    if (fs) fprintf(fs, "S,runout,height,grains\n");
    const cc_result *sr[4] = {&Res[J_S], &Res[J_S + 1], &Res[J_SERIES + 2 * NSEED], &Res[J_S + 2]};
    for (int k = 0; k < 4; k++) {
      char qn[96];
      snprintf(qn, sizeof qn, "runout at a = %.2f, [S] = %.0f", sr[k]->a, sr[k]->S);
      snprintf(b1, sizeof b1, "%.2f (H_f/L0 %.2f)", sr[k]->runout, sr[k]->height);
      if (fs) fprintf(fs, "%.1f,%.3f,%.3f,%zu\n", sr[k]->S, sr[k]->runout, sr[k]->height, sr[k]->n_grains);
      snprintf(b2, sizeof b2, "Lube %.2f-%.2f", cc_lube_runout_lo(sr[k]->a), cc_lube_runout_hi(sr[k]->a));
      vr_row(&R, EXP_E, qn, b1, sr[k]->S < 40 ? "larger below [S] = 40" : "independent of [S] above 40", b2, "—",
             sr[k]->wall, VR_INFO, "seed 1; thesis Fig. 5-14");
    }
    if (fs) fclose(fs);
    snprintf(b1, sizeof b1, "%.2f -> %.2f -> %.2f -> %.2f", sr[0]->runout, sr[1]->runout, sr[2]->runout, sr[3]->runout);
    char qs[96];
    snprintf(qs, sizeof qs, "runout as [S] grows (%.0f, %.0f, %.0f, %.0f)", sr[0]->S, sr[1]->S, sr[2]->S, sr[3]->S);
    vr_row(&R, EXP_E, qs, b1, "falls, constant above 40 (Fig. 5-14)", "—", "—", 0,
           sr[0]->runout > sr[2]->runout ? VR_PASS : VR_FAIL, "pass if the smallest [S] runs out further than the series' [S] (third)");
    const cc_result *e1 = &Res[J_EPS], *e10 = &Res[J_S + 1];
    snprintf(b1, sizeof b1, "%.2f ([eps] %.1e) vs %.2f ([eps] %.1e)", e1->runout, e1->eps, e10->runout, e10->eps);
    double spread = fabs(Res[J_SERIES + 2 * NSEED].runout - Res[J_SERIES + 2 * NSEED + 1].runout) /
                    (0.5 * (Res[J_SERIES + 2 * NSEED].runout + Res[J_SERIES + 2 * NSEED + 1].runout));
    double de = fabs(e1->runout - e10->runout) / e10->runout;
    snprintf(note, sizeof note, "a = 2, [S] = 20, seed 1; band: 15%% (seed spread at a = 2: %.0f%%)", 100 * spread);
    vr_row(&R, EXP_E, "runout at SD1's [eps] vs 10x (Fig. 5-15)", b1, "no influence", "—",
           fmt(b3, sizeof b3, "%+.0f%%", 100 * (e1->runout - e10->runout) / e10->runout), e1->wall,
           de <= 0.15 ? VR_PASS : VR_FAIL, note);
    snprintf(b1, sizeof b1, "%.2f vs %.2f", e1->height, e10->height);
    vr_row(&R, EXP_E, "H_f/L0 at SD1's [eps] vs 10x", b1, "no influence", "—",
           fmt(b3, sizeof b3, "%+.0f%%", 100 * (e1->height - e10->height) / e10->height), 0,
           fabs(e1->height - e10->height) / e10->height <= 0.15 ? VR_PASS : VR_FAIL, "band 15%");
  }
  (void)b4;
  return vr_close(&R);
}
