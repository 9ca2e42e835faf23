/* Scenes shared by the DEM physics tests (tests/test_dem_physics.c, suite
 * dem_physics) and the long validation runs (tests/validate/dem_*.c).
 * Public API only, so that what is validated is what a host program sees. */
#ifndef GRANULA_DEM_COMMON_H
#define GRANULA_DEM_COMMON_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "granula.h"

#define DEM_PI 3.14159265358979323846

/* The thesis's material (Zhao thesis Table 4-1 and Appendix C). */
#define DEM_RHO 2650.0 /* kg/m^3 */
#define DEM_KN 3.0e7   /* N/m */
#define DEM_KS 2.7e7   /* N/m */

/* splitmix64 (Steele, Lea & Flood 2014): a tiny, seedable, portable
 * generator, so scenes are the same on every machine. */
static inline uint64_t dem_rng_next(uint64_t *s) {
  uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
/* Uniform in [0, 1). */
static inline double dem_rng_uniform(uint64_t *s) { return (double)(dem_rng_next(s) >> 11) * 0x1.0p-53; }

static inline double dem_sphere_mass(double r, double rho) { return rho * 4.0 / 3.0 * DEM_PI * r * r * r; }

/* Set the linear law (Zhao thesis Eqs. 3.3-3.6) on material mat. Returns
 * the first failing status. */
static inline int dem_set_linear(granula_particles *ps, int mat, double rho, double kn, double ks, double mu,
                                 double beta, double eta, double zeta_n, double zeta_t) {
  int st;
  if ((st = granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, rho))) return st;
  if ((st = granula_particles_set_material(ps, mat, GRANULA_MAT_KN, kn))) return st;
  if ((st = granula_particles_set_material(ps, mat, GRANULA_MAT_KS, ks))) return st;
  if ((st = granula_particles_set_material(ps, mat, GRANULA_MAT_FRICTION, mu))) return st;
  if ((st = granula_particles_set_material(ps, mat, GRANULA_MAT_ROLLING_BETA, beta))) return st;
  if ((st = granula_particles_set_material(ps, mat, GRANULA_MAT_ROLLING_ETA, eta))) return st;
  if ((st = granula_particles_set_material(ps, mat, GRANULA_MAT_DAMPING_NORMAL, zeta_n))) return st;
  return granula_particles_set_material(ps, mat, GRANULA_MAT_DAMPING_TANGENTIAL, zeta_t);
}

/* Total mechanical energy plus the cumulative dissipated energy:
 * E_kin (translational + rotational) + E_pot + E_elastic + E_dissipated
 * - W_external.  Constant to integration accuracy (issue 2, section 4). */
static inline int dem_energy(const granula_particles *ps, double *total, double *kin) {
  double kt = 0, kr = 0, ep = 0, el = 0, ed = 0, wx = 0;
  int st;
  if ((st = granula_particles_measure(ps, GRANULA_M_KINETIC_TRANSLATIONAL, &kt))) return st;
  if ((st = granula_particles_measure(ps, GRANULA_M_KINETIC_ROTATIONAL, &kr))) return st;
  if ((st = granula_particles_measure(ps, GRANULA_M_POTENTIAL, &ep))) return st;
  if ((st = granula_particles_measure(ps, GRANULA_M_ELASTIC, &el))) return st;
  if ((st = granula_particles_measure(ps, GRANULA_M_DISSIPATED, &ed))) return st;
  if ((st = granula_particles_measure(ps, GRANULA_M_EXTERNAL_WORK, &wx))) return st;
  if (total) *total = kt + kr + ep + el + ed - wx;
  if (kin) *kin = kt + kr;
  return GRANULA_OK;
}

/* ---------------------------------------------------------------------
 * The undamped 1250-particle box of Zhao thesis Ch. 4.2: spheres of
 * D = 2 mm, rho = 2650, K_n = 3e7 N/m (K_s = 2.7e7, unused since the
 * friction is zero), no gravity, no friction, no rolling resistance, no
 * damping, every velocity component uniform in [-1, 1] m/s, inside six
 * plane walls of the same material.  Positions: random sequential
 * insertion without overlap from a seed.
 *
 * The thesis does not give the box size, and the energy drift depends on
 * it: with velocity Verlet each collision changes the energy by a
 * relative error of either sign (+-1.4e-2 of the pair's energy at
 * dt = 1e-7 s, depending on where in a step the contact begins), so the
 * drift is a random walk growing as the square root of the number of
 * collisions.  Two boxes are used:
 *   DEM_BOX_DILUTE: a 100 mm cube (solid fraction 0.005, ~0.3 collisions
 *     per particle in 10 ms) -- the regime in which LAMMPS and LIGGGHTS
 *     can agree "to every digit" (issue 2) and which reproduces their
 *     magnitudes;
 *   DEM_BOX_DENSE: a 20 x 20 x 50 mm prism (solid fraction 0.26, ~10
 *     collisions per particle in 10 ms), a harsher test.
 * --------------------------------------------------------------------- */
static const double DEM_BOX_DILUTE[3] = {0.100, 0.100, 0.100};
static const double DEM_BOX_DENSE[3] = {0.020, 0.020, 0.050};
#define DEM_BOX_N 1250
#define DEM_BOX_R 1.0e-3
/* Build the box scene [0, hi] in a new particle system of ctx with time step dt. */
static inline int dem_box_scene(granula_ctx *ctx, double dt, uint64_t seed, const double dem_box_hi[3],
                                granula_particles **out) {
  granula_particles *ps = NULL;
  int mat, st, w;
  double *pos = NULL, *vel = NULL, *rad = NULL;
  int *mats = NULL;
  *out = NULL;
  if ((st = granula_particles_create(ctx, &ps))) return st;
  if ((st = granula_particles_add_material(ps, &mat))) goto fail;
  if ((st = dem_set_linear(ps, mat, DEM_RHO, DEM_KN, DEM_KS, 0.0, 0.0, 0.0, 0.0, 0.0))) goto fail;
  {
    const double lo[3] = {-0.001, -0.001, -0.001};
    const double hi[3] = {dem_box_hi[0] + 0.001, dem_box_hi[1] + 0.001, dem_box_hi[2] + 0.001};
    const int per[3] = {0, 0, 0};
    if ((st = granula_particles_set_box(ps, lo, hi, per))) goto fail;
  }
  for (int a = 0; a < 3; a++) {
    double p[3] = {0, 0, 0}, n[3] = {0, 0, 0};
    n[a] = 1.0;
    if ((st = granula_particles_add_wall(ps, p, n, mat, &w))) goto fail;
    p[a] = dem_box_hi[a];
    n[a] = -1.0;
    if ((st = granula_particles_add_wall(ps, p, n, mat, &w))) goto fail;
  }
  pos = malloc(sizeof(double) * 3 * DEM_BOX_N);
  vel = malloc(sizeof(double) * 3 * DEM_BOX_N);
  rad = malloc(sizeof(double) * DEM_BOX_N);
  mats = malloc(sizeof(int) * DEM_BOX_N);
  if (!pos || !vel || !rad || !mats) {
    st = GRANULA_E_NOMEM;
    goto fail;
  }
  uint64_t s = seed;
  int n = 0;
  while (n < DEM_BOX_N) {
    double x[3];
    for (int a = 0; a < 3; a++) x[a] = DEM_BOX_R + (dem_box_hi[a] - 2 * DEM_BOX_R) * dem_rng_uniform(&s);
    int ok = 1;
    for (int j = 0; j < n && ok; j++) {
      double dx = x[0] - pos[3 * j], dy = x[1] - pos[3 * j + 1], dz = x[2] - pos[3 * j + 2];
      /* a small clearance so that no contact exists at t = 0 */
      if (dx * dx + dy * dy + dz * dz < (2.0 * DEM_BOX_R * 1.001) * (2.0 * DEM_BOX_R * 1.001)) ok = 0;
    }
    if (!ok) continue;
    for (int a = 0; a < 3; a++) pos[3 * n + a] = x[a];
    n++;
  }
  for (int i = 0; i < DEM_BOX_N; i++) {
    for (int a = 0; a < 3; a++) vel[3 * i + a] = -1.0 + 2.0 * dem_rng_uniform(&s);
    rad[i] = DEM_BOX_R;
    mats[i] = mat;
  }
  if ((st = granula_particles_add(ps, DEM_BOX_N, pos, vel, rad, mats, NULL))) goto fail;
  if ((st = granula_particles_set_timestep(ps, dt))) goto fail;
  free(pos);
  free(vel);
  free(rad);
  free(mats);
  *out = ps;
  return GRANULA_OK;
fail:
  free(pos);
  free(vel);
  free(rad);
  free(mats);
  granula_particles_destroy(ps);
  return st;
}

/* Run the box for duration T (s) and return the relative drift of the
 * total energy |E(T) - E(0)| / E(0) and its maximum over samples taken
 * every `every` steps.  Returns the status of the first failing call
 * (GRANULA_E_UNSTABLE for an unstable step). */
static inline int dem_box_drift(granula_particles *ps, double dt, double T, int64_t every, double *drift_end,
                                double *drift_max) {
  double e0, e;
  int st;
  if ((st = dem_energy(ps, &e0, NULL))) return st;
  e = e0;
  int64_t nsteps = (int64_t)llround(T / dt), done = 0;
  double dmax = 0;
  while (done < nsteps) {
    int64_t k = nsteps - done < every ? nsteps - done : every;
    if ((st = granula_particles_step(ps, k))) return st;
    done += k;
    if ((st = dem_energy(ps, &e, NULL))) return st;
    double d = fabs(e - e0) / e0;
    if (d > dmax) dmax = d;
  }
  *drift_end = fabs(e - e0) / e0;
  if (drift_max) *drift_max = dmax;
  return GRANULA_OK;
}

#endif
