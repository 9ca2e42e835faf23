/* A grain with more than a batch of contacts (src/particles/contact_common.h: the pair law runs
 * over batches of GR_LB = 64 touching pairs, and the reactions are gathered per row with a
 * 64-bit flag word for short rows and a separate loop for longer ones).  A large sphere
 * (R = 10 mm) carries N = 240 small ones (r = 1 mm) on a Fibonacci lattice of its surface, each
 * pressed in by its own overlap delta_k in [1, 2] um, at rest, no gravity, no damping.  After one
 * step of 1e-10 s (the grains move by ~1e-15 m, 1e-9 of an overlap) every small grain must feel
 * the normal force of its own overlap along its own normal, and the large one minus their sum:
 *   linear:        F = K_n delta
 *   Hertz-Mindlin: F = (4/3) E* sqrt(R* delta) delta, E* = E / (2 (1 - nu^2)), R* = r R / (r + R)
 * (Hertz 1882; Johnson 1985, Contact Mechanics, Eq. 4.22).  Tolerance 1e-8 relative: the motion
 * within the step changes the overlaps by ~1e-9 of themselves, and the forces are sums of
 * O(1) terms with rounding ~1e-16 (measured: 4.6e-10 linear, 1.5e-9 Hertz-Mindlin, the motion's
 * share).  Both laws at 1 and 2 threads, the large grain added first (it owns 238 of its pairs:
 * a long row in the batched law) and last (it is the partner in 207: a long reverse row in the
 * gather of the reactions); each case checks that its row is longer than 64. */
#include "check_util.h"
#include "particles/particles_internal.h"

#include <math.h>
#include <string.h>

#define NS 240
#define RB 1e-2
#define RS 1e-3
#define PI_ 3.14159265358979323846

static double overlap_of(int k) { return 1e-6 * (1.0 + (double)k / (NS - 1)); }

static void normal_of(int k, double n[3]) {
  const double golden = PI_ * (3.0 - sqrt(5.0));
  const double z = 1.0 - 2.0 * (k + 0.5) / NS, rr = sqrt(1.0 - z * z), ph = golden * k;
  n[0] = rr * cos(ph), n[1] = rr * sin(ph), n[2] = z;
}

/* big_last: the large grain is added after the small ones, so that it is the partner of the pairs
 * (its reverse row is long) instead of their owner */
static void run_case(int law, int nthreads, int big_last) {
  granula_ctx *c = gr_ctx();
  GR_OK(c, granula_ctx_set_threads(c, nthreads));
  granula_particles *ps;
  GR_OK(c, granula_particles_create(c, &ps));
  int m;
  GR_OK(c, granula_particles_add_material(ps, &m));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_DENSITY, 2650));
  const double kn = 1e6, E = 7e10, nu = 0.25;
  if (law == GRANULA_CONTACT_HERTZ_MINDLIN) {
    GR_OK(c, granula_particles_set_contact_law(ps, GRANULA_CONTACT_HERTZ_MINDLIN));
    GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_YOUNG, E));
    GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_POISSON, nu));
  } else {
    GR_OK(c, granula_particles_set_pair(ps, m, m, GRANULA_MAT_KN, kn));
    GR_OK(c, granula_particles_set_pair(ps, m, m, GRANULA_MAT_KS, 0.9 * kn));
  }
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_FRICTION, 0.5));
  GR_OK(c, granula_particles_set_timestep(ps, 1e-10));
  static double pos[3 * (NS + 1)], rad[NS + 1];
  static int mat[NS + 1];
  const int ib = big_last ? NS : 0, i0 = big_last ? 0 : 1; /* index of the large grain, of small grain 0 */
  for (int d = 0; d < 3; d++) pos[3 * ib + d] = 0.0;
  rad[ib] = RB, mat[ib] = m;
  for (int k = 0; k < NS; k++) {
    double n[3];
    normal_of(k, n);
    const double dist = RB + RS - overlap_of(k);
    for (int d = 0; d < 3; d++) pos[3 * (k + i0) + d] = dist * n[d];
    rad[k + i0] = RS, mat[k + i0] = m;
  }
  GR_OK(c, granula_particles_add(ps, NS + 1, pos, NULL, rad, mat, NULL));
  GR_OK(c, granula_particles_step(ps, 1));

  /* the large grain's rows: forward (pairs it owns) and reverse (pairs it is the partner of) */
  const int64_t sb = ps->slot_of_id[ps->rank_id[ib]];
  const int64_t fwd = ps->pfirst[sb + 1] - ps->pfirst[sb], rev = ps->rfirst[sb + 1] - ps->rfirst[sb];
  ck_assert_msg(fwd + rev >= NS && (big_last ? rev : fwd) > 64, "rows of the large grain (added %s): %lld own, %lld reverse",
                big_last ? "last" : "first", (long long)fwd, (long long)rev);

  static double f[3 * (NS + 1)], coord[NS + 1];
  GR_OK(c, granula_particles_get(ps, GRANULA_P_FORCE, 0, NS + 1, f));
  GR_OK(c, granula_particles_get(ps, GRANULA_P_COORDINATION, 0, NS + 1, coord));
  ck_assert_msg(coord[ib] == NS, "large grain: %g contacts", coord[ib]);
  const double estar = E / (2 * (1 - nu * nu)), rstar = RS * RB / (RS + RB);
  double sum[3] = {0, 0, 0}, worst = 0, fbig = 0;
  for (int k = 0; k < NS; k++) {
    const double dl = overlap_of(k);
    const double F = law == GRANULA_CONTACT_HERTZ_MINDLIN ? 4.0 / 3.0 * estar * sqrt(rstar * dl) * dl : kn * dl;
    double n[3];
    normal_of(k, n);
    double err = 0;
    for (int d = 0; d < 3; d++) {
      err += (f[3 * (k + i0) + d] - F * n[d]) * (f[3 * (k + i0) + d] - F * n[d]);
      sum[d] += f[3 * (k + i0) + d];
    }
    worst = fmax(worst, sqrt(err) / F);
    fbig = fbig > F ? fbig : F;
  }
  ck_assert_msg(worst < 1e-8, "law %d, %d threads: worst relative force error %.3e", law, nthreads, worst);
  for (int d = 0; d < 3; d++)
    ck_assert_msg(fabs(f[3 * ib + d] + sum[d]) < 1e-10 * NS * fbig, "law %d: large grain %.6e against -%.6e (axis %d)",
                  law, f[3 * ib + d], sum[d], d);
  granula_particles_destroy(ps);
  granula_ctx_destroy(c);
}

START_TEST(linear_long_row) {
  for (int t = 1; t <= 2; t++)
    for (int last = 0; last < 2; last++) run_case(GRANULA_CONTACT_LINEAR, t, last);
}
END_TEST

START_TEST(hertz_mindlin_long_row) {
  for (int t = 1; t <= 2; t++)
    for (int last = 0; last < 2; last++) run_case(GRANULA_CONTACT_HERTZ_MINDLIN, t, last);
}
END_TEST

Suite *granula_suite_long_rows(void);
Suite *granula_suite_long_rows(void) {
  Suite *s = suite_create("long_rows");
  TCase *t = tcase_create("big_grain");
  tcase_set_timeout(t, 60);
  tcase_add_test(t, linear_long_row);
  tcase_add_test(t, hertz_mindlin_long_row);
  suite_add_tcase(s, t);
  return s;
}
