/* Fluid-grid cost: ns per cell-step, pressure-solver iterations per solve,
 * bytes per cell, on 1 and 2 threads, for grids from 1e4 to 1e6 cells and
 * the thesis's coupling grid 5 x 5 x 200.
 *
 * Scene: a channel driven by a body force along x (periodic in x), no-slip
 * floor, open (pressure) top, gravity, a porous block (n = 0.4, beta = 200
 * kg/(m^3 s)) in the lower half: every term of the solver is active.  The
 * time is the best of 3 repetitions of `nsteps` steps after a warm-up (the
 * machine is shared; best-of-n filters interference); both the wall clock
 * and the process CPU time (summed over threads) are reported.
 * Usage: bench_grid [max_cells]   (default 1.2e6) */
#include "granula.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* CPU time of the process (all threads): on a loaded machine this is a
 * steadier measure of the work than the wall clock */
static double cpu(void) {
  struct timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

#define CHECK(x)                                                                      \
  do {                                                                                \
    int st_ = (x);                                                                    \
    if (st_) {                                                                        \
      char m_[512];                                                                   \
      granula_ctx_last_error(ctx, m_, sizeof m_);                                     \
      fprintf(stderr, "%s: %s (%s)\n", #x, granula_status_name(st_), m_);            \
      exit(1);                                                                        \
    }                                                                                 \
  } while (0)

static void run(int64_t nx, int64_t ny, int64_t nz, int threads, int nsteps) {
  granula_ctx *ctx;
  granula_ctx_create(NULL, NULL, &ctx);
  CHECK(granula_ctx_set_threads(ctx, threads));
  int64_t n[3] = {nx, ny, nz};
  double h = 0.01, lo[3] = {0, 0, 0}, hi[3] = {nx * h, ny * h, nz * h};
  granula_grid *g;
  CHECK(granula_grid_create(ctx, n, lo, hi, &g));
  CHECK(granula_grid_set_bc(g, 0, GRANULA_BC_PERIODIC, NULL));
  CHECK(granula_grid_set_bc(g, 1, GRANULA_BC_PERIODIC, NULL));
  CHECK(granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, NULL));
  double grav[3] = {0, 0, -9.81};
  CHECK(granula_grid_set_gravity(g, grav));
  int64_t m = nx * ny * nz;
  double *a = malloc(sizeof(double) * (size_t)(3 * m));
  for (int64_t q = 0; q < m; q++) a[q] = (q / (nx * ny)) < nz / 2 && (q % nx) > nx / 4 && (q % nx) < nx / 2 ? 0.4 : 1.0;
  CHECK(granula_grid_set(g, GRANULA_G_POROSITY, a));
  for (int64_t q = 0; q < m; q++) a[q] = a[q] < 1.0 ? 200.0 : 0.0;
  CHECK(granula_grid_set(g, GRANULA_G_EXCHANGE, a));
  for (int64_t q = 0; q < m; q++) {
    a[3 * q] = 5.0; /* N/m^3 */
    a[3 * q + 1] = a[3 * q + 2] = 0.0;
  }
  CHECK(granula_grid_set(g, GRANULA_G_SOURCE, a));
  /* initial eddies of 0.3 m/s so that convection and the pressure solve work */
  for (int64_t q = 0; q < m; q++) {
    double x = (q % nx + 0.5) / nx, y = ((q / nx) % ny + 0.5) / ny, z = (q / (nx * ny) + 0.5) / nz;
    a[3 * q] = 0.3 * sin(6.2832 * x) * cos(3.1416 * z) * (1 + 0.3 * y);
    a[3 * q + 1] = 0.1 * cos(6.2832 * y);
    a[3 * q + 2] = 0.3 * cos(6.2832 * x) * sin(3.1416 * z);
  }
  CHECK(granula_grid_set(g, GRANULA_G_VELOCITY, a));
  CHECK(granula_grid_set_timestep(g, 5e-3));
  CHECK(granula_grid_step(g, 1)); /* cold start: hydrostatic pressure built from p = 0 */
  double cold;
  granula_grid_measure(g, GRANULA_GM_PRESSURE_ITERS, &cold);
  CHECK(granula_grid_step(g, 2)); /* warm-up */
  double best = 1e300, bestcpu = 1e300, its = 0, mits = 0;
  for (int rep = 0; rep < 3; rep++) {
    double t0 = now(), c0 = cpu();
    double itsum = 0, msum = 0, v;
    for (int s = 0; s < nsteps; s++) {
      CHECK(granula_grid_step(g, 1));
      granula_grid_measure(g, GRANULA_GM_PRESSURE_ITERS, &v);
      itsum += v;
      granula_grid_measure(g, GRANULA_GM_MOMENTUM_ITERS, &v);
      msum += v;
    }
    double t = now() - t0, tc = cpu() - c0;
    if (t < best) best = t;
    if (tc < bestcpu) bestcpu = tc;
    its = itsum / nsteps / 2.0; /* 2 PISO correctors per step */
    mits = msum / nsteps;
  }
  int64_t mem;
  granula_ctx_memory(ctx, &mem, NULL);
  double cfl, div;
  granula_grid_measure(g, GRANULA_GM_COURANT, &cfl);
  granula_grid_measure(g, GRANULA_GM_DIVERGENCE, &div);
  printf("%4lld x %4lld x %4lld %8lld cells  thr %d  wall %7.1f  cpu %7.1f ns/cell-step  %5.2f p-iters/solve (cold %4.1f)  "
         "%4.1f m-sweeps  %5.0f B/cell  (C %.2f, dt*div %.1e)\n",
         (long long)nx, (long long)ny, (long long)nz, (long long)m, threads, best / nsteps / m * 1e9,
         bestcpu / nsteps / m * 1e9, its, cold / 2.0, mits, (double)mem / m, cfl, div);
  fflush(stdout);
  free(a);
  granula_grid_destroy(g);
  granula_ctx_destroy(ctx);
}

int main(int argc, char **argv) {
  double maxc = argc > 1 ? atof(argv[1]) : 1.2e6;
  int64_t sizes[][3] = {{5, 5, 200}, {24, 24, 16}, {48, 48, 48}, {128, 96, 96}};
  printf("granula fluid grid bench (PISO, 2 correctors, MG-PCG rtol 1e-9; best of 3)\n");
  for (int i = 0; i < 4; i++) {
    int64_t m = sizes[i][0] * sizes[i][1] * sizes[i][2];
    if (m > maxc) continue;
    int nsteps = m > 500000 ? 2 : (m > 50000 ? 5 : 20);
    for (int th = 1; th <= 2; th++) run(sizes[i][0], sizes[i][1], sizes[i][2], th, nsteps);
  }
  return 0;
}
