/* make validate: drained triaxial tests (Zhao thesis Ch. 4.3.1) at reduced
 * size (1000 grains instead of 10000; 25% axial strain instead of 30%),
 * dense and loose at p0 = 50 and 100 kPa, theta = 30 deg, beta = 1,
 * eta = 0.1.  Thesis (Table 4-2): phi_peak 41.4 deg (dense), phi_cv
 * 32.6 deg (both).  Pass bands: phi_cv within 4 deg of 32.6 for every run
 * (a 1000-grain sample's critical-state friction scatters by about 2 deg
 * between seeds); dense phi_peak within 5 deg of 41.4 and above the same
 * run's phi_cv; the servo holding the lateral stress within 25%.
 * Writes validate_triaxial_{dense,loose}_{50,100}.csv. */
#define _POSIX_C_SOURCE 200809L
#include "scene_common.h"

int main(void) {
  int fails = 0;
  printf("%-6s %-6s %6s %8s %8s %8s %8s %8s %7s\n", "sample", "p0kPa", "N", "n_prep", "n_inner", "phi_pk", "phi_cv",
         "lat_err", "wall_s");
  for (int dense = 1; dense >= 0; dense--)
    for (int k = 0; k < 2; k++) {
      double p0 = k ? 100e3 : 50e3;
      char csv[128];
      snprintf(csv, sizeof csv, "validate_triaxial_%s_%d.csv", dense ? "dense" : "loose", (int)(p0 / 1e3));
      sc_tx_result r;
      if (sc_triaxial(dense, p0, 1000, 0.25, 2024, csv, &r)) return 1;
      printf("%-6s %-6.0f %6zu %8.3f %8.3f %8.1f %8.1f %8.3f %7.0f\n", dense ? "dense" : "loose", p0 / 1e3, r.n,
             r.n_after, r.n_interior, r.phi_peak, r.phi_cv, r.lat_err, r.wall);
      if (fabs(r.phi_cv - 32.6) > 4) fails++, printf("  FAIL: phi_cv %.1f not within 4 deg of 32.6\n", r.phi_cv);
      if (dense && (fabs(r.phi_peak - 41.4) > 5 || r.phi_peak <= r.phi_cv))
        fails++, printf("  FAIL: dense phi_peak %.1f (thesis 41.4)\n", r.phi_peak);
      if (r.lat_err > 0.25) fails++, printf("  FAIL: lateral stress error %.2f\n", r.lat_err);
    }
  if (fails) printf("triaxial: %d FAILED\n", fails);
  else printf("triaxial: all within the bands\n");
  return fails ? 1 : 0;
}
