/* make validate: the full time-step table of the undamped 1250-particle
 * box (Zhao thesis Ch. 4.2, Eq. 4.1, ERRATA 9).
 *
 * For dt = 1e-7, 2e-7, 5e-7 s the relative drift of the total energy after
 * 10 ms is compared with what LAMMPS and LIGGGHTS give on this test
 * (issue 2: 5.6e-5, 1.1e-3, 9.2e-2); dt = 1e-6 s is above the critical
 * step sqrt(m/K_n) = 6.08e-7 s and must be refused with
 * GRANULA_E_UNSTABLE.  Scenes in dem_common.h.
 *
 *  - dilute box (100 mm cube, the peers' regime): mean and max of the
 *    drift over 8 seeds; the mean must not exceed the peers' value (the
 *    peers' number is one realization of the same random walk);
 *  - dense box (20 x 20 x 50 mm): one seed, reported for information
 *    (about 30 times more collisions, hence ~sqrt(30) more drift).
 *
 * Exit status 0 if every dilute-box row passes and 1e-6 s is refused.
 * Cost: about 1.1e9 particle-steps, ~1-2 min on 2 cores. */
#include <stdio.h>
#include <time.h>

#include "dem_common.h"

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Run one box; returns the status of the run. */
static int run_box(const double hi[3], double dt, uint64_t seed, double *d_end, double *d_max, double *dcrit,
                   char *msg, size_t msgsize) {
  granula_ctx *ctx = NULL;
  granula_particles *ps = NULL;
  if (granula_ctx_create(NULL, NULL, &ctx) != GRANULA_OK) return GRANULA_E_NOMEM;
  granula_ctx_set_threads(ctx, 0);
  int st = dem_box_scene(ctx, dt, seed, hi, &ps);
  if (st == GRANULA_OK) {
    granula_particles_critical_timestep(ps, dcrit);
    st = dem_box_drift(ps, dt, 0.010, 1000, d_end, d_max);
  }
  granula_ctx_last_error(ctx, msg, msgsize);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  return st;
}

int main(void) {
  const double dts[4] = {1.0e-7, 2.0e-7, 5.0e-7, 1.0e-6};
  const double peers[4] = {5.6e-5, 1.1e-3, 9.2e-2, -1};
  const int nseeds = 8;
  int failures = 0;
  char msg[512];
  printf("dem_timestep: undamped 1250-particle box, relative energy drift after 10 ms (Zhao thesis Ch. 4.2)\n");
  printf("%9s | %-36s | %-22s | %9s | %s\n", "dt (s)", "dilute 100 mm cube: mean (max), 8 seeds", "dense 20x20x50 mm",
         "peers", "verdict");
  for (int i = 0; i < 4; i++) {
    double t0 = now(), mean = 0, worst = 0, d_end = 0, d_max = 0, dcrit = 0;
    int st = GRANULA_OK;
    for (int s = 1; s <= nseeds && st == GRANULA_OK; s++) {
      st = run_box(DEM_BOX_DILUTE, dts[i], (uint64_t)s, &d_end, &d_max, &dcrit, msg, sizeof msg);
      mean += d_end / nseeds;
      if (d_end > worst) worst = d_end;
    }
    if (peers[i] < 0) {
      int ok = st == GRANULA_E_UNSTABLE;
      printf("%9.1e | %-36s | %-22s | %9s | %s (critical step %.3e s)\n", dts[i], ok ? "refused" : "NOT REFUSED",
             "-", "unstable", ok ? "ok" : "FAIL", dcrit);
      if (ok) printf("          message: %s\n", msg);
      failures += !ok;
      continue;
    }
    if (st != GRANULA_OK) {
      printf("%9.1e | failed: %s (%s)\n", dts[i], granula_status_name(st), msg);
      failures++;
      continue;
    }
    double dd_end = 0, dd_max = 0;
    int st2 = run_box(DEM_BOX_DENSE, dts[i], 20140607u, &dd_end, &dd_max, &dcrit, msg, sizeof msg);
    char dense[64];
    if (st2 == GRANULA_OK)
      snprintf(dense, sizeof dense, "%.2e (max %.2e)", dd_end, dd_max);
    else
      snprintf(dense, sizeof dense, "%s", granula_status_name(st2));
    char dil[64];
    snprintf(dil, sizeof dil, "%.2e (%.2e)", mean, worst);
    int ok = mean <= peers[i];
    printf("%9.1e | %-36s | %-22s | %9.1e | %s  [%.0f s]\n", dts[i], dil, dense, peers[i],
           ok ? "ok (mean <= peers)" : "WORSE THAN PEERS", now() - t0);
    fflush(stdout);
    failures += !ok;
  }
  printf("dem_timestep: %s\n", failures ? "FAILED" : "passed");
  return failures ? 1 : 0;
}
