/* make validate: drained triaxial tests (Zhao thesis Ch. 4.3.1, Tables 4-2
 * and 4-3) at reduced size, reported through report.h.
 *
 * Reductions (stated in the report): about 1000 grains instead of the
 * thesis's 10000, 25% axial strain instead of 30%, the sweeps at a 2.5x
 * higher strain rate than the main runs, one seed per sweep point.
 *
 * Runs (each one process; two at a time, GRANULA_VALIDATE_JOBS overrides):
 *   main:  dense, p0 = 100 kPa, theta = 30, eta = 0.1, seeds 1-3, I = 2e-3;
 *          loose 100 kPa; dense and loose 50 kPa (seed 1);
 *          dense 100 kPa with 2000 grains (seed 1): the sample-size effect;
 *   sweep: dense 100 kPa, seed 1, I = 5e-3: theta = 15..40 (eta = 0.1,
 *          Table 4-2) and eta = 0, 0.3, 0.5 (theta = 30, Table 4-3).
 *
 * Tolerances (not loosened to make a row pass):
 *   phi_cv within 4 deg of 32.6 for each main run: the thesis's own
 *     quoted range for real quartz sand is 32-34 deg, and the seed-to-seed
 *     spread of a 1000-grain sample is about 1-2 deg;
 *   dense phi_peak within 5 deg of 41.4 and above the run's phi_cv;
 *   dense prepared porosity (interior, point counting, one d50 inside the
 *     walls) within 0.02 of the thesis's 0.37: the bulk of a random
 *     close packing of this PSD; loose within 0.03 of 0.45;
 *   lateral stress held within 5% of p0 after 1% strain (the wall-stress
 *     noise of a 1000-grain sample is 1-2%);
 *   loose: phi_peak - phi_cv < 2 deg (no peak: the stress ratio rises to
 *     the critical state, thesis Fig. 4-4); dense and loose phi_cv within
 *     3 deg of each other (the same critical state, thesis 4.3.1.2);
 *   sweep trends: the change of phi over the thesis's range has the
 *     thesis's sign and at least half its size (single seeds of a
 *     1000-grain sample: +-1.5 deg per point);
 *   inertial number I = rate d50 sqrt(rho / p0) below 1e-2 (the
 *     quasi-static bound of GDR MiDi 2004 is about 1e-3; the rate effect
 *     between I = 2e-3 and 5e-3 is reported from the same seed).
 *
 * `triaxial_validate smoke` exercises the same code at 100 grains.
 * Single run (for the sample-size study, not part of make validate):
 *   triaxial_validate one dense=1 p0=100 n=4000 seed=1 theta=30 eta=0.1 I=2e-3 eps=0.25
 */
#define _POSIX_C_SOURCE 200809L
#include "report.h"
#include "scene_common.h"


typedef struct {
  sc_tx_params p;
  char tag[48];  /* CSV name and label */
  char label[96];
  sc_tx_result r;
  int ok;
} job;

typedef struct {
  job *jobs;
  sc_tx_result *res;
} pool;

static int job_fn(int i, void *res, void *user) { return sc_triaxial(&((pool *)user)->jobs[i].p, (sc_tx_result *)res); }

static void job_done(int i, void *user) {
  const job *j = &((pool *)user)->jobs[i];
  const sc_tx_result *r = &((pool *)user)->res[i];
  printf("  done: %-28s phi_peak %5.1f phi_cv %5.1f porosity %.3f (interior %.3f)  %4.0f s\n", j->label, r->phi_peak,
         r->phi_cv, r->n_prep, r->n_interior, r->wall);
  fflush(stdout);
}

/* run every job; results land in jobs[i].r, jobs[i].ok */
static void run_jobs(job *jobs, int n, int nproc) {
  sc_tx_result *res = calloc((size_t)n, sizeof *res);
  int *ok = calloc((size_t)n, sizeof *ok);
  if (res && ok) {
    pool u = {jobs, res};
    sc_run_parallel(n, nproc, sizeof *res, res, ok, job_fn, job_done, &u);
    for (int i = 0; i < n; i++) {
      jobs[i].ok = ok[i];
      if (ok[i]) jobs[i].r = res[i];
    }
  }
  free(res), free(ok);
}

static job mk(int dense, double p0_kpa, size_t n, uint64_t seed, double theta, double eta, double I, const char *tag,
              const char *label) {
  job j;
  memset(&j, 0, sizeof j);
  j.p = sc_tx_defaults();
  j.p.dense = dense, j.p.p0 = p0_kpa * 1e3, j.p.n = n, j.p.seed = seed, j.p.theta_deg = theta, j.p.eta = eta;
  j.p.inertial = I;
  snprintf(j.tag, sizeof j.tag, "%s", tag);
  snprintf(j.label, sizeof j.label, "%s", label);
  return j;
}

static int one(int argc, char **argv) {
  sc_tx_params p = sc_tx_defaults();
  for (int i = 2; i < argc; i++) {
    char k[32];
    double v;
    if (sscanf(argv[i], "%31[^=]=%lf", k, &v) != 2) return fprintf(stderr, "bad argument %s\n", argv[i]), 2;
    if (!strcmp(k, "dense")) p.dense = (int)v;
    else if (!strcmp(k, "p0")) p.p0 = v * 1e3;
    else if (!strcmp(k, "n")) p.n = (size_t)v;
    else if (!strcmp(k, "seed")) p.seed = (uint64_t)v;
    else if (!strcmp(k, "theta")) p.theta_deg = v;
    else if (!strcmp(k, "eta")) p.eta = v;
    else if (!strcmp(k, "I")) p.inertial = v;
    else if (!strcmp(k, "eps")) p.eps_max = v;
    else return fprintf(stderr, "unknown key %s\n", k), 2;
  }
  p.verbose = 1;
  sc_tx_result r;
  if (sc_triaxial(&p, &r)) return 1;
  printf("%s p0 %.0f kPa N %zu seed %llu theta %.0f eta %.2f I %.1e: porosity cell %.4f interior %.4f, width %.1f d50, "
         "phi_peak %.2f (eps %.3f) phi_cv %.2f, final porosity %.4f eps_v %.4f, lateral err %.3f, prep %.0f s, wall %.0f s\n",
         p.dense ? "dense" : "loose", p.p0 / 1e3, r.n, (unsigned long long)p.seed, p.theta_deg, p.eta, p.inertial, r.n_prep,
         r.n_interior, r.width_d50, r.phi_peak, r.eps_peak, r.phi_cv, r.n_final, r.eps_v_final, r.lat_err, r.t_prep, r.wall);
  return 0;
}

/* append the shear history of job j (its own CSV) to f as one gnuplot block */
static void append_block(FILE *f, const job *j) {
  char path[512], line[256];
  vr_csv_path(path, sizeof path, j->tag);
  FILE *g = fopen(path, "r");
  if (!g) return;
  /* a header line per block: gnuplot's columnheader(1) is the label */
  fprintf(f, "%s,eps_vol,q_kPa,p_kPa,sin_phi,porosity\n", j->label);
  int first = 1;
  while (fgets(line, sizeof line, g)) {
    if (first) {
      first = 0;
      continue; /* header */
    }
    fputs(line, f);
  }
  fprintf(f, "\n\n");
  fclose(g);
}

static double mean_of(const double *v, int n) {
  double s = 0;
  for (int i = 0; i < n; i++) s += v[i];
  return s / n;
}
static double sd_of(const double *v, int n) {
  double m = mean_of(v, n), s = 0;
  for (int i = 0; i < n; i++) s += (v[i] - m) * (v[i] - m);
  return n > 1 ? sqrt(s / (n - 1)) : 0;
}



int main(int argc, char **argv) {
  if (argc > 1 && !strcmp(argv[1], "one")) return one(argc, argv);
  const char *E = "Drained triaxial tests (Ch. 4.3.1)", *ES = "Triaxial sweeps in theta and eta (Tables 4-2, 4-3)";
  const double I_main = 2e-3, I_sweep = 5e-3;
  const double th[6] = {15, 20, 25, 30, 35, 40}, th_pk[6] = {35.7, 38.6, 40.4, 41.4, 41.5, 42.6},
               th_cv[6] = {29, 31.3, 32, 32.6, 32.6, 32.6};
  const double et[4] = {0, 0.1, 0.3, 0.5}, et_pk[4] = {35.0, 41.4, 45.5, 47.2}, et_cv[4] = {27.6, 32.6, 37.9, 40.9};
  job jobs[32];
  int nj = 0;
  /* main runs first: 0-2 dense seeds, 3 loose, 4 dense 50, 5 loose 50, 6 N = 2000 */
  for (int s = 1; s <= 3; s++) {
    char t[48], l[96];
    snprintf(t, sizeof t, "triax_dense100_s%d", s);
    snprintf(l, sizeof l, "dense 100 kPa seed %d", s);
    jobs[nj++] = mk(1, 100, 1000, (uint64_t)s, 30, 0.1, I_main, t, l);
  }
  jobs[nj++] = mk(0, 100, 1000, 1, 30, 0.1, I_main, "triax_loose100_s1", "loose 100 kPa seed 1");
  jobs[nj++] = mk(1, 50, 1000, 1, 30, 0.1, I_main, "triax_dense50_s1", "dense 50 kPa seed 1");
  jobs[nj++] = mk(0, 50, 1000, 1, 30, 0.1, I_main, "triax_loose50_s1", "loose 50 kPa seed 1");
  jobs[nj++] = mk(1, 100, 2000, 1, 30, 0.1, I_main, "triax_dense100_n2000", "dense 100 kPa N=2000 seed 1");
  const int jsweep = nj;
  for (int k = 0; k < 6; k++) {
    char t[48], l[96];
    snprintf(t, sizeof t, "triax_theta%02.0f", th[k]);
    snprintf(l, sizeof l, "sweep theta %.0f eta 0.1", th[k]);
    jobs[nj++] = mk(1, 100, 1000, 1, th[k], 0.1, I_sweep, t, l);
  }
  const int jeta = nj; /* eta = 0, 0.3, 0.5; eta = 0.1 is theta = 30 above */
  for (int k = 0; k < 4; k++) {
    if (k == 1) continue;
    char t[48], l[96];
    snprintf(t, sizeof t, "triax_eta%02.0f", 10 * et[k]);
    snprintf(l, sizeof l, "sweep theta 30 eta %.1f", et[k]);
    jobs[nj++] = mk(1, 100, 1000, 1, 30, et[k], I_sweep, t, l);
  }
  static char csvs[32][512];
  for (int i = 0; i < nj; i++) jobs[i].p.csv = vr_csv_path(csvs[i], sizeof csvs[i], jobs[i].tag);
  /* `triaxial_validate smoke`: the same runs and report code at 100 grains
   * and 3% strain (a minute of CPU), to exercise the program; its rows are
   * not a validation */
  int smoke = argc > 1 && !strcmp(argv[1], "smoke");
  if (smoke)
    for (int i = 0; i < nj; i++) jobs[i].p.n = jobs[i].p.n / 10, jobs[i].p.eps_max = 0.03, jobs[i].p.prep_steps = 20000;
  int nproc = 2;
  if (getenv("GRANULA_VALIDATE_JOBS")) nproc = atoi(getenv("GRANULA_VALIDATE_JOBS"));
  double t0 = vr_now();
  printf("triaxial: %d runs, %d at a time\n", nj, nproc);
  run_jobs(jobs, nj, nproc);
  double wall_total = vr_now() - t0;

  vr_report rep;
  vr_open(&rep, smoke ? "triaxial_smoke" : "triaxial_validate");
  char a[128], b[128], c[128], d[128], note[512];
  for (int i = 0; i < nj; i++)
    if (!jobs[i].ok) {
      vr_row(&rep, i < jsweep ? E : ES, jobs[i].label, "run failed", "—", "—", "—", 0, VR_FAIL, "the run did not finish");
    }
  const job *J = jobs;
  const sc_tx_result *R0 = &J[0].r;
  vr_text(&rep, E,
          "Sample: the narrow PSD reconstructed from thesis Ch. 4.1 (1.8-3.6 mm by mass, d50 = 2.4 mm), K_n = 3e7, "
          "K_s = 2.7e7 N/m, theta = 30 deg, beta = 1, eta = 0.1, density scaled to 2.65e12 kg/m^3 (ERRATA 13), six "
          "smooth servo walls.  Reductions: %zu grains instead of 10000 (a cell %.1f d50 wide), 25%% axial strain instead "
          "of 30%%; phi_cv is the mean over 20-25%% strain, phi_peak the peak of a 0.75%%-strain running mean.  Dense "
          "samples follow thesis 4.3.1.1: isotropic compression with zero friction and rolling resistance, then the "
          "real values and compression again; loose samples are compressed with the real values.  Contact damping "
          "(30%% of critical) is used during the preparation only; the shear is undamped.  Time step %.2f sqrt(m_min/K_n) "
          "= %.2e s.  Total wall time of the %d runs (%d at a time): %.0f s.",
          R0->n, R0->width_d50, J[0].p.lambda, R0->dt, nj, nproc, wall_total);
  /* mass scaling and rate */
  {
    double I_thesis = 1e-4 * SC_D50 * sqrt(2.65e12 / 100e3);
    vr_row(&rep, E, "inertial number I of the shear (100 kPa)", FMT(a, "%.1e (rate %.2e /s)", R0->inertial, R0->rate),
           FMT(b, "%.1e (rate 1e-4 /s)", I_thesis), "< 1e-3 quasi-static (GDR MiDi 2004)", "—", 0,
           R0->inertial < 1e-2 ? VR_PASS : VR_FAIL,
           "I = rate d50 sqrt(rho/p0); tolerance I < 1e-2 (the rate effect at 2e-3 vs 5e-3 is measured below)");
  }
  /* porosity */
  double pk[3], cv[3], ni[3], nc[3], wall3 = 0;
  int ns = 0;
  for (int s = 0; s < 3; s++)
    if (J[s].ok) pk[ns] = J[s].r.phi_peak, cv[ns] = J[s].r.phi_cv, ni[ns] = J[s].r.n_interior, nc[ns] = J[s].r.n_prep,
                 wall3 += J[s].r.wall, ns++;
  if (ns > 0) {
    double m = mean_of(ni, ns);
    vr_row(&rep, E, "dense porosity after preparation, interior", FMT(a, "%.3f ± %.3f (%d seeds)", m, sd_of(ni, ns), ns),
           "0.37", "—", FMT(b, "%+.3f", m - 0.37), wall3, fabs(m - 0.37) <= 0.02 ? VR_PASS : VR_FAIL,
           "point counting (60^3 points) in the box one d50 inside the walls; tolerance 0.02");
    vr_row(&rep, E, "dense porosity after preparation, whole cell", FMT(a, "%.3f ± %.3f", mean_of(nc, ns), sd_of(nc, ns)),
           "0.37", "—", FMT(b, "%+.3f", mean_of(nc, ns) - 0.37), wall3, VR_INFO,
           "includes the loose layer against the six flat walls, a third of a 9-grain-wide cell");
    double mp = mean_of(pk, ns), mc = mean_of(cv, ns);
    int okp = fabs(mp - 41.4) <= 5, okc = fabs(mc - 32.6) <= 4;
    for (int s = 0; s < ns; s++) okp = okp && pk[s] > cv[s];
    vr_row(&rep, E, "phi_peak, dense, 100 kPa", FMT(a, "%.1f ± %.1f° (%d seeds)", mp, sd_of(pk, ns), ns), "41.4°", "—",
           FMT(b, "%+.1f°", mp - 41.4), wall3, okp ? VR_PASS : VR_FAIL, "tolerance ±5° and above phi_cv");
    vr_row(&rep, E, "phi_cv, dense, 100 kPa", FMT(a, "%.1f ± %.1f° (%d seeds)", mc, sd_of(cv, ns), ns), "32.6°",
           "32-34° quartz sand (thesis 4.3.1.2)", FMT(b, "%+.1f°", mc - 32.6), wall3, okc ? VR_PASS : VR_FAIL,
           "tolerance ±4°");
  }
  for (int i = 0; i < jsweep; i++) {
    const job *j = &J[i];
    if (!j->ok) continue;
    const sc_tx_result *r = &j->r;
    int dense = j->p.dense;
    snprintf(note, sizeof note,
             "N = %zu (%.1f d50 wide), porosity cell %.3f / interior %.3f, coordination %.2f; peak at eps_a = %.3f; "
             "final porosity %.3f, eps_v = %+.3f (min %+.3f); lateral stress within %.1f%%%s",
             r->n, r->width_d50, r->n_prep, r->n_interior, r->coord, r->eps_peak, r->n_final, r->eps_v_final,
             r->eps_v_min, 100 * r->lat_err, r->prep_converged ? "" : "; preparation stopped at its step limit");
    if (dense) {
      int st = fabs(r->phi_peak - 41.4) <= 5 && r->phi_peak > r->phi_cv ? VR_PASS : VR_FAIL;
      if (j->p.n != J[0].p.n) st = VR_INFO;
      vr_row(&rep, E, FMT(c, "phi_peak, %s", j->label), FMT(a, "%.1f°", r->phi_peak), "41.4°", "—",
             FMT(b, "%+.1f°", r->phi_peak - 41.4), r->wall, st, note);
    } else {
      vr_row(&rep, E, FMT(c, "phi_peak - phi_cv, %s", j->label), FMT(a, "%.1f°", r->phi_peak - r->phi_cv),
             "no peak (Fig. 4-4)", "—", "—", r->wall, r->phi_peak - r->phi_cv < 2 ? VR_PASS : VR_FAIL,
             "tolerance < 2°");
      vr_row(&rep, E, FMT(c, "porosity after preparation, %s", j->label), FMT(a, "%.3f", r->n_interior), "0.45", "—",
             FMT(b, "%+.3f", r->n_interior - 0.45), r->wall, fabs(r->n_interior - 0.45) <= 0.03 ? VR_PASS : VR_FAIL,
             "interior, point counting; tolerance 0.03");
    }
    int stc = fabs(r->phi_cv - 32.6) <= 4 ? VR_PASS : VR_FAIL;
    if (j->p.n != J[0].p.n) stc = VR_INFO;
    vr_row(&rep, E, FMT(c, "phi_cv, %s", j->label), FMT(a, "%.1f°", r->phi_cv), "32.6°", "—",
           FMT(b, "%+.1f°", r->phi_cv - 32.6), r->wall, stc, dense ? "tolerance ±4°" : note);
    vr_row(&rep, E, FMT(c, "lateral stress error, %s", j->label), FMT(a, "%.1f%%", 100 * r->lat_err), "—", "—", "—",
           r->wall, r->lat_err < 0.05 ? VR_PASS : VR_FAIL, "worst |σ3 - p0|/p0 after 1% strain; tolerance 5%");
  }
  /* dense and loose reach the same critical state */
  for (int k = 0; k < 2; k++) {
    const job *dj = &J[k ? 4 : 0], *lj = &J[k ? 5 : 3];
    if (!dj->ok || !lj->ok) continue;
    double dphi = dj->r.phi_cv - lj->r.phi_cv;
    vr_row(&rep, E, FMT(c, "phi_cv dense - loose, %s kPa", k ? "50" : "100"), FMT(a, "%+.1f°", dphi), "0 (same CSL)",
           "—", "—", dj->r.wall + lj->r.wall, fabs(dphi) <= 3 ? VR_PASS : VR_FAIL,
           FMT(note, "final porosity dense %.3f, loose %.3f (thesis 0.454 for both); tolerance 3°", dj->r.n_final,
               lj->r.n_final));
  }
  if (J[6].ok && J[0].ok)
    vr_text(&rep, E,
            "Sample size (seed 1, dense, 100 kPa): %zu grains (%.1f d50 wide) phi_peak %.1f°, phi_cv %.1f°, cell porosity "
            "%.3f; %zu grains (%.1f d50 wide) phi_peak %.1f°, phi_cv %.1f°, cell porosity %.3f.  The thesis used 10000 "
            "grains (a representative volume after Modenese 2013).  In a cell this narrow the layer of grains against "
            "each smooth wall is looser and slides freely, and it is a large part of the sample.",
            J[0].r.n, J[0].r.width_d50, J[0].r.phi_peak, J[0].r.phi_cv, J[0].r.n_prep, J[6].r.n, J[6].r.width_d50,
            J[6].r.phi_peak, J[6].r.phi_cv, J[6].r.n_prep);
  /* stress-strain curves of the main runs */
  {
    char path[512];
    FILE *f = fopen(vr_csv_path(path, sizeof path, "triax_stress_strain"), "w");
    if (f) {
      for (int i = 0; i < jsweep; i++)
        if (J[i].ok) append_block(f, &J[i]);
      fclose(f);
      vr_plot(&rep, E, "triax_stress_strain",
              "Deviator stress q and volumetric strain (compression +) against axial strain, dense and loose, 50 and "
              "100 kPa, theta = 30°, eta = 0.1 (thesis Fig. 4-4)");
    }
  }
  /* ---- sweeps */
  vr_text(&rep, ES,
          "Dense samples at 100 kPa, seed 1, %zu grains, inertial number %.0e (2.5x the main runs' rate, to afford the "
          "nine runs), 25%% axial strain.  One seed per point: the seed-to-seed spread of the main runs (above) is the "
          "error bar of each point.  Pass criteria are on the trends only: the change over the thesis's range must have "
          "its sign and at least half its size.",
          R0->n, I_sweep);
  double sp[6], sc[6];
  int okth = 1;
  for (int k = 0; k < 6; k++) {
    const job *j = &J[jsweep + k];
    okth = okth && j->ok;
    sp[k] = j->r.phi_peak, sc[k] = j->r.phi_cv;
    if (!j->ok) continue;
    vr_row(&rep, ES, FMT(c, "phi_peak, theta = %.0f°", th[k]), FMT(a, "%.1f°", sp[k]), FMT(b, "%.1f°", th_pk[k]), "—",
           FMT(d, "%+.1f°", sp[k] - th_pk[k]), j->r.wall, VR_INFO, "Table 4-2");
    vr_row(&rep, ES, FMT(c, "phi_cv, theta = %.0f°", th[k]), FMT(a, "%.1f°", sc[k]), FMT(b, "%.1f°", th_cv[k]), "—",
           FMT(d, "%+.1f°", sc[k] - th_cv[k]), j->r.wall, VR_INFO, "Table 4-2");
  }
  if (okth) {
    double ours = sp[5] - sp[0], th_d = th_pk[5] - th_pk[0];
    vr_row(&rep, ES, "phi_peak(40°) - phi_peak(15°)", FMT(a, "%+.1f°", ours), FMT(b, "%+.1f°", th_d), "—", "—", 0,
           ours >= 0.5 * th_d ? VR_PASS : VR_FAIL, "tolerance: at least half the thesis's rise");
    double oc = sc[5] - sc[1], tc = th_cv[5] - th_cv[1];
    vr_row(&rep, ES, "phi_cv(40°) - phi_cv(20°)", FMT(a, "%+.1f°", oc), FMT(b, "%+.1f°", tc), "—", "—", 0,
           fabs(oc) <= 3 ? VR_PASS : VR_FAIL, "the thesis: phi_cv almost unchanged above 20°; tolerance ±3°");
    double o15 = sc[1] - sc[0], t15 = th_cv[1] - th_cv[0];
    vr_row(&rep, ES, "phi_cv(20°) - phi_cv(15°)", FMT(a, "%+.1f°", o15), FMT(b, "%+.1f°", t15), "—", "—", 0, VR_INFO,
           "single seeds: within the ±1.5° scatter of one point");
    char path[512];
    FILE *f = fopen(vr_csv_path(path, sizeof path, "triax_theta"), "w");
    if (f) {
      fprintf(f, "theta,phi_peak,phi_cv,thesis_peak,thesis_cv\n");
      for (int k = 0; k < 6; k++) fprintf(f, "%.0f,%.2f,%.2f,%.1f,%.1f\n", th[k], sp[k], sc[k], th_pk[k], th_cv[k]);
      fclose(f);
    }
    f = fopen(vr_csv_path(path, sizeof path, "triax_theta_curves"), "w");
    if (f) {
      for (int k = 0; k < 6; k++) append_block(f, &J[jsweep + k]);
      fclose(f);
    }
    vr_plot(&rep, ES, "triax_theta",
            "phi_peak and phi_cv against the inter-particle friction angle theta (eta = 0.1), ours and Table 4-2; "
            "right: q/p0 against axial strain of the sweep runs (thesis Fig. 4-8a)");
  }
  /* eta sweep: eta = 0.1 is the theta = 30 run */
  const job *ej[4] = {&J[jeta], &J[jsweep + 3], &J[jeta + 1], &J[jeta + 2]};
  double ep[4], ec[4];
  int oket = 1;
  for (int k = 0; k < 4; k++) {
    okth = ej[k]->ok;
    oket = oket && okth;
    ep[k] = ej[k]->r.phi_peak, ec[k] = ej[k]->r.phi_cv;
    if (!okth) continue;
    vr_row(&rep, ES, FMT(c, "phi_peak, eta = %.1f", et[k]), FMT(a, "%.1f°", ep[k]), FMT(b, "%.1f°", et_pk[k]), "—",
           FMT(d, "%+.1f°", ep[k] - et_pk[k]), ej[k]->r.wall, VR_INFO, "Table 4-3");
    vr_row(&rep, ES, FMT(c, "phi_cv, eta = %.1f", et[k]), FMT(a, "%.1f°", ec[k]), FMT(b, "%.1f°", et_cv[k]), "—",
           FMT(d, "%+.1f°", ec[k] - et_cv[k]), ej[k]->r.wall, VR_INFO, "Table 4-3");
  }
  if (oket) {
    double o = ec[3] - ec[0], t = et_cv[3] - et_cv[0];
    vr_row(&rep, ES, "phi_cv(eta 0.5) - phi_cv(eta 0)", FMT(a, "%+.1f°", o), FMT(b, "%+.1f°", t), "—", "—", 0,
           o >= 0.5 * t ? VR_PASS : VR_FAIL, "tolerance: at least half the thesis's rise");
    double op = ep[3] - ep[0], tp = et_pk[3] - et_pk[0];
    vr_row(&rep, ES, "phi_peak(eta 0.5) - phi_peak(eta 0)", FMT(a, "%+.1f°", op), FMT(b, "%+.1f°", tp), "—", "—", 0,
           op >= 0.5 * tp ? VR_PASS : VR_FAIL, "tolerance: at least half the thesis's rise");
    double dv0 = ej[0]->r.eps_v_min, dv1 = ej[1]->r.eps_v_min;
    vr_row(&rep, ES, "dilation eta = 0 vs eta = 0.1 (min eps_v)", FMT(a, "%+.3f vs %+.3f", dv0, dv1),
           "smaller at eta = 0 (Fig. 4-9b)", "—", "—", 0, dv0 > dv1 ? VR_PASS : VR_FAIL,
           "eps_v compression positive: dilation is negative");
    char path[512];
    FILE *f = fopen(vr_csv_path(path, sizeof path, "triax_eta"), "w");
    if (f) {
      fprintf(f, "eta,phi_peak,phi_cv,thesis_peak,thesis_cv\n");
      for (int k = 0; k < 4; k++) fprintf(f, "%.1f,%.2f,%.2f,%.1f,%.1f\n", et[k], ep[k], ec[k], et_pk[k], et_cv[k]);
      fclose(f);
    }
    f = fopen(vr_csv_path(path, sizeof path, "triax_eta_curves"), "w");
    if (f) {
      for (int k = 0; k < 4; k++) append_block(f, ej[k]);
      fclose(f);
    }
    vr_plot(&rep, ES, "triax_eta",
            "phi_peak and phi_cv against the rolling plastic moment coefficient eta (theta = 30°), ours and Table 4-3; "
            "right: q/p0 against axial strain of the sweep runs (thesis Fig. 4-9a)");
  }
  /* rate effect: the theta = 30 sweep run is the seed-1 main run at 2.5x the rate */
  if (J[0].ok && J[jsweep + 3].ok) {
    const sc_tx_result *f5 = &J[jsweep + 3].r;
    vr_row(&rep, E, "rate effect on phi_peak / phi_cv (I 5e-3 minus 2e-3, seed 1)",
           FMT(a, "%+.1f° / %+.1f°", f5->phi_peak - R0->phi_peak, f5->phi_cv - R0->phi_cv), "—", "—", "—", f5->wall,
           VR_INFO, "the same sample sheared 2.5x faster: the sweeps' bias from their higher rate");
  }
  return vr_close(&rep);
}
