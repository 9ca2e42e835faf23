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
    else if (!strcmp(k, "damp")) p.shear_damp = v;
    else if (!strcmp(k, "wallmu")) p.wall_mu = v;
    else if (!strcmp(k, "lambda")) p.lambda = v;
    else if (!strcmp(k, "prep_steps")) p.prep_steps = (int64_t)v;
    else return fprintf(stderr, "unknown key %s\n", k), 2;
  }
  p.verbose = 1;
  sc_tx_result r;
  if (sc_triaxial(&p, &r)) return 1;
  printf("%s p0 %.0f kPa N %zu seed %llu theta %.0f eta %.2f I %.1e: porosity cell %.4f interior %.4f, width %.1f d50, "
         "phi_peak %.2f (eps %.3f) phi_cv %.2f, final porosity %.4f eps_v %.4f, lateral err %.3f, prep %.0f s, wall %.0f s\n",
         p.dense ? "dense" : "loose", p.p0 / 1e3, r.n, (unsigned long long)p.seed, p.theta_deg, p.eta, p.inertial, r.n_prep,
         r.n_interior, r.width_d50, r.phi_peak, r.eps_peak, r.phi_cv, r.n_final, r.eps_v_final, r.lat_err, r.t_prep, r.wall);
  printf("  coordination %.2f; Love-Weber interior phi_peak %.2f phi_cv %.2f; phi_cv 20-22.5%% %.2f; sd(sin phi) %.3f; "
         "deps_v/deps_a %.3f; eps_v max %+.4f min %+.4f; final interior porosity %.4f; KE/elastic %.3g\n",
         r.coord, r.phi_peak_lw, r.phi_cv_lw, r.phi_cv_half, r.sd_sin_cv, r.dev_deps, r.eps_v_max, r.eps_v_min,
         r.n_final_interior, r.ke_ratio);
  return 0;
}

/* append the shear history of job j (its own CSV) to f as one gnuplot block */
static void append_block(FILE *f, const job *j) {
  char path[512], line[256];
  vr_csv_path(path, sizeof path, j->tag);
  FILE *g = fopen(path, "r");
  if (!g) return;
  /* a header line per block: gnuplot's columnheader(1) is the label */
  fprintf(f, "%s,eps_vol,q_kPa,p_kPa,sin_phi,porosity,sin_phi_lw\n", j->label);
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



/* mean and sample standard deviation of field f over jobs idx[0..n) that finished */
static int stats(const job *J, const int *idx, int n, double (*f)(const sc_tx_result *), double *m, double *sd) {
  double v[16];
  int k = 0;
  for (int i = 0; i < n && k < 16; i++)
    if (J[idx[i]].ok) v[k++] = f(&J[idx[i]].r);
  *m = k ? mean_of(v, k) : NAN;
  *sd = k ? sd_of(v, k) : NAN;
  return k;
}
static double f_pk(const sc_tx_result *r) { return r->phi_peak; }
static double f_cv(const sc_tx_result *r) { return r->phi_cv; }
static double f_pklw(const sc_tx_result *r) { return r->phi_peak_lw; }
static double f_cvlw(const sc_tx_result *r) { return r->phi_cv_lw; }
static double f_ni(const sc_tx_result *r) { return r->n_interior; }
static double f_nc(const sc_tx_result *r) { return r->n_prep; }
static double f_slope(const sc_tx_result *r) { return r->dev_deps; }
static double f_sd(const sc_tx_result *r) { return r->sd_sin_cv; }

/* The thesis's eta = 0.1 angles at eta = 0.2 (docs/scene-triaxial-repose.md
 * section 4): three dense seeds and a loose one at the main runs' rate.
 * Its own report, triaxial_calib; `triaxial_validate calib` runs it alone. */
static int calib(int nproc) {
  const char *EC = "Triaxial tests at eta = 0.2 (the calibration)";
  const double eta = 0.2;
  job jobs[4];
  int nj = 0;
  static char csvs[4][512];
  for (int s = 1; s <= 3; s++) {
    char t[48], l[96];
    snprintf(t, sizeof t, "triax_calib_dense_s%d", s);
    snprintf(l, sizeof l, "dense 100 kPa eta 0.2 seed %d", s);
    jobs[nj++] = mk(1, 100, 1000, (uint64_t)s, 30, eta, 2e-3, t, l);
  }
  jobs[nj++] = mk(0, 100, 1000, 1, 30, eta, 2e-3, "triax_calib_loose_s1", "loose 100 kPa eta 0.2 seed 1");
  for (int i = 0; i < nj; i++) jobs[i].p.csv = vr_csv_path(csvs[i], sizeof csvs[i], jobs[i].tag);
  double t0 = vr_now();
  printf("triaxial calib: %d runs, %d at a time\n", nj, nproc);
  run_jobs(jobs, nj, nproc);
  double wall = vr_now() - t0, cpu = 0;
  for (int i = 0; i < nj; i++) cpu += jobs[i].ok ? jobs[i].r.wall : 0;
  vr_report rep;
  vr_open(&rep, "triaxial_calib");
  char a[160], b[160], note[400];
  vr_text(&rep, EC,
          "The main runs' set-up (1000 grains, dense and loose protocols, 100 kPa, I = 2e-3) with eta = 0.2 instead of "
          "0.1. At eta = 0.1 our angles are 4-5 deg below the thesis's; a single eta = 0.2 run of the sweeps matched the "
          "thesis's eta = 0.1 row. If the thesis's implementation resists rolling twice as much at a given eta (a rolling "
          "radius R1 + R2 in Eq. 3.6 instead of (R1 + R2)/2 would), the thesis's eta = 0.1 is our 0.2, and the same "
          "factor must hold in the collapse (collapse_calib) and the angle of repose. Tolerance: the seed mean within "
          "2 deg of the thesis (the seed sd is about 1 deg: 2 deg is 3.5 standard errors of a 3-seed mean). %d runs, "
          "%.0f s wall (%d at a time).",
          nj, wall, nproc);
  int idx[3] = {0, 1, 2}, bad = 0;
  double mp, sp, mc, sc, x, y;
  int ns = stats(jobs, idx, 3, f_pk, &mp, &sp);
  stats(jobs, idx, 3, f_cv, &mc, &sc);
  if (ns == 3) {
    stats(jobs, idx, 3, f_pklw, &x, &y);
    snprintf(note, sizeof note, "dense, 3 seeds; LW interior %.1f ± %.1f°; eta = 0.1 gives 37.5 ± 1.0° (main runs)", x, y);
    vr_row(&rep, EC, "phi_peak at eta = 0.2", FMT(a, "%.1f ± %.1f° (3 seeds)", mp, sp), "41.4° (eta = 0.1)", "—",
           FMT(b, "%+.1f°", mp - 41.4), cpu, fabs(mp - 41.4) <= 2 ? VR_PASS : VR_FAIL, note);
    stats(jobs, idx, 3, f_cvlw, &x, &y);
    snprintf(note, sizeof note, "dense, 3 seeds, mean over 20-25%% strain; LW interior %.1f ± %.1f°; eta = 0.1 gives 27.5 ± 1.2°", x, y);
    vr_row(&rep, EC, "phi_cv at eta = 0.2", FMT(a, "%.1f ± %.1f° (3 seeds)", mc, sc), "32.6° (eta = 0.1)",
           "32-34° quartz sand (thesis 4.3.1.2)", FMT(b, "%+.1f°", mc - 32.6), 0, fabs(mc - 32.6) <= 2 ? VR_PASS : VR_FAIL,
           note);
  } else
    bad = 1;
  if (jobs[3].ok) {
    const sc_tx_result *r = &jobs[3].r;
    snprintf(note, sizeof note, "interior porosity %.3f; peak %.1f° at eps_a = %.3f; the same critical state as the dense "
             "samples within 2° (thesis Fig. 4-4)", r->n_interior, r->phi_peak, r->eps_peak);
    vr_row(&rep, EC, "phi_cv loose at eta = 0.2", FMT(a, "%.1f°", r->phi_cv), "32.6° (eta = 0.1)", "—",
           FMT(b, "%+.1f°", r->phi_cv - 32.6), r->wall, ns == 3 && fabs(r->phi_cv - mc) <= 2 ? VR_PASS : VR_FAIL, note);
  } else
    bad = 1;
  for (int i = 0; i < nj; i++)
    if (!jobs[i].ok) vr_row(&rep, EC, jobs[i].label, "run failed", "—", "—", "—", 0, VR_FAIL, "the run did not finish");
  return vr_close(&rep) || bad;
}

int main(int argc, char **argv) {
  if (argc > 1 && !strcmp(argv[1], "one")) return one(argc, argv);
  if (argc > 1 && !strcmp(argv[1], "calib"))
    return calib(getenv("GRANULA_VALIDATE_JOBS") ? atoi(getenv("GRANULA_VALIDATE_JOBS")) : 2);
  const char *E = "Drained triaxial tests (Ch. 4.3.1)", *EN = "Triaxial tests: numerical checks",
             *ES = "Triaxial sweeps in theta and eta (Tables 4-2, 4-3)";
  const double I_main = 2e-3, I_sweep = 5e-3;
  const double th[6] = {15, 20, 25, 30, 35, 40}, th_pk[6] = {35.7, 38.6, 40.4, 41.4, 41.5, 42.6},
               th_cv[6] = {29, 31.3, 32, 32.6, 32.6, 32.6};
  const double et[4] = {0, 0.1, 0.3, 0.5}, et_pk[4] = {35.0, 41.4, 45.5, 47.2}, et_cv[4] = {27.6, 32.6, 37.9, 40.9};
  job jobs[32];
  int nj = 0;
  /* main runs: 0-2 dense seeds, 3 loose, 4 dense 50, 5 loose 50, 6 loose seed 2 */
  for (int s = 1; s <= 3; s++) {
    char t[48], l[96];
    snprintf(t, sizeof t, "triax_dense100_s%d", s);
    snprintf(l, sizeof l, "dense 100 kPa seed %d", s);
    jobs[nj++] = mk(1, 100, 1000, (uint64_t)s, 30, 0.1, I_main, t, l);
  }
  jobs[nj++] = mk(0, 100, 1000, 1, 30, 0.1, I_main, "triax_loose100_s1", "loose 100 kPa seed 1");
  jobs[nj++] = mk(1, 50, 1000, 1, 30, 0.1, I_main, "triax_dense50_s1", "dense 50 kPa seed 1");
  jobs[nj++] = mk(0, 50, 1000, 1, 30, 0.1, I_main, "triax_loose50_s1", "loose 50 kPa seed 1");
  jobs[nj++] = mk(0, 100, 1000, 2, 30, 0.1, I_main, "triax_loose100_s2", "loose 100 kPa seed 2");
  const int jmain = nj;
  /* numerical checks on the seed-1 dense sample: half the rate, damped
   * shear, four times the grains (at the sweeps' rate, compared with the
   * theta = 30 sweep run, the same sample at the same rate) */
  const int jrate = nj;
  jobs[nj++] = mk(1, 100, 1000, 1, 30, 0.1, 0.5 * I_main, "triax_check_rate", "dense 100 kPa seed 1, I = 1e-3");
  const int jdamp = nj;
  jobs[nj] = mk(1, 100, 1000, 1, 30, 0.1, I_main, "triax_check_damp", "dense 100 kPa seed 1, damped shear");
  jobs[nj++].p.shear_damp = 0.3;
  const int jsize = nj;
  jobs[nj++] = mk(1, 100, 4000, 1, 30, 0.1, I_sweep, "triax_check_n4000", "dense 100 kPa seed 1, N = 4000");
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
  /* second seeds where a trend row decides: theta = 20 and 40, eta = 0 */
  const int jseed2 = nj;
  jobs[nj++] = mk(1, 100, 1000, 2, 20, 0.1, I_sweep, "triax_theta20_s2", "sweep theta 20 eta 0.1 seed 2");
  jobs[nj++] = mk(1, 100, 1000, 2, 40, 0.1, I_sweep, "triax_theta40_s2", "sweep theta 40 eta 0.1 seed 2");
  jobs[nj++] = mk(1, 100, 1000, 2, 30, 0.0, I_sweep, "triax_eta00_s2", "sweep theta 30 eta 0 seed 2");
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
  /* the longest run first, so that it does not finish alone at the end */
  {
    job tmp = jobs[jsize];
    memmove(jobs + 1, jobs, (size_t)jsize * sizeof *jobs);
    jobs[0] = tmp;
    run_jobs(jobs, nj, nproc);
    tmp = jobs[0];
    memmove(jobs, jobs + 1, (size_t)jsize * sizeof *jobs);
    jobs[jsize] = tmp;
  }
  double wall_total = vr_now() - t0;

  vr_report rep;
  vr_open(&rep, smoke ? "triaxial_smoke" : "triaxial_validate");
  char a[160], b[160], c[160], d[160], note[640];
  for (int i = 0; i < nj; i++)
    if (!jobs[i].ok)
      vr_row(&rep, i < jmain ? E : i < jsweep ? EN : ES, jobs[i].label, "run failed", "—", "—", "—", 0, VR_FAIL,
             "the run did not finish");
  const job *J = jobs;
  const sc_tx_result *R0 = &J[0].r;
  vr_text(&rep, E,
          "Sample: the narrow PSD reconstructed from thesis Ch. 4.1 (1.8-3.6 mm by mass, d50 = 2.4 mm), K_n = 3e7, "
          "K_s = 2.7e7 N/m, theta = 30 deg, beta = 1, eta = 0.1, density scaled to 2.65e12 kg/m^3 (ERRATA 13), six "
          "smooth servo walls.  Reductions: %zu grains instead of 10000 (a cell %.1f d50 wide), 25%% axial strain instead "
          "of 30%%; phi_cv is the mean of sin(phi) over 20-25%% strain, phi_peak the peak of a 1.25%%-strain running mean "
          "(five samples: the sample-to-sample noise of the stress ratio, sd(sin phi) = 0.015-0.025, made the maximum of a "
          "shorter mean a 2-3 deg \"peak\" on a flat curve).  sin(phi) = (s1 - s3)/(s1 + s3) from the wall forces; "
          "the same from the Love-Weber contact stress (ERRATA 5) of the box one d50 inside the walls is given as LW.  "
          "Dense samples follow thesis 4.3.1.1: isotropic compression with zero friction and rolling resistance, then the "
          "real values and compression again; loose samples are compressed with the real values.  Contact damping "
          "(30%% of critical) is used during the preparation only; the shear is undamped.  Time step %.2f sqrt(m_min/K_n) "
          "= %.2e s.  Total wall time of the %d runs here and below (%d at a time): %.0f s.",
          R0->n, R0->width_d50, J[0].p.lambda, R0->dt, nj, nproc, wall_total);
  {
    double I_thesis = 1e-4 * SC_D50 * sqrt(2.65e12 / 100e3);
    vr_row(&rep, E, "inertial number I of the shear (100 kPa)", FMT(a, "%.1e (rate %.2e /s)", R0->inertial, R0->rate),
           FMT(b, "%.1e (rate 1e-4 /s)", I_thesis), "< 1e-3 quasi-static (GDR MiDi 2004)", "—", 0,
           R0->inertial < 1e-2 ? VR_PASS : VR_FAIL,
           "I = rate d50 sqrt(rho/p0); tolerance I < 1e-2 (the rate effect is measured in the numerical checks)");
  }
  const int dense3[3] = {0, 1, 2};
  double m, sd, m2, sd2;
  int ns = stats(J, dense3, 3, f_ni, &m, &sd);
  double wall3 = 0;
  for (int s = 0; s < 3; s++) wall3 += J[s].ok ? J[s].r.wall : 0;
  if (ns > 0) {
    vr_row(&rep, E, "dense porosity after preparation, interior", FMT(a, "%.3f ± %.3f (%d seeds)", m, sd, ns), "0.37",
           "—", FMT(b, "%+.3f", m - 0.37), wall3, fabs(m - 0.37) <= 0.02 ? VR_PASS : VR_FAIL,
           "point counting (60^3 points) in the box one d50 inside the walls; tolerance 0.02");
    stats(J, dense3, 3, f_nc, &m, &sd);
    vr_row(&rep, E, "dense porosity after preparation, whole cell", FMT(a, "%.3f ± %.3f", m, sd), "0.37", "—",
           FMT(b, "%+.3f", m - 0.37), wall3, VR_INFO,
           "includes the loose layer against the six flat walls, a third of a 9-grain-wide cell");
    double mp, sp, mc, sc;
    stats(J, dense3, 3, f_pk, &mp, &sp);
    stats(J, dense3, 3, f_cv, &mc, &sc);
    int okp = fabs(mp - 41.4) <= 5, okc = fabs(mc - 32.6) <= 4;
    for (int s = 0; s < 3; s++) okp = okp && (!J[s].ok || J[s].r.phi_peak > J[s].r.phi_cv);
    stats(J, dense3, 3, f_pklw, &m, &sd);
    vr_row(&rep, E, "phi_peak, dense, 100 kPa", FMT(a, "%.1f ± %.1f° (%d seeds)", mp, sp, ns), "41.4°", "—",
           FMT(b, "%+.1f°", mp - 41.4), wall3, okp ? VR_PASS : VR_FAIL,
           FMT(note, "tolerance ±5° and above phi_cv; LW interior %.1f ± %.1f°", m, sd));
    stats(J, dense3, 3, f_cvlw, &m, &sd);
    stats(J, dense3, 3, f_slope, &m2, &sd2);
    vr_row(&rep, E, "phi_cv, dense, 100 kPa", FMT(a, "%.1f ± %.1f° (%d seeds)", mc, sc, ns), "32.6°",
           "32-34° quartz sand (thesis 4.3.1.2)", FMT(b, "%+.1f°", mc - 32.6), wall3, okc ? VR_PASS : VR_FAIL,
           FMT(note, "tolerance ±4°; LW interior %.1f ± %.1f°; d eps_v / d eps_a over the window %+.3f ± %.3f "
                     "(still dilating: the critical state is at or below this value)", m, sd, m2, sd2));
  }
  for (int i = 0; i < jmain; i++) {
    const job *j = &J[i];
    if (!j->ok) continue;
    const sc_tx_result *r = &j->r;
    int dense = j->p.dense;
    snprintf(note, sizeof note,
             "N = %zu (%.1f d50 wide), porosity cell %.3f / interior %.3f, coordination %.2f; peak at eps_a = %.3f; "
             "LW interior phi_peak %.1f°, phi_cv %.1f°; eps_v largest contraction %+.3f, largest dilation %+.3f, end "
             "%+.3f (d eps_v/d eps_a %+.3f over the window); lateral walls moved out %.1f%%; final porosity cell %.3f / "
             "interior %.3f; lateral stress within %.1f%%%s",
             r->n, r->width_d50, r->n_prep, r->n_interior, r->coord, r->eps_peak, r->phi_peak_lw, r->phi_cv_lw,
             r->eps_v_max, r->eps_v_min, r->eps_v_final, r->dev_deps, -100 * r->eps_lat, r->n_final,
             r->n_final_interior, 100 * r->lat_err, r->prep_converged ? "" : "; preparation stopped at its step limit");
    if (dense) {
      vr_row(&rep, E, FMT(c, "phi_peak, %s", j->label), FMT(a, "%.1f°", r->phi_peak), "41.4°", "—",
             FMT(b, "%+.1f°", r->phi_peak - 41.4), r->wall,
             fabs(r->phi_peak - 41.4) <= 5 && r->phi_peak > r->phi_cv ? VR_PASS : VR_FAIL, note);
    } else {
      vr_row(&rep, E, FMT(c, "phi_peak - phi_cv, %s", j->label), FMT(a, "%.1f°", r->phi_peak - r->phi_cv),
             "no peak (Fig. 4-4)", "—", "—", r->wall, r->phi_peak - r->phi_cv < 2 ? VR_PASS : VR_FAIL,
             FMT(d, "tolerance < 2°; sd(sin phi) in the window %.3f", r->sd_sin_cv));
      vr_row(&rep, E, FMT(c, "porosity after preparation, %s", j->label), FMT(a, "%.3f", r->n_interior), "0.45", "—",
             FMT(b, "%+.3f", r->n_interior - 0.45), r->wall, fabs(r->n_interior - 0.45) <= 0.03 ? VR_PASS : VR_FAIL,
             "interior, point counting; tolerance 0.03");
      vr_row(&rep, E, FMT(c, "contraction, %s", j->label), FMT(a, "%+.3f", r->eps_v_max), "> 0 (loose contracts, Fig. 4-4)",
             "—", "—", r->wall, r->eps_v_max > 0.002 ? VR_PASS : VR_FAIL,
             "largest eps_v (compression +) during the shear; tolerance > 0.002 (the wall-position noise is 1e-4)");
    }
    vr_row(&rep, E, FMT(c, "phi_cv, %s", j->label), FMT(a, "%.1f°", r->phi_cv), "32.6°", "—",
           FMT(b, "%+.1f°", r->phi_cv - 32.6), r->wall, fabs(r->phi_cv - 32.6) <= 4 ? VR_PASS : VR_FAIL,
           dense ? "tolerance ±4°" : note);
    vr_row(&rep, E, FMT(c, "lateral stress error, %s", j->label), FMT(a, "%.1f%%", 100 * r->lat_err), "—", "—", "—",
           r->wall, r->lat_err < 0.05 ? VR_PASS : VR_FAIL, "worst |σ3 - p0|/p0 after 1% strain; tolerance 5%");
  }
  for (int k = 0; k < 2; k++) {
    const job *dj = &J[k ? 4 : 0], *lj = &J[k ? 5 : 3];
    if (!dj->ok || !lj->ok) continue;
    double dphi = dj->r.phi_cv - lj->r.phi_cv;
    vr_row(&rep, E, FMT(c, "phi_cv dense - loose, %s kPa", k ? "50" : "100"), FMT(a, "%+.1f°", dphi), "0 (same CSL)",
           "—", "—", dj->r.wall + lj->r.wall, fabs(dphi) <= 3 ? VR_PASS : VR_FAIL,
           FMT(note, "final interior porosity dense %.3f, loose %.3f (thesis 0.454 for both); tolerance 3°",
               dj->r.n_final_interior, lj->r.n_final_interior));
  }
  {
    char path[512];
    FILE *f = fopen(vr_csv_path(path, sizeof path, "triax_stress_strain"), "w");
    if (f) {
      for (int i = 0; i < jmain; i++)
        if (J[i].ok && i != 6) append_block(f, &J[i]);
      fclose(f);
      vr_plot(&rep, E, "triax_stress_strain",
              "Deviator stress q and volumetric strain (compression +) against axial strain, dense and loose, 50 and "
              "100 kPa, theta = 30°, eta = 0.1 (thesis Fig. 4-4)");
    }
  }
  /* ---- numerical checks */
  vr_text(&rep, EN,
          "Each check changes one numerical choice of the seed-1 dense 100 kPa test and reports the change of phi_peak "
          "and phi_cv (the seed-to-seed spread of the main runs, about 1 deg, is the noise of one difference).  "
          "Rate: I = 1e-3 against 2e-3.  Vibration: contact damping 30%% of critical during the shear against none "
          "(undamped contacts keep elastic waves; if they mattered the damped shear would be stronger).  Sample size: "
          "4000 grains (%.1f d50 wide) against 1000, both at I = 5e-3.  Stress measure: the Love-Weber stress of the "
          "interior against the wall forces.  Critical state: the slope d eps_v/d eps_a and phi over 20-22.5%% against "
          "22.5-25%%.  Wall friction is not varied: the thesis's walls are smooth, and friction on them carries shear "
          "that makes the wall stresses non-principal (a trial with tan 30 on the walls read 37.7 deg from the walls "
          "and 30.7 deg inside).",
          J[jsize].ok ? J[jsize].r.width_d50 : 0.0);
  {
    const job *pairs[3][2] = {{&J[jrate], &J[0]}, {&J[jdamp], &J[0]}, {&J[jsize], &J[jsweep + 3]}};
    const char *names[3] = {"rate: I = 1e-3 minus 2e-3", "damped shear minus undamped",
                            "sample size: N = 4000 minus 1000 (I = 5e-3)"};
    for (int k = 0; k < 3; k++) {
      const job *x = pairs[k][0], *y = pairs[k][1];
      if (!x->ok || !y->ok) continue;
      double dp = x->r.phi_peak - y->r.phi_peak, dc = x->r.phi_cv - y->r.phi_cv;
      vr_row(&rep, EN, FMT(c, "%s: phi_peak / phi_cv", names[k]), FMT(a, "%+.1f° / %+.1f°", dp, dc), "—", "—", "—",
             x->r.wall, fabs(dc) < 2.5 ? VR_PASS : VR_FAIL,
             FMT(note, "%.1f° / %.1f° against %.1f° / %.1f° (LW interior phi_cv %.1f° against %.1f°); pass if phi_cv "
                       "moves by less than 2.5° (twice the seed spread): then this choice does not explain the 5° gap",
                 x->r.phi_peak, x->r.phi_cv, y->r.phi_peak, y->r.phi_cv, x->r.phi_cv_lw, y->r.phi_cv_lw));
    }
    if (J[jsize].ok)
      vr_row(&rep, EN, "N = 4000: phi_peak / phi_cv", FMT(a, "%.1f° / %.1f°", J[jsize].r.phi_peak, J[jsize].r.phi_cv),
             "41.4° / 32.6°", "—", FMT(b, "%+.1f° / %+.1f°", J[jsize].r.phi_peak - 41.4, J[jsize].r.phi_cv - 32.6),
             J[jsize].r.wall, VR_INFO,
             FMT(note, "LW interior %.1f° / %.1f°; interior porosity %.3f after preparation, %.3f at the end; d eps_v/d "
                       "eps_a %+.3f over the window",
                 J[jsize].r.phi_peak_lw, J[jsize].r.phi_cv_lw, J[jsize].r.n_interior, J[jsize].r.n_final_interior,
                 J[jsize].r.dev_deps));
    double mw, sw, ml, sl;
    int n1 = stats(J, dense3, 3, f_cv, &mw, &sw);
    stats(J, dense3, 3, f_cvlw, &ml, &sl);
    if (n1)
      vr_row(&rep, EN, "stress measure: phi_cv LW interior minus walls", FMT(a, "%+.1f°", ml - mw), "—", "—", "—", wall3,
             fabs(ml - mw) < 2.5 ? VR_PASS : VR_FAIL,
             FMT(note, "dense 100 kPa, %d seeds: %.1f ± %.1f° inside, %.1f ± %.1f° from the walls; pass if < 2.5°", n1, ml,
                 sl, mw, sw));
    double h1 = 0, h2 = 0;
    int nh = 0;
    for (int s = 0; s < 3; s++)
      if (J[s].ok) {
        double sin_all = sin(J[s].r.phi_cv / SC_DEG), sin_h = sin(J[s].r.phi_cv_half / SC_DEG);
        h1 += J[s].r.phi_cv_half, h2 += asin(2 * sin_all - sin_h) * SC_DEG, nh++;
      }
    stats(J, dense3, 3, f_slope, &m2, &sd2);
    stats(J, dense3, 3, f_sd, &m, &sd);
    if (nh)
      vr_row(&rep, EN, "critical state: phi over 20-22.5% / 22.5-25%", FMT(a, "%.1f° / %.1f°", h1 / nh, h2 / nh), "—",
             "—", "—", wall3, fabs(h1 - h2) / nh < 1.5 ? VR_PASS : VR_FAIL,
             FMT(note, "dense 100 kPa seed means; d eps_v/d eps_a %+.3f ± %.3f over the window, sd(sin phi) %.3f; pass "
                       "if the halves differ by < 1.5°",
                 m2, sd2, m));
  }
  /* ---- sweeps */
  vr_text(&rep, ES,
          "Dense samples at 100 kPa, seed 1, %zu grains, inertial number %.0e (2.5x the main runs' rate, to afford the "
          "runs), 25%% axial strain; a second seed at theta = 20 and 40 and at eta = 0 (the rows that decide a trend or "
          "the largest gap), whose mean is used there.  The seed-to-seed spread of the main runs (about 1 deg) is the "
          "error bar of a single point.  Pass criteria are on the trends only: the change over the thesis's range must "
          "have its sign and at least half its size.",
          R0->n, I_sweep);
  double sp[6], sc[6];
  int okth = 1;
  for (int k = 0; k < 6; k++) {
    const job *j = &J[jsweep + k];
    okth = okth && j->ok;
    sp[k] = j->r.phi_peak, sc[k] = j->r.phi_cv;
    const job *j2 = k == 1 ? &J[jseed2] : k == 5 ? &J[jseed2 + 1] : NULL;
    int two = j2 && j2->ok && j->ok;
    if (two) sp[k] = 0.5 * (sp[k] + j2->r.phi_peak), sc[k] = 0.5 * (sc[k] + j2->r.phi_cv);
    if (!j->ok) continue;
    const char *nt = two ? FMT(note, "Table 4-2; seeds 1 and 2: %.1f° and %.1f° / %.1f° and %.1f°", j->r.phi_peak,
                                j2->r.phi_peak, j->r.phi_cv, j2->r.phi_cv)
                         : "Table 4-2";
    vr_row(&rep, ES, FMT(c, "phi_peak, theta = %.0f°", th[k]), FMT(a, "%.1f°", sp[k]), FMT(b, "%.1f°", th_pk[k]), "—",
           FMT(d, "%+.1f°", sp[k] - th_pk[k]), j->r.wall, VR_INFO, nt);
    vr_row(&rep, ES, FMT(c, "phi_cv, theta = %.0f°", th[k]), FMT(a, "%.1f°", sc[k]), FMT(b, "%.1f°", th_cv[k]), "—",
           FMT(d, "%+.1f°", sc[k] - th_cv[k]), j->r.wall, VR_INFO,
           FMT(note, "Table 4-2; LW interior %.1f° (seed 1)", j->r.phi_cv_lw));
  }
  if (okth) {
    double ours = sp[5] - sp[0], th_d = th_pk[5] - th_pk[0];
    vr_row(&rep, ES, "phi_peak(40°) - phi_peak(15°)", FMT(a, "%+.1f°", ours), FMT(b, "%+.1f°", th_d), "—", "—", 0,
           ours >= 0.5 * th_d ? VR_PASS : VR_FAIL, "tolerance: at least half the thesis's rise");
    double oc = sc[5] - sc[1], tc = th_cv[5] - th_cv[1];
    vr_row(&rep, ES, "phi_cv(40°) - phi_cv(20°)", FMT(a, "%+.1f°", oc), FMT(b, "%+.1f°", tc), "—", "—", 0,
           fabs(oc) <= 3 ? VR_PASS : VR_FAIL,
           "two seeds at each end; the thesis: phi_cv almost unchanged above 20°; tolerance ±3°");
    double o15 = sc[1] - sc[0], t15 = th_cv[1] - th_cv[0];
    vr_row(&rep, ES, "phi_cv(20°) - phi_cv(15°)", FMT(a, "%+.1f°", o15), FMT(b, "%+.1f°", t15), "—", "—", 0, VR_INFO,
           "within the ±1.5° scatter of a difference of single seeds");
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
  const job *ej[4] = {&J[jeta], &J[jsweep + 3], &J[jeta + 1], &J[jeta + 2]};
  double ep[4], ec[4];
  int oket = 1;
  for (int k = 0; k < 4; k++) {
    int ok = ej[k]->ok;
    oket = oket && ok;
    ep[k] = ej[k]->r.phi_peak, ec[k] = ej[k]->r.phi_cv;
    const job *j2 = k == 0 ? &J[jseed2 + 2] : NULL;
    int two = j2 && j2->ok && ok;
    if (two) ep[k] = 0.5 * (ep[k] + j2->r.phi_peak), ec[k] = 0.5 * (ec[k] + j2->r.phi_cv);
    if (!ok) continue;
    const char *nt = two ? FMT(note, "Table 4-3; seeds 1 and 2: %.1f° and %.1f° / %.1f° and %.1f°", ej[k]->r.phi_peak,
                                j2->r.phi_peak, ej[k]->r.phi_cv, j2->r.phi_cv)
                         : "Table 4-3";
    vr_row(&rep, ES, FMT(c, "phi_peak, eta = %.1f", et[k]), FMT(a, "%.1f°", ep[k]), FMT(b, "%.1f°", et_pk[k]), "—",
           FMT(d, "%+.1f°", ep[k] - et_pk[k]), ej[k]->r.wall, VR_INFO, nt);
    vr_row(&rep, ES, FMT(c, "phi_cv, eta = %.1f", et[k]), FMT(a, "%.1f°", ec[k]), FMT(b, "%.1f°", et_cv[k]),
           k == 0 ? "≈ 21-24° frictional spheres without rolling resistance (see text)" : "—",
           FMT(d, "%+.1f°", ec[k] - et_cv[k]), ej[k]->r.wall, VR_INFO,
           FMT(note, "Table 4-3; LW interior %.1f° (seed 1)", ej[k]->r.phi_cv_lw));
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
  if (J[0].ok && J[jsweep + 3].ok) {
    const sc_tx_result *f5 = &J[jsweep + 3].r;
    vr_row(&rep, EN, "rate: I = 5e-3 minus 2e-3 (the sweeps' rate): phi_peak / phi_cv",
           FMT(a, "%+.1f° / %+.1f°", f5->phi_peak - R0->phi_peak, f5->phi_cv - R0->phi_cv), "—", "—", "—", f5->wall,
           VR_INFO, "the same sample sheared 2.5x faster: the sweeps' bias from their higher rate");
  }
  int rc = vr_close(&rep);
  if (!smoke) rc |= calib(nproc);
  return rc;
}
