/* make validate: the full time-step table of the undamped 1250-particle
 * box (Zhao thesis Ch. 4.2, Eq. 4.1, ERRATA 9).
 *
 * For dt = 1e-7, 2e-7, 5e-7 s the relative drift of the total energy after
 * 10 ms must not exceed what LAMMPS and LIGGGHTS give on this test
 * (issue 2: 5.6e-5, 1.1e-3, 9.2e-2); dt = 1e-6 s is above the critical
 * step sqrt(m/K_n) = 6.08e-7 s and must be refused with
 * GRANULA_E_UNSTABLE.  The scene is in dem_common.h (the Check suite
 * dem_physics runs the first two rows).  Exit status 0 if all rows pass.
 *
 * Cost: about 2.4e8 particle-steps (dominated by dt = 1e-7 s). */
#include <stdio.h>
#include <time.h>

#include "dem_common.h"

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(void) {
  const double dts[4] = {1.0e-7, 2.0e-7, 5.0e-7, 1.0e-6};
  const double peers[4] = {5.6e-5, 1.1e-3, 9.2e-2, -1};
  int failures = 0;
  printf("dem_timestep: undamped 1250-particle box, 10 ms (Zhao thesis Ch. 4.2)\n");
  printf("%10s %14s %14s %14s %10s %s\n", "dt (s)", "drift(10ms)", "max drift", "peers", "wall (s)", "verdict");
  for (int i = 0; i < 4; i++) {
    granula_ctx *ctx = NULL;
    granula_particles *ps = NULL;
    char msg[512] = "";
    if (granula_ctx_create(NULL, NULL, &ctx) != GRANULA_OK) return 2;
    granula_ctx_set_threads(ctx, 0);
    int st = dem_box_scene(ctx, dts[i], 20140607u, &ps);
    if (st != GRANULA_OK) {
      granula_ctx_last_error(ctx, msg, sizeof msg);
      printf("scene setup failed: %s (%s)\n", granula_status_name(st), msg);
      return 2;
    }
    double dcrit = 0;
    granula_particles_critical_timestep(ps, &dcrit);
    double d_end = 0, d_max = 0, t0 = now();
    st = dem_box_drift(ps, dts[i], 0.010, 1000, &d_end, &d_max);
    double wall = now() - t0;
    if (peers[i] < 0) {
      /* above the critical step: must be refused */
      int ok = st == GRANULA_E_UNSTABLE;
      granula_ctx_last_error(ctx, msg, sizeof msg);
      printf("%10.1e %14s %14s %14s %10.2f %s (critical %.3e s: %s)\n", dts[i], "-", "-", "unstable", wall,
             ok ? "refused, ok" : "NOT REFUSED", dcrit, msg);
      failures += !ok;
    } else if (st != GRANULA_OK) {
      granula_ctx_last_error(ctx, msg, sizeof msg);
      printf("%10.1e failed: %s (%s)\n", dts[i], granula_status_name(st), msg);
      failures++;
    } else {
      int ok = d_end <= peers[i];
      printf("%10.1e %14.3e %14.3e %14.1e %10.2f %s\n", dts[i], d_end, d_max, peers[i], wall,
             ok ? "ok (<= peers)" : "WORSE THAN PEERS");
      failures += !ok;
    }
    granula_particles_destroy(ps);
    granula_ctx_destroy(ctx);
  }
  printf("dem_timestep: %s\n", failures ? "FAILED" : "passed");
  return failures ? 1 : 0;
}
