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
 * Rows through report.h (tolerances: the dilute mean at most the peers'
 * value -- a drift of either sign per collision makes the peers' number
 * one draw of the same random walk, so the mean of 8 seeds must not be
 * worse; 1e-6 s must be refused).  Exit status 0 if every dilute-box row
 * passes and 1e-6 s is refused.  Cost: about 1.1e9 particle-steps, ~1-2
 * min on 2 cores. */
#include <stdio.h>

#include "dem_common.h"
#include "report.h"

/* format into a char array and yield it (for vr_row arguments) */
#define FMT(buf, ...) (snprintf(buf, sizeof buf, __VA_ARGS__), buf)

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
  const char *E = "Time step selection (Ch. 4.2)";
  const double dts[4] = {1.0e-7, 2.0e-7, 5.0e-7, 1.0e-6};
  const double peers[4] = {5.6e-5, 1.1e-3, 9.2e-2, -1};
  const char *thesis[4] = {"conserved (Fig. 4-2)", "not conserved", "not conserved", "—"};
  const int nseeds = 8;
  char msg[512], a[128], b[128], c[128], d[128], note[768];
  vr_report rep;
  vr_open(&rep, "dem_timestep");
  vr_text(&rep, E,
          "The undamped box of thesis Ch. 4.2: %d spheres of D = 2 mm, K_n = 3e7 N/m, rho = 2650 kg/m^3, no gravity, "
          "friction, rolling resistance or damping, every velocity component uniform in [-1, 1] m/s, six walls.  The "
          "quantity is the relative change of the total energy (kinetic + elastic) after 10 ms.  The thesis gives no "
          "box size: the dilute box (100 mm cube, about 0.3 collisions per particle) is the regime of the LAMMPS and "
          "LIGGGHTS numbers of issue 2, the dense box (20 x 20 x 50 mm, about 10 collisions per particle) is reported "
          "for information.  Velocity Verlet changes the energy of each collision by a relative error of either sign, "
          "so the drift is a random walk over collisions: the tolerance is that the mean over 8 seeds is not above the "
          "peers' single value.  1e-6 s is above sqrt(m/K_n) (ERRATA 9) and must be refused.",
          DEM_BOX_N);
  for (int i = 0; i < 4; i++) {
    double t0 = vr_now(), mean = 0, worst = 0, d_end = 0, d_max = 0, dcrit = 0;
    int st = GRANULA_OK;
    for (int s = 1; s <= nseeds && st == GRANULA_OK; s++) {
      st = run_box(DEM_BOX_DILUTE, dts[i], (uint64_t)s, &d_end, &d_max, &dcrit, msg, sizeof msg);
      mean += d_end / nseeds;
      if (d_end > worst) worst = d_end;
    }
    if (peers[i] < 0) {
      int ok = st == GRANULA_E_UNSTABLE;
      vr_row(&rep, E, FMT(c, "dt = %.0e s", dts[i]), ok ? "refused (GRANULA_E_UNSTABLE)" : "NOT REFUSED",
             "above the critical step", "unstable (LAMMPS, LIGGGHTS)", "—", vr_now() - t0, ok ? VR_PASS : VR_FAIL,
             FMT(note, "critical step sqrt(m/K_n) = %.3e s; message: %s", dcrit, ok ? msg : granula_status_name(st)));
      continue;
    }
    if (st != GRANULA_OK) {
      vr_row(&rep, E, FMT(c, "energy drift after 10 ms, dilute box, dt = %.0e s", dts[i]), "failed", thesis[i],
             FMT(b, "%.1e", peers[i]), "—", vr_now() - t0, VR_FAIL, FMT(note, "%s: %s", granula_status_name(st), msg));
      continue;
    }
    int ok = mean <= peers[i];
    vr_row(&rep, E, FMT(c, "energy drift after 10 ms, dilute box, dt = %.0e s", dts[i]),
           FMT(a, "%.2e (max %.2e, %d seeds)", mean, worst, nseeds), thesis[i],
           FMT(b, "%.1e (LAMMPS, LIGGGHTS)", peers[i]), FMT(d, "x%.2f of the peers", mean / peers[i]), vr_now() - t0,
           ok ? VR_PASS : VR_FAIL,
           FMT(note, "lambda = dt / sqrt(m/K_n) = %.2f; tolerance: mean <= the peers' value", dts[i] / dcrit));
    double t1 = vr_now(), dd_end = 0, dd_max = 0;
    int st2 = run_box(DEM_BOX_DENSE, dts[i], 20140607u, &dd_end, &dd_max, &dcrit, msg, sizeof msg);
    vr_row(&rep, E, FMT(c, "energy drift after 10 ms, dense box, dt = %.0e s", dts[i]),
           st2 == GRANULA_OK ? FMT(a, "%.2e (max %.2e, 1 seed)", dd_end, dd_max) : granula_status_name(st2), thesis[i],
           "—", "—", vr_now() - t1, VR_INFO, "about 30x the collisions of the dilute box: about sqrt(30) x its drift");
    fflush(stdout);
  }
  return vr_close(&rep);
}
