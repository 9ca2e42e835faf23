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
 * each; results do not depend on that number.
 *
 * Parts (GRANULA_COLLAPSE_PARTS, a comma list; default all), each its own
 * report file so that one can be re-run alone:
 *   series   the aspect-ratio series (GRANULA_COLLAPSE_SCALE, GRANULA_COLLAPSE_SEEDS)
 *            -> collapse_validate.tsv (Ch. 5.3.2 and 5.4 rows, the failure plane)
 *   effects  eta = 0 and 0.3 against 0.1, and [eps]        -> collapse_effects.tsv
 *   size     [S] at a = 2, GRANULA_COLLAPSE_SIZE_SEEDS (default 3) seeds per point -> collapse_size.tsv
 *   scale    a = 10 and a = 3.3 at growing column widths (GRANULA_COLLAPSE_SCALE_A
 *            = "10", "3.3" or both)                          -> collapse_scale.tsv
 *   calib    the series again at eta = 0.2, the value at which the triaxial tests
 *            reproduce the thesis's eta = 0.1 angles (docs/scene-triaxial-repose.md
 *            section 4): does one factor 2 in eta also bring the runout to Lube?
 *                                                            -> collapse_calib.tsv
 *   walls    the periodic slice replaced by frictional side walls (a channel like
 *            Lube et al.'s) at a = 10 and 3.3 and three gaps: how much of the
 *            runout excess over Lube the channel's walls can take away
 *                                                            -> collapse_walls.tsv
 *   full     a = 10 at the thesis's own SD1 column width, L0 = 25 D10 ([S] = 250,
 *            ~28000 grains), seed 1, at eta = 0.1 and 0.2; about 50 CPU min per run,
 *            so only when named (not part of "all")   -> collapse_full.tsv
 * With GRANULA_COLLAPSE_CACHE=1 finished runs are kept and re-used
 * (collapse_common.h), so a part can be run in pieces under the CPU lock.
 * `collapse_validate one key=value ...` runs one collapse (see one()). */
#define _POSIX_C_SOURCE 200809L
#include "collapse_common.h"
#include "report.h"

#define NA 6
static const double A_LIST[NA] = {0.5, 1.0, 2.0, 3.3, 5.0, 10.0};
/* column width in D10: [S] = a L0/D10 from 15 (a = 0.5; thesis 25 at a = 1)
 * to 65; the thesis: L0 = 25 D10, [S] = 25-250 */
static const double L0_LIST[NA] = {30.0, 20.0, 15.0, 12.0, 9.0, 6.5};
#define NSEED_MAX 8
#define EPS_MULT 10.0 /* [eps] = 10 x SD1, inside the thesis's T3 range */
/* [S] at a = 2: L0 = 5 .. 20 D10, [S] = 10 .. 40 (thesis Fig. 5-14: an effect below 40) */
#define NSL 5
static const double S_L0[NSL] = {5.0, 7.5, 10.0, 15.0, 20.0};
/* width convergence: a = 10 (the thesis's SD1 column is 25 D10 wide, [S] = 250) and a = 3.3 (SD2: 25 D10, [S] = 82) */
#define NW10 4
#define NW33 4
static const double W10_L0[NW10] = {4.0, 6.5, 9.0, 12.0};
static const double W33_L0[NW33] = {7.2, 12.0, 18.0, 25.0};
/* a second seed up to these widths (a = 10, a = 3.3) */
#define W10_SEED2_MAX 6.5
#define W33_SEED2_MAX 12.0
/* side walls: gaps (mm) and the wall friction angle; the columns are the series' a = 10 and 3.3 */
#define NWG 3
static const double WG_MM[NWG] = {12.5, 25.0, 50.0};
#define WALL_DEG 30.0     /* as rough as the grains (theta) */
#define WALL_DEG_LOW 15.0 /* a smoother wall, e.g. glass */

static const char *EXP_A = "Column collapse: runout and height vs a (Ch. 5.3.2)";
static const char *EXP_M = "Column collapse: mechanics at a = 3.3 (Ch. 5.4)";
static const char *EXP_E = "Column collapse: eta and [eps] (Ch. 5.3.2, 5.3.4)";
static const char *EXP_S = "Column collapse: model size ratio [S] at a = 2 (Ch. 5.3.3)";
static const char *EXP_W = "Column collapse: convergence with the column width in grains (a = 3.3, 10)";
static const char *EXP_C = "Column collapse: the series at eta = 0.2 (the triaxial calibration)";
static const char *EXP_Y = "Column collapse: frictional side walls instead of the periodic slice (a = 3.3, 10)";
static const char *EXP_F = "Column collapse: a = 10 at the thesis's column width (SD1, L0 = 25 D10)";
#ifndef FULL_L0
#define FULL_L0 25.0 /* the thesis's SD1 width in D10 (-DFULL_L0=4 for a quick test of the part) */
#endif
#define CALIB_ETA 0.2
/* the failure-plane reference 45 + phi/2 (thesis Eq. 5.3), phi = the thesis's angle of repose 31.3 deg */
#define RANKINE_DEG (45 + 31.3 / 2)

static char *fmt(char *b, size_t n, const char *f, double v) {
  snprintf(b, n, f, v);
  return b;
}

static double rval(const cc_result *q, int what) {
  switch (what) {
    case 0: return q->runout;
    case 1: return q->height;
    case 2: return q->a;
    case 3: return q->T_stop;
    case 4: return q->failure_deg;
    case 5: return q->rot_e0_max;
    case 6: return q->rot_at_peak;
    default: return q->S;
  }
}

/* mean, min, max and sample standard deviation over n results (stride apart) */
static void mean_range(const cc_result *r, size_t n, size_t stride, int what, double *mean, double *lo, double *hi) {
  *mean = 0, *lo = INFINITY, *hi = -INFINITY;
  for (size_t i = 0; i < n; i++) {
    double v = rval(r + i * stride, what);
    *mean += v / (double)n;
    if (v < *lo) *lo = v;
    if (v > *hi) *hi = v;
  }
}
static double sdev(const cc_result *r, size_t n, size_t stride, int what) {
  double m, lo, hi, s2 = 0;
  mean_range(r, n, stride, what, &m, &lo, &hi);
  for (size_t i = 0; i < n; i++) s2 += pow(rval(r + i * stride, what) - m, 2);
  return n > 1 ? sqrt(s2 / (double)(n - 1)) : 0;
}

static int part_on(const char *name) {
  const char *e = getenv("GRANULA_COLLAPSE_PARTS");
  if (!e || !*e || !strcmp(e, "all")) return 1;
  size_t k = strlen(name);
  for (const char *q = e; (q = strstr(q, name)); q += k)
    if ((q == e || q[-1] == ',') && (q[k] == 0 || q[k] == ',')) return 1;
  return 0;
}

/* a part that runs only when named in GRANULA_COLLAPSE_PARTS */
static int part_named(const char *name) {
  const char *e = getenv("GRANULA_COLLAPSE_PARTS");
  return e && *e && strcmp(e, "all") && part_on(name);
}

static int env_int(const char *name, int def, int lo, int hi) {
  const char *e = getenv(name);
  int v = e && *e ? atoi(e) : def;
  return v < lo ? lo : v > hi ? hi : v;
}

/* job list */
static cc_params P[256];
static cc_result Res[256];
static size_t NJ;
static size_t add_job(const cc_params *p) {
  P[NJ] = *p;
  return NJ++;
}
static cc_params base_params(double a, double L0_d, uint64_t seed) {
  cc_params p;
  memset(&p, 0, sizeof p);
  p.a = a, p.L0_d = L0_d, p.eta = 0.1, p.eps_mult = EPS_MULT, p.seed = seed;
  return p;
}
static uint64_t seed_k(int k) { return 1 + 100 * (uint64_t)k; }

/* the failure plane at SD1's [eps] (FE_S) and at 10x (FE_T) on the same column (part scale) */
static size_t FE_S[12], FE_T[12];
static int NFE;

/* failure-plane rows over a set of runs: the thesis's definition, and the earlier one */
static void failure_rows(vr_report *R, const char *exp, const char *label, const size_t *idx, size_t n) {
  char b1[160], b2[96], b3[96], note[700];
  double s = 0, s2 = 0, so = 0, so2 = 0;
  int k = 0, ko = 0;
  for (size_t i = 0; i < n; i++) {
    const cc_result *q = &Res[idx[i]];
    if (q->failure_points >= 4 && isfinite(q->failure_deg)) s += q->failure_deg, s2 += q->failure_deg * q->failure_deg, k++;
    double o = q->fail_deg_zx[2][1]; /* [T] = 0.1, mean speed, z on x_b: the earlier measurement */
    if (q->fail_np[2][1] >= 4 && isfinite(o)) so += o, so2 += o * o, ko++;
  }
  double m = k ? s / k : NAN, sd = k > 1 ? sqrt(fmax(0, (s2 - k * m * m) / (k - 1))) : 0;
  double mo = ko ? so / ko : NAN, sdo = ko > 1 ? sqrt(fmax(0, (so2 - ko * mo * mo) / (ko - 1))) : 0;
  const double rank = RANKINE_DEG;
  char qn[160];
  snprintf(qn, sizeof qn, "failure-plane angle (Eq. 5.3), %s", label);
  snprintf(b1, sizeof b1, "%.1f +- %.1f deg (%d runs)", m, sd, k);
  snprintf(note, sizeof note,
           "thesis Fig. 5-5: at [T] = 0.07 a grain moves if its speed exceeds 1%% of sqrt(g H0); boundary of the moving "
           "wedge from the moving volume fraction in slices 2 D10 thick, x_b fitted against z where the wedge is partial "
           "(runs with >= 4 slices); band 5 deg. The earlier measurement of this program (mean speed since the release, "
           "[T] = 0.1, z fitted against x_b) gives %.1f +- %.1f deg on the same runs",
           mo, sdo);
  vr_row(R, exp, qn, b1, "approx. 61 deg", fmt(b2, sizeof b2, "45 + phi/2 = %.1f deg", rank),
         fmt(b3, sizeof b3, "%+.1f deg", m - rank), 0, k && fabs(m - rank) <= 5 ? VR_PASS : VR_FAIL, note);
}

/* every run's failure plane at every sampling time, both criteria, both fits (docs/collapse.md) */
static void failure_csv(const char *name, const size_t *idx, size_t n) {
  char csvp[512];
  FILE *ff = fopen(vr_csv_path(csvp, sizeof csvp, name), "w");
  if (!ff) return;
  fprintf(ff, "a,L0_D10,seed,T,criterion,deg,slices,toe_L0,deg_z_on_x\n");
  for (size_t i = 0; i < n; i++) {
    const cc_result *q = &Res[idx[i]];
    for (int it = 0; it < CC_NFT; it++)
      for (int m = 0; m < 2; m++)
        fprintf(ff, "%.2f,%.1f,%llu,%.2f,%s,%.1f,%d,%.2f,%.1f\n", q->a, P[idx[i]].L0_d, (unsigned long long)P[idx[i]].seed,
                CC_FAIL_T[it], m ? "mean_speed" : "speed", q->fail_deg[it][m], q->fail_np[it][m], q->fail_toe[it][m],
                q->fail_deg_zx[it][m]);
  }
  fclose(ff);
}

static int part_series(const size_t *J, int ns, double shrink, double wall_all) {
  vr_report R;
  vr_open(&R, "collapse_validate");
  char b1[160], b2[96], b3[96], note[700], scale_note[200] = "", csvp[512];
  if (shrink != 1.0)
    snprintf(scale_note, sizeof scale_note,
             " (GRANULA_COLLAPSE_SCALE = %.2f: every column %.2fx the widths listed, [S] scaled alike)", shrink, shrink);
  const cc_result *base = &Res[J[3 * ns]];
  double cpu = 0;
  for (int i = 0; i < NA * ns; i++) cpu += Res[J[i]].cpu;
  vr_text(&R, EXP_A,
          "Reduced set-up (tests/validate/collapse_common.h): the thesis's PSD reconstruction (1.8-3.6 mm by mass, "
          "D10 = 2 mm), theta = 30 deg, beta = 1, eta = 0.1, no damping in the flow, rough floor of fixed grains of the "
          "same PSD, smooth back wall, y periodic. Reductions: the slice is %.1f mm deep (about 5 mean diameters; the "
          "thesis: 30 mm), the column %.1f-%.1f D10 wide (thesis: 25 D10) and %zu-%zu grains (thesis: up to 70000), so "
          "[S] = H0/D10 = %.0f-%.0f (thesis 25-250, its threshold 40). Why the dimensionless groups "
          "of Ch. 5.2 are kept: a is set by H0 = a L0; phi by the thesis's contact parameters; the porosity by a "
          "frictionless damped deposition (%.3f at a = 3.3, thesis 0.37 in Ch. 5.1); [eps] = rho g H0 (1-n)/(K_n/D) "
          "by scaling K_n with the column (K_n = 3e7 N/m x L0/0.05 m / %.0f), i.e. %.0fx the SD1 value (%.1e at "
          "a = 3.3), inside the thesis's T3 range 6.5e-5-6.5e-4 for which it reports no influence (Fig. 5-15; checked "
          "in the eta/[eps] section). The time step keeps the thesis's dt/sqrt(m(D10)/K_n) = 0.164. Gravity 981 m/s^2 "
          "(ERRATA 8). %d seeds per aspect ratio (mean, min-max and standard deviation shown). The thesis's Fig. 5-10 "
          "values are not in its text: it states that T1 (eta = 0.1) matches Lube et al. (2005) well, so the thesis "
          "column shows Lube's value marked approx. Pass bands: runout within 30%% and height within 25%% of Lube (the "
          "scatter of Lube's own data about its fit is 15-20%%). The a = 10 column is the narrowest in grains, but its "
          "runout stays 26-35%% above Lube from 4 to 12 D10 (convergence section; docs/collapse.md). %d runs: %.0f "
          "CPU s, the whole program %.0f s wall%s.",
          1e3 * base->W, Res[J[(NA - 1) * ns]].L0 / CC_D10, Res[J[0]].L0 / CC_D10, Res[J[0]].n_grains,
          Res[J[(NA - 1) * ns]].n_grains, Res[J[0]].S, Res[J[(NA - 1) * ns]].S, base->porosity, EPS_MULT, EPS_MULT,
          base->eps, ns, NA * ns, cpu, wall_all, scale_note);
  FILE *fr = fopen(vr_csv_path(csvp, sizeof csvp, "collapse_runout"), "w");
  if (fr) fprintf(fr, "a,runout,runout_lo,runout_hi,height,height_lo,height_hi,lube_runout,lube_height,S,grains\n");
  static cc_result q[NSEED_MAX];
  for (int ia = 0; ia < NA; ia++) {
    for (int s = 0; s < ns; s++) q[s] = Res[J[ia * ns + s]];
    double am, alo, ahi, rm, rlo, rhi, hm, hlo, hhi, wall = 0;
    mean_range(q, ns, 1, 2, &am, &alo, &ahi);
    mean_range(q, ns, 1, 0, &rm, &rlo, &rhi);
    mean_range(q, ns, 1, 1, &hm, &hlo, &hhi);
    double rsd = sdev(q, ns, 1, 0), hsd = sdev(q, ns, 1, 1);
    for (int s = 0; s < ns; s++) wall += q[s].cpu;
    double lr = cc_lube_runout(am), lh = cc_lube_height(am), llo = cc_lube_runout_lo(am), lhi = cc_lube_runout_hi(am);
    if (fr)
      fprintf(fr, "%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.1f,%zu\n", am, rm, rlo, rhi, hm, hlo, hhi, lr, lh,
              q[0].S, q[0].n_grains);
    double err = cc_lube_runout_err(rm, am);
    char qn[96], rs[128];
    snprintf(qn, sizeof qn, "(L_f-L0)/L0 at a = %.2f", am);
    snprintf(rs, sizeof rs, "%.2f (%.2f-%.2f, sd %.2f)", rm, rlo, rhi, rsd);
    if (llo != lhi) snprintf(b2, sizeof b2, "%.2f-%.2f (band)", llo, lhi);
    else snprintf(b2, sizeof b2, "%.2f", lr);
    snprintf(b1, sizeof b1, "approx. %s", b2);
    snprintf(note, sizeof note, "[S] = %.0f, %zu grains, L0 = %.1f D10, %d seeds; %s; wall = CPU s of the seeds", q[0].S,
             q[0].n_grains, q[0].L0 / CC_D10, ns,
             am <= 1.8 ? "Lube 1.2 a" : am > 2.8 ? "Lube 1.9 a^(2/3)" : "transition band 1.8 < a < 2.8 (ERRATA 11)");
    vr_row(&R, EXP_A, qn, rs, b1, b2, fmt(b3, sizeof b3, "%+.0f%%", 100 * err), wall,
           fabs(err) <= 0.30 ? VR_PASS : VR_FAIL, note);
    snprintf(qn, sizeof qn, "H_f/L0 at a = %.2f", am);
    snprintf(rs, sizeof rs, "%.2f (%.2f-%.2f, sd %.2f)", hm, hlo, hhi, hsd);
    snprintf(b1, sizeof b1, "approx. %.2f", lh);
    vr_row(&R, EXP_A, qn, rs, b1, fmt(b2, sizeof b2, "%.2f", lh), fmt(b3, sizeof b3, "%+.0f%%", 100 * (hm - lh) / lh),
           wall, fabs(hm - lh) / lh <= 0.25 ? VR_PASS : VR_FAIL, am <= 1.15 ? "Lube H_f = H0 (a <= 1.15)" : "Lube a^(2/5)");
  }
  if (fr) fclose(fr);
  vr_plot(&R, EXP_A, "collapse_runout",
          "Normalized runout (L_f-L0)/L0 and deposit height H_f/L0 against a: granula (mean, min-max of the seeds), "
          "Lube et al. (2005) Eqs. 2.1-2.2 (between a = 1.8 and 2.8 both branches, dashed)");
  for (int ia = 0; ia < NA; ia++) {
    for (int s = 0; s < ns; s++) q[s] = Res[J[ia * ns + s]];
    double m, lo, hi, am, x1, x2;
    mean_range(q, ns, 1, 3, &m, &lo, &hi);
    mean_range(q, ns, 1, 2, &am, &x1, &x2);
    char qn[96], rs[96];
    snprintf(qn, sizeof qn, "duration [T] = t/sqrt(H0/g) at a = %.2f", am);
    snprintf(rs, sizeof rs, "%.2f (%.2f-%.2f)", m, lo, hi);
    int big = A_LIST[ia] >= 5;
    vr_row(&R, EXP_A, qn, rs, big ? "approaching 2.5" : "decreasing with a", big ? "2.5 (Lacaze et al. 2008)" : "—",
           big ? fmt(b3, sizeof b3, "%+.0f%%", 100 * (m - 2.5) / 2.5) : "—", 0,
           big ? (fabs(m - 2.5) <= 1.25 ? VR_PASS : VR_FAIL) : VR_INFO,
           "first time the 1% front has covered 95% of its final runout (thesis Fig. 5-12: when the runout approaches "
           "a constant value); band for a >= 5: 2.5 +- 50%");
  }
  {
    const char *kinds[2] = {"collapse_front", "collapse_deposit"};
    for (int kk = 0; kk < 2; kk++) {
      FILE *fo = fopen(vr_csv_path(csvp, sizeof csvp, kinds[kk]), "w");
      for (int ia = 0; fo && ia < NA; ia++) {
        const cc_params *pp = &P[J[ia * ns]];
        FILE *fi = fopen(kk ? pp->csv_deposit : pp->csv_front, "r");
        if (!fi) continue;
        fprintf(fo, "%s# a = %.2f\n", ia ? "\n\n" : "", Res[J[ia * ns]].a);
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
  {
    size_t idx[NA * NSEED_MAX];
    for (int i = 0; i < NA * ns; i++) idx[i] = J[i];
    failure_rows(&R, EXP_A, "all aspect ratios", idx, (size_t)(NA * ns));
    failure_csv("collapse_failure_series", idx, (size_t)(NA * ns));
  }
  for (int ia = 0; ia < NA; ia++) {
    double s = 0, top = 0;
    size_t n = 0;
    for (int k = 0; k < ns; k++) {
      const cc_result *qq = &Res[J[ia * ns + k]];
      s += qq->hbar_mean * qq->n_out, top += qq->hbar_top_frac * qq->n_out, n += qq->n_out;
    }
    char qn[96], rs[96];
    snprintf(qn, sizeof qn, "Eq. 5.19 mean initial height of outermost 1%%, a = %.1f", A_LIST[ia]);
    snprintf(rs, sizeof rs, "%.2f (%.0f%% above 0.8; %zu grains)", n ? s / n : NAN, n ? 100 * top / n : 0, n);
    vr_row(&R, EXP_A, qn, rs, A_LIST[ia] < 3 ? "mostly from the top" : "mostly 0.40-0.60",
           A_LIST[ia] < 3 ? "0.67 +- 0.07 (Thompson and Huppert 2007)" : "—", "—", 0, VR_INFO,
           "pooled over the seeds; thesis Fig. 5-35");
  }
  /* mechanics at a = 3.3 */
  {
    const cc_result *qb = base;
    vr_text(&R, EXP_M,
            "The a = %.2f run of the series (seed 1, %zu grains, [S] = %.0f): energies per Eqs. 5.8-5.11 with heights "
            "from the top of the rough floor and E0 = M g H0/2 (the measured initial E_p is %.3f E0: grain centres lie "
            "below the column's mid-height by about a radius); E_diss = E0 - E_p - E_k; E_k,rot = sum of I w^2 / 2 "
            "with I = 2 m r^2 / 5 (thesis Eq. 5.9), the engine's GRANULA_M_KINETIC_ROTATIONAL and granula_energies "
            "agree. The engine's own balance "
            "(potential + kinetic + elastic + dissipated by friction and rolling, the drag/buoyancy work subtracted) "
            "closes to %.1e E0. Sections A-E at x/L0 = 1, 2, 3, 4, 5 (the thesis's Fig. 5-26 is not in its text; B = 2 L0 "
            "fits its remark that for a = 0.93 few grains pass B); the flux P of Eq. 5.14 is the kinetic energy "
            "(translational + rotational) of the grains crossing the section in intervals of 0.05 [T], normalized; the "
            "profile at B splits the current flow depth h_B(t) into five layers and averages over windows of 0.5 [T] "
            "(Fig. 5-29).",
            qb->a, qb->n_grains, qb->S, qb->ep0_over_e0, qb->closure);
    vr_row(&R, EXP_M, "[T] of peak kinetic energy", fmt(b1, sizeof b1, "%.2f", qb->T_ek_peak), "approx. 1.0 (Fig. 5-20)",
           "—", fmt(b3, sizeof b3, "%+.2f", qb->T_ek_peak - 1.0), qb->cpu,
           fabs(qb->T_ek_peak - 1.0) <= 0.5 ? VR_PASS : VR_FAIL, "band +-0.5");
    vr_row(&R, EXP_M, "peak E_k / E0", fmt(b1, sizeof b1, "%.3f", qb->ek_peak), "— (Fig. 5-20, not in text)", "—", "—", 0,
           VR_INFO, "");
    vr_row(&R, EXP_M, "E_diss / E0 at rest", fmt(b1, sizeof b1, "%.3f", qb->diss_final), "— (Fig. 5-21, not in text)",
           "—", "—", 0, VR_INFO, "includes E0 - E_p(0) (the definition of E0)");
    {
      double mx = 0, pk = 0;
      for (int k = 0; k < ns; k++)
        mx = fmax(mx, Res[J[3 * ns + k]].rot_e0_max), pk = fmax(pk, Res[J[3 * ns + k]].rot_at_peak);
      snprintf(note, sizeof note,
               "largest over the run and the seeds; band 0.5%% of E0 (Fig. 5-22's axis is not in the text; this reads "
               "it on Fig. 5-20's E0 scale). The share falls with the column width in grains: see the convergence "
               "section");
      vr_row(&R, EXP_M, "max E_k,rot / E0", fmt(b1, sizeof b1, "%.2f%%", 100 * mx), "< 0.5% (Fig. 5-22)", "—", "—", 0,
             mx < 0.005 ? VR_PASS : VR_FAIL, note);
      snprintf(b1, sizeof b1, "%.2f%% at the peak (largest of the seeds), %.2f%% time-averaged (seed 1)", 100 * pk,
               100 * qb->rot_mean);
      snprintf(note, sizeof note,
               "band 0.5%% of E_k at the kinetic-energy peak (the thesis: below 0.5%% of the kinetic energy). Late in "
               "the run the last moving grains roll "
               "(a sphere rolling without slip carries 2/7 of its translational energy in rotation) and E_k,rot/E_k "
               "reaches %.0f%% while E_k > 5%% of its peak; at the peak it is set by the shear across the flow depth in "
               "grains (see the convergence section)",
               100 * qb->rot_frac_max);
      vr_row(&R, EXP_M, "E_k,rot / E_k", b1, "< 0.5% (Fig. 5-22 text)", "—", "—", 0, pk < 0.005 ? VR_PASS : VR_FAIL, note);
    }
    vr_row(&R, EXP_M, "energy balance closure", fmt(b1, sizeof b1, "%.1e E0", qb->closure), "—", "0 (conservation)", "—",
           0, qb->closure < 1e-2 ? VR_PASS : VR_FAIL, "max over the run of |balance| / E0; band 1e-2");
    const char *nm = "ABCDE";
    int kmax = 0;
    for (int k = 0; k < CC_NSEC; k++) {
      char qn[96];
      snprintf(qn, sizeof qn, "peak KE flux P at %c (x = %.0f L0)", nm[k], qb->sec_x[k]);
      snprintf(b1, sizeof b1, "%.3f at [T] = %.2f", qb->flux_peak[k], qb->flux_T[k]);
      vr_row(&R, EXP_M, qn, b1, "— (Fig. 5-27a)", "—", "—", 0, VR_INFO, "Eq. 5.14");
      if (qb->flux_peak[k] > qb->flux_peak[kmax]) kmax = k;
    }
    snprintf(b1, sizeof b1, "%c", nm[kmax]);
    vr_row(&R, EXP_M, "section of the largest flux, a = 3.3", b1, "B", "—", kmax == 1 ? "—" : "differs", 0,
           kmax == 1 ? VR_PASS : VR_FAIL, "thesis Fig. 5-27(a)");
    for (int ia = 0; ia < NA; ia++) {
      if (ia == 3) continue;
      const cc_result *qa = &Res[J[ia * ns]];
      int km = 0;
      for (int k = 0; k < CC_NSEC; k++)
        if (qa->flux_peak[k] > qa->flux_peak[km]) km = k;
      char qn[96];
      snprintf(qn, sizeof qn, "section of the largest flux, a = %.1f", A_LIST[ia]);
      snprintf(b1, sizeof b1, "%c (P = %.3f)", nm[km], qa->flux_peak[km]);
      vr_row(&R, EXP_M, qn, b1, ia <= 1 ? "A (a = 0.93)" : ia == 4 ? "B (a = 5.91)" : ia == 5 ? "A (a = 9.27)" : "—", "—",
             "—", 0, VR_INFO, "thesis Fig. 5-28, seed 1");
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
  return vr_close(&R);
}

/* eta = 0, 0.1 (the series' a = 3.3 runs), 0.3; [eps] */
static int part_effects(const size_t *J01, const size_t *J00, const size_t *J03, int ne, size_t je1, size_t je10) {
  vr_report R;
  vr_open(&R, "collapse_effects");
  char b1[200], b3[96], note[600];
  vr_text(&R, EXP_E,
          "eta = 0 (free rolling, the thesis's T2) and eta = 0.3 against the thesis's 0.1 at a = 3.3, the column of "
          "the series (%.1f D10 wide), %d seeds each (the same seeds); [eps] at a = 2, L0 = 10 D10 ([S] = 20) at the "
          "thesis's own SD1 value (K_n = 3e7 N/m x L0/0.05 m, dt 3.2x smaller) against 10x that. A change smaller "
          "than the spread between seeds is 'no effect'.",
          P[J01[0]].L0_d, ne);
  static cc_result q[3][NSEED_MAX];
  const size_t *js[3] = {J00, J01, J03};
  const double etas[3] = {0.0, 0.1, 0.3};
  double m[3], lo[3], hi[3], rk[3], rklo[3], rkhi[3], re[3], relo[3], rehi[3];
  for (int e = 0; e < 3; e++) {
    for (int k = 0; k < ne; k++) q[e][k] = Res[js[e][k]];
    mean_range(q[e], ne, 1, 0, &m[e], &lo[e], &hi[e]);
    mean_range(q[e], ne, 1, 6, &rk[e], &rklo[e], &rkhi[e]);
    mean_range(q[e], ne, 1, 5, &re[e], &relo[e], &rehi[e]);
  }
  double wall0 = 0;
  for (int k = 0; k < ne; k++) wall0 += q[0][k].cpu;
  snprintf(b1, sizeof b1, "%.2f (%.2f-%.2f) vs %.2f (%.2f-%.2f)", m[0], lo[0], hi[0], m[1], lo[1], hi[1]);
  vr_row(&R, EXP_E, "runout eta = 0 vs eta = 0.1, a = 3.3", b1, "eta = 0 longer (T2)", "—",
         fmt(b3, sizeof b3, "%+.0f%%", 100 * (m[0] - m[1]) / m[1]), wall0, m[0] > m[1] ? VR_PASS : VR_FAIL,
         "pass if the eta = 0 mean is longer");
  snprintf(b1, sizeof b1, "%.2f (%.2f-%.2f) vs %.2f", m[2], lo[2], hi[2], m[1]);
  vr_row(&R, EXP_E, "runout eta = 0.3 vs eta = 0.1, a = 3.3", b1, "shorter (phi grows with eta, Table 4-3)", "—",
         fmt(b3, sizeof b3, "%+.0f%%", 100 * (m[2] - m[1]) / m[1]), 0, m[2] < m[1] ? VR_PASS : VR_FAIL,
         "pass if the eta = 0.3 mean is shorter");
  for (int e = 0; e < 3; e++) {
    char qn[96];
    snprintf(qn, sizeof qn, "rotational share at eta = %.1f, a = 3.3", etas[e]);
    snprintf(b1, sizeof b1, "E_k,rot/E_k at the peak %.2f%% (%.2f-%.2f); max E_k,rot/E0 %.2f%% (%.2f-%.2f)", 100 * rk[e],
             100 * rklo[e], 100 * rkhi[e], 100 * re[e], 100 * relo[e], 100 * rehi[e]);
    vr_row(&R, EXP_E, qn, b1, "< 0.5% (eta = 0.1, Fig. 5-22)", "—", "—", 0, VR_INFO,
           "mean (min-max) of the seeds; the rolling moment cap eta r |F_n| (Eq. 3.6) limits the spin");
  }
  const cc_result *e1 = &Res[je1], *e10 = &Res[je10];
  snprintf(b1, sizeof b1, "%.2f ([eps] %.1e) vs %.2f ([eps] %.1e)", e1->runout, e1->eps, e10->runout, e10->eps);
  double de = fabs(e1->runout - e10->runout) / e10->runout;
  snprintf(note, sizeof note, "a = 2, [S] = 20, seed 1; band 15%% (the seed sd at a = 2, [S] = 20 is in the [S] section)");
  vr_row(&R, EXP_E, "runout at SD1's [eps] vs 10x (Fig. 5-15)", b1, "no influence", "—",
         fmt(b3, sizeof b3, "%+.0f%%", 100 * (e1->runout - e10->runout) / e10->runout), e1->cpu,
         de <= 0.15 ? VR_PASS : VR_FAIL, note);
  snprintf(b1, sizeof b1, "%.2f vs %.2f", e1->height, e10->height);
  vr_row(&R, EXP_E, "H_f/L0 at SD1's [eps] vs 10x", b1, "no influence", "—",
         fmt(b3, sizeof b3, "%+.0f%%", 100 * (e1->height - e10->height) / e10->height), 0,
         fabs(e1->height - e10->height) / e10->height <= 0.15 ? VR_PASS : VR_FAIL, "band 15%");
  return vr_close(&R);
}

/* P(F > f) for an F distribution with (nu, nu) degrees of freedom: the regularized incomplete beta
 * I_x(nu/2, nu/2) at x = 1 / (1 + f), by Simpson's rule over [0, x] against the whole of [0, 1]
 * (nu >= 2: the integrand t^(a-1) (1-t)^(a-1) is bounded); nu = 2 gives 1 / (1 + f) exactly */
static double f_equal_df_tail(double f, int nu) {
  const double a = 0.5 * nu, x = 1.0 / (1.0 + f);
  const int m = 4000;
  double part = 0, whole = 0;
  for (int k = 0; k <= m; k++) {
    const double w = (k == 0 || k == m) ? 1 : (k % 2 ? 4 : 2), t = (double)k / m, u = x * t;
    whole += w * pow(t, a - 1) * pow(1 - t, a - 1);
    part += w * pow(u, a - 1) * pow(1 - u, a - 1);
  }
  return x * part / whole;
}

/* [S] at a = 2 with nss seeds per point */
static int part_size(const size_t *J, int nss) {
  vr_report R;
  vr_open(&R, "collapse_size");
  char b1[200], b2[96], note[400], csvp[512];
  double cpu = 0;
  for (int i = 0; i < NSL * nss; i++) cpu += Res[J[i]].cpu;
  vr_text(&R, EXP_S,
          "a = 2 columns L0 = 5, 7.5, 10, 15 and 20 D10 wide ([S] = H0/D10 = 10-40), %d seeds each (seeds 1, 101, "
          "201, ...), otherwise the series' set-up. The thesis (Ch. 5.3.3, Fig. 5-14, which the text does not "
          "contain) finds that [S] influences the runout significantly only below 40 and takes 40 as the size of a "
          "representative elementary volume (Ch. 5.2, after Modenese 2013): above it the sample's size has little or "
          "no impact on the result. The text gives no direction for the influence below 40. Shown: mean, min-max and "
          "sample standard deviation of the seeds. %d runs, %.0f CPU s.",
          nss, NSL * nss, cpu);
  FILE *fs = fopen(vr_csv_path(csvp, sizeof csvp, "collapse_size"), "w");
  if (fs) fprintf(fs, "S,runout,runout_lo,runout_hi,runout_sd,height,height_sd,grains\n");
  static cc_result q[NSEED_MAX];
  double mean[NSL], sd[NSL];
  for (int k = 0; k < NSL; k++) {
    double wall = 0;
    for (int s = 0; s < nss; s++) q[s] = Res[J[k * nss + s]], wall += q[s].cpu;
    double am, alo, ahi, sm, slo, shi, rm, rlo, rhi, hm, hlo, hhi;
    mean_range(q, nss, 1, 2, &am, &alo, &ahi);
    mean_range(q, nss, 1, 7, &sm, &slo, &shi);
    mean_range(q, nss, 1, 0, &rm, &rlo, &rhi);
    mean_range(q, nss, 1, 1, &hm, &hlo, &hhi);
    double rsd = sdev(q, nss, 1, 0), hsd = sdev(q, nss, 1, 1);
    mean[k] = rm, sd[k] = rsd;
    if (fs) fprintf(fs, "%.1f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%zu\n", sm, rm, rlo, rhi, rsd, hm, hsd, q[0].n_grains);
    char qn[96];
    snprintf(qn, sizeof qn, "runout at a = %.2f, [S] = %.0f (L0 = %.1f D10)", am, sm, S_L0[k]);
    snprintf(b1, sizeof b1, "%.2f (%.2f-%.2f, sd %.2f); H_f/L0 %.2f (sd %.2f)", rm, rlo, rhi, rsd, hm, hsd);
    snprintf(b2, sizeof b2, "Lube %.2f-%.2f", cc_lube_runout_lo(am), cc_lube_runout_hi(am));
    snprintf(note, sizeof note, "%d seeds, %zu grains; wall = CPU s of the seeds; thesis Fig. 5-14", nss, q[0].n_grains);
    vr_row(&R, EXP_S, qn, b1, sm < 40 ? "influenced below [S] = 40" : "little influence above 40", b2, "—", wall, VR_INFO,
           note);
  }
  if (fs) fclose(fs);
  /* the trend: the smallest [S] against the largest, in units of their standard errors */
  double se = sqrt(sd[0] * sd[0] / nss + sd[NSL - 1] * sd[NSL - 1] / nss);
  double z = se > 0 ? (mean[0] - mean[NSL - 1]) / se : 0;
  snprintf(b1, sizeof b1, "%.2f -> %.2f -> %.2f -> %.2f -> %.2f", mean[0], mean[1], mean[2], mean[3], mean[4]);
  snprintf(note, sizeof note,
           "means of %d seeds; the smallest against the largest [S]: %.1f standard errors of the difference (no trend "
           "in the mean; the thesis gives no direction)",
           nss, z);
  vr_row(&R, EXP_S, "runout as [S] grows (10, 15, 20, 30, 40)", b1, "influenced below 40 (Fig. 5-14)", "—",
         fmt(b2, sizeof b2, "%+.2f", mean[0] - mean[NSL - 1]), 0, VR_INFO, note);
  /* the representative volume: one column's runout scatters below [S] = 40 and hardly above; an F test of the
   * seed variances at the smallest and the largest [S] */
  const double F = sd[NSL - 1] > 0 ? (sd[0] * sd[0]) / (sd[NSL - 1] * sd[NSL - 1]) : HUGE_VAL;
  const double pF = nss >= 3 && isfinite(F) ? f_equal_df_tail(F, nss - 1) : 1.0;
  snprintf(b1, sizeof b1, "sd %.2f -> %.2f -> %.2f -> %.2f -> %.2f", sd[0], sd[1], sd[2], sd[3], sd[4]);
  snprintf(note, sizeof note,
           "seed standard deviation of the runout, %d seeds per [S]; pass if the variance at [S] = 10 exceeds that "
           "at [S] = 40 by a one-sided F test at 1%% (F = %.0f, %d and %d degrees of freedom, p = %.4f) and the 40 "
           "sd is below 5%% of its mean runout: a single run below the REV differs from the converged runout by "
           "as much as the thesis's \"significant influence\", one above it does not",
           nss, F, nss - 1, nss - 1, pF);
  vr_row(&R, EXP_S, "run-to-run spread of the runout as [S] grows (representative volume)", b1,
         "significant below 40, little above (Ch. 5.3.3)", "—", fmt(b2, sizeof b2, "p = %.4f", pF), 0,
         pF < 0.01 && sd[NSL - 1] < 0.05 * mean[NSL - 1] ? VR_PASS : VR_FAIL, note);
  vr_plot(&R, EXP_S, "collapse_size",
          "Runout (L_f-L0)/L0 at a = 2 against [S] = H0/D10 (mean and min-max of the seeds; thesis Fig. 5-14), with "
          "Lube et al. (2005)'s transition band");
  return vr_close(&R);
}

/* width convergence at a = 10 and 3.3 */
/* the series at eta = CALIB_ETA; Js: the eta = 0.1 series of the same widths and seeds (NULL if not run) */
static int part_calib(const size_t *Jc, const size_t *Js, int ns, double shrink) {
  vr_report R;
  vr_open(&R, "collapse_calib");
  char b1[160], b2[96], b3[96], note[600], csvp[512];
  double cpu = 0;
  for (int i = 0; i < NA * ns; i++) cpu += Res[Jc[i]].cpu;
  vr_text(&R, EXP_C,
          "The aspect-ratio series of the first section (same widths, scale %.2f, seeds and set-up) with the rolling "
          "coefficient eta = %.1f instead of the thesis's 0.1. At eta = 0.2 our triaxial samples give phi_peak 42.5 deg "
          "and phi_cv 32.9 deg, the thesis's eta = 0.1 values (41.4 / 32.6 deg, Table 4-3) within a degree "
          "(docs/scene-triaxial-repose.md section 4), i.e. the thesis's modified ESyS-Particle resists rolling about "
          "twice as much at a given eta as Eqs. 3.5-3.6 read literally (a rolling radius R1 + R2 instead of (R1 + R2)/2 "
          "would do it; the code is not available to check). If that is the cause, the same factor must also bring "
          "the runouts, which at eta = 0.1 exceed Lube et al. (2005) by 15-35%% for a >= 3.3, to Lube, whom the thesis's "
          "T1 series matches. Same pass bands as the series (runout 30%%, height 25%%). %d runs, %.0f CPU s.",
          shrink, CALIB_ETA, NA * ns, cpu);
  FILE *fr = fopen(vr_csv_path(csvp, sizeof csvp, "collapse_calib"), "w");
  if (fr) fprintf(fr, "a,runout,runout_lo,runout_hi,height,height_lo,height_hi,runout_eta01,height_eta01\n");
  static cc_result q[NSEED_MAX], q1[NSEED_MAX];
  double e2 = 0, e1 = 0;
  int nbig = 0;
  for (int ia = 0; ia < NA; ia++) {
    for (int s = 0; s < ns; s++) q[s] = Res[Jc[ia * ns + s]];
    double am, alo, ahi, rm, rlo, rhi, hm, hlo, hhi, r1 = NAN, h1 = NAN, x, y, wall = 0;
    mean_range(q, ns, 1, 2, &am, &alo, &ahi);
    mean_range(q, ns, 1, 0, &rm, &rlo, &rhi);
    mean_range(q, ns, 1, 1, &hm, &hlo, &hhi);
    if (Js) {
      for (int s = 0; s < ns; s++) q1[s] = Res[Js[ia * ns + s]];
      mean_range(q1, ns, 1, 0, &r1, &x, &y);
      mean_range(q1, ns, 1, 1, &h1, &x, &y);
    }
    for (int s = 0; s < ns; s++) wall += q[s].cpu;
    double lh = cc_lube_height(am), llo = cc_lube_runout_lo(am), lhi = cc_lube_runout_hi(am);
    const double err = cc_lube_runout_err(rm, am);
    if (A_LIST[ia] >= 3) e2 += fabs(err), e1 += fabs(cc_lube_runout_err(r1, am)), nbig++;
    if (fr) fprintf(fr, "%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f\n", am, rm, rlo, rhi, hm, hlo, hhi, r1, h1);
    char qn[96], rs[128];
    snprintf(qn, sizeof qn, "eta = %.1f: (L_f-L0)/L0 at a = %.2f", CALIB_ETA, am);
    snprintf(rs, sizeof rs, "%.2f (%.2f-%.2f, sd %.2f)", rm, rlo, rhi, sdev(q, ns, 1, 0));
    if (llo != lhi) snprintf(b2, sizeof b2, "%.2f-%.2f (band)", llo, lhi);
    else snprintf(b2, sizeof b2, "%.2f", llo);
    snprintf(b1, sizeof b1, "approx. %s", b2);
    snprintf(note, sizeof note, "%d seeds, L0 = %.1f D10, %zu grains; eta = 0.1 on the same columns: %.2f", ns,
             q[0].L0 / CC_D10, q[0].n_grains, r1);
    vr_row(&R, EXP_C, qn, rs, b1, b2, fmt(b3, sizeof b3, "%+.0f%%", 100 * err), wall,
           fabs(err) <= 0.30 ? VR_PASS : VR_FAIL, note);
    snprintf(qn, sizeof qn, "eta = %.1f: H_f/L0 at a = %.2f", CALIB_ETA, am);
    snprintf(rs, sizeof rs, "%.2f (%.2f-%.2f, sd %.2f)", hm, hlo, hhi, sdev(q, ns, 1, 1));
    snprintf(b1, sizeof b1, "approx. %.2f", lh);
    snprintf(note, sizeof note, "eta = 0.1 on the same columns: %.2f", h1);
    vr_row(&R, EXP_C, qn, rs, b1, fmt(b2, sizeof b2, "%.2f", lh), fmt(b3, sizeof b3, "%+.0f%%", 100 * (hm - lh) / lh),
           0, fabs(hm - lh) / lh <= 0.25 ? VR_PASS : VR_FAIL, note);
  }
  if (fr) fclose(fr);
  if (Js && nbig) {
    snprintf(b1, sizeof b1, "%.0f%% at eta = %.1f, %.0f%% at eta = 0.1", 100 * e2 / nbig, CALIB_ETA, 100 * e1 / nbig);
    vr_row(&R, EXP_C, "mean |runout error| against Lube, a >= 3.3", b1, "T1 matches Lube", "0", "—", 0,
           e2 < e1 ? VR_PASS : VR_FAIL,
           "pass if eta = 0.2 is closer to Lube than eta = 0.1 over a = 3.3, 5 and 10 (the seed means); the hypothesis "
           "that one factor 2 in eta maps our rolling resistance onto the thesis's");
  }
  vr_plot(&R, EXP_C, "collapse_calib",
          "Normalized runout and deposit height against a at eta = 0.2 (mean, min-max of the seeds) and at eta = 0.1 "
          "(the series), with Lube et al. (2005)");
  return vr_close(&R);
}

static int part_scale(const size_t *J10, const int *n10, const size_t *J33, const int *n33, int do10, int do33, size_t jw,
                      size_t je) {
  vr_report R;
  vr_open(&R, "collapse_scale");
  char b1[240], b2[96], b3[96], note[600], csvp[512];
  vr_text(&R, EXP_W,
          "The same set-up at growing column widths L0 (in D10), [eps] and the slice depth (12.5 mm) kept: a = 10 at "
          "L0 = 4 (the series at GRANULA_COLLAPSE_SCALE = 0.6), 6.5 (scale 1), 9 and 12 D10 ([S] = 40-120); a = 3.3 "
          "at L0 = 7.2 (scale 0.6), 12 (scale 1), 18 and 25 D10 ([S] = 24-82; 25 D10 = 0.05 m is the thesis's SD2 "
          "column, Appendix C, in a slice 12.5 mm deep instead of 30 mm). Seed 1 at every width, seed 101 too up to "
          "%.1f D10 (a = 10) and %.0f D10 (a = 3.3); the failure "
          "plane and the rotational energy of each run as in the series. The thesis's own SD1 a = 10 column "
          "(25 D10 wide, ~57000 grains in its 30 mm slice) would take about 2800 CPU s here even in our 12.5 mm slice, "
          "beyond one 15-minute slot. The failure plane is also read at SD1's own [eps] (K_n 10x, 3.2x the steps) "
          "on a = 10 at 6.5, 9 and 12 D10 and a = 3.3 at 12 D10, seeds 1 and 101 (and 201 beyond 6.5 D10), against the "
          "same columns at 10x; the "
          "runs that are not part of the width study stop at [T] = 0.35.",
          W10_SEED2_MAX, W33_SEED2_MAX);
  {
    size_t idx[2 * (NW10 + NW33)], n = 0;
    for (int set = 0; set < 2; set++) {
      if (set == 0 ? !do10 : !do33) continue;
      const int *nn = set == 0 ? n10 : n33;
      int nw = set == 0 ? NW10 : NW33, off = 0;
      for (int k = 0; k < nw; k++)
        for (int s = 0; s < nn[k]; s++, off++) idx[n++] = set == 0 ? J10[off] : J33[off];
    }
    failure_csv("collapse_failure", idx, n);
  }
  FILE *fw = fopen(vr_csv_path(csvp, sizeof csvp, "collapse_scale"), "w");
  if (fw) fprintf(fw, "a,L0_D10,S,runout,runout_lo,runout_hi,height,T_stop,failure_deg,rot_e0,rot_peak,grains,cpu\n");
  for (int set = 0; set < 2; set++) {
    if (set == 0 ? !do10 : !do33) continue;
    const size_t *J = set == 0 ? J10 : J33;
    const int *nn = set == 0 ? n10 : n33;
    int nw = set == 0 ? NW10 : NW33;
    const double *L = set == 0 ? W10_L0 : W33_L0;
    double first = NAN, last = NAN;
    size_t fidx[2 * 8];
    int nf = 0;
    if (fw && set == 1) fprintf(fw, "\n\n");
    for (int k = 0, off = 0; k < nw; off += nn[k], k++) {
      cc_result q[2];
      double cpu = 0;
      for (int s = 0; s < nn[k]; s++) q[s] = Res[J[off + s]], cpu += q[s].cpu, fidx[nf++] = J[off + s];
      double am, x1, x2, rm, rlo, rhi, hm, h1, h2, tm, t1, t2, fm, f1, f2, re, e1, e2, rp, p1, p2, sm, s1, s2;
      mean_range(q, nn[k], 1, 2, &am, &x1, &x2);
      mean_range(q, nn[k], 1, 0, &rm, &rlo, &rhi);
      mean_range(q, nn[k], 1, 1, &hm, &h1, &h2);
      mean_range(q, nn[k], 1, 3, &tm, &t1, &t2);
      mean_range(q, nn[k], 1, 4, &fm, &f1, &f2);
      mean_range(q, nn[k], 1, 5, &re, &e1, &e2);
      mean_range(q, nn[k], 1, 6, &rp, &p1, &p2);
      mean_range(q, nn[k], 1, 7, &sm, &s1, &s2);
      if (fw)
        fprintf(fw, "%.2f,%.2f,%.1f,%.3f,%.3f,%.3f,%.3f,%.2f,%.1f,%.5f,%.5f,%zu,%.0f\n", am, L[k], sm, rm, rlo, rhi, hm, tm,
                fm, re, rp, q[0].n_grains, cpu);
      if (k == 0) first = rm;
      last = rm;
      char qn[128];
      snprintf(qn, sizeof qn, "a = %.2f, L0 = %.1f D10 ([S] = %.0f, %zu grains)", am, L[k], sm, q[0].n_grains);
      double lr = cc_lube_runout(am), err = (rm - lr) / lr;
      snprintf(b1, sizeof b1, "runout %.2f (%.2f-%.2f), H_f/L0 %.2f (Lube %.2f), duration [T] %.2f (%.2f-%.2f)", rm, rlo,
               rhi, hm, cc_lube_height(am), tm, t1, t2);
      snprintf(note, sizeof note,
               "%d seed%s; runout error against Lube 1.9 a^(2/3) (band 30%%); duration: thesis 2.5 for large a; wall = "
               "CPU s",
               nn[k], nn[k] > 1 ? "s (min-max)" : "");
      vr_row(&R, EXP_W, qn, b1, "runout approx. Lube", fmt(b2, sizeof b2, "Lube %.2f", lr),
             fmt(b3, sizeof b3, "%+.0f%%", 100 * err), cpu, fabs(err) <= 0.30 ? VR_PASS : VR_FAIL, note);
      snprintf(qn, sizeof qn, "a = %.2f, L0 = %.1f D10: E_k,rot / E_k at the kinetic-energy peak", am, L[k]);
      snprintf(b1, sizeof b1, "%.2f%% (%.2f-%.2f); max E_k,rot/E0 %.2f%% (%.2f-%.2f)", 100 * rp, 100 * p1, 100 * p2,
               100 * re, 100 * e1, 100 * e2);
      vr_row(&R, EXP_W, qn, b1, "< 0.5% of E_k (Fig. 5-22)", "—", "—", 0, rp < 0.005 ? VR_PASS : VR_FAIL,
             "the thesis's wording; band 0.5% of E_k at the peak (max E_k,rot/E0 for the reading on the E0 scale)");
      snprintf(qn, sizeof qn, "a = %.2f, L0 = %.1f D10: failure-plane angle", am, L[k]);
      snprintf(b1, sizeof b1, "%.1f deg (%.1f-%.1f; %d slices, seed 1)", fm, f1, f2, q[0].failure_points);
      vr_row(&R, EXP_W, qn, b1, "approx. 61 deg", "45 + phi/2 = 60.6 deg", fmt(b3, sizeof b3, "%+.1f deg", fm - RANKINE_DEG), 0,
             VR_INFO, "thesis definition ([T] = 0.07, |v| > 1% sqrt(g H0)); pooled over the widths below");
    }
    char qn[128];
    snprintf(qn, sizeof qn, "a = %s: runout from the narrowest to the widest column", set == 0 ? "10" : "3.3");
    snprintf(b1, sizeof b1, "%.2f -> %.2f (%+.0f%%)", first, last, 100 * (last - first) / first);
    vr_row(&R, EXP_W, qn, b1, "—", "—", "—", 0, VR_INFO, "the width-in-grains effect");
    snprintf(qn, sizeof qn, "a = %s, all widths", set == 0 ? "10" : "3.3");
    failure_rows(&R, EXP_W, qn, fidx, (size_t)nf);
  }
  if (fw) fclose(fw);
  if (do10) {
    /* a = 10 at L0 = 6.5 D10 (seed 1): a slice twice as deep, and the thesis's own [eps] */
    const cc_result *r0 = &Res[J10[2]], *rw = &Res[jw], *re = &Res[je];
    snprintf(b1, sizeof b1, "runout %.2f (W = %.0f mm, %zu grains) vs %.2f (W = %.1f mm)", rw->runout, 1e3 * rw->W,
             rw->n_grains, r0->runout, 1e3 * r0->W);
    vr_row(&R, EXP_W, "a = 10, L0 = 6.5 D10: slice depth", b1, "— (thesis: 30 mm)", "—",
           fmt(b3, sizeof b3, "%+.0f%%", 100 * (rw->runout - r0->runout) / r0->runout), rw->cpu, VR_INFO,
           "seed 1 both; the plane-strain slice is periodic, so its depth only sets how many grains the flow holds across");
    snprintf(b1, sizeof b1, "runout %.2f ([eps] %.1e) vs %.2f ([eps] %.1e)", re->runout, re->eps, r0->runout, r0->eps);
    vr_row(&R, EXP_W, "a = 10, L0 = 6.5 D10: SD1's [eps] vs 10x", b1, "no influence (Fig. 5-15)", "—",
           fmt(b3, sizeof b3, "%+.0f%%", 100 * (re->runout - r0->runout) / r0->runout), re->cpu, VR_INFO, "seed 1 both");
  }
  {
    /* the failure plane at SD1's [eps] against the same columns at 10x (FE_S, FE_T: main) */
    const size_t *js = FE_S, *jt = FE_T;
    const int n = NFE;
    for (int k = 0; k < n; k++) {
      const cc_result *q1 = &Res[js[k]], *q10 = &Res[jt[k]];
      char qn[160];
      snprintf(qn, sizeof qn, "a = %.1f, L0 = %.1f D10, seed %llu: failure plane at SD1's [eps] vs 10x", P[js[k]].a, P[js[k]].L0_d,
               (unsigned long long)P[js[k]].seed);
      snprintf(b1, sizeof b1, "%.1f deg (%d slices) vs %.1f deg (%d); at [T] = 0.10: %.1f vs %.1f deg", q1->failure_deg,
               q1->failure_points, q10->failure_deg, q10->failure_points, q1->fail_deg[2][0], q10->fail_deg[2][0]);
      vr_row(&R, EXP_W, qn, b1, "approx. 61 deg", "45 + phi/2 = 60.6 deg",
             fmt(b3, sizeof b3, "%+.1f deg", q1->failure_deg - q10->failure_deg), q1->cpu, VR_INFO,
             "the thesis's reading ([T] = 0.07, |v| > 1% sqrt(g H0)); error = stiff minus soft; a run that is not part of "
             "the width study stops at [T] = 0.35");
    }
    if (n) {
      failure_rows(&R, EXP_W, "SD1's [eps] (a = 10 at 6.5-12 D10, a = 3.3 at 12 D10, seeds 1, 101, 201)", js, (size_t)n);
      failure_rows(&R, EXP_W, "the same columns at 10x SD1's [eps]", jt, (size_t)n);
    }
  }
  vr_plot(&R, EXP_W, "collapse_scale",
          "Runout (L_f-L0)/L0 against the column width L0/D10 at a = 10 and 3.3 (min-max of the seeds), with Lube et al. "
          "(2005); and the rotational kinetic energy share and the failure-plane angle against the width");
  return vr_close(&R);
}

/* side walls: one configuration, its walled runs and the periodic runs of the same slice depth */
typedef struct {
  double a, L0_d, W_mm, deg;
  int nw, np;            /* seeds of the walled and of the periodic runs */
  size_t jw[2], jp[2];
} wall_cfg;
#define NWC 8
static wall_cfg WC[NWC];
static int NWCS;

static void walls_jobs(void) {
  /* a = 10 (6.5 D10) at the three gaps, a = 3.3 (12 D10) at the first two, both with walls as rough as
   * the grains; a = 10 at the narrowest gap with smoother walls as well (against the periodic runs of
   * the 30 deg entry of the same gap).  Seeds 1 and 101 throughout. */
  const struct { double a, L0, W, deg; int nw, np; } c[] = {
      {10.0, 6.5, WG_MM[0], WALL_DEG, 2, 2},     {10.0, 6.5, WG_MM[1], WALL_DEG, 2, 2},
      {10.0, 6.5, WG_MM[2], WALL_DEG, 2, 2},     {10.0, 6.5, WG_MM[0], WALL_DEG_LOW, 2, 0},
      {3.3, 12.0, WG_MM[0], WALL_DEG, 2, 2},     {3.3, 12.0, WG_MM[1], WALL_DEG, 2, 2}};
  _Static_assert(sizeof c / sizeof c[0] <= NWC, "WC holds NWC configurations");
  NWCS = (int)(sizeof c / sizeof c[0]);
  for (int k = 0; k < NWCS; k++) {
    wall_cfg *w = &WC[k];
    memset(w, 0, sizeof *w);
    w->a = c[k].a, w->L0_d = c[k].L0, w->W_mm = c[k].W, w->deg = c[k].deg, w->nw = c[k].nw, w->np = c[k].np;
    for (int s = 0; s < w->nw; s++) {
      cc_params p = base_params(w->a, w->L0_d, seed_k(s));
      p.W = 1e-3 * w->W_mm, p.side_deg = w->deg;
      w->jw[s] = add_job(&p);
    }
    for (int s = 0; s < w->np; s++) {
      cc_params p = base_params(w->a, w->L0_d, seed_k(s));
      p.W = 1e-3 * w->W_mm;
      w->jp[s] = add_job(&p);
    }
  }
  /* a configuration without its own periodic runs uses those of the same a and gap */
  for (int k = 0; k < NWCS; k++)
    if (!WC[k].np)
      for (int j = 0; j < NWCS; j++)
        if (WC[j].np && WC[j].a == WC[k].a && WC[j].W_mm == WC[k].W_mm) {
          WC[k].np = WC[j].np, memcpy(WC[k].jp, WC[j].jp, sizeof WC[k].jp);
          break;
        }
}

static double runs_mean(const size_t *j, int n, double *lo, double *hi, int what) {
  double m = 0;
  *lo = INFINITY, *hi = -INFINITY;
  for (int s = 0; s < n; s++) {
    double v = what ? Res[j[s]].height : Res[j[s]].runout;
    m += v / n, *lo = fmin(*lo, v), *hi = fmax(*hi, v);
  }
  return m;
}

static int part_walls(void) {
  vr_report R;
  vr_open(&R, "collapse_walls");
  char b1[300], b2[96], b3[120], note[700], csvp[512], qn[160];
  double cpu = 0, nw_lo = 1, nw_hi = 0, np_lo = 1, np_hi = 0; /* porosity of the walled and periodic columns */
  for (int k = 0; k < NWCS; k++) {
    for (int s = 0; s < WC[k].nw; s++) {
      const cc_result *q = &Res[WC[k].jw[s]];
      cpu += q->cpu, nw_lo = fmin(nw_lo, q->porosity), nw_hi = fmax(nw_hi, q->porosity);
    }
    for (int s = 0; s < WC[k].np; s++)
      np_lo = fmin(np_lo, Res[WC[k].jp[s]].porosity), np_hi = fmax(np_hi, Res[WC[k].jp[s]].porosity);
  }
  vr_text(&R, EXP_Y,
          "The thesis's slice is periodic in y (Fig. 5-1 C: no side walls, the wall-free plane-strain limit); Lube et al. "
          "(2005) collapsed their columns in a channel between side walls, and Balmforth and Kerswell (2005, J. Fluid "
          "Mech. 538) found the runout scaling of such collapses to change with the channel's width. Here the series' "
          "a = 10 (L0 = 6.5 D10) and a = 3.3 (12 D10) columns are set up again between two plane walls at y = 0 and "
          "y = W (the grains' stiffness, Coulomb friction tan %.0f deg = the grains' own, or tan %.0f deg for a smoother "
          "wall; no rolling resistance), otherwise exactly as the periodic runs, and compared with periodic slices of "
          "the same depth W. The frictionless, damped deposition packs the grains more loosely against a wall: the "
          "walled columns have porosity %.3f-%.3f against %.3f-%.3f. Seeds 1 and 101; %.0f CPU s for "
          "the walled runs.",
          WALL_DEG, WALL_DEG_LOW, nw_lo, nw_hi, np_lo, np_hi, cpu);
  FILE *fw = fopen(vr_csv_path(csvp, sizeof csvp, "collapse_walls"), "w");
  if (fw) fprintf(fw, "a,L0_D10,W_mm,L0_over_W,wall_deg,walled,walled_lo,walled_hi,periodic,lube\n");
  /* reduction d = (periodic - walled) / periodic; the wall drag on a flow h deep between walls W apart
   * over its basal friction goes as tan(theta_w) h / W (Taberlet et al. 2003, Phys. Rev. Lett. 91:
   * 264301: W / h sets whether a channel is narrow); h is taken as the deposit height H_f of the
   * periodic runs: c = d W / (H_f tan theta_w) */
  double csum = 0, c2 = 0;
  int nc = 0, mono = 1, shorter = 1;
  for (int k = 0; k < NWCS; k++) {
    const wall_cfg *w = &WC[k];
    double wl, wh, pl, ph, hl, hh;
    double rw = runs_mean(w->jw, w->nw, &wl, &wh, 0), rp = runs_mean(w->jp, w->np, &pl, &ph, 0);
    double hw = runs_mean(w->jw, w->nw, &hl, &hh, 1), hp = runs_mean(w->jp, w->np, &hl, &hh, 1);
    double a = Res[w->jw[0]].a, L0 = w->L0_d * CC_D10, lr = cc_lube_runout(a), d = (rp - rw) / rp;
    double c = d * 1e-3 * w->W_mm / (hp * L0 * tan(w->deg * CC_PI / 180));
    csum += c, c2 += c * c, nc++;
    if (!(rw < rp)) shorter = 0;
    /* the next gap of the same a and wall: the reduction must shrink */
    for (int j = k + 1; j < NWCS; j++)
      if (WC[j].a == w->a && WC[j].deg == w->deg && WC[j].W_mm > w->W_mm) {
        double xl, xh, r2w = runs_mean(WC[j].jw, WC[j].nw, &xl, &xh, 0), r2p = runs_mean(WC[j].jp, WC[j].np, &xl, &xh, 0);
        if (!((r2p - r2w) / r2p < d)) mono = 0;
        break;
      }
    if (fw)
      fprintf(fw, "%.2f,%.1f,%.1f,%.3f,%.0f,%.3f,%.3f,%.3f,%.3f,%.3f\n", a, w->L0_d, w->W_mm, L0 / (1e-3 * w->W_mm), w->deg, rw, wl,
              wh, rp, lr);
    snprintf(qn, sizeof qn, "a = %.1f, L0 = %.1f D10, W = %.1f mm (W/L0 = %.2f), walls %.0f deg", a, w->L0_d, w->W_mm,
             1e-3 * w->W_mm / L0, w->deg);
    snprintf(b1, sizeof b1, "runout %.2f (%.2f-%.2f) walled, %.2f (%.2f-%.2f) periodic (%+.0f%%); H_f/L0 %.2f walled, %.2f periodic",
             rw, wl, wh, rp, pl, ph, -100 * d, hw, hp);
    snprintf(b3, sizeof b3, "walled %+.0f%%, periodic %+.0f%%", 100 * (rw - lr) / lr, 100 * (rp - lr) / lr);
    snprintf(note, sizeof note,
             "%d walled and %d periodic run%s (seeds 1%s); c = d W / (H_f tan theta_w) = %.2f with d the relative "
             "shortening, H_f the periodic deposit height; %zu grains walled; CPU s of the walled runs",
             w->nw, w->np, w->np > 1 ? "s" : "", w->nw > 1 || w->np > 1 ? ", 101" : "", c, Res[w->jw[0]].n_grains);
    double cw = 0;
    for (int s = 0; s < w->nw; s++) cw += Res[w->jw[s]].cpu;
    vr_row(&R, EXP_Y, qn, b1, "— (periodic slice)", fmt(b2, sizeof b2, "Lube %.2f", lr), b3, cw, VR_INFO, note);
  }
  if (fw) fclose(fw);
  double cm = csum / nc, csd = nc > 1 ? sqrt(fmax(0, (c2 - nc * cm * cm) / (nc - 1))) : 0;
  snprintf(b1, sizeof b1, "%s; shortening %s with the gap", shorter ? "every walled runout shorter than the periodic" :
           "a walled runout NOT shorter", mono ? "falls" : "does NOT fall");
  vr_row(&R, EXP_Y, "side walls shorten the runout, less as the channel widens", b1, "—",
         "channel-width dependence (Balmforth and Kerswell 2005)", "—", 0, shorter && mono ? VR_PASS : VR_FAIL,
         "pass if the walled mean is below the periodic mean of the same depth in every configuration and the "
         "relative shortening falls from each gap to the next wider one (same a, same wall)");
  snprintf(b1, sizeof b1, "c = %.2f +- %.2f over %d configurations (a = 3.3 and 10, W/L0 0.5-3.8, walls 15 and 30 deg)", cm,
           csd, nc);
  vr_row(&R, EXP_Y, "shortening d against tan(theta_w) H_f / W", b1, "—", "d = c tan(theta_w) H_f / W", "—", 0, VR_INFO,
         "one constant for every a, gap and wall friction if the walls act as a drag on a flow whose depth scales "
         "with the deposit height H_f (Taberlet et al. 2003: W/h decides whether a channel is narrow)");
  for (int k = 0; k < NWCS; k++) {
    const wall_cfg *w = &WC[k];
    if (w->deg != WALL_DEG || (k && WC[k - 1].a == w->a)) continue;
    /* the gap, with walls as rough as the grains, at which the runout would meet Lube's: d = (rp - lube) / rp */
    double xl, xh, rp = runs_mean(w->jp, w->np, &xl, &xh, 0), a = Res[w->jw[0]].a, lr = cc_lube_runout(a);
    double hp = runs_mean(w->jp, w->np, &xl, &xh, 1);
    double dn = (rp - lr) / rp, gap = dn > 0 ? cm * tan(WALL_DEG * CC_PI / 180) * hp / dn : NAN;
    snprintf(qn, sizeof qn, "a = %.1f: the gap W/L0 at which walls of %.0f deg bring the runout to Lube's", a, WALL_DEG);
    snprintf(b1, sizeof b1, "W = %.1f L0 = %.1f H_f (periodic %.2f, Lube %.2f: d = %.0f%%)", gap, gap / hp, rp, lr, 100 * dn);
    vr_row(&R, EXP_Y, qn, b1, "—", "Lube's channel", "—", 0, VR_INFO,
           "from d = c tan(theta_w) H_f / W with the fitted c; smoother walls scale it by tan(theta_w) / tan 30 deg");
  }
  vr_plot(&R, EXP_Y, "collapse_walls",
          "Runout against L0/W with frictional side walls (filled: walls as rough as the grains, open: 15 deg walls) and in "
          "periodic slices of the same depth, a = 10 and 3.3, with Lube et al. (2005)");
  return vr_close(&R);
}

/* a = 10 at L0 = 25 D10, eta = 0.1 (the thesis's) and CALIB_ETA: jf[0], jf[1] */
static int part_full(const size_t *jf) {
  vr_report R;
  vr_open(&R, "collapse_full");
  char b1[240], b2[96], b3[96], note[600];
  const cc_result *q0 = &Res[jf[0]], *q2 = &Res[jf[1]];
  vr_text(&R, EXP_F,
          "The a = 10 column at the width of the thesis's SD1 (Appendix C: L0 = 25 D10 = 0.05 m, H0 = 0.5 m, "
          "[S] = 250), with this program's set-up otherwise (collapse_common.h: the 12.5 mm periodic slice instead of "
          "30 mm, [eps] 10x SD1's, K_n scaled with the column), seed 1, at the thesis's eta = 0.1 and at eta = %.1f "
          "(the triaxial calibration). The width study stops at 12 D10; at a = 10 its runout stays 26-35%% above "
          "Lube et al. (2005) from 4 to 12 D10 at eta = 0.1, and the calibration series gives +10%% at eta = 0.2 on "
          "the narrowest columns. This part asks whether either changes at the thesis's own width. %zu grains; "
          "%.0f and %.0f CPU s (one thread each, run side by side).",
          CALIB_ETA, q0->n_grains, q0->cpu, q2->cpu);
  const cc_result *qs[2] = {q0, q2};
  const double etas[2] = {0.1, CALIB_ETA};
  for (int e = 0; e < 2; e++) {
    const cc_result *q = qs[e];
    double lr = cc_lube_runout(q->a), lh = cc_lube_height(q->a), err = (q->runout - lr) / lr;
    char qn[128];
    snprintf(qn, sizeof qn, "eta = %.1f: (L_f-L0)/L0 at a = %.2f, L0 = %.0f D10", etas[e], q->a, FULL_L0);
    snprintf(b1, sizeof b1, "%.2f", q->runout);
    snprintf(note, sizeof note, "[S] = %.0f, %zu grains, seed 1; Lube 1.9 a^(2/3), band 30%%; duration [T] %.2f (thesis: "
             "about 2.5 for large a)", q->S, q->n_grains, q->T_stop);
    vr_row(&R, EXP_F, qn, b1, "approx. Lube (T1)", fmt(b2, sizeof b2, "%.2f", lr), fmt(b3, sizeof b3, "%+.0f%%", 100 * err),
           q->cpu, fabs(err) <= 0.30 ? VR_PASS : VR_FAIL, note);
    snprintf(qn, sizeof qn, "eta = %.1f: H_f/L0 at a = %.2f, L0 = %.0f D10", etas[e], q->a, FULL_L0);
    snprintf(b1, sizeof b1, "%.2f", q->height);
    vr_row(&R, EXP_F, qn, b1, "approx. Lube", fmt(b2, sizeof b2, "%.2f", lh),
           fmt(b3, sizeof b3, "%+.0f%%", 100 * (q->height - lh) / lh), 0, fabs(q->height - lh) / lh <= 0.25 ? VR_PASS : VR_FAIL,
           "Lube a^0.4, band 25%; deposit surface from contact points");
    snprintf(qn, sizeof qn, "eta = %.1f: E_k,rot / E_k at the kinetic-energy peak", etas[e]);
    snprintf(b1, sizeof b1, "%.2f%%; max E_k,rot/E0 %.2f%%", 100 * q->rot_at_peak, 100 * q->rot_e0_max);
    vr_row(&R, EXP_F, qn, b1, "< 0.5% of E_k (Fig. 5-22)", "—", "—", 0, q->rot_at_peak < 0.005 ? VR_PASS : VR_FAIL,
           "the thesis's wording; band 0.5% of E_k at the peak");
    snprintf(qn, sizeof qn, "eta = %.1f: failure-plane angle (Eq. 5.3)", etas[e]);
    snprintf(b1, sizeof b1, "%.1f deg (%d slices)", q->failure_deg, q->failure_points);
    const double rank = RANKINE_DEG;
    vr_row(&R, EXP_F, qn, b1, "approx. 61 deg", fmt(b2, sizeof b2, "45 + phi/2 = %.1f deg", rank),
           fmt(b3, sizeof b3, "%+.1f deg", q->failure_deg - rank), 0,
           q->failure_points >= 4 && fabs(q->failure_deg - rank) <= 5 ? VR_PASS : VR_FAIL,
           "thesis definition ([T] = 0.07, |v| > 1% sqrt(g H0)); band 5 deg, as the series");
  }
  double e1 = cc_lube_runout_err(q0->runout, q0->a), e2 = cc_lube_runout_err(q2->runout, q2->a);
  snprintf(b1, sizeof b1, "%+.0f%% at eta = %.1f, %+.0f%% at eta = 0.1", 100 * e2, CALIB_ETA, 100 * e1);
  vr_row(&R, EXP_F, "runout error against Lube, eta = 0.2 vs 0.1", b1, "T1 matches Lube", "0", "—", 0,
         fabs(e2) < fabs(e1) ? VR_PASS : VR_FAIL,
         "pass if eta = 0.2 is closer to Lube than eta = 0.1: the factor-2 hypothesis of the calibration section at "
         "the thesis's width");
  return vr_close(&R);
}

/* `collapse_validate one key=value ...`: one collapse with this program's set-up, printed, no report.
 * Keys (defaults those of the series): a (10), L0 (column width in D10, 6.5), seed (1), eta (0.1),
 * eps ([eps] over SD1's, 10), W (slice depth, mm, 12.5), side (side-wall friction angle, deg; 0 =
 * periodic), tmax (stop at this [T]; 0 = when the flow has stopped), failcsv (path: the failure-plane
 * slices at each sampling time, cc_params.csv_failure). */
static int one(int argc, char **argv) {
  cc_params p = base_params(10.0, 6.5, 1);
  p.detail = 1;
  double W_mm = 12.5;
  for (int i = 2; i < argc; i++) {
    const char *e = strchr(argv[i], '=');
    if (!e) {
      fprintf(stderr, "collapse_validate one: expected key=value, got '%s'\n", argv[i]);
      return 2;
    }
    size_t k = (size_t)(e - argv[i]);
    const char *v = e + 1;
#define KEY(s) (k == strlen(s) && !strncmp(argv[i], s, k))
    if (KEY("a")) p.a = atof(v);
    else if (KEY("L0")) p.L0_d = atof(v);
    else if (KEY("seed")) p.seed = strtoull(v, NULL, 10);
    else if (KEY("eta")) p.eta = atof(v);
    else if (KEY("eps")) p.eps_mult = atof(v);
    else if (KEY("W")) W_mm = atof(v);
    else if (KEY("side")) p.side_deg = atof(v);
    else if (KEY("tmax")) p.T_max = atof(v);
    else if (KEY("failcsv")) p.csv_failure = v;
    else {
      fprintf(stderr, "collapse_validate one: unknown key '%.*s'\n", (int)k, argv[i]);
      return 2;
    }
#undef KEY
  }
  if (!(p.a > 0 && p.L0_d >= 2 && p.eps_mult > 0 && W_mm > 0 && p.side_deg >= 0 && p.side_deg < 90 && p.eta >= 0)) {
    fprintf(stderr, "collapse_validate one: a, L0 >= 2, eps and W must be positive, 0 <= side < 90, eta >= 0\n");
    return 2;
  }
  p.W = 1e-3 * W_mm;
  cc_result r;
  int st = cc_run(&p, &r);
  if (st) {
    fprintf(stderr, "collapse_validate one: the run failed (%s)\n", granula_status_name(st));
    return 1;
  }
  printf("a %.2f, L0 %.1f D10, seed %llu, eta %.2f, [eps] %.2e (%gx SD1), W %.1f mm, %s: %zu grains, porosity %.3f\n",
         r.a, p.L0_d, (unsigned long long)p.seed, p.eta, r.eps, p.eps_mult, W_mm,
         p.side_deg > 0 ? "side walls" : "periodic", r.n_grains, r.porosity);
  printf("runout %.3f, H_f/L0 %.3f, duration [T] %.2f, end [T] %.2f; CPU %.0f s (preparation %.0f)\n", r.runout, r.height,
         r.T_stop, r.T_end, r.cpu, r.cpu_prep);
  for (int k = 0; k < CC_NFT; k++)
    printf("failure plane at [T] = %.2f: speed %.1f deg (%d slices), mean speed %.1f deg (%d)\n", CC_FAIL_T[k],
           r.fail_deg[k][0], r.fail_np[k][0], r.fail_deg[k][1], r.fail_np[k][1]);
  return 0;
}

int main(int argc, char **argv) {
  if (argc > 1 && !strcmp(argv[1], "one")) return one(argc, argv);
  double t0 = cc_now();
  const char *sc = getenv("GRANULA_COLLAPSE_SCALE");
  double shrink = sc && *sc ? atof(sc) : 1.0;
  if (!(shrink >= 0.3 && shrink <= 1.0)) shrink = 1.0;
  const int ns = env_int("GRANULA_COLLAPSE_SEEDS", 2, 1, NSEED_MAX), nss = env_int("GRANULA_COLLAPSE_SIZE_SEEDS", 3, 1, NSEED_MAX);
  const int ne = ns < 2 ? ns : 2;
  const int do_calib = part_on("calib"), do_full = part_named("full"), do_walls = part_on("walls");
  const int do_series = part_on("series"), do_effects = part_on("effects"), do_size = part_on("size"), do_scale = part_on("scale");
  const char *sa = getenv("GRANULA_COLLAPSE_SCALE_A");
  const int do10 = !sa || !*sa || strstr(sa, "10") != NULL, do33 = !sa || !*sa || strstr(sa, "3.3") != NULL;
  static char energy[512], flux[512], fluxprof[512], fronts[NA][512], depa[NA][512];
  size_t jfull[2] = {0, 0}, Jcal[NA * NSEED_MAX], Jser[NA * NSEED_MAX], J00[NSEED_MAX], J03[NSEED_MAX], Jsz[NSL * NSEED_MAX], J10[2 * NW10], J33[2 * NW33], je1 = 0, je10 = 0, jw10 = 0, je10x = 0;
  int n10[NW10], n33[NW33];
  /* the series: always built when the effects need its a = 3.3 runs */
  if (do_series || do_effects || do_calib)
    for (int ia = 0; ia < NA; ia++)
      for (int s = 0; s < ns; s++) {
        cc_params p = base_params(A_LIST[ia], fmax(4.0, shrink * L0_LIST[ia]), seed_k(s));
        p.detail = 1;
        if (s == 0 && do_series) {
          char nm[64];
          snprintf(nm, sizeof nm, "collapse_front_a%d", ia);
          p.csv_front = vr_csv_path(fronts[ia], sizeof fronts[ia], nm);
          snprintf(nm, sizeof nm, "collapse_deposit_a%d", ia);
          p.csv_deposit = vr_csv_path(depa[ia], sizeof depa[ia], nm);
          if (ia == 3) {
            p.csv_energy = vr_csv_path(energy, sizeof energy, "collapse_energy");
            p.csv_flux = vr_csv_path(flux, sizeof flux, "collapse_flux");
            p.csv_fluxprof = vr_csv_path(fluxprof, sizeof fluxprof, "collapse_fluxprof");
          }
        }
        Jser[ia * ns + s] = add_job(&p);
      }
  if (do_calib)
    for (int ia = 0; ia < NA; ia++)
      for (int s = 0; s < ns; s++) {
        cc_params p = base_params(A_LIST[ia], fmax(4.0, shrink * L0_LIST[ia]), seed_k(s));
        p.eta = CALIB_ETA;
        Jcal[ia * ns + s] = add_job(&p);
      }
  if (do_effects) {
    for (int s = 0; s < ne; s++) {
      cc_params p = base_params(A_LIST[3], fmax(4.0, shrink * L0_LIST[3]), seed_k(s));
      p.eta = 0.0;
      J00[s] = add_job(&p);
      p.eta = 0.3;
      J03[s] = add_job(&p);
    }
    cc_params p = base_params(2.0, 10.0, 1);
    je10 = add_job(&p);
    p.eps_mult = 1.0;
    je1 = add_job(&p);
  }
  if (do_size)
    for (int k = 0; k < NSL; k++)
      for (int s = 0; s < nss; s++) {
        cc_params p = base_params(2.0, S_L0[k], seed_k(s));
        Jsz[k * nss + s] = add_job(&p);
      }
  if (do_scale) {
    int m = 0;
    for (int k = 0; k < NW10 && do10; k++) {
      n10[k] = W10_L0[k] <= W10_SEED2_MAX ? 2 : 1;
      for (int s = 0; s < n10[k]; s++) {
        cc_params p = base_params(10.0, W10_L0[k], seed_k(s));
        p.detail = 1;
        J10[m++] = add_job(&p);
      }
    }
    if (do10) {
      cc_params p = base_params(10.0, 6.5, 1);
      p.W = 25e-3;
      jw10 = add_job(&p);
      p.W = 0, p.eps_mult = 1.0, p.detail = 1;
      je10x = add_job(&p);
    }
    m = 0;
    for (int k = 0; k < NW33 && do33; k++) {
      n33[k] = W33_L0[k] <= W33_SEED2_MAX ? 2 : 1;
      for (int s = 0; s < n33[k]; s++) {
        cc_params p = base_params(3.3, W33_L0[k], seed_k(s));
        p.detail = 1;
        J33[m++] = add_job(&p);
      }
    }
  }
  if (do_scale) {
    /* the failure plane at SD1's [eps] against the same column at 10x, seeds 1 and 101 (and 201 beyond
     * 6.5 D10): a = 10 at 6.5, 9, 12 D10 and a = 3.3 at 12 D10.  The runs not in the width study stop at [T] = 0.35 (only the failure
     * plane is read from them); a = 10, 6.5 D10, seed 1 at SD1's [eps] is the full run above. */
    const struct { double a, L0; int seed_k, k10; } fe[] = {
        {10.0, 6.5, 0, 2}, {10.0, 6.5, 1, 3}, {10.0, 9.0, 0, 4}, {10.0, 9.0, 1, -1},
        {10.0, 12.0, 0, 5}, {10.0, 12.0, 1, -1}, {3.3, 12.0, 0, 2}, {3.3, 12.0, 1, 3},
        {10.0, 9.0, 2, -1}, {10.0, 12.0, 2, -1}, {3.3, 12.0, 2, -1}};
    _Static_assert(sizeof fe / sizeof fe[0] <= sizeof FE_S / sizeof FE_S[0], "FE_S holds every pair");
    for (int k = 0; k < (int)(sizeof fe / sizeof fe[0]); k++) {
      int is10 = fe[k].a > 5;
      if (is10 ? !do10 : !do33) continue;
      cc_params q = base_params(fe[k].a, fe[k].L0, seed_k(fe[k].seed_k));
      q.eps_mult = 1.0, q.detail = 1, q.T_max = 0.35;
      FE_S[NFE] = k == 0 ? je10x : add_job(&q);
      if (fe[k].k10 >= 0) FE_T[NFE] = is10 ? J10[fe[k].k10] : J33[fe[k].k10];
      else {
        q.eps_mult = EPS_MULT;
        FE_T[NFE] = add_job(&q);
      }
      NFE++;
    }
  }
  if (do_walls) walls_jobs();
  if (do_full)
    for (int e = 0; e < 2; e++) {
      cc_params p = base_params(10.0, FULL_L0, 1);
      p.detail = 1;
      if (e) p.eta = CALIB_ETA;
      jfull[e] = add_job(&p);
    }
  /* biggest first, for the load balance of the pool */
  static size_t order[256];
  static double cost[256];
  for (size_t i = 0; i < NJ; i++) {
    order[i] = i;
    cost[i] = pow(P[i].a, 1.5) * pow(P[i].L0_d, 3) * (P[i].eps_mult == 1.0 ? sqrt(EPS_MULT) : 1.0) *
              (P[i].W > 0 ? P[i].W / 12.5e-3 : 1.0);
  }
  for (size_t i = 1; i < NJ; i++)
    for (size_t j = i; j > 0 && cost[order[j]] > cost[order[j - 1]]; j--) {
      size_t t = order[j];
      order[j] = order[j - 1], order[j - 1] = t;
    }
  static cc_params Po[256];
  static cc_result Ro[256];
  for (size_t i = 0; i < NJ; i++) Po[i] = P[order[i]];
  int jobs = cc_jobs();
  fprintf(stderr, "collapse_validate: %zu runs on %d host threads\n", NJ, jobs);
  cc_run_all(Po, Ro, NJ, jobs);
  for (size_t i = 0; i < NJ; i++) Res[order[i]] = Ro[i];
  double wall_all = cc_now() - t0;
  for (size_t i = 0; i < NJ; i++)
    if (Res[i].status) {
      vr_report R;
      fprintf(stderr, "run %zu failed (%s)\n", i, granula_status_name(Res[i].status));
      vr_open(&R, "collapse_validate");
      vr_row(&R, EXP_A, "simulation", granula_status_name(Res[i].status), "—", "—", "—", Res[i].wall, VR_FAIL, "a run failed");
      return vr_close(&R);
    }
  int fails = 0; /* exit status: a FAIL row in any part run */
  if (do_series) fails |= part_series(Jser, ns, shrink, wall_all);
  if (do_effects) fails |= part_effects(&Jser[3 * ns], J00, J03, ne, je1, je10);
  if (do_size) fails |= part_size(Jsz, nss);
  if (do_scale) fails |= part_scale(J10, n10, J33, n33, do10, do33, jw10, je10x);
  if (do_calib) fails |= part_calib(Jcal, Jser, ns, shrink);
  if (do_walls) fails |= part_walls();
  if (do_full) fails |= part_full(jfull);
  return fails ? 1 : 0;
}
