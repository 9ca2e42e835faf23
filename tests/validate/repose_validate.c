/* make validate: angle of repose (Zhao thesis Ch. 4.3.2, Fig. 4-11),
 * reported through report.h.
 *
 * The thesis's 0.05 m x 0.05 m column on a rough floor, in a periodic
 * slice 10 mm deep (about 4 grains; the thesis gives no depth for this
 * model) at 100 g (ERRATA 8: the deposit depends on g only through
 * [eps] = rho g H (1 - n) D / K_n, 6e-6 here; time scales as sqrt(H/g)).
 * eta = 0.1 (thesis 31.3 deg), eta = 0 (free rolling: lower) and eta = 0.2
 * (the triaxial calibration, docs/scene-triaxial-repose.md section 4), two
 * seeds each, two runs at a time in forked processes.
 *
 * Tolerances (not loosened to make a row pass):
 *   eta = 0.1: mean of the seeds within 5 deg of 31.3 -- the thesis's own
 *     error bars (two locations on one slope) are about 2 deg, and a
 *     4-grain-deep periodic slice adds scatter (seed spread reported);
 *   eta = 0 below eta = 0.1 for the seed means (Fig. 4-11);
 *   at rest: the collapse runs in 2.5 ms chunks until, after 0.04 s, the
 *     translational kinetic energy is below 1e-5 M g H (M the grains' mass,
 *     H the column width) and the steepest slope and the deposit height
 *     changed by less than 0.5 deg and 0.2 d50 over the last 0.02 s (about
 *     3 sqrt(H/g)); else the row fails at t_max = 0.16 s.  The undamped
 *     pile keeps an elastic vibration whose energy decays slowly (measured:
 *     1e-4 of the peak kinetic energy 0.08 s after the gate went, with the
 *     profile frozen to 0.01 deg from 0.065 s on), so a threshold of 1e-6
 *     M g H was never reached and the old fixed-time comparison (0.04 s
 *     against 0.06 s) caught the last relaxation of the slope.
 */
#define _POSIX_C_SOURCE 200809L
#include "report.h"
#include "scene_common.h"

enum { NRUN = 6 };
/* runs 0-1: eta = 0.1, 2-3: eta = 0, 4-5: eta = 0.2 (the value at which the
 * triaxial tests reproduce the thesis's eta = 0.1 angles) */
static const double ETA_RUN[NRUN] = {0.1, 0.1, 0.0, 0.0, 0.2, 0.2};
static int eta_class(int i) { return i < 2 ? 1 : i < 4 ? 0 : 2; }

static sc_repose_params P[NRUN];
static char csv[NRUN][512];

static int run_fn(int i, void *res, void *user) {
  (void)user;
  return sc_repose(&P[i], (sc_repose_result *)res);
}

static void run_done(int i, void *user) {
  sc_repose_result *r = (sc_repose_result *)user + i;
  printf("  done: eta %.1f seed %llu: angle %.1f deg (%.1f at t_check), %.0f s\n", P[i].eta,
         (unsigned long long)P[i].seed, r->angle, r->angle_check, r->wall);
  fflush(stdout);
}

static sc_repose_params defaults(void) {
  sc_repose_params q = {.eta = 0.1, .depth = 0.01, .seed = 107, .t_fill = 0.04, .t_chunk = 0.0025, .t_min = 0.04,
                        .t_window = 0.02, .t_max = 0.16, .ke_rest = 1e-5, .still_deg = 0.5, .settle_damp = 0.0,
                        .csv = NULL, .hist = NULL};
  return q;
}

/* `repose_validate one eta=0.1 seed=107 tmax=0.2 damp=0 hist=path`: one run */
static int one(int argc, char **argv) {
  sc_repose_params q = defaults();
  static char hist[512];
  for (int i = 2; i < argc; i++) {
    char k[32];
    double v;
    if (!strncmp(argv[i], "hist=", 5)) {
      snprintf(hist, sizeof hist, "%s", argv[i] + 5);
      q.hist = hist;
      continue;
    }
    if (sscanf(argv[i], "%31[^=]=%lf", k, &v) != 2) return fprintf(stderr, "bad argument %s\n", argv[i]), 2;
    if (!strcmp(k, "eta")) q.eta = v;
    else if (!strcmp(k, "seed")) q.seed = (uint64_t)v;
    else if (!strcmp(k, "tmax")) q.t_max = v;
    else if (!strcmp(k, "tmin")) q.t_min = v;
    else if (!strcmp(k, "damp")) q.settle_damp = v;
    else if (!strcmp(k, "depth")) q.depth = v;
    else if (!strcmp(k, "ke")) q.ke_rest = v;
    else return fprintf(stderr, "unknown key %s\n", k), 2;
  }
  sc_repose_result r;
  if (sc_repose(&q, &r)) return 1;
  printf("eta %.2f seed %llu damp %.2f: angle %.2f (%.2f %.3f s earlier), mean %.2f, height %.4f, front %.4f, "
         "t_end %.4f, ke end/peak %.2e, %s, %.0f s\n",
         q.eta, (unsigned long long)q.seed, q.settle_damp, r.angle, r.angle_check, q.t_window, r.mean_angle, r.height,
         r.front, r.t_end, r.ke_end / r.ke_peak, r.settled ? "at rest" : "NOT at rest", r.wall);
  return 0;
}

int main(int argc, char **argv) {
  if (argc > 1 && !strcmp(argv[1], "one")) return one(argc, argv);
  const char *E = "Angle of repose (Ch. 4.3.2)";
  for (int i = 0; i < NRUN; i++) {
    char name[64];
    P[i] = defaults();
    P[i].eta = ETA_RUN[i];
    P[i].seed = (uint64_t)(97 + 10 * (i % 2 + 1));
    snprintf(name, sizeof name, "repose_eta%s_s%d", i < 2 ? "01" : i < 4 ? "0" : "02", i % 2 + 1);
    P[i].csv = vr_csv_path(csv[i], sizeof csv[i], name);
  }
  sc_repose_result R[NRUN];
  int ok[NRUN];
  memset(R, 0, sizeof R);
  double t0 = vr_now();
  printf("repose: %d runs, 2 at a time\n", NRUN);
  sc_run_parallel(NRUN, 2, sizeof R[0], R, ok, run_fn, run_done, R);
  double wall = vr_now() - t0;
  vr_report rep;
  vr_open(&rep, "repose_validate");
  vr_text(&rep, E,
          "A 0.05 m x 0.05 m column (the thesis's size) filled under gravity with contact damping (30%% of critical, "
          "a preparation device switched off before the gate goes), on a rough floor of fixed grains of the same PSD, "
          "smooth back wall and gate; periodic depth 10 mm (about 4 grains; the thesis gives none), %zu grains + %lld "
          "floor grains, g = 981 m/s^2 (ERRATA 8), dt = 1e-7 s, theta = 30 deg, beta = 1.  The collapse is undamped "
          "and run until the deposit is at rest: after 0.04 s, translational kinetic energy below 1e-5 M g H and the "
          "steepest slope and the deposit height unchanged (0.5 deg, 0.2 d50) over the last 0.02 s (2.8 sqrt(H/g)), "
          "checked every 2.5 ms, at most %.2f s.  The angle is the steepest 20 mm least-squares slope of the "
          "contact-point profile between 10%% and 90%% of the deposit height (the thesis reads the steepest angle of "
          "the profile); the mean slope between 20%% and 80%% is given in the notes.  Total wall time %.0f s for %d runs "
          "(2 at a time).",
          R[0].n, (long long)R[0].nfloor, P[0].t_max, wall, NRUN);
  double mean[3] = {0, 0, 0}, lo[3] = {1e9, 1e9, 1e9}, hi[3] = {-1e9, -1e9, -1e9}, w[3] = {0, 0, 0};
  int cnt[3] = {0, 0, 0};
  char a[128], b[128], c[128], note[512];
  for (int i = 0; i < NRUN; i++) {
    int e = eta_class(i);
    if (!ok[i]) {
      vr_row(&rep, E, FMT(c, "angle of repose, eta = %.1f, seed %d", P[i].eta, i % 2 + 1), "run failed", "—", "—", "—", 0,
             VR_FAIL, "the run did not finish");
      continue;
    }
    const sc_repose_result *r = &R[i];
    int still = !r->settled;
    snprintf(c, sizeof c, "angle of repose, eta = %.1f, seed %d", P[i].eta, i % 2 + 1);
    snprintf(note, sizeof note,
             "mean slope %.1f°; %.1f° at t = %.2f s; deposit height %.4f m (column %.4f m), 1%% front %.3f m; %s", r->mean_angle,
             r->angle_check, r->t_end - P[i].t_window, r->height, r->column_height, r->front,
             r->settled ? FMT(a, "at rest at t = %.3f s (kinetic energy %.1e of its peak)", r->t_end, r->ke_end / r->ke_peak)
                        : FMT(a, "NOT at rest at t = %.3f s (kinetic energy %.1e of its peak)", r->t_end, r->ke_end / r->ke_peak));
    vr_row(&rep, E, c, FMT(a, "%.1f°", r->angle), e == 1 ? "31.3°" : e == 2 ? "31.3° (eta = 0.1)" : "below eta = 0.1",
           "—", e ? FMT(b, "%+.1f°", r->angle - 31.3) : "—", r->wall, still ? VR_FAIL : VR_INFO, note);
    mean[e] += r->angle, cnt[e]++, w[e] += r->wall;
    if (r->angle < lo[e]) lo[e] = r->angle;
    if (r->angle > hi[e]) hi[e] = r->angle;
  }
  for (int e = 0; e < 3; e++) mean[e] = cnt[e] ? mean[e] / cnt[e] : NAN;
  if (cnt[1])
    vr_row(&rep, E, "angle of repose, eta = 0.1 (mean of seeds)", FMT(a, "%.1f° (%.1f-%.1f, %d seeds)", mean[1], lo[1], hi[1], cnt[1]),
           "31.3°", "31° coarse quartz sand (Lube et al. 2005)", FMT(b, "%+.1f°", mean[1] - 31.3), w[1],
           fabs(mean[1] - 31.3) <= 5 ? VR_PASS : VR_FAIL, "tolerance ±5°");
  if (cnt[0] && cnt[1])
    vr_row(&rep, E, "eta = 0 minus eta = 0.1 (seed means)", FMT(a, "%+.1f°", mean[0] - mean[1]), "< 0 (Fig. 4-11)", "—",
           "—", w[0] + w[1], mean[0] < mean[1] ? VR_PASS : VR_FAIL, FMT(c, "eta = 0: %.1f° (%.1f-%.1f)", mean[0], lo[0], hi[0]));
  if (cnt[2])
    vr_row(&rep, E, "angle of repose, eta = 0.2 (mean of seeds)",
           FMT(a, "%.1f° (%.1f-%.1f, %d seeds)", mean[2], lo[2], hi[2], cnt[2]), "31.3° (eta = 0.1)", "—",
           FMT(b, "%+.1f°", mean[2] - 31.3), w[2], fabs(mean[2] - 31.3) <= 5 ? VR_PASS : VR_FAIL,
           FMT(note, "tolerance ±5° (as eta = 0.1); the test of the hypothesis that the thesis's eta = 0.1 is our 0.2 "
                  "(triaxial_calib, collapse_calib): eta = 0.1 here gives %.1f°", mean[1]));
  /* profiles for the plot: one block per run */
  char path[512], line[256];
  FILE *f = fopen(vr_csv_path(path, sizeof path, "repose_profile"), "w");
  if (f) {
    for (int i = 0; i < NRUN; i++) {
      FILE *g = ok[i] ? fopen(csv[i], "r") : NULL;
      if (!g) continue;
      fprintf(f, "eta %.1f seed %d,height\n", P[i].eta, i % 2 + 1); /* block header: the plot's title */
      int first = 1;
      while (fgets(line, sizeof line, g)) {
        if (first) {
          first = 0;
          continue;
        }
        fputs(line, f);
      }
      fprintf(f, "\n\n");
      fclose(g);
    }
    fclose(f);
    vr_plot(&rep, E, "repose_profile",
            "Deposit surface profiles (contact points) after the collapse, eta = 0.1, 0 and 0.2, two seeds each; the "
            "dashed line has the thesis's 31.3°");
  }
  return vr_close(&rep);
}
