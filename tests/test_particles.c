/* The DEM engine's mechanics: handle, ids and ranks, every error path,
 * allocator fault injection, determinism across thread counts, periodic
 * contacts, walls, history carry-over, instability detection, energy
 * bookkeeping, exact drag.  (Contact-law physics against analytic results
 * lives in test_dem_physics.c.) */
#include "check_util.h"
#include "particles/particles_internal.h"

#include <stdint.h>
#include <string.h>

#define PI 3.14159265358979323846

static granula_particles *new_ps(granula_ctx *c, int *mat) {
  granula_particles *ps = NULL;
  GR_OK(c, granula_particles_create(c, &ps));
  GR_OK(c, granula_particles_add_material(ps, mat));
  GR_OK(c, granula_particles_set_timestep(ps, 1e-7));
  return ps;
}

static double measure(granula_particles *ps, int q) {
  double v[3] = {0, 0, 0};
  ck_assert_int_eq(granula_particles_measure(ps, q, v), GRANULA_OK);
  return v[0];
}

/* Deterministic pseudo-random numbers in [0, 1). */
static double rnd(uint64_t *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) * (1.0 / 9007199254740992.0);
}

/* A small granular scene: n spheres on a jittered lattice in a box with
 * walls at x = 0, x = L, z = 0 and y periodic, with gravity, friction,
 * rolling resistance and damping: exercises every code path. */
static granula_particles *scene(granula_ctx *c, int n, int rolling, int damping, int64_t *ids) {
  int m;
  granula_particles *ps = new_ps(c, &m);
  double L = 0.012;
  double lo[3] = {0, 0, 0}, hi[3] = {L, L, 1.0};
  int per[3] = {0, 1, 0};
  GR_OK(c, granula_particles_set_box(ps, lo, hi, per));
  double g[3] = {0, 0, -981};
  GR_OK(c, granula_particles_set_gravity(ps, g));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_BETA, 1.0));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_ETA, rolling ? 0.1 : 0.0));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_DAMPING_NORMAL, damping ? 0.2 : 0.0));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_DAMPING_TANGENTIAL, damping ? 0.1 : 0.0));
  int w;
  double p0[3] = {0, 0, 0}, nx[3] = {1, 0, 0}, p1[3] = {L, 0, 0}, mx[3] = {-1, 0, 0}, nz[3] = {0, 0, 1};
  GR_OK(c, granula_particles_add_wall(ps, p0, nx, m, &w));
  GR_OK(c, granula_particles_add_wall(ps, p1, mx, m, &w));
  GR_OK(c, granula_particles_add_wall(ps, p0, nz, m, &w));
  double *pos = malloc((size_t)n * 3 * sizeof(double)), *vel = malloc((size_t)n * 3 * sizeof(double));
  double *rad = malloc((size_t)n * sizeof(double));
  int *mat = malloc((size_t)n * sizeof(int));
  uint64_t s = 7;
  int side = 5;
  for (int i = 0; i < n; i++) {
    int a = i % side, b = (i / side) % side, k = i / (side * side);
    pos[3 * i] = 0.0012 + a * 0.0023 + 1e-5 * rnd(&s);
    pos[3 * i + 1] = 0.0012 + b * 0.0023 + 1e-5 * rnd(&s);
    pos[3 * i + 2] = 0.0011 + k * 0.00215;
    for (int d = 0; d < 3; d++) vel[3 * i + d] = 0.4 * (rnd(&s) - 0.5);
    rad[i] = 0.001 * (0.9 + 0.1 * rnd(&s));
    mat[i] = m;
  }
  GR_OK(c, granula_particles_add(ps, (size_t)n, pos, vel, rad, mat, ids));
  free(pos);
  free(vel);
  free(rad);
  free(mat);
  return ps;
}

/* ------------------------------------------------------------------ basics */

START_TEST(ids_ranks_remove) {
  granula_ctx *c = gr_ctx();
  int m;
  granula_particles *ps = new_ps(c, &m);
  double pos[9] = {0, 0, 0, 0.01, 0, 0, 0.02, 0, 0}, r[3] = {1e-3, 2e-3, 3e-3};
  int mat[3] = {m, m, m};
  int64_t ids[3];
  GR_OK(c, granula_particles_add(ps, 3, pos, NULL, r, mat, ids));
  ck_assert_int_eq(ids[0], 0);
  ck_assert_int_eq(ids[2], 2);
  GR_OK(c, granula_particles_step(ps, 3)); /* the engine re-sorts storage */
  int64_t rm = 1;
  GR_OK(c, granula_particles_remove(ps, 1, &rm));
  double pnew[3] = {0.05, 0, 0};
  GR_OK(c, granula_particles_add(ps, 1, pnew, NULL, r, mat, ids));
  ck_assert_int_eq(ids[0], 3); /* never reused */
  int64_t n, got[3];
  GR_OK(c, granula_particles_count(ps, &n));
  ck_assert_int_eq(n, 3);
  GR_OK(c, granula_particles_get_ids(ps, 0, 3, got));
  ck_assert_int_eq(got[0], 0);
  ck_assert_int_eq(got[1], 2);
  ck_assert_int_eq(got[2], 3);
  double rr[3], mass[3];
  GR_OK(c, granula_particles_get(ps, GRANULA_P_RADIUS, 0, 3, rr));
  ck_assert(rr[0] == 1e-3 && rr[1] == 3e-3 && rr[2] == 1e-3);
  GR_OK(c, granula_particles_get(ps, GRANULA_P_MASS, 1, 1, mass));
  ck_assert(fabs(mass[0] - 2650 * 4.0 / 3.0 * PI * 27e-9) < 1e-12 * mass[0]);
  /* set / get in rank order */
  double v[9] = {1, 2, 3, 4, 5, 6, 7, 8, 9}, back[9];
  GR_OK(c, granula_particles_set(ps, GRANULA_P_VELOCITY, 0, 3, v));
  GR_OK(c, granula_particles_get(ps, GRANULA_P_VELOCITY, 0, 3, back));
  ck_assert(memcmp(v, back, sizeof v) == 0);
  GR_OK(c, granula_particles_get(ps, GRANULA_P_VELOCITY, 2, 1, back));
  ck_assert(back[0] == 7 && back[2] == 9);
  /* fixed particles keep zero velocity and never move */
  int64_t fid = 2;
  GR_OK(c, granula_particles_set_fixed(ps, 1, &fid, 1));
  double fx[3], fl;
  GR_OK(c, granula_particles_get(ps, GRANULA_P_POSITION, 1, 1, fx));
  GR_OK(c, granula_particles_step(ps, 10));
  GR_OK(c, granula_particles_get(ps, GRANULA_P_POSITION, 1, 1, back));
  ck_assert(memcmp(fx, back, 3 * sizeof(double)) == 0);
  GR_OK(c, granula_particles_get(ps, GRANULA_P_FIXED, 1, 1, &fl));
  ck_assert(fl == 1.0);
  GR_OK(c, granula_particles_destroy(ps));
  GR_OK(c, granula_ctx_destroy(c));
}
END_TEST

START_TEST(error_paths) {
  granula_ctx *c = gr_ctx();
  granula_particles *ps = NULL;
  double v3[3] = {0, 0, 0}, d1 = 1e-3, out[16];
  int64_t id0 = 0, n;
  int m = 0, w, per[3] = {0, 0, 0};
  /* NULL handles */
  ck_assert_int_eq(granula_particles_create(NULL, &ps), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_create(c, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_destroy(NULL), GRANULA_OK);
  ck_assert_int_eq(granula_particles_set_timestep(NULL, 1), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_step(NULL, 1), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_count(NULL, &n), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_measure(NULL, GRANULA_M_TIME, out), GRANULA_E_INVALID);
  GR_OK(c, granula_particles_create(c, &ps));
  /* step before dt */
  ck_assert_int_eq(granula_particles_step(ps, 1), GRANULA_E_STATE);
  ck_assert_int_eq(granula_particles_set_timestep(ps, 0), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set_timestep(ps, NAN), GRANULA_E_INVALID);
  GR_OK(c, granula_particles_set_timestep(ps, 1e-7));
  ck_assert_int_eq(granula_particles_step(ps, -1), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set_gravity(ps, NULL), GRANULA_E_INVALID);
  double bad3[3] = {0, INFINITY, 0};
  ck_assert_int_eq(granula_particles_set_gravity(ps, bad3), GRANULA_E_INVALID);
  double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1}, hi_bad[3] = {1, 0, 1};
  ck_assert_int_eq(granula_particles_set_box(ps, lo, hi_bad, per), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set_box(ps, lo, hi, NULL), GRANULA_E_INVALID);
  int per_bad[3] = {0, 2, 0};
  ck_assert_int_eq(granula_particles_set_box(ps, lo, hi, per_bad), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set_skin(ps, -1), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set_contact_law(ps, 7), GRANULA_E_INVALID);
  /* materials */
  ck_assert_int_eq(granula_particles_add_material(ps, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set_material(ps, 0, GRANULA_MAT_KN, 1), GRANULA_E_NOTFOUND);
  GR_OK(c, granula_particles_add_material(ps, &m));
  ck_assert_int_eq(granula_particles_set_material(ps, m, 0, 1), GRANULA_E_NOTFOUND);
  ck_assert_int_eq(granula_particles_set_material(ps, m, 99, 1), GRANULA_E_NOTFOUND);
  ck_assert_int_eq(granula_particles_set_material(ps, m, GRANULA_MAT_KN, -1), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set_material(ps, m, GRANULA_MAT_DAMPING_NORMAL, 1.0), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set_material(ps, m, GRANULA_MAT_POISSON, 0.5), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_get_material(ps, m, GRANULA_MAT_KN, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_get_material(ps, 5, GRANULA_MAT_KN, out), GRANULA_E_NOTFOUND);
  ck_assert_int_eq(granula_particles_get_material(ps, m, 42, out), GRANULA_E_NOTFOUND);
  ck_assert_int_eq(granula_particles_set_pair(ps, m, 3, GRANULA_MAT_KN, 1), GRANULA_E_NOTFOUND);
  ck_assert_int_eq(granula_particles_set_pair(ps, m, m, 0, 1), GRANULA_E_NOTFOUND);
  ck_assert_int_eq(granula_particles_set_pair(ps, m, m, GRANULA_MAT_DENSITY, 1), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set_pair(ps, m, m, GRANULA_MAT_FRICTION, -1), GRANULA_E_INVALID);
  /* particles */
  double pos[3] = {0.5, 0.5, 0.5}, r0 = 0, rn = NAN;
  int mbad = 4;
  ck_assert_int_eq(granula_particles_add(ps, 1, NULL, NULL, &d1, &m, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_add(ps, 1, pos, NULL, &r0, &m, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_add(ps, 1, pos, NULL, &rn, &m, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_add(ps, 1, pos, NULL, &d1, &mbad, NULL), GRANULA_E_NOTFOUND);
  ck_assert_int_eq(granula_particles_add(ps, 1, bad3, NULL, &d1, &m, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_add(ps, 1, pos, bad3, &d1, &m, NULL), GRANULA_E_INVALID);
  GR_OK(c, granula_particles_count(ps, &n));
  ck_assert_int_eq(n, 0); /* failed calls changed nothing */
  GR_OK(c, granula_particles_add(ps, 1, pos, NULL, &d1, &m, &id0));
  int64_t idbad = 5;
  ck_assert_int_eq(granula_particles_remove(ps, 1, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_remove(ps, 1, &idbad), GRANULA_E_NOTFOUND);
  ck_assert_int_eq(granula_particles_set_fixed(ps, 1, &idbad, 1), GRANULA_E_NOTFOUND);
  ck_assert_int_eq(granula_particles_set_fixed(ps, 1, NULL, 1), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_count(ps, NULL), GRANULA_E_INVALID);
  /* fields */
  ck_assert_int_eq(granula_particles_get(ps, 99, 0, 1, out), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_get(ps, GRANULA_P_POSITION, 0, 2, out), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_get(ps, GRANULA_P_POSITION, -1, 1, out), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_get(ps, GRANULA_P_POSITION, 0, 1, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set(ps, GRANULA_P_FORCE, 0, 1, v3), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set(ps, GRANULA_P_MASS, 0, 1, v3), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set(ps, GRANULA_P_VELOCITY, 0, 1, bad3), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set(ps, GRANULA_P_RADIUS, 0, 1, &r0), GRANULA_E_INVALID);
  double mneg = -1, m7 = 7;
  ck_assert_int_eq(granula_particles_set(ps, GRANULA_P_DRAG_COEFF, 0, 1, &mneg), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set(ps, GRANULA_P_MATERIAL, 0, 1, &m7), GRANULA_E_NOTFOUND);
  int64_t idbuf[4];
  ck_assert_int_eq(granula_particles_get_ids(ps, 0, 2, idbuf), GRANULA_E_INVALID);
  /* walls */
  double nz[3] = {0, 0, 1}, n0[3] = {0, 0, 0};
  ck_assert_int_eq(granula_particles_add_wall(ps, lo, n0, m, &w), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_add_wall(ps, lo, nz, 9, &w), GRANULA_E_NOTFOUND);
  ck_assert_int_eq(granula_particles_add_wall(ps, NULL, nz, m, &w), GRANULA_E_INVALID);
  GR_OK(c, granula_particles_add_wall(ps, lo, nz, m, &w));
  ck_assert_int_eq(granula_particles_wall_set_velocity(ps, w + 1, v3), GRANULA_E_NOTFOUND);
  ck_assert_int_eq(granula_particles_wall_set_velocity(ps, w, bad3), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_wall_force(ps, w, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_wall_force(ps, -1, out), GRANULA_E_NOTFOUND);
  GR_OK(c, granula_particles_wall_remove(ps, w));
  ck_assert_int_eq(granula_particles_wall_remove(ps, w), GRANULA_E_NOTFOUND);
  ck_assert_int_eq(granula_particles_wall_force(ps, w, out), GRANULA_E_NOTFOUND);
  /* measures and contacts */
  ck_assert_int_eq(granula_particles_measure(ps, 999, out), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_measure(ps, GRANULA_M_TIME, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_get_contacts(ps, 0, 1, NULL, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_get_contacts(ps, -1, 0, NULL, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_critical_timestep(ps, NULL), GRANULA_E_INVALID);
  /* dt above the critical step is refused */
  double dtc;
  GR_OK(c, granula_particles_critical_timestep(ps, &dtc));
  ck_assert(fabs(dtc - sqrt(2650 * 4.0 / 3.0 * PI * 1e-9 / 3e7)) < 1e-12 * dtc);
  GR_OK(c, granula_particles_set_timestep(ps, 1.01 * dtc));
  ck_assert_int_eq(granula_particles_step(ps, 1), GRANULA_E_UNSTABLE);
  char msg[512];
  granula_ctx_last_error(c, msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "critical"));
  ck_assert(measure(ps, GRANULA_M_STEP) == 0);
  /* periodic axis shorter than two interaction ranges */
  GR_OK(c, granula_particles_set_timestep(ps, 1e-7));
  double hi_small[3] = {1, 0.004, 1}; /* < 2 (2 R + skin) = 4.4 mm */
  int per_y[3] = {0, 1, 0};
  GR_OK(c, granula_particles_set_box(ps, lo, hi_small, per_y));
  ck_assert_int_eq(granula_particles_step(ps, 1), GRANULA_E_INVALID);
  /* a borrowing coupler blocks destruction */
  granula__particles_use(ps, 1);
  ck_assert_int_eq(granula_particles_destroy(ps), GRANULA_E_STATE);
  granula__particles_use(ps, -1);
  GR_OK(c, granula_particles_destroy(ps));
  GR_OK(c, granula_ctx_destroy(c));
}
END_TEST

/* ------------------------------------------------------------------ fault injection */

static int faulty_run(gr_fail_alloc *a) {
  granula_ctx *c = NULL;
  int st = granula_ctx_create(gr_fail_alloc_fn, a, &c);
  if (st) return st;
  granula_particles *ps = NULL;
  int m = 0, w;
  int64_t ids[8];
  double pos[24], r[8], lo[3] = {0, 0, 0}, hi[3] = {0.02, 0.02, 0.02}, nz[3] = {0, 0, 1};
  int mat[8], per[3] = {1, 1, 0};
  for (int i = 0; i < 8; i++) {
    pos[3 * i] = 0.001 + 0.00205 * (i % 4);
    pos[3 * i + 1] = 0.0005 + 0.0025 * (i / 4);
    pos[3 * i + 2] = 0.001 - 1e-9; /* resting on the floor wall */
    r[i] = 0.001;
    mat[i] = 0;
  }
  st = granula_particles_create(c, &ps);
  if (!st) st = granula_particles_add_material(ps, &m);
  if (!st) st = granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_BETA, 1.0);
  if (!st) st = granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_ETA, 0.1);
  if (!st) st = granula_particles_set_timestep(ps, 1e-7);
  double g[3] = {0, 0, -981};
  if (!st) st = granula_particles_set_gravity(ps, g);
  if (!st) st = granula_particles_set_box(ps, lo, hi, per);
  if (!st) st = granula_particles_add(ps, 8, pos, NULL, r, mat, ids);
  if (!st) st = granula_particles_add_wall(ps, lo, nz, m, &w);
  if (!st) st = granula_particles_step(ps, 5);
  if (!st) st = granula_particles_remove(ps, 1, &ids[3]);
  if (!st) st = granula_particles_step(ps, 5);
  double buf[GRANULA_CONTACT_DATA * 16];
  double ncont = 0;
  if (!st) st = granula_particles_measure(ps, GRANULA_M_CONTACTS, &ncont);
  if (!st && ncont > 0) st = granula_particles_get_contacts(ps, 0, 1, NULL, buf);
  if (st && ps) {
    /* the handle is still usable once memory is back */
    char msg[256];
    granula_ctx_last_error(c, msg, sizeof msg);
    ck_assert_msg(st == GRANULA_E_NOMEM, "budget %ld: %s", a->budget, msg);
    a->budget = -1;
    int64_t nn;
    GR_OK(c, granula_particles_count(ps, &nn));
    double dm;
    if (granula_particles_get_material(ps, 0, GRANULA_MAT_KN, &dm) != GRANULA_OK) GR_OK(c, granula_particles_add_material(ps, &m));
    GR_OK(c, granula_particles_set_timestep(ps, 1e-7));
    double pfree[3] = {0.019, 0.019, 0.01};
    GR_OK(c, granula_particles_add(ps, 1, pfree, NULL, r, mat, NULL));
    GR_OK(c, granula_particles_step(ps, 3));
  }
  granula_particles_destroy(ps);
  granula_ctx_destroy(c);
  return st;
}

START_TEST(fault_injection) {
  int successes = 0;
  for (long k = 0; k < 400 && !successes; k++) {
    gr_fail_alloc a = {k, 0, 0};
    int st = faulty_run(&a);
    ck_assert_msg(st == GRANULA_OK || st == GRANULA_E_NOMEM, "k = %ld: status %s", k, granula_status_name(st));
    ck_assert_msg(a.live == 0, "k = %ld: %ld blocks leaked", k, a.live);
    if (st == GRANULA_OK) successes = 1;
  }
  ck_assert_msg(successes, "no budget below 400 allocations let the scene run");
}
END_TEST

/* Steady-state stepping allocates nothing. */
START_TEST(steady_state_no_alloc) {
  gr_fail_alloc a = {-1, 0, 0};
  granula_ctx *c;
  ck_assert_int_eq(granula_ctx_create(gr_fail_alloc_fn, &a, &c), GRANULA_OK);
  granula_particles *ps = scene(c, 100, 1, 1, NULL);
  GR_OK(c, granula_particles_step(ps, 10000)); /* the bed settles; buffers reach their size */
  long before = a.count;
  GR_OK(c, granula_particles_step(ps, 3000));
  double rb = measure(ps, GRANULA_M_REBUILDS);
  ck_assert_msg(a.count == before, "%ld allocations in 3000 steady steps (%g rebuilds so far)", a.count - before, rb);
  granula_particles_destroy(ps);
  granula_ctx_destroy(c);
  ck_assert_int_eq(a.live, 0);
}
END_TEST

/* ------------------------------------------------------------------ determinism */

static void run_threads(int threads, int np, double *x, double *v, int nsteps) {
  granula_ctx *c = gr_ctx();
  GR_OK(c, granula_ctx_set_threads(c, threads));
  granula_particles *ps = scene(c, np, 1, 1, NULL);
  GR_OK(c, granula_particles_step(ps, nsteps));
  int64_t n;
  GR_OK(c, granula_particles_count(ps, &n));
  GR_OK(c, granula_particles_get(ps, GRANULA_P_POSITION, 0, n, x));
  GR_OK(c, granula_particles_get(ps, GRANULA_P_OMEGA, 0, n, v));
  x[3 * n] = measure(ps, GRANULA_M_DISSIPATED);
  x[3 * n + 1] = measure(ps, GRANULA_M_ELASTIC);
  ck_assert(measure(ps, GRANULA_M_REBUILDS) > 1);
  granula_particles_destroy(ps);
  granula_ctx_destroy(c);
}

START_TEST(threads_bitwise) {
  static double x1[302], x2[302], w1[300], w2[300];
  run_threads(1, 100, x1, w1, 4000); /* small: per-pass hand-off to the pool */
  run_threads(2, 100, x2, w2, 4000);
  ck_assert(memcmp(x1, x2, sizeof x1) == 0);
  ck_assert(memcmp(w1, w2, sizeof w1) == 0);
  ck_assert(x1[300] > 0); /* something dissipated: the scene did collide */
  /* large enough for the persistent parallel region, with rebuilds inside */
  static double y1[3 * 2500 + 2], y2[3 * 2500 + 2], u1[3 * 2500], u2[3 * 2500];
  run_threads(1, 2500, y1, u1, 1500);
  run_threads(2, 2500, y2, u2, 1500);
  ck_assert(memcmp(y1, y2, sizeof y1) == 0);
  ck_assert(memcmp(u1, u2, sizeof u1) == 0);
}
END_TEST

/* ------------------------------------------------------------------ contacts */

/* Two spheres pressed together: contact data and ordering. */
START_TEST(contacts_accessor) {
  granula_ctx *c = gr_ctx();
  int m;
  granula_particles *ps = new_ps(c, &m);
  double pos[9] = {0.0, 0, 0, 0.00199, 0, 0, 0.1, 0, 0}, r[3] = {1e-3, 1e-3, 1e-3};
  int mat[3] = {m, m, m};
  GR_OK(c, granula_particles_add(ps, 3, pos, NULL, r, mat, NULL));
  int w;
  double pw[3] = {-0.00099, 0, 0}, nz[3] = {1, 0, 0}; /* touches particle 0 only */
  GR_OK(c, granula_particles_add_wall(ps, pw, nz, m, &w));
  ck_assert(measure(ps, GRANULA_M_CONTACTS) == 2);
  ck_assert(fabs(measure(ps, GRANULA_M_COORDINATION) - 3.0 / 3.0) < 1e-15);
  int64_t ids[4];
  double d[2 * GRANULA_CONTACT_DATA];
  GR_OK(c, granula_particles_get_contacts(ps, 0, 2, ids, d));
  ck_assert_int_eq(ids[0], 0);
  ck_assert_int_eq(ids[1], 1);
  ck_assert_int_eq(ids[2], 0);
  ck_assert_int_eq(ids[3], -1 - w);
  /* normal force on 0 from 1: -K_n delta x (Eq. 3.3), delta = 1e-5 m */
  ck_assert(fabs(d[6] + 3e7 * 1e-5) < 1e-6 * 3e7 * 1e-5);
  ck_assert(fabs(d[3] - 0.00199) < 1e-15); /* branch vector 0 -> 1 */
  ck_assert(fabs(d[0] - (0.001 - 0.5e-5)) < 1e-15);
  /* the wall pushes 0 along +x by K_n * 1e-5 */
  ck_assert(fabs(d[GRANULA_CONTACT_DATA + 6] - 3e7 * 1e-5) < 1e-6 * 300);
  ck_assert(fabs(d[GRANULA_CONTACT_DATA + 3] + 0.00099) < 1e-15);
  /* elastic energy: two normal springs of 1/2 K delta^2 */
  ck_assert(fabs(measure(ps, GRANULA_M_ELASTIC) - 2 * 0.5 * 3e7 * 1e-10) < 1e-9 * 3e-3);
  double coord[3];
  GR_OK(c, granula_particles_get(ps, GRANULA_P_COORDINATION, 0, 3, coord));
  ck_assert(coord[0] == 2 && coord[1] == 1 && coord[2] == 0);
  ck_assert_int_eq(granula_particles_get_contacts(ps, 1, 2, ids, d), GRANULA_E_INVALID);
  granula_particles_destroy(ps);
  granula_ctx_destroy(c);
}
END_TEST

/* A sliding contact across a periodic face behaves exactly like the same
 * contact in the middle of the box (tolerance: round-off of the shifted
 * coordinates, 1e-9 relative), and its history survives the wrap. */
static void periodic_pair(double y0, double out[6]) {
  granula_ctx *c = gr_ctx();
  int m;
  granula_particles *ps = new_ps(c, &m);
  double lo[3] = {-0.02, 0, -0.02}, hi[3] = {0.02, 0.02, 0.02};
  int per[3] = {0, 1, 0};
  GR_OK(c, granula_particles_set_box(ps, lo, hi, per));
  /* 1 above 0 along y, overlapping by 1e-6, sliding along x */
  double pos[6] = {0, y0, 0, 0, y0 + 0.002, 0}, vel[6] = {0.05, 0.3, 0, -0.05, -0.3, 0}, r[2] = {1e-3, 1e-3};
  for (int i = 0; i < 2; i++)
    if (pos[3 * i + 1] >= 0.02) pos[3 * i + 1] -= 0.02;
  int mat[2] = {m, m};
  GR_OK(c, granula_particles_add(ps, 2, pos, vel, r, mat, NULL));
  GR_OK(c, granula_particles_step(ps, 6));
  ck_assert(measure(ps, GRANULA_M_CONTACTS) == 1); /* the collision lasts ~14 steps */
  GR_OK(c, granula_particles_step(ps, 200));
  double v[6], w[6];
  GR_OK(c, granula_particles_get(ps, GRANULA_P_VELOCITY, 0, 2, v));
  GR_OK(c, granula_particles_get(ps, GRANULA_P_OMEGA, 0, 2, w));
  out[0] = v[0];
  out[1] = v[1];
  out[2] = w[2];
  out[3] = v[4];
  out[4] = measure(ps, GRANULA_M_DISSIPATED);
  out[5] = measure(ps, GRANULA_M_KINETIC_ROTATIONAL);
  granula_particles_destroy(ps);
  granula_ctx_destroy(c);
}

START_TEST(periodic_contact_across_face) {
  double mid[6], face[6];
  periodic_pair(0.009, mid);
  periodic_pair(0.019, face); /* the contact spans y = 0.02 == 0 */
  ck_assert(mid[1] < 0);      /* bounced */
  ck_assert(mid[4] > 0);      /* friction worked */
  for (int k = 0; k < 6; k++) ck_assert_msg(fabs(face[k] - mid[k]) <= 1e-9 * fabs(mid[k]) + 1e-15, "%d: %g vs %g", k, face[k], mid[k]);
}
END_TEST

/* Contact history keyed by ids: a sphere S resting on a fixed sphere F,
 * held by friction and rolling resistance against a small horizontal push;
 * removing an unrelated particle mid-run (storage is compacted and
 * re-sorted, the list rebuilt) leaves S's trajectory bitwise unchanged. */
static void history_run(int remove_other, double out[7]) {
  granula_ctx *c = gr_ctx();
  int m;
  granula_particles *ps = new_ps(c, &m);
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_BETA, 1.0));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_ETA, 0.1));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_DAMPING_NORMAL, 0.3));
  GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_DAMPING_TANGENTIAL, 0.3));
  double g[3] = {0, 0, -981};
  GR_OK(c, granula_particles_set_gravity(ps, g));
  double pos[9] = {0.05, 0, 0.05, 0, 0, 0, 0, 0, 0.002}, r[3] = {1e-3, 1e-3, 1e-3};
  double vel[9] = {0, 0, 0, 0, 0, 0, 0.001, 0, 0};
  int mat[3] = {m, m, m};
  int64_t ids[3];
  GR_OK(c, granula_particles_add(ps, 3, pos, vel, r, mat, ids));
  GR_OK(c, granula_particles_set_fixed(ps, 1, &ids[1], 1));
  GR_OK(c, granula_particles_set_fixed(ps, 1, &ids[0], 1));
  double mass;
  GR_OK(c, granula_particles_get(ps, GRANULA_P_MASS, 2, 1, &mass));
  double fe[3] = {0.02 * mass * 981, 0, 0};
  GR_OK(c, granula_particles_set(ps, GRANULA_P_EXTERNAL_FORCE, 2, 1, fe));
  GR_OK(c, granula_particles_step(ps, 3000));
  if (remove_other) GR_OK(c, granula_particles_remove(ps, 1, &ids[0]));
  GR_OK(c, granula_particles_step(ps, 3000));
  int64_t n;
  GR_OK(c, granula_particles_count(ps, &n));
  GR_OK(c, granula_particles_get(ps, GRANULA_P_POSITION, n - 1, 1, out));
  GR_OK(c, granula_particles_get(ps, GRANULA_P_OMEGA, n - 1, 1, out + 3));
  double d[GRANULA_CONTACT_DATA];
  GR_OK(c, granula_particles_get_contacts(ps, 0, 1, NULL, d));
  out[6] = d[9]; /* tangential force on F along x: the spring holds S */
  granula_particles_destroy(ps);
  granula_ctx_destroy(c);
}

START_TEST(history_survives_removal) {
  double a[7], b[7];
  history_run(0, a);
  history_run(1, b);
  double mass = 2650 * 4.0 / 3.0 * PI * 1e-9;
  /* the spring carries the push (5% for the transient still decaying) */
  ck_assert_msg(fabs(fabs(a[6]) - 0.02 * mass * 981) < 0.05 * 0.02 * mass * 981, "%g", a[6]);
  ck_assert(memcmp(a, b, sizeof a) == 0);
}
END_TEST

/* ------------------------------------------------------------------ instability and loss */

START_TEST(instability_keeps_state) {
  granula_ctx *c = gr_ctx();
  int m;
  granula_particles *ps = new_ps(c, &m);
  /* two spheres approaching at 3000 m/s: the overlap runs away (> R/2) */
  double pos[6] = {0, 0, 0, 0.00201, 0, 0}, vel[6] = {3000, 0, 0, -3000, 0, 0}, r[2] = {1e-3, 1e-3};
  int mat[2] = {m, m};
  GR_OK(c, granula_particles_set_skin(ps, 0.001));
  GR_OK(c, granula_particles_add(ps, 2, pos, vel, r, mat, NULL));
  int st = GRANULA_OK;
  double before[6], after[6], step_before = 0;
  for (int k = 0; k < 100 && st == GRANULA_OK; k++) {
    GR_OK(c, granula_particles_get(ps, GRANULA_P_POSITION, 0, 2, before));
    step_before = measure(ps, GRANULA_M_STEP);
    st = granula_particles_step(ps, 1);
  }
  ck_assert_int_eq(st, GRANULA_E_UNSTABLE);
  char msg[512];
  granula_ctx_last_error(c, msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "overlap"));
  GR_OK(c, granula_particles_get(ps, GRANULA_P_POSITION, 0, 2, after));
  ck_assert(memcmp(before, after, sizeof before) == 0);
  ck_assert(measure(ps, GRANULA_M_STEP) == step_before);
  /* a non-finite force is caught as well */
  double fbig[6] = {1e308, 0, 0, 1e308, 0, 0}, far[6] = {0, 0, 0, 0.5, 0, 0}, v0[6] = {0};
  GR_OK(c, granula_particles_set(ps, GRANULA_P_POSITION, 0, 2, far));
  GR_OK(c, granula_particles_set(ps, GRANULA_P_VELOCITY, 0, 2, v0));
  GR_OK(c, granula_particles_set(ps, GRANULA_P_EXTERNAL_FORCE, 0, 2, fbig));
  st = granula_particles_step(ps, 5); /* a = 1e308 / m overflows */
  ck_assert_int_eq(st, GRANULA_E_UNSTABLE);
  /* coincident particles are refused before any step */
  double same[6] = {0, 0, 0, 0, 0, 0};
  double zero3[6] = {0};
  GR_OK(c, granula_particles_set(ps, GRANULA_P_EXTERNAL_FORCE, 0, 2, zero3));
  GR_OK(c, granula_particles_set(ps, GRANULA_P_POSITION, 0, 2, same));
  ck_assert_int_eq(granula_particles_step(ps, 1), GRANULA_E_UNSTABLE);
  granula_particles_destroy(ps);
  granula_ctx_destroy(c);
}
END_TEST

typedef struct {
  int warns;
  char last[256];
} log_rec;
static void rec(void *u, int level, const char *msg) {
  log_rec *r = u;
  if (level == GRANULA_LOG_WARN) {
    r->warns++;
    strncpy(r->last, msg, sizeof r->last - 1);
  }
}

START_TEST(lost_particles) {
  granula_ctx *c = gr_ctx();
  log_rec r = {0, ""};
  GR_OK(c, granula_ctx_set_log(c, GRANULA_LOG_WARN, rec, &r));
  int m;
  granula_particles *ps = new_ps(c, &m);
  double lo[3] = {0, 0, 0}, hi[3] = {0.1, 0.1, 0.1};
  int per[3] = {1, 0, 0};
  GR_OK(c, granula_particles_set_box(ps, lo, hi, per));
  double pos[6] = {0.05, 0.0995, 0.05, 0.0995, 0.05, 0.05}, vel[6] = {0, 2, 0, 2, 0, 0}, rr[2] = {1e-3, 1e-3};
  int mat[2] = {m, m};
  GR_OK(c, granula_particles_add(ps, 2, pos, vel, rr, mat, NULL));
  GR_OK(c, granula_particles_step(ps, 20000)); /* 2 ms at 2 m/s: 4 mm */
  int64_t n;
  GR_OK(c, granula_particles_count(ps, &n));
  ck_assert_int_eq(n, 1); /* the y-mover left, the x-mover wrapped */
  ck_assert(measure(ps, GRANULA_M_LOST) == 1);
  ck_assert_int_eq(r.warns, 1);
  ck_assert_ptr_nonnull(strstr(r.last, "id 0"));
  double x[3];
  GR_OK(c, granula_particles_get(ps, GRANULA_P_POSITION, 0, 1, x));
  ck_assert(x[0] >= 0 && x[0] < 0.1 && x[0] < 0.01);
  granula_particles_destroy(ps);
  granula_ctx_destroy(c);
}
END_TEST

/* ------------------------------------------------------------------ energy and drag */

/* E_kin + E_pot + E_elastic + E_dissipated - W_external is constant to
 * integration accuracy in a scene with friction, rolling resistance,
 * damping, gravity and a moving lid.  Tolerance 2e-3 of the energy
 * exchanged so far: the error is second order in dt (measured 3.5e-3 at
 * dt = 1e-7, 8.7e-4 at 5e-8, the value used here; frictionless undamped
 * scenes close to 1e-4), dominated by the force jump of the damper when a
 * contact forms between two steps. */
START_TEST(energy_closes) {
  granula_ctx *c = gr_ctx();
  granula_particles *ps = scene(c, 100, 1, 1, NULL);
  GR_OK(c, granula_particles_set_timestep(ps, 5e-8));
  int lid;
  double pl[3] = {0, 0, 0.0088}, nl[3] = {0, 0, -1}, vl[3] = {0, 0, -2.0};
  GR_OK(c, granula_particles_add_wall(ps, pl, nl, 0, &lid));
  GR_OK(c, granula_particles_wall_set_velocity(ps, lid, vl));
  double e0 = 0, ek0 = 0, ep0 = 0, scale = 0;
  for (int k = 0; k <= 8; k++) {
    double ek = measure(ps, GRANULA_M_KINETIC_TRANSLATIONAL) + measure(ps, GRANULA_M_KINETIC_ROTATIONAL);
    double ep = measure(ps, GRANULA_M_POTENTIAL), ed = measure(ps, GRANULA_M_DISSIPATED);
    double e = ek + ep + measure(ps, GRANULA_M_ELASTIC) + ed - measure(ps, GRANULA_M_EXTERNAL_WORK);
    if (k == 0) {
      e0 = e;
      ek0 = ek;
      ep0 = ep;
    }
    /* the scale of the energy exchanged so far */
    scale = fmax(scale, ek + fabs(ep - ep0) + ed);
    ck_assert_msg(fabs(e - e0) < 2e-3 * scale, "step %d: drift %g of %g", k * 2500, (e - e0) / scale, scale);
    if (k == 3) {
      double up[3] = {0, 0, 1.0}; /* the lid has pressed the bed; now it retreats */
      GR_OK(c, granula_particles_wall_set_velocity(ps, lid, up));
    }
    GR_OK(c, granula_particles_step(ps, 2500));
  }
  ck_assert(measure(ps, GRANULA_M_DISSIPATED) > 0.1 * ek0);
  ck_assert(measure(ps, GRANULA_M_EXTERNAL_WORK) != 0); /* the lid pushed */
  double f[3];
  GR_OK(c, granula_particles_wall_force(ps, lid, f));
  GR_OK(c, granula_particles_wall_remove(ps, lid));
  GR_OK(c, granula_particles_step(ps, 100));
  granula_particles_destroy(ps);
  granula_ctx_destroy(c);
}
END_TEST

/* The linear drag is integrated exactly: v(t) = u + (v0 - u) exp(-c t / m)
 * (plus F_ext t / m drift), to round-off (1e-12 relative) even for
 * c dt / m = 20, far beyond any explicit stability limit. */
START_TEST(drag_exact) {
  granula_ctx *c = gr_ctx();
  int m;
  granula_particles *ps = new_ps(c, &m);
  double pos[3] = {0, 0, 0}, vel[3] = {1, 0, 0}, r = 1e-3;
  GR_OK(c, granula_particles_add(ps, 1, pos, vel, &r, &m, NULL));
  double mass;
  GR_OK(c, granula_particles_get(ps, GRANULA_P_MASS, 0, 1, &mass));
  double cc = 20 * mass / 1e-7, u[3] = {0, 0.5, 0};
  GR_OK(c, granula_particles_set(ps, GRANULA_P_DRAG_COEFF, 0, 1, &cc));
  GR_OK(c, granula_particles_set(ps, GRANULA_P_DRAG_VELOCITY, 0, 1, u));
  GR_OK(c, granula_particles_step(ps, 1));
  double v[3];
  GR_OK(c, granula_particles_get(ps, GRANULA_P_VELOCITY, 0, 1, v));
  ck_assert(fabs(v[0] - exp(-20.0)) < 1e-12);
  ck_assert(fabs(v[1] - 0.5 * (1 - exp(-20.0))) < 1e-12);
  /* weak drag plus a constant force: compare with the exact solution */
  double c2 = 0.1 * mass / 1e-7 / 1000, F[3] = {0, 0, 1e-3};
  double v0[3] = {0, 0, 0}, u0[3] = {0, 0, 0};
  GR_OK(c, granula_particles_set(ps, GRANULA_P_VELOCITY, 0, 1, v0));
  GR_OK(c, granula_particles_set(ps, GRANULA_P_DRAG_VELOCITY, 0, 1, u0));
  GR_OK(c, granula_particles_set(ps, GRANULA_P_DRAG_COEFF, 0, 1, &c2));
  GR_OK(c, granula_particles_set(ps, GRANULA_P_EXTERNAL_FORCE, 0, 1, F));
  GR_OK(c, granula_particles_step(ps, 1000));
  GR_OK(c, granula_particles_get(ps, GRANULA_P_VELOCITY, 0, 1, v));
  double t = 1000 * 1e-7, vinf = F[2] / c2;
  double exact = vinf * (1 - exp(-c2 * t / mass));
  ck_assert_msg(fabs(v[2] - exact) < 1e-12 * exact, "%.17g vs %.17g", v[2], exact);
  /* the work of F_ext and drag is the kinetic energy change */
  double ek = measure(ps, GRANULA_M_KINETIC_TRANSLATIONAL), w0 = measure(ps, GRANULA_M_EXTERNAL_WORK);
  GR_OK(c, granula_particles_step(ps, 1000));
  double dk = measure(ps, GRANULA_M_KINETIC_TRANSLATIONAL) - ek, dw = measure(ps, GRANULA_M_EXTERNAL_WORK) - w0;
  ck_assert_msg(fabs(dk - dw) < 1e-10 * fabs(dk), "%g vs %g", dk, dw);
  double ff[3];
  GR_OK(c, granula_particles_get(ps, GRANULA_P_FLUID_FORCE, 0, 1, ff));
  ck_assert(ff[2] > 0 && ff[2] < F[2]);
  granula_particles_destroy(ps);
  granula_ctx_destroy(c);
}
END_TEST

/* A sphere resting on a floor under gravity: the wall carries its weight
 * (wall_force = m g to 1e-6 after damping out the drop), and with the
 * Hertz law the rest overlap is (3 m g / (4 E* sqrt R))^(2/3) (1e-4). */
START_TEST(floor_weight_linear_hertz) {
  for (int law = 1; law <= 2; law++) {
    granula_ctx *c = gr_ctx();
    int m;
    granula_particles *ps = new_ps(c, &m);
    GR_OK(c, granula_particles_set_contact_law(ps, law));
    GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_DAMPING_NORMAL, 0.5));
    if (law == 2) GR_OK(c, granula_particles_set_material(ps, m, GRANULA_MAT_YOUNG, 1e8));
    double g[3] = {0, 0, -9.81};
    GR_OK(c, granula_particles_set_gravity(ps, g));
    int w;
    double p0[3] = {0, 0, 0}, nz[3] = {0, 0, 1};
    GR_OK(c, granula_particles_add_wall(ps, p0, nz, m, &w));
    double pos[3] = {0, 0, 1e-3}, r = 1e-3;
    GR_OK(c, granula_particles_add(ps, 1, pos, NULL, &r, &m, NULL));
    GR_OK(c, granula_particles_step(ps, 200000));
    double f[3], mass, x[3];
    GR_OK(c, granula_particles_wall_force(ps, w, f));
    GR_OK(c, granula_particles_get(ps, GRANULA_P_MASS, 0, 1, &mass));
    GR_OK(c, granula_particles_get(ps, GRANULA_P_POSITION, 0, 1, x));
    ck_assert_msg(fabs(f[2] + mass * 9.81) < 1e-6 * mass * 9.81, "law %d: %g vs %g", law, f[2], -mass * 9.81);
    double delta = r - x[2];
    double expect = law == 1 ? mass * 9.81 / 3e7 : pow(3 * mass * 9.81 / (4 * (1e8 / (2 * (1 - 0.0625))) * sqrt(r)), 2.0 / 3.0);
    ck_assert_msg(fabs(delta - expect) < 1e-4 * expect, "law %d: overlap %g vs %g", law, delta, expect);
    granula_particles_destroy(ps);
    granula_ctx_destroy(c);
  }
}
END_TEST

/* Mixing rules and set_pair overrides reach the kernels: a sphere pressed
 * on a wall of a second material feels the harmonic mean of K_n, then the
 * override. */
START_TEST(mixing_and_override) {
  granula_ctx *c = gr_ctx();
  int a, b;
  granula_particles *ps = new_ps(c, &a);
  GR_OK(c, granula_particles_add_material(ps, &b));
  GR_OK(c, granula_particles_set_material(ps, b, GRANULA_MAT_KN, 1e7));
  int w;
  double p0[3] = {0, 0, 0}, nz[3] = {0, 0, 1};
  GR_OK(c, granula_particles_add_wall(ps, p0, nz, b, &w));
  double pos[3] = {0, 0, 1e-3 - 1e-6}, r = 1e-3;
  GR_OK(c, granula_particles_add(ps, 1, pos, NULL, &r, &a, NULL));
  double d[GRANULA_CONTACT_DATA];
  GR_OK(c, granula_particles_get_contacts(ps, 0, 1, NULL, d));
  double kh = 2 * 3e7 * 1e7 / 4e7;
  ck_assert(fabs(d[8] - kh * 1e-6) < 1e-9 * kh * 1e-6);
  GR_OK(c, granula_particles_set_pair(ps, b, a, GRANULA_MAT_KN, 5e6));
  GR_OK(c, granula_particles_get_contacts(ps, 0, 1, NULL, d));
  ck_assert(fabs(d[8] - 5e6 * 1e-6) < 1e-9 * 5.0);
  double kv;
  GR_OK(c, granula_particles_get_material(ps, b, GRANULA_MAT_KN, &kv));
  ck_assert(kv == 1e7);
  granula_particles_destroy(ps);
  granula_ctx_destroy(c);
}
END_TEST

/* A fixed grain behind a wall plane (rough floor under a gate) and two
 * overlapping fixed grains do nothing; a free grain behind the plane at
 * build time is on the far side and ignores it. */
START_TEST(fixed_and_far_side) {
  granula_ctx *c = gr_ctx();
  int m;
  granula_particles *ps = new_ps(c, &m);
  double pos[12] = {0.0005, 0, 0, 0.0012, 0, 0, 0.01, 0, 0, -0.0005, 0.01, 0}, r[4] = {1e-3, 1e-3, 1e-3, 1e-3};
  int mat[4] = {m, m, m, m};
  int64_t ids[4];
  GR_OK(c, granula_particles_add(ps, 4, pos, NULL, r, mat, ids));
  GR_OK(c, granula_particles_set_fixed(ps, 2, ids, 1));
  int w;
  double p0[3] = {0.001, 0, 0}, nx[3] = {-1, 0, 0};
  GR_OK(c, granula_particles_add_wall(ps, p0, nx, m, &w)); /* fixed 0 and 1 straddle or lie behind it */
  GR_OK(c, granula_particles_step(ps, 100));
  double f[3];
  GR_OK(c, granula_particles_wall_force(ps, w, f));
  ck_assert(f[0] == 0 && f[1] == 0 && f[2] == 0);
  double v[3];
  GR_OK(c, granula_particles_get(ps, GRANULA_P_VELOCITY, 2, 1, v)); /* id 2: behind the plane, free, untouched */
  ck_assert(v[0] == 0 && v[1] == 0 && v[2] == 0);
  granula_particles_destroy(ps);
  granula_ctx_destroy(c);
}
END_TEST

/* Configuration getters (src/particles/query.c): defaults, values set, NULL handling. */
START_TEST(config_queries) {
  granula_ctx *c = gr_ctx();
  granula_particles *ps = NULL;
  GR_OK(c, granula_particles_create(c, &ps));
  ck_assert_ptr_eq(granula_particles_context(ps), c);
  ck_assert_ptr_null(granula_particles_context(NULL));
  double lo[3], hi[3], g[3] = {1, 1, 1}, dt = -1;
  int per[3] = {7, 7, 7};
  /* defaults: no box (unbounded, non-periodic), dt unset, no gravity */
  GR_OK(c, granula_particles_get_box(ps, lo, hi, per));
  for (int d = 0; d < 3; d++) ck_assert(isinf(lo[d]) && lo[d] < 0 && isinf(hi[d]) && hi[d] > 0 && per[d] == 0);
  GR_OK(c, granula_particles_get_timestep(ps, &dt));
  ck_assert(dt == 0.0);
  GR_OK(c, granula_particles_get_gravity(ps, g));
  ck_assert(g[0] == 0 && g[1] == 0 && g[2] == 0);
  const double blo[3] = {-1, 0, 2}, bhi[3] = {1, 0.5, 3}, gv[3] = {0.1, -0.2, -9.81};
  const int bper[3] = {1, 0, 1};
  GR_OK(c, granula_particles_set_box(ps, blo, bhi, bper));
  GR_OK(c, granula_particles_set_timestep(ps, 2.5e-6));
  GR_OK(c, granula_particles_set_gravity(ps, gv));
  GR_OK(c, granula_particles_get_box(ps, lo, hi, per));
  for (int d = 0; d < 3; d++) ck_assert(lo[d] == blo[d] && hi[d] == bhi[d] && per[d] == bper[d]);
  GR_OK(c, granula_particles_get_box(ps, NULL, NULL, per)); /* every output optional */
  GR_OK(c, granula_particles_get_box(ps, NULL, NULL, NULL));
  GR_OK(c, granula_particles_get_timestep(ps, &dt));
  ck_assert(dt == 2.5e-6);
  GR_OK(c, granula_particles_get_gravity(ps, g));
  for (int d = 0; d < 3; d++) ck_assert(g[d] == gv[d]);
  /* error paths: NULL handle, NULL output; a failed set leaves the stored values */
  ck_assert_int_eq(granula_particles_get_box(NULL, lo, hi, per), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_get_timestep(NULL, &dt), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_get_timestep(ps, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_ctx_last_error(c, NULL, 0), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_get_gravity(NULL, g), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_get_gravity(ps, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_particles_set_timestep(ps, -1.0), GRANULA_E_INVALID);
  GR_OK(c, granula_particles_get_timestep(ps, &dt));
  ck_assert(dt == 2.5e-6);
  GR_OK(c, granula_particles_destroy(ps));
  GR_OK(c, granula_ctx_destroy(c));
}
END_TEST

Suite *granula_suite_particles(void);
Suite *granula_suite_particles(void) {
  Suite *s = suite_create("particles");
  TCase *t = tcase_create("engine");
  tcase_set_timeout(t, 120);
  tcase_add_test(t, ids_ranks_remove);
  tcase_add_test(t, error_paths);
  tcase_add_test(t, fault_injection);
  tcase_add_test(t, steady_state_no_alloc);
  tcase_add_test(t, threads_bitwise);
  tcase_add_test(t, contacts_accessor);
  tcase_add_test(t, periodic_contact_across_face);
  tcase_add_test(t, history_survives_removal);
  tcase_add_test(t, instability_keeps_state);
  tcase_add_test(t, lost_particles);
  tcase_add_test(t, energy_closes);
  tcase_add_test(t, drag_exact);
  tcase_add_test(t, floor_weight_linear_hertz);
  tcase_add_test(t, mixing_and_override);
  tcase_add_test(t, fixed_and_far_side);
  tcase_add_test(t, config_queries);
  suite_add_tcase(s, t);
  return s;
}
