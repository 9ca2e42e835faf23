/* Cost of the scene helpers: random insertion of 1e5 particles into a
 * box (loose packing), the porosity of a box and the load the fluid
 * carries over it.
 * Best of 5 runs (the machine is shared: numbers are noisy). */
#include "granula.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(void) {
  granula_ctx *c;
  if (granula_ctx_create(NULL, NULL, &c)) return 1;
  const double d[5] = {1.8e-3, 2.0e-3, 2.4e-3, 3.0e-3, 3.6e-3}, P[5] = {0, 10, 50, 85, 100};
  granula_psd *p;
  if (granula_psd_create_table(c, 5, d, P, GRANULA_PSD_BY_MASS, 1, &p)) return 1;
  const size_t n = 100000;
  double vmean;
  granula_psd_mean_volume(p, &vmean);
  /* a box for porosity 0.7 if all are placed (loose, as before deposition) */
  double V = (double)n * vmean / 0.3, L = cbrt(V / 2);
  const double lo[3] = {0, 0, 0}, hi[3] = {L, L, 2 * L};
  double *x = malloc(3 * n * sizeof *x), *r = malloc(n * sizeof *r);
  double best = 1e30, phi = 0;
  size_t placed = 0;
  for (int rep = 0; rep < 5; rep++) {
    granula_psd_seed(p, 1);
    double t0 = now();
    if (granula_pack_random(p, 2, lo, hi, NULL, n, 100, 0.0, x, r, &placed, &phi)) return 1;
    double t = now() - t0;
    if (t < best) best = t;
  }
  printf("pack_random: %zu of %zu placed, porosity %.3f, best of 5: %.3f s (%.0f ns/particle)\n", placed, n, phi, best,
         1e9 * best / (double)n);
  /* porosity of a central box */
  const double blo[3] = {0.1 * L, 0.1 * L, 0.1 * L}, bhi[3] = {0.9 * L, 0.9 * L, 1.9 * L};
  best = 1e30;
  double por = 0, eb = 0;
  for (int rep = 0; rep < 5; rep++) {
    double t0 = now();
    granula_porosity_spheres(c, placed, x, r, blo, bhi, &por, &eb);
    double t = now() - t0;
    if (t < best) best = t;
  }
  printf("porosity_spheres: %.4f (+0/-%.2g) over %zu spheres, best of 5: %.2f ms (%.1f ns/sphere)\n", por, eb, placed,
         1e3 * best, 1e9 * best / (double)placed);
  /* the load the fluid carries, over the same box, from a particle system holding them */
  granula_particles *ps;
  int mat;
  if (granula_particles_create(c, &ps) || granula_particles_add_material(ps, &mat)) return 1;
  int *m = malloc(placed * sizeof *m);
  double *fe = calloc(3 * placed, sizeof *fe);
  for (size_t i = 0; i < placed; i++) m[i] = mat, fe[3 * i + 2] = 1e-5;
  const double g[3] = {0, 0, -9.81};
  double out[GRANULA_LOAD_COUNT];
  if (granula_particles_add(ps, placed, x, NULL, r, m, NULL) || granula_particles_set_gravity(ps, g) ||
      granula_particles_set(ps, GRANULA_P_EXTERNAL_FORCE, 0, (int64_t)placed, fe))
    return 1;
  best = 1e30;
  for (int rep = 0; rep < 5; rep++) {
    double t0 = now();
    if (granula_measure_fluid_load(ps, 1000, blo, bhi, out)) return 1;
    double t = now() - t0;
    if (t < best) best = t;
  }
  printf("measure_fluid_load: share %.3f over %.0f of %zu particles, best of 5: %.2f ms (%.1f ns/particle)\n",
         out[GRANULA_LOAD_SHARE], out[GRANULA_LOAD_PARTICLES], placed, 1e3 * best, 1e9 * best / (double)placed);
  granula_particles_destroy(ps);
  free(m);
  free(fe);
  free(x);
  free(r);
  granula_psd_destroy(p);
  granula_ctx_destroy(c);
  return 0;
}
