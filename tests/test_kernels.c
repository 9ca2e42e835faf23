/* Contact-kernel variants (src/particles/contact_linear.c): the kernel
 * without energy bookkeeping (granula_particles_set_energy_tracking) and the
 * one-material kernel (pair parameters broadcast instead of gathered) must
 * give bitwise the same motion as the general kernels.  Exact comparisons
 * (memcmp) are the right tolerance here: the variants only drop or hoist
 * work, they do not change the arithmetic of a force. */
#include "check_util.h"

#include <stdint.h>
#include <string.h>

static double rnd(uint64_t *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) * (1.0 / 9007199254740992.0);
}

#define NP 150

/* 150 grains dropped in a box (walls x = 0, x = L, floor; y periodic) with
 * friction, rolling resistance and damping.  nmat = 1: one material; 2: two
 * materials whose pair values are all set to the same numbers, half the
 * grains of each (the general kernel that gathers pair parameters). */
static granula_particles *scene(granula_ctx *c, int nmat) {
  granula_particles *ps;
  GR_OK(c, granula_particles_create(c, &ps));
  int m[2];
  for (int a = 0; a < nmat; a++) {
    GR_OK(c, granula_particles_add_material(ps, &m[a]));
    GR_OK(c, granula_particles_set_material(ps, m[a], GRANULA_MAT_DENSITY, 2650));
  }
  const int keys[7] = {GRANULA_MAT_KN,           GRANULA_MAT_KS,          GRANULA_MAT_FRICTION,
                       GRANULA_MAT_ROLLING_BETA, GRANULA_MAT_ROLLING_ETA, GRANULA_MAT_DAMPING_NORMAL,
                       GRANULA_MAT_DAMPING_TANGENTIAL};
  const double vals[7] = {3e7, 2.7e7, 0.577, 1.0, 0.1, 0.2, 0.1};
  for (int a = 0; a < nmat; a++)
    for (int b = a; b < nmat; b++)
      for (int q = 0; q < 7; q++) GR_OK(c, granula_particles_set_pair(ps, m[a], m[b], keys[q], vals[q]));
  double L = 0.012;
  double lo[3] = {0, 0, 0}, hi[3] = {L, L, 1.0};
  int per[3] = {0, 1, 0};
  GR_OK(c, granula_particles_set_box(ps, lo, hi, per));
  double g[3] = {0, 0, -981};
  GR_OK(c, granula_particles_set_gravity(ps, g));
  GR_OK(c, granula_particles_set_timestep(ps, 1e-7));
  int w;
  double p0[3] = {0, 0, 0}, nx[3] = {1, 0, 0}, p1[3] = {L, 0, 0}, mx[3] = {-1, 0, 0}, nz[3] = {0, 0, 1};
  GR_OK(c, granula_particles_add_wall(ps, p0, nx, m[0], &w));
  GR_OK(c, granula_particles_add_wall(ps, p1, mx, m[0], &w));
  GR_OK(c, granula_particles_add_wall(ps, p0, nz, m[0], &w));
  double pos[3 * NP], vel[3 * NP], rad[NP];
  int mat[NP];
  uint64_t s = 11;
  for (int i = 0; i < NP; i++) {
    int a = i % 5, b = (i / 5) % 5, k = i / 25;
    pos[3 * i] = 0.0012 + a * 0.00201 + 1e-5 * rnd(&s);
    pos[3 * i + 1] = 0.0012 + b * 0.00201 + 1e-5 * rnd(&s);
    pos[3 * i + 2] = 0.0011 + k * 0.00201;
    for (int d = 0; d < 3; d++) vel[3 * i + d] = 0.4 * (rnd(&s) - 0.5);
    rad[i] = 0.001 * (0.9 + 0.1 * rnd(&s));
    mat[i] = m[i % nmat];
  }
  GR_OK(c, granula_particles_add(ps, NP, pos, vel, rad, mat, NULL));
  return ps;
}

static double measure(granula_particles *ps, int q) {
  double v = 0;
  ck_assert_int_eq(granula_particles_measure(ps, q, &v), GRANULA_OK);
  return v;
}

/* positions, velocities, spins, forces, torques */
static void state(granula_ctx *c, granula_particles *ps, double *out) {
  const int f[5] = {GRANULA_P_POSITION, GRANULA_P_VELOCITY, GRANULA_P_OMEGA, GRANULA_P_FORCE, GRANULA_P_TORQUE};
  for (int q = 0; q < 5; q++) GR_OK(c, granula_particles_get(ps, f[q], 0, NP, out + 3 * NP * q));
}

START_TEST(energy_tracking_off) {
  granula_ctx *c = gr_ctx();
  granula_particles *a = scene(c, 1), *b = scene(c, 1);
  ck_assert_int_eq(granula_particles_set_energy_tracking(NULL, 0), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set_energy_tracking(a, 2), GRANULA_E_INVALID);
  GR_OK(c, granula_particles_step(a, 6000)); /* the first contacts */
  GR_OK(c, granula_particles_step(b, 6000));
  const double d1 = measure(b, GRANULA_M_DISSIPATED);
  ck_assert(d1 == measure(a, GRANULA_M_DISSIPATED));
  GR_OK(c, granula_particles_set_energy_tracking(b, 0));
  GR_OK(c, granula_particles_step(a, 12000)); /* settling: ~100 contacts */
  GR_OK(c, granula_particles_step(b, 12000));
  static double sa[15 * NP], sb[15 * NP];
  state(c, a, sa);
  state(c, b, sb);
  ck_assert(memcmp(sa, sb, sizeof sa) == 0);
  ck_assert(measure(a, GRANULA_M_ELASTIC) == measure(b, GRANULA_M_ELASTIC));
  /* off: nothing more is counted; on: the grains kept colliding */
  /* the measure sums per-grain accounts in storage order, which a rebuild
   * permutes: equal to the last bits (150 terms: 1e-12 is ~50x the
   * worst reordering error) */
  ck_assert(gr_reldiff(measure(b, GRANULA_M_DISSIPATED), d1) < 1e-12);
  ck_assert(measure(a, GRANULA_M_DISSIPATED) > 2 * d1);
  ck_assert(measure(a, GRANULA_M_CONTACTS) > 50);
  /* back on: counted again from there */
  GR_OK(c, granula_particles_set_energy_tracking(b, 1));
  GR_OK(c, granula_particles_step(b, 2000));
  ck_assert(measure(b, GRANULA_M_DISSIPATED) > 1.001 * d1);
  granula_particles_destroy(a);
  granula_particles_destroy(b);
  granula_ctx_destroy(c);
}
END_TEST

START_TEST(one_material_same_as_general) {
  granula_ctx *c = gr_ctx();
  granula_particles *a = scene(c, 1), *b = scene(c, 2);
  GR_OK(c, granula_particles_step(a, 16000));
  GR_OK(c, granula_particles_step(b, 16000));
  static double sa[15 * NP], sb[15 * NP];
  state(c, a, sa);
  state(c, b, sb);
  ck_assert(memcmp(sa, sb, sizeof sa) == 0);
  ck_assert(measure(a, GRANULA_M_DISSIPATED) == measure(b, GRANULA_M_DISSIPATED));
  ck_assert(measure(a, GRANULA_M_DISSIPATED) > 0);
  ck_assert(measure(a, GRANULA_M_CONTACTS) > 50);
  granula_particles_destroy(a);
  granula_particles_destroy(b);
  granula_ctx_destroy(c);
}
END_TEST

Suite *granula_suite_kernels(void);
Suite *granula_suite_kernels(void) {
  Suite *s = suite_create("kernels");
  TCase *t = tcase_create("variants");
  tcase_set_timeout(t, 120);
  tcase_add_test(t, energy_tracking_off);
  tcase_add_test(t, one_material_same_as_general);
  suite_add_tcase(s, t);
  return s;
}
