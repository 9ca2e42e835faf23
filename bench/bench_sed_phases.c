/* Coupling overhead over a whole batch sedimentation (Zhao thesis Ch. 6.2.2), phase by phase.
 *
 * bench_coupler measures the overhead on the suspension at t = 0: grains that touch nothing, so
 * the DEM alone is at its cheapest and the fluid's share at its largest.  The case itself runs
 * from that suspension to a deposit in which every grain is in contact.  This program runs the
 * case (tests/validate/coupler_common.h: the thesis's PSD, porosity 0.89, K_n = 3e7 N/m, 5 mm
 * cells, interval 100; a shorter prism, H = 0.1 m by default) and at `probes` instants evenly
 * spaced in time copies its state, through in-memory checkpoints, into twins that each run
 * `steps` DEM steps from exactly that state:
 *   DEM:      the particles alone, drag coefficient, drag velocity and external force zeroed,
 *             under the buoyant weight (g (1 - rho_f/rho_s)), so that a deposit rests on the
 *             contacts it has in the coupled run;
 *   DEM+drag: the particles alone with the fluid fields of the exchange (what the particle
 *             engine pays for the drag relaxation);
 *   seq, conc: the coupled system at interval 100, sequential and concurrent.
 * Each twin is timed with energy tracking on and off (best of `reps`).  The main run is not
 * disturbed: it continues from its own state.  The overhead of the case is the ratio of the
 * summed times (equal weight per probe: the probes are evenly spaced in time and the particle
 * count is constant), against the DEM alone at the same tracking setting.
 *
 * A twin runs one exchange (100 steps, not timed: the neighbour lists are rebuilt), then `steps`
 * timed steps (3000 by default, 0.6 ms): its contacts are those of the main run's
 * state and change little in that time.
 * One thread per context.  The concurrent twin needs a free core for its fluid thread: run with
 * both CPU slots held (`/work/bin/cpurun --both`).
 * Usage: bench_sed_phases [H = 0.1 m] [t_end = 0.7 s] [probes = 8] [steps = 3000] [reps = 3] */
#include "tests/validate/coupler_common.h"
#include "bench_util.h"

enum { T_DEM, T_DRAG, T_SEQ, T_CONC, NTWIN };
static const char *twin_name[NTWIN] = {"DEM", "DEM+drag", "seq", "conc"};

/* ns per particle-step of `steps` steps of one twin from the checkpoints: pck (particles alone)
 * or cck (the coupled system) */
static double twin(const cp_sed *s, int kind, int energy, bench_mem *pck, bench_mem *cck, long steps) {
  granula_ctx *ctx;
  CHECK(NULL, granula_ctx_create(NULL, NULL, &ctx));
  granula_particles *ps;
  granula_grid *g = NULL;
  granula_coupler *c = NULL;
  CHECK(ctx, granula_particles_create(ctx, &ps));
  if (kind == T_DEM || kind == T_DRAG) {
    pck->pos = 0;
    CHECK(ctx, granula_particles_load(ps, bench_mem_read, pck));
    if (kind == T_DEM) {
      /* the buoyant weight instead of the fluid: a deposit then rests on the same contacts as
       * in the coupled run (with the full weight it would compact and ring, and the cost of
       * that different motion would be counted as the coupling's) */
      const double gb[3] = {0, 0, -9.81 * (1 - 1000.0 / 2650.0)};
      CHECK(ctx, granula_particles_set_gravity(ps, gb));
      int64_t n;
      CHECK(ctx, granula_particles_count(ps, &n));
      double *z = calloc((size_t)(3 * n), sizeof *z);
      if (!z) exit(1);
      CHECK(ctx, granula_particles_set(ps, GRANULA_P_DRAG_COEFF, 0, n, z));
      CHECK(ctx, granula_particles_set(ps, GRANULA_P_DRAG_VELOCITY, 0, n, z));
      CHECK(ctx, granula_particles_set(ps, GRANULA_P_EXTERNAL_FORCE, 0, n, z));
      free(z);
    }
  } else {
    const double lo[3] = {0, 0, 0}, hi[3] = {s->W, s->W, s->H};
    const int64_t nc[3] = {s->ncell[0], s->ncell[1], s->ncell[2]};
    CHECK(ctx, granula_grid_create(ctx, nc, lo, hi, &g));
    CHECK(ctx, granula_coupler_create(ctx, ps, g, &c));
    cck->pos = 0;
    CHECK(ctx, granula_coupler_load(c, bench_mem_read, cck));
    CHECK(ctx, granula_coupler_set_mode(c, kind == T_CONC ? GRANULA_COUPLE_CONCURRENT : GRANULA_COUPLE_SEQUENTIAL));
  }
  CHECK(ctx, granula_particles_set_energy_tracking(ps, energy));
  /* warm-up, not timed: one exchange (the neighbour lists and contact rows, derived state that a
   * checkpoint does not hold, are rebuilt in the first step; the fluid thread starts) */
  if (c)
    CHECK(ctx, granula_coupler_step(c, 1));
  else
    CHECK(ctx, granula_particles_step(ps, 100));
  const double t0 = cp_now();
  if (c)
    CHECK(ctx, granula_coupler_step(c, steps / 100));
  else
    CHECK(ctx, granula_particles_step(ps, steps));
  const double t = cp_now() - t0;
  int64_t n;
  CHECK(ctx, granula_particles_count(ps, &n));
  granula_coupler_destroy(c);
  granula_grid_destroy(g);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  return t / ((double)n * (double)(steps / 100 * 100)) * 1e9;
}

int main(int argc, char **argv) {
  const double H = argc > 1 ? atof(argv[1]) : 0.1, t_end = argc > 2 ? atof(argv[2]) : 0.7;
  const int probes = argc > 3 ? atoi(argv[3]) : 8;
  const long steps = argc > 4 ? atol(argv[4]) : 3000;
  const int reps = argc > 5 ? atoi(argv[5]) : 3;
  if (!(H >= 0.05 && H <= 1.0) || !(t_end > 0) || probes < 1 || steps < 100 || reps < 1) {
    fprintf(stderr, "usage: bench_sed_phases [H 0.05..1 m] [t_end > 0 s] [probes >= 1] [steps >= 100] [reps >= 1]\n");
    return 2;
  }
  setvbuf(stdout, NULL, _IOLBF, 0);
  cp_sed s;
  cp_sed_config cf = {0.025, H, 3e7, 2e-7, 100, GRANULA_COUPLE_SEQUENTIAL, GRANULA_POROSITY_OVERLAP, 2024};
  if (cp_sed_make(&s, &cf)) {
    fprintf(stderr, "scene set-up failed\n");
    return 1;
  }
  printf("batch sedimentation, H = %.2f m, %d grains, %d x %d x %d cells, DEM step 2e-7 s, interval 100; "
         "%d probes to t = %.2f s, %ld steps per twin, best of %d\n",
         H, s.n, s.ncell[0], s.ncell[1], s.ncell[2], probes, t_end, steps, reps);
  printf("  t (s)  settling  coord | ns/particle-step, tracking on:  DEM  DEM+drag   seq   conc | off:  DEM  "
         "DEM+drag   seq   conc | conc overhead on / off\n");
  const long per = (long)lround(t_end / probes / (cf.dt * cf.interval)); /* exchanges between probes */
  double sum[2][NTWIN] = {{0}};
  const double w0 = cp_now();
  for (int k = 0; k < probes; k++) {
    if (k > 0) CHECK(s.ctx, granula_coupler_step(s.c, per));
    bench_mem pck = {0}, cck = {0};
    CHECK(s.ctx, granula_particles_save(s.ps, bench_mem_write, &pck)); /* (allowed while a coupler uses ps) */
    CHECK(s.ctx, granula_coupler_save(s.c, bench_mem_write, &cck));
    double t, co;
    cp_sed_sample m;
    CHECK(s.ctx, granula_particles_measure(s.ps, GRANULA_M_TIME, &t));
    CHECK(s.ctx, granula_particles_measure(s.ps, GRANULA_M_COORDINATION, &co));
    CHECK(s.ctx, cp_sed_measure_particles(&s, &m));
    double best[2][NTWIN];
    for (int e = 0; e < 2; e++)
      for (int q = 0; q < NTWIN; q++) best[e][q] = INFINITY;
    for (int r = 0; r < reps; r++) /* round-robin: a slow phase of the machine hits every twin */
      for (int e = 0; e < 2; e++)
        for (int q = 0; q < NTWIN; q++) best[e][q] = fmin(best[e][q], twin(&s, q, 1 - e, &pck, &cck, steps));
    free(pck.d), free(cck.d);
    for (int e = 0; e < 2; e++)
      for (int q = 0; q < NTWIN; q++) sum[e][q] += best[e][q];
    printf("  %5.3f  %8.0f  %5.2f |                               %5.1f  %8.1f  %5.1f  %5.1f |      %5.1f  %8.1f  "
           "%5.1f  %5.1f | %+6.1f%% / %+6.1f%%\n",
           t, m.nsusp, co, best[0][0], best[0][1], best[0][2], best[0][3], best[1][0], best[1][1], best[1][2],
           best[1][3], 100 * (best[0][T_CONC] / best[0][T_DEM] - 1), 100 * (best[1][T_CONC] / best[1][T_DEM] - 1));
  }
  printf("over the case (sum of the probes), against the DEM alone at the same tracking setting:\n");
  for (int e = 0; e < 2; e++) {
    printf("  tracking %-3s:", e == 0 ? "on" : "off");
    for (int q = 1; q < NTWIN; q++)
      printf("  %s %+.1f%%", twin_name[q], 100 * (sum[e][q] / sum[e][T_DEM] - 1));
    printf("  (DEM alone %.1f ns/particle-step on average)\n", sum[e][T_DEM] / probes);
  }
  printf("wall %.0f s\n", cp_now() - w0);
  cp_sed_free(&s);
  return 0;
}
