/* make validate: angle of repose (Zhao thesis Ch. 4.3.2, Fig. 4-11) at
 * reduced depth (periodic 10 mm, about 4 grains, instead of 30 mm), for
 * eta = 0.1 (thesis 31.3 deg) and eta = 0 (free rolling: lower), two seeds
 * each.  Pass bands: eta = 0.1 within 5 deg of 31.3 (the thesis's own
 * two-location error bars are about 2 deg; a 4-grain-deep periodic slice
 * adds scatter), and eta = 0 below eta = 0.1.  Writes
 * validate_repose_eta{0,01}_s{1,2}.csv. */
#define _POSIX_C_SOURCE 200809L
#include "scene_common.h"

int main(void) {
  int fails = 0;
  double mean[2] = {0, 0};
  printf("%-5s %-5s %6s %8s %8s %8s %7s\n", "eta", "seed", "N", "angle", "H_f", "front", "wall_s");
  for (int e = 0; e < 2; e++)
    for (int seed = 1; seed <= 2; seed++) {
      double eta = e ? 0.1 : 0.0;
      char csv[128];
      snprintf(csv, sizeof csv, "validate_repose_eta%s_s%d.csv", e ? "01" : "0", seed);
      sc_repose_result r;
      if (sc_repose(eta, 0.01, (uint64_t)(97 + 10 * seed), csv, &r)) return 1;
      printf("%-5.2f %-5d %6zu %8.1f %8.4f %8.4f %7.0f%s\n", eta, seed, r.n, r.angle, r.height, r.front, r.wall,
             r.settled ? "" : "  (not at rest)");
      mean[e] += 0.5 * r.angle;
    }
  printf("mean angle: eta = 0.1: %.1f deg (thesis 31.3); eta = 0: %.1f deg (thesis: lower)\n", mean[1], mean[0]);
  if (fabs(mean[1] - 31.3) > 5) fails++, printf("FAIL: eta = 0.1 angle %.1f\n", mean[1]);
  if (!(mean[0] < mean[1])) fails++, printf("FAIL: eta = 0 not below eta = 0.1\n");
  return fails ? 1 : 0;
}
