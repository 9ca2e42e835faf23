/* Coupled checkpoint cost (granula_coupler_save / _load through memory
 * callbacks).  Scene: the batch-sedimentation prism of Zhao thesis Ch. 6.2.2
 * at the size of bench_coupler (6000 spheres, here D = 2.5 mm on a loose
 * lattice, 0.025 x 0.025 x 1 m, lateral periodic, 5 x 5 x 200 cells), a few
 * concurrent exchanges so that a lagged reaction is pending.  Prints the
 * stream size, the save time, and the time of a load into a fresh coupler
 * on a fresh particle system and grid (best of `reps`: the machine is shared
 * and has 2 cores), and the time of one exchange for comparison.
 * Usage: bench_coupler_checkpoint [reps=5] */
#include "bench_util.h"

enum { NP = 6000 };
static const int64_t NC[3] = {5, 5, 200};
static const double LO[3] = {0, 0, 0}, HI[3] = {0.025, 0.025, 1.0};

static void trio(granula_ctx *ctx, granula_particles **ps, granula_grid **g, granula_coupler **c) {
  CHECK(ctx, granula_particles_create(ctx, ps));
  CHECK(ctx, granula_grid_create(ctx, NC, LO, HI, g));
  CHECK(ctx, granula_coupler_create(ctx, *ps, *g, c));
}

int main(int argc, char **argv) {
  int reps = argc > 1 ? atoi(argv[1]) : 5;
  if (reps < 1) reps = 1;
  granula_ctx *ctx = NULL;
  if (granula_ctx_create(NULL, NULL, &ctx)) return 1;
  granula_particles *ps;
  granula_grid *g;
  granula_coupler *c;
  trio(ctx, &ps, &g, &c);
  int m;
  CHECK(ctx, granula_particles_add_material(ps, &m));
  CHECK(ctx, granula_particles_set_material(ps, m, GRANULA_MAT_DENSITY, 2650));
  CHECK(ctx, granula_particles_set_material(ps, m, GRANULA_MAT_KN, 3e4));
  CHECK(ctx, granula_particles_set_material(ps, m, GRANULA_MAT_FRICTION, 0.5));
  const double grav[3] = {0, 0, -9.81}, top[3] = {0, 0, 0}, nz[3] = {0, 0, 1};
  const int per[3] = {1, 1, 0};
  CHECK(ctx, granula_particles_set_gravity(ps, grav));
  CHECK(ctx, granula_particles_set_box(ps, LO, HI, per));
  int w;
  CHECK(ctx, granula_particles_add_wall(ps, LO, nz, m, &w));
  double *pos = malloc(3 * NP * sizeof(double)), *rad = malloc(NP * sizeof(double));
  int *mat = malloc(NP * sizeof(int));
  for (int i = 0; i < NP; i++) {
    pos[3 * i] = 0.0015625 + 0.003125 * (i % 8);
    pos[3 * i + 1] = 0.0015625 + 0.003125 * ((i / 8) % 8);
    pos[3 * i + 2] = 0.0013 + 0.0031 * (i / 64) + 2e-4 * ((i % 8 + (i / 8) % 8) % 2);
    rad[i] = 1.25e-3;
    mat[i] = m;
  }
  CHECK(ctx, granula_particles_add(ps, NP, pos, NULL, rad, mat, NULL));
  double dtc;
  CHECK(ctx, granula_particles_critical_timestep(ps, &dtc));
  CHECK(ctx, granula_particles_set_timestep(ps, 0.2 * dtc));
  CHECK(ctx, granula_grid_set_gravity(g, grav));
  for (int f = 0; f < 4; f++) CHECK(ctx, granula_grid_set_bc(g, f, GRANULA_BC_PERIODIC, NULL));
  CHECK(ctx, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, top));
  CHECK(ctx, granula_coupler_set_periodic(c, per));
  CHECK(ctx, granula_coupler_set_substeps(c, 50));
  CHECK(ctx, granula_coupler_set_mode(c, GRANULA_COUPLE_CONCURRENT));
  CHECK(ctx, granula_coupler_step(c, 2));
  double t0 = bench_now();
  CHECK(ctx, granula_coupler_step(c, 1));
  double t_exch = bench_now() - t0;

  bench_mem s = {0};
  double best_save = 1e30, best_load = 1e30;
  for (int r = 0; r < reps; r++) {
    s.n = 0;
    t0 = bench_now();
    CHECK(ctx, granula_coupler_save(c, bench_mem_write, &s));
    double t = bench_now() - t0;
    if (t < best_save) best_save = t;
  }
  for (int r = 0; r < reps; r++) {
    granula_particles *ps2;
    granula_grid *g2;
    granula_coupler *c2;
    trio(ctx, &ps2, &g2, &c2);
    s.pos = 0;
    t0 = bench_now();
    CHECK(ctx, granula_coupler_load(c2, bench_mem_read, &s));
    double t = bench_now() - t0;
    if (t < best_load) best_load = t;
    granula_coupler_destroy(c2);
    granula_grid_destroy(g2);
    granula_particles_destroy(ps2);
  }
  printf("coupled checkpoint, %d particles, %lld cells (concurrent, reaction pending):\n", NP,
         (long long)(NC[0] * NC[1] * NC[2]));
  printf("  stream %zu bytes (%.0f B per particle)\n", s.n, (double)s.n / NP);
  printf("  save %.2f ms (%.0f ns per particle), load into fresh handles %.2f ms (%.0f ns per particle), best of %d\n",
         1e3 * best_save, 1e9 * best_save / NP, 1e3 * best_load, 1e9 * best_load / NP, reps);
  printf("  one exchange (50 DEM steps + 1 fluid step) %.2f ms: a save costs %.2f exchanges\n", 1e3 * t_exch,
         best_save / t_exch);
  free(s.d);
  free(pos);
  free(rad);
  free(mat);
  granula_coupler_destroy(c);
  granula_grid_destroy(g);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  return 0;
}
