/* Coupler cost.  Prints
 *  1. the porosity kernels: ns per particle to build the weights (overlap, centroid);
 *  2. coupled throughput for the batch-sedimentation scene of Zhao thesis Ch. 6.2.2 (6000
 *     spheres D in [1.8, 3.8] mm, 0.025 x 0.025 x 1 m prism, lateral periodic, 5 x 5 x 200
 *     cells, DEM 1e-7 s, fluid = interval x DEM step): ns per particle-step with the fluid
 *     included, at intervals 10, 50, 100, sequential and concurrent, against DEM alone;
 *  3. speed against error: the single-sphere settling of Ch. 6.2.1 (terminal slip vs the
 *     0.2815 m/s of Eq. 6.20) for each interval, mode and porosity method.
 * Parts 2 runs every case with the energy bookkeeping on (the default) and off
 * (granula_particles_set_energy_tracking): the overhead is stated against the DEM alone at the
 * same setting.
 * One thread per context (concurrent mode requires it).  The machine is shared and has 2
 * cores: each number is the best of `reps` runs.
 * Usage: bench_coupler [reps=3] [dem_steps=2000] [parts=123] (digits: which parts run) */
#include "bench_util.h"

#include <math.h>

#define PI 3.14159265358979323846

static double urand(unsigned long long *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) * (1.0 / 9007199254740992.0);
}

enum { NSED = 6000 };
static double sed_pos[3 * NSED], sed_rad[NSED];

/* random non-overlapping spheres, D uniform in [1.8, 3.8] mm, in the lower 0.9 of the prism:
 * solid fraction ~0.11 there (the thesis's initial porosity 0.89) */
static void make_sediment(void) {
  unsigned long long s = 2024;
  const double W = 0.025, H = 0.9;
  int n = 0;
  while (n < NSED) {
    double r = 0.5e-3 * (1.8 + 2.0 * urand(&s)), x = r + (W - 2 * r) * urand(&s), y = W * urand(&s),
           z = r + (H - 2 * r) * urand(&s);
    int ok = 1;
    for (int q = n - 1; q >= 0 && ok; q--) {
      double dx = x - sed_pos[3 * q], dy = y - sed_pos[3 * q + 1], dz = z - sed_pos[3 * q + 2];
      if (fabs(dz) > 4e-3) continue;
      dy -= W * floor(dy / W + 0.5);
      if (dx * dx + dy * dy + dz * dz < (r + sed_rad[q]) * (r + sed_rad[q])) ok = 0;
    }
    if (!ok) continue;
    sed_pos[3 * n] = x, sed_pos[3 * n + 1] = y, sed_pos[3 * n + 2] = z, sed_rad[n] = r;
    n++;
  }
}

typedef struct {
  granula_ctx *ctx;
  granula_particles *ps;
  granula_grid *g;
  granula_coupler *c;
} scene;

static void sed_scene(scene *sc, int with_fluid, int energy) {
  memset(sc, 0, sizeof *sc);
  CHECK(NULL, granula_ctx_create(NULL, NULL, &sc->ctx));
  granula_ctx *ctx = sc->ctx;
  int mat, wall;
  const double lo[3] = {0, 0, 0}, hi[3] = {0.025, 0.025, 1.0}, g3[3] = {0, 0, -9.81};
  const int per[3] = {1, 1, 0};
  CHECK(ctx, granula_particles_create(ctx, &sc->ps));
  CHECK(ctx, granula_particles_add_material(sc->ps, &mat));
  /* Zhao thesis Table 6-3 */
  CHECK(ctx, granula_particles_set_material(sc->ps, mat, GRANULA_MAT_DENSITY, 2650));
  CHECK(ctx, granula_particles_set_material(sc->ps, mat, GRANULA_MAT_KN, 3e7));
  CHECK(ctx, granula_particles_set_material(sc->ps, mat, GRANULA_MAT_KS, 2.7e7));
  CHECK(ctx, granula_particles_set_material(sc->ps, mat, GRANULA_MAT_FRICTION, tan(30 * PI / 180)));
  CHECK(ctx, granula_particles_set_material(sc->ps, mat, GRANULA_MAT_ROLLING_BETA, 1.0));
  CHECK(ctx, granula_particles_set_material(sc->ps, mat, GRANULA_MAT_ROLLING_ETA, 0.1));
  CHECK(ctx, granula_particles_set_timestep(sc->ps, 1e-7));
  CHECK(ctx, granula_particles_set_gravity(sc->ps, g3));
  CHECK(ctx, granula_particles_set_box(sc->ps, lo, hi, per));
  const double wp[3] = {0, 0, 0}, wn[3] = {0, 0, 1};
  CHECK(ctx, granula_particles_add_wall(sc->ps, wp, wn, mat, &wall));
  static int mats[NSED];
  for (int i = 0; i < NSED; i++) mats[i] = mat;
  CHECK(ctx, granula_particles_add(sc->ps, NSED, sed_pos, NULL, sed_rad, mats, NULL));
  CHECK(ctx, granula_particles_set_energy_tracking(sc->ps, energy));
  if (!with_fluid) return;
  const int64_t n[3] = {5, 5, 200};
  CHECK(ctx, granula_grid_create(ctx, n, lo, hi, &sc->g));
  CHECK(ctx, granula_grid_set_fluid(sc->g, 1000, 1e-3));
  CHECK(ctx, granula_grid_set_gravity(sc->g, g3));
  for (int f = 0; f < 4; f++) CHECK(ctx, granula_grid_set_bc(sc->g, f, GRANULA_BC_PERIODIC, NULL));
  const double top[3] = {0, 0, 0};
  CHECK(ctx, granula_grid_set_bc(sc->g, 5, GRANULA_BC_PRESSURE, top));
  CHECK(ctx, granula_coupler_create(ctx, sc->ps, sc->g, &sc->c));
  CHECK(ctx, granula_coupler_set_periodic(sc->c, per));
}

static void scene_free(scene *sc) {
  granula_coupler_destroy(sc->c);
  granula_grid_destroy(sc->g);
  granula_particles_destroy(sc->ps);
  granula_ctx_destroy(sc->ctx);
}

static double last_split[3], last_iters[2];

/* ns per particle-step of the DEM alone with (drag != 0) or without the drag fields set: what
 * the particle engine itself pays for the fluid forces */
static double run_dem(int drag, int energy, long dem_steps, int reps) {
  double best = INFINITY;
  static double cc[NSED], uu[3 * NSED];
  for (int i = 0; i < NSED; i++) cc[i] = 3e-4; /* a typical c of these grains, kg/s */
  for (int r = 0; r < reps; r++) {
    scene sc;
    sed_scene(&sc, 0, energy);
    if (drag) {
      CHECK(sc.ctx, granula_particles_set(sc.ps, GRANULA_P_DRAG_COEFF, 0, NSED, cc));
      CHECK(sc.ctx, granula_particles_set(sc.ps, GRANULA_P_DRAG_VELOCITY, 0, NSED, uu));
      CHECK(sc.ctx, granula_particles_set(sc.ps, GRANULA_P_EXTERNAL_FORCE, 0, NSED, uu));
    }
    CHECK(sc.ctx, granula_particles_step(sc.ps, 100));
    double t0 = bench_now();
    CHECK(sc.ctx, granula_particles_step(sc.ps, dem_steps));
    best = fmin(best, (bench_now() - t0) / ((double)NSED * (double)dem_steps) * 1e9);
    scene_free(&sc);
  }
  return best;
}

/* ns per particle-step */
static double run_sed(int with_fluid, int interval, int mode, int method, int energy, long dem_steps, int reps) {
  double best = INFINITY;
  for (int r = 0; r < reps; r++) {
    scene sc;
    sed_scene(&sc, with_fluid, energy);
    if (with_fluid) {
      CHECK(sc.ctx, granula_coupler_set_substeps(sc.c, interval));
      CHECK(sc.ctx, granula_coupler_set_mode(sc.c, mode));
      CHECK(sc.ctx, granula_coupler_set_porosity(sc.c, method, 0, 0.05));
      CHECK(sc.ctx, granula_coupler_step(sc.c, 1)); /* warm-up: commit, lists, buffers */
    } else {
      CHECK(sc.ctx, granula_particles_step(sc.ps, interval));
    }
    double t0 = bench_now();
    if (with_fluid) CHECK(sc.ctx, granula_coupler_step(sc.c, dem_steps / interval));
    else CHECK(sc.ctx, granula_particles_step(sc.ps, dem_steps));
    double t = bench_now() - t0;
    double ns = t / ((double)NSED * (double)(dem_steps / interval * interval)) * 1e9;
    if (ns < best && with_fluid) {
      double tm[3];
      CHECK(sc.ctx, granula_coupler_diagnostics(sc.c, GRANULA_CDIAG_TIMING, tm));
      last_split[0] = tm[0], last_split[1] = tm[1], last_split[2] = tm[2];
      CHECK(sc.ctx, granula_grid_measure(sc.g, GRANULA_GM_PRESSURE_ITERS, &last_iters[0]));
      CHECK(sc.ctx, granula_grid_measure(sc.g, GRANULA_GM_MOMENTUM_ITERS, &last_iters[1]));
    }
    best = fmin(best, ns);
    scene_free(&sc);
  }
  return best;
}

/* single-sphere settling (Ch. 6.2.1): relative error of the slip at 0.2 s vs 0.2815 m/s, and time */
static double settle(int interval, int mode, int method, double *secs) {
  granula_ctx *ctx;
  granula_particles *ps;
  granula_grid *g;
  granula_coupler *c;
  int mat;
  const int64_t n[3] = {3, 3, 16};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.045, 0.045, 0.24}, g3[3] = {0, 0, -9.81}, top[3] = {0, 0, 0};
  const int per[3] = {0, 0, 0};
  CHECK(NULL, granula_ctx_create(NULL, NULL, &ctx));
  CHECK(ctx, granula_particles_create(ctx, &ps));
  CHECK(ctx, granula_particles_add_material(ps, &mat));
  CHECK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, 2650));
  CHECK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 10));
  CHECK(ctx, granula_particles_set_timestep(ps, 1e-5));
  CHECK(ctx, granula_particles_set_gravity(ps, g3));
  CHECK(ctx, granula_particles_set_box(ps, lo, hi, per));
  CHECK(ctx, granula_grid_create(ctx, n, lo, hi, &g));
  CHECK(ctx, granula_grid_set_gravity(g, g3));
  CHECK(ctx, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, top));
  const double pos[3] = {0.0225, 0.0225, 0.2}, r = 1e-3;
  CHECK(ctx, granula_particles_add(ps, 1, pos, NULL, &r, &mat, NULL));
  CHECK(ctx, granula_coupler_create(ctx, ps, g, &c));
  CHECK(ctx, granula_coupler_set_substeps(c, interval));
  CHECK(ctx, granula_coupler_set_mode(c, mode));
  CHECK(ctx, granula_coupler_set_porosity(c, method, 0, 0.05));
  double t0 = bench_now();
  CHECK(ctx, granula_coupler_step(c, 20000 / interval)); /* 0.2 s */
  *secs = bench_now() - t0;
  double v[3], u[3];
  CHECK(ctx, granula_particles_get(ps, GRANULA_P_VELOCITY, 0, 1, v));
  CHECK(ctx, granula_particles_get(ps, GRANULA_P_DRAG_VELOCITY, 0, 1, u));
  granula_coupler_destroy(c);
  granula_grid_destroy(g);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  return fabs((u[2] - v[2]) - 0.2815) / 0.2815;
}

int main(int argc, char **argv) {
  int reps = argc > 1 ? atoi(argv[1]) : 3;
  long dem_steps = argc > 2 ? atol(argv[2]) : 2000;
  const char *parts = argc > 3 ? argv[3] : "123";
  if (reps < 1) reps = 1;
  make_sediment();

  /* 1. porosity kernels through the public path: coupler_update on the sedimentation scene */
  printf("coupler bench (best of %d; 1 thread per context; shared 2-core machine)\n", reps);
  for (int method = 1; method <= 2 && strchr(parts, '1'); method++) {
    double best = INFINITY;
    scene sc;
    sed_scene(&sc, 1, 1);
    CHECK(sc.ctx, granula_coupler_set_porosity(sc.c, method, 0, 0.05));
    for (int r = 0; r < reps; r++) {
      double t0 = bench_now();
      for (int k = 0; k < 20; k++) CHECK(sc.ctx, granula_coupler_update(sc.c));
      best = fmin(best, (bench_now() - t0) / (20.0 * NSED) * 1e9);
    }
    printf("  coupler_update (read state, %s porosity, gather, forces): %.0f ns per particle\n",
           method == 1 ? "centroid" : "overlap", best);
    scene_free(&sc);
  }

  /* 2. coupled throughput, energy bookkeeping on and off.  The cases run round-robin (one run of
   * each per round, `reps` rounds, best per case), so that a slow phase of the shared machine
   * hits every case alike and the ratios to the DEM alone stay meaningful. */
  if (strchr(parts, '2')) {
    enum { NCASE = 9 };
    const int ints[3] = {10, 50, 100};
    double best[2][NCASE], split[2][NCASE][3], iters[2][NCASE][2];
    for (int en = 0; en < 2; en++)
      for (int k = 0; k < NCASE; k++) best[en][k] = INFINITY;
    for (int r = 0; r < reps; r++)
      for (int en = 0; en < 2; en++)
        for (int k = 0; k < NCASE; k++) {
          /* case 0: DEM alone, 1: DEM alone with drag fields, 2..7: interval x mode, 8: centroid */
          const int energy = 1 - en;
          double t;
          if (k < 2)
            t = run_dem(k, energy, dem_steps, 1);
          else if (k < 8)
            t = run_sed(1, ints[(k - 2) / 2], 1 + (k - 2) % 2, GRANULA_POROSITY_OVERLAP, energy, dem_steps, 1);
          else
            t = run_sed(1, 100, 1, GRANULA_POROSITY_CENTROID, energy, dem_steps, 1);
          if (t < best[en][k]) {
            best[en][k] = t;
            for (int q = 0; q < 3; q++) split[en][k][q] = last_split[q];
            iters[en][k][0] = last_iters[0], iters[en][k][1] = last_iters[1];
          }
        }
    printf("\nsedimentation, %d spheres, 5x5x200 cells, %ld DEM steps of 1e-7 s:\n", NSED, dem_steps);
    for (int en = 0; en < 2; en++) {
      const double dem = best[en][0], demd = best[en][1];
      printf(" energy tracking %s:\n", en == 0 ? "on (default)" : "off");
      printf("  DEM alone:                        %8.1f ns/particle-step\n", dem);
      printf("  DEM alone with the drag fields:   %8.1f ns/particle-step (%+.1f%%: the particle engine's exact drag "
             "relaxation)\n",
             demd, 100 * (demd / dem - 1));
      printf("  interval  mode        porosity   ns/particle-step  overhead vs DEM (vs DEM+drag)   time split "
             "DEM/fluid/coupling   fluid iters (p, mom)\n");
      for (int k = 2; k < NCASE; k++) {
        const double t = best[en][k], *sp = split[en][k], sum = sp[0] + sp[1] + sp[2];
        printf("  %8d  %-10s  %-9s  %16.1f  %+14.1f%% (%+7.1f%%)     %4.0f%% / %4.0f%% / %4.0f%%          %3.0f, "
               "%3.0f\n",
               k < 8 ? ints[(k - 2) / 2] : 100, k < 8 && (k - 2) % 2 ? "concurrent" : "sequential",
               k < 8 ? "overlap" : "centroid", t, 100 * (t / dem - 1), 100 * (t / demd - 1), 100 * sp[0] / sum,
               100 * sp[1] / sum, 100 * sp[2] / sum, iters[en][k][0], iters[en][k][1]);
      }
    }
    /* the overhead's reference: the DEM alone costs (nearly) the same with the bookkeeping on and
     * off in this dilute scene (few contacts: the dissipation terms are rare) */
    const double on = best[0][0], off = best[1][0], c_on = best[0][7], c_off = best[1][7];
    printf(" summary, interval 100 concurrent (overlap): DEM alone on %.1f / off %.1f ns (%+.1f%%); coupled on %.1f "
           "(%+.1f%% vs DEM alone on, %+.1f%% vs off), off %.1f (%+.1f%% vs DEM alone off)\n",
           on, off, 100 * (on / off - 1), c_on, 100 * (c_on / on - 1), 100 * (c_on / off - 1), c_off,
           100 * (c_off / off - 1));
  }

  /* 3. speed against error */
  if (!strchr(parts, '3')) return 0;
  const int ints[3] = {10, 50, 100};
  printf("\nsingle-sphere settling to 0.2 s (D = 2 mm; error of the slip vs 0.2815 m/s):\n");
  printf("  interval  mode        porosity   error     wall s\n");
  for (int i = 0; i < 3; i++)
    for (int mode = 1; mode <= 2; mode++)
      for (int method = 1; method <= 2; method++) {
        double secs, best = INFINITY, err = 0;
        for (int r = 0; r < reps; r++) {
          err = settle(ints[i], mode, method, &secs);
          best = fmin(best, secs);
        }
        printf("  %8d  %-10s  %-9s  %.2e  %.3f\n", ints[i], mode == 1 ? "sequential" : "concurrent",
               method == 1 ? "centroid" : "overlap", err, best);
      }
  return 0;
}
