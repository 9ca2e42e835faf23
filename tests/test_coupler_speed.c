/* The particle engine's drag path with and without the energy bookkeeping
 * (granula_particles_set_energy_tracking).  Off, the kicks skip the work of
 * the drag and external forces (GRANULA_M_EXTERNAL_WORK), the only thing the
 * bookkeeping feeds; the velocity update is the same expression either way,
 * so the trajectories must be bitwise the same, on the one-thread loop, on
 * the two-thread region and in both coupler modes.  On, the energy balance
 * kinetic + potential + elastic + dissipated - external work must still
 * close. */
#include "check_util.h"

#include <stdio.h>
#include <string.h>

enum { NQ = 6 }; /* compared fields */
static const int qfield[NQ] = {GRANULA_P_POSITION, GRANULA_P_VELOCITY, GRANULA_P_OMEGA,
                               GRANULA_P_FORCE,    GRANULA_P_TORQUE,   GRANULA_P_FLUID_FORCE};

static double urand(unsigned long long *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) * (1.0 / 9007199254740992.0);
}

static double meas(granula_particles *ps, int q) {
  double v = 0;
  ck_assert_int_eq(granula_particles_measure(ps, q, &v), GRANULA_OK);
  return v;
}

/* kinetic + potential + elastic + dissipated - external work */
static double balance(granula_particles *ps) {
  return meas(ps, GRANULA_M_KINETIC_TRANSLATIONAL) + meas(ps, GRANULA_M_KINETIC_ROTATIONAL) +
         meas(ps, GRANULA_M_POTENTIAL) + meas(ps, GRANULA_M_ELASTIC) + meas(ps, GRANULA_M_DISSIPATED) -
         meas(ps, GRANULA_M_EXTERNAL_WORK);
}

/* n spheres (r in [0.85, 0.98] mm) dropped in a laterally periodic 16 x 16 mm column onto a floor
 * that slides sideways (its friction does work: the wall-work path), gravity 10 g (the column
 * compacts within the test's 12 ms), linear contacts with
 * friction, rolling resistance and optionally damping (the kernels with predicted velocities) */
static granula_particles *column(granula_ctx *c, int n, int damping) {
  granula_particles *ps;
  int m, w;
  GR_OK(c, granula_particles_create(c, &ps));
  GR_OK(c, granula_particles_add_material(ps, &m));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_DENSITY, 2650));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_KN, 1e4));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_KS, 8e3));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_FRICTION, 0.5));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_BETA, 1.0));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_ETA, 0.1));
  if (damping) GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_DAMPING_NORMAL, 0.3));
  GR_OK(c, granula_particles_set_timestep(ps, 2e-6));
  const double g[3] = {0, 0, -98.1}, lo[3] = {0, 0, 0}, hi[3] = {0.016, 0.016, 1.0}, p0[3] = {0, 0, 0},
               nz[3] = {0, 0, 1}, vw[3] = {0.02, 0, 0};
  const int per[3] = {1, 1, 0};
  GR_OK(c, granula_particles_set_gravity(ps, g));
  GR_OK(c, granula_particles_set_box(ps, lo, hi, per));
  GR_OK(c, granula_particles_add_wall(ps, p0, nz, m, &w));
  GR_OK(c, granula_particles_wall_set_velocity(ps, w, vw));
  /* a lattice, 8 x 8 per layer at 2 mm (gaps 0.04 to 0.3 mm), random velocities: the first
   * collisions within a few hundred steps */
  double *pos = malloc(sizeof(double) * 3 * (size_t)n), *vel = malloc(sizeof(double) * 3 * (size_t)n),
         *rad = malloc(sizeof(double) * (size_t)n);
  int *mat = malloc(sizeof(int) * (size_t)n);
  unsigned long long s = 7;
  for (int i = 0; i < n; i++) {
    const int ix = i % 8, iy = (i / 8) % 8, iz = i / 64;
    rad[i] = 1e-3 * (0.85 + 0.13 * urand(&s));
    pos[3 * i] = 1e-3 + 2e-3 * ix;
    pos[3 * i + 1] = 1e-3 + 2e-3 * iy;
    pos[3 * i + 2] = 1e-3 + 2e-3 * iz;
    for (int d = 0; d < 3; d++) vel[3 * i + d] = 0.5 * (urand(&s) - 0.5);
    mat[i] = m;
  }
  GR_OK(c, granula_particles_add(ps, (size_t)n, pos, vel, rad, mat, NULL));
  free(pos), free(vel), free(rad), free(mat);
  return ps;
}

/* fluid fields as a coupler sets them at an exchange: drag coefficients with a response time
 * m / c from 1e-2 s to 1 s (some particles without drag), an upward drag velocity, and a
 * buoyancy-like external force */
static void set_fluid(granula_ctx *c, granula_particles *ps, int n, int drag, unsigned long long seed) {
  double *cc = malloc(sizeof(double) * (size_t)n), *u = malloc(sizeof(double) * 3 * (size_t)n),
         *f = malloc(sizeof(double) * 3 * (size_t)n), *mass = malloc(sizeof(double) * (size_t)n);
  GR_OK(c, granula_particles_get(ps, GRANULA_P_MASS, 0, (int64_t)n, mass));
  for (int i = 0; i < n; i++) {
    cc[i] = i % 7 == 3 || !drag ? 0.0 : mass[i] / (1e-2 * pow(100.0, urand(&seed)));
    u[3 * i] = 0.01 * (urand(&seed) - 0.5);
    u[3 * i + 1] = 0.01 * (urand(&seed) - 0.5);
    u[3 * i + 2] = 0.05 * urand(&seed);
    f[3 * i] = f[3 * i + 1] = 0.0;
    f[3 * i + 2] = 0.38 * 98.1 * mass[i] * urand(&seed);
  }
  GR_OK(c, granula_particles_set(ps, GRANULA_P_DRAG_COEFF, 0, (int64_t)n, cc));
  GR_OK(c, granula_particles_set(ps, GRANULA_P_DRAG_VELOCITY, 0, (int64_t)n, u));
  GR_OK(c, granula_particles_set(ps, GRANULA_P_EXTERNAL_FORCE, 0, (int64_t)n, f));
  free(cc), free(u), free(f), free(mass);
}

static void same_state(granula_ctx *c, granula_particles *a, granula_particles *b, int n, const char *what) {
  double *sa = malloc(sizeof(double) * 3 * (size_t)n), *sb = malloc(sizeof(double) * 3 * (size_t)n);
  for (int q = 0; q < NQ; q++) {
    GR_OK(c, granula_particles_get(a, qfield[q], 0, (int64_t)n, sa));
    GR_OK(c, granula_particles_get(b, qfield[q], 0, (int64_t)n, sb));
    ck_assert_msg(memcmp(sa, sb, sizeof(double) * 3 * (size_t)n) == 0, "%s: field %d differs", what, qfield[q]);
  }
  free(sa), free(sb);
}

/* a with the bookkeeping on, b off from the start; steps in calls of uneven length (the first
 * step of a call drifts on its own, the others are fused into the previous kick), the fluid
 * fields changed between calls */
static void on_off_run(int threads, int n, int damping, int drag) {
  granula_ctx *c = gr_ctx();
  GR_OK(c, granula_ctx_set_threads(c, threads));
  granula_particles *a = column(c, n, damping), *b = column(c, n, damping);
  GR_OK(c, granula_particles_set_energy_tracking(b, 0));
  const int calls[6] = {1, 37, 1500, 2, 3000, 1460};
  const double e0 = balance(a);
  double wsum = 0.0; /* |work| of the drag and external forces, the scale of the balance */
  double ncont = 0.0; /* contacts seen at the ends of the calls */
  for (int k = 0; k < 6; k++) {
    set_fluid(c, a, n, drag, 100 + (unsigned long long)k);
    set_fluid(c, b, n, drag, 100 + (unsigned long long)k);
    const double w0 = meas(a, GRANULA_M_EXTERNAL_WORK);
    GR_OK(c, granula_particles_step(a, calls[k]));
    GR_OK(c, granula_particles_step(b, calls[k]));
    wsum += fabs(meas(a, GRANULA_M_EXTERNAL_WORK) - w0);
    same_state(c, a, b, n, "on vs off");
    ncont += meas(a, GRANULA_M_CONTACTS);
  }
  /* off: nothing counted */
  ck_assert(meas(b, GRANULA_M_EXTERNAL_WORK) == 0.0);
  ck_assert(meas(b, GRANULA_M_DISSIPATED) == 0.0);
  /* on: the balance closes.  The potential energy released (~1e-4 J here) goes into drag work,
   * friction and springs; the residual is the integrator's energy error at dt / t_contact ~ 0.03
   * (velocity Verlet, O((dt/t_c)^2) per contact, ~1e-3 of the exchanged energy) and rounding.
   * A work term with the wrong sign or a missing factor would leave a residual of order wsum. */
  const double e1 = balance(a);
  fprintf(stderr, "on_off_run(%d, %d, %d, %d): residual %.3e J, work %.3e J, contacts %g, rebuilds %g\n", threads, n,
          damping, drag, e1 - e0, wsum, ncont, meas(a, GRANULA_M_REBUILDS));
  ck_assert(meas(a, GRANULA_M_REBUILDS) >= 2); /* the permutation at a rebuild is covered */
  ck_assert(ncont > n / 4); /* the contact kernels took part */
  ck_assert_msg(wsum > 1e-6, "drag work %g too small for the test to mean anything", wsum);
  ck_assert_msg(fabs(e1 - e0) < 1e-2 * wsum, "energy balance: residual %.3e J, drag and external work %.3e J",
                e1 - e0, wsum);
  /* switched on again, b counts from there (and its trajectory stays the same) */
  GR_OK(c, granula_particles_set_energy_tracking(b, 1));
  const double eb0 = balance(b) - balance(a);
  GR_OK(c, granula_particles_step(a, 300));
  GR_OK(c, granula_particles_step(b, 300));
  same_state(c, a, b, n, "on vs on again");
  ck_assert(meas(b, GRANULA_M_EXTERNAL_WORK) != 0.0);
  /* the two balances differ by what b did not count while off, a constant: the work counted
   * since is the same (to the rounding of sums over a different order after rebuilds) */
  ck_assert_msg(fabs(balance(b) - balance(a) - eb0) < 1e-9 * wsum, "b's balance drifted by %.3e J",
                balance(b) - balance(a) - eb0);
  granula_particles_destroy(a);
  granula_particles_destroy(b);
  granula_ctx_destroy(c);
}

START_TEST(drag_energy_off_same_trajectory) { on_off_run(1, 320, 0, 1); }
END_TEST

START_TEST(drag_energy_off_same_trajectory_damped) { on_off_run(1, 320, 1, 1); }
END_TEST

/* F_ext without drag: the engine's plain kick plus F_ext (fluid mode 1) */
START_TEST(external_force_energy_off_same_trajectory) { on_off_run(1, 320, 0, 0); }
END_TEST

/* 2 threads and more than 2048 particles: the multi-threaded region (kick and next drift fused
 * per worker, spinning barriers) */
START_TEST(drag_energy_off_same_trajectory_threads) { on_off_run(2, 2112, 0, 1); }
END_TEST

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* The work is summed over fixed blocks of slots and the blocks in order: the same value, to the
 * bit, on the one-thread loop and on the two-thread region (whose kick ranges move at run time),
 * with drag, F_ext and a sliding floor; and a step that fails leaves no trace in it. */
START_TEST(drag_work_same_for_threads) {
  const int n = 2112;
  granula_ctx *c1 = gr_ctx(), *c2 = gr_ctx();
  GR_OK(c1, granula_ctx_set_threads(c1, 1));
  GR_OK(c2, granula_ctx_set_threads(c2, 2));
  granula_particles *a = column(c1, n, 0), *b = column(c2, n, 0);
  const int calls[5] = {1, 37, 400, 2, 600};
  for (int k = 0; k < 5; k++) {
    set_fluid(c1, a, n, 1, 300 + (unsigned long long)k);
    set_fluid(c2, b, n, 1, 300 + (unsigned long long)k);
    GR_OK(c1, granula_particles_step(a, calls[k]));
    GR_OK(c2, granula_particles_step(b, calls[k]));
    same_state(c1, a, b, n, "1 vs 2 threads");
    const double wa = meas(a, GRANULA_M_EXTERNAL_WORK), wb = meas(b, GRANULA_M_EXTERNAL_WORK);
    ck_assert_msg(same_bits(wa, wb), "external work %.17g (1 thread) vs %.17g (2 threads)", wa, wb);
    ck_assert(wa != 0.0);
    ck_assert(same_bits(meas(a, GRANULA_M_DISSIPATED), meas(b, GRANULA_M_DISSIPATED)));
  }
  /* a step that fails (one particle pushed off by an absurd external force: it leaves the
   * neighbour skin in one step) changes nothing; after the force is repaired b goes on (its
   * list was rebuilt at the failed attempt, a's was not: the force sums run in another order,
   * so from here a and b differ from the last bits on, amplified by the collisions: 2.3e-8 of
   * the work after 100 steps, on main as on this engine; 1e-6 allows for that.  Work of the
   * failed attempt left in the sum would be of order 1e250 * v: the bitwise check right after
   * it) */
  const double w0 = meas(b, GRANULA_M_EXTERNAL_WORK), s0 = meas(b, GRANULA_M_STEP);
  double f[3];
  GR_OK(c2, granula_particles_get(b, GRANULA_P_EXTERNAL_FORCE, 5, 1, f));
  const double fbig[3] = {0.0, 0.0, 1e250};
  GR_OK(c2, granula_particles_set(b, GRANULA_P_EXTERNAL_FORCE, 5, 1, fbig));
  ck_assert_int_eq(granula_particles_step(b, 3), GRANULA_E_UNSTABLE);
  ck_assert(same_bits(meas(b, GRANULA_M_EXTERNAL_WORK), w0));
  ck_assert(meas(b, GRANULA_M_STEP) == s0);
  GR_OK(c2, granula_particles_set(b, GRANULA_P_EXTERNAL_FORCE, 5, 1, f));
  GR_OK(c1, granula_particles_step(a, 100));
  GR_OK(c2, granula_particles_step(b, 100));
  const double wa = meas(a, GRANULA_M_EXTERNAL_WORK), wb = meas(b, GRANULA_M_EXTERNAL_WORK);
  ck_assert_msg(fabs(wa - wb) < 1e-6 * fabs(wa), "after the failed step: work %.17g vs %.17g", wa, wb);
  granula_particles_destroy(a);
  granula_particles_destroy(b);
  granula_ctx_destroy(c1);
  granula_ctx_destroy(c2);
}
END_TEST

/* ------------------------------------------------------------ coupled */

typedef struct {
  granula_ctx *ctx;
  granula_particles *ps;
  granula_grid *g;
  granula_coupler *c;
} cscene;

/* 200 spheres settling in water in a 10 x 10 x 100 mm prism on 2 x 2 x 10 cells */
static void settle_scene(cscene *s, int mode, int energy) {
  memset(s, 0, sizeof *s);
  s->ctx = gr_ctx();
  granula_ctx *c = s->ctx;
  int m, w;
  const double lo[3] = {0, 0, 0}, hi[3] = {0.01, 0.01, 0.1}, g[3] = {0, 0, -9.81}, p0[3] = {0, 0, 0},
               nz[3] = {0, 0, 1}, top[3] = {0, 0, 0};
  const int per[3] = {1, 1, 0};
  GR_OK(c, granula_particles_create(c, &s->ps));
  GR_OK(c, granula_particles_add_material(s->ps, &m));
  GR_OK(c, granula_particles_set_material(s->ps, m, GRANULA_MAT_DENSITY, 2650));
  GR_OK(c, granula_particles_set_material(s->ps, m, GRANULA_MAT_KN, 1e4));
  GR_OK(c, granula_particles_set_material(s->ps, m, GRANULA_MAT_FRICTION, 0.5));
  GR_OK(c, granula_particles_set_timestep(s->ps, 2e-6));
  GR_OK(c, granula_particles_set_gravity(s->ps, g));
  GR_OK(c, granula_particles_set_box(s->ps, lo, hi, per));
  GR_OK(c, granula_particles_add_wall(s->ps, p0, nz, m, &w));
  double pos[3 * 200], rad[200];
  int mat[200];
  unsigned long long r = 11;
  for (int i = 0; i < 200; i++) {
    rad[i] = 0.5e-3 * (0.9 + 0.2 * urand(&r));
    pos[3 * i] = 1.25e-3 + 2.5e-3 * (i % 4);
    pos[3 * i + 1] = 1.25e-3 + 2.5e-3 * ((i / 4) % 4);
    pos[3 * i + 2] = 2e-3 + 2.5e-3 * (i / 16) + 1e-4 * urand(&r);
    mat[i] = m;
  }
  GR_OK(c, granula_particles_add(s->ps, 200, pos, NULL, rad, mat, NULL));
  GR_OK(c, granula_particles_set_energy_tracking(s->ps, energy));
  const int64_t n[3] = {2, 2, 10};
  GR_OK(c, granula_grid_create(c, n, lo, hi, &s->g));
  GR_OK(c, granula_grid_set_fluid(s->g, 1000, 1e-3));
  GR_OK(c, granula_grid_set_gravity(s->g, g));
  for (int f = 0; f < 4; f++) GR_OK(c, granula_grid_set_bc(s->g, f, GRANULA_BC_PERIODIC, NULL));
  GR_OK(c, granula_grid_set_bc(s->g, 5, GRANULA_BC_PRESSURE, top));
  GR_OK(c, granula_coupler_create(c, s->ps, s->g, &s->c));
  GR_OK(c, granula_coupler_set_substeps(s->c, 10));
  GR_OK(c, granula_coupler_set_mode(s->c, mode));
}

static void cscene_free(cscene *s) {
  granula_coupler_destroy(s->c);
  granula_grid_destroy(s->g);
  granula_particles_destroy(s->ps);
  granula_ctx_destroy(s->ctx);
}

START_TEST(coupled_energy_off_same_trajectory) {
  for (int mode = GRANULA_COUPLE_SEQUENTIAL; mode <= GRANULA_COUPLE_CONCURRENT; mode++) {
    cscene a, b;
    settle_scene(&a, mode, 1);
    settle_scene(&b, mode, 0);
    const double e0 = balance(a.ps);
    for (int k = 0; k < 3; k++) { /* 150 exchanges in calls of 50: the pipeline across calls */
      GR_OK(a.ctx, granula_coupler_step(a.c, 50));
      GR_OK(b.ctx, granula_coupler_step(b.c, 50));
      same_state(a.ctx, a.ps, b.ps, 200, mode == GRANULA_COUPLE_SEQUENTIAL ? "sequential" : "concurrent");
    }
    static double ga[3 * 40], gb[3 * 40];
    GR_OK(a.ctx, granula_grid_get(a.g, GRANULA_G_VELOCITY, ga));
    GR_OK(b.ctx, granula_grid_get(b.g, GRANULA_G_VELOCITY, gb));
    ck_assert(memcmp(ga, gb, sizeof ga) == 0);
    GR_OK(a.ctx, granula_grid_get(a.g, GRANULA_G_PRESSURE, ga));
    GR_OK(b.ctx, granula_grid_get(b.g, GRANULA_G_PRESSURE, gb));
    ck_assert(memcmp(ga, gb, 40 * sizeof(double)) == 0);
    /* with the bookkeeping on, the particle-side balance closes: the potential energy released
     * went into drag and buoyancy work (counted as external work), friction and springs; 1e-2
     * as in the uncoupled runs above */
    const double wext = meas(a.ps, GRANULA_M_EXTERNAL_WORK), e1 = balance(a.ps);
    ck_assert_msg(wext < 0, "the fluid took energy from the grains: %g", wext);
    ck_assert_msg(fabs(e1 - e0) < 1e-2 * fabs(wext), "coupled balance: residual %.3e J of %.3e", e1 - e0, wext);
    ck_assert(meas(b.ps, GRANULA_M_EXTERNAL_WORK) == 0.0);
    cscene_free(&a);
    cscene_free(&b);
  }
}
END_TEST

Suite *granula_suite_coupler_speed(void);
Suite *granula_suite_coupler_speed(void) {
  Suite *s = suite_create("coupler_speed");
  TCase *t = tcase_create("energy_tracking");
  tcase_set_timeout(t, 240);
  tcase_add_test(t, drag_energy_off_same_trajectory);
  tcase_add_test(t, drag_energy_off_same_trajectory_damped);
  tcase_add_test(t, external_force_energy_off_same_trajectory);
  tcase_add_test(t, drag_energy_off_same_trajectory_threads);
  tcase_add_test(t, drag_work_same_for_threads);
  tcase_add_test(t, coupled_energy_off_same_trajectory);
  suite_add_tcase(s, t);
  return s;
}
