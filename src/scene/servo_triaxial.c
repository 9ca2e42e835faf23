/* Drained triaxial test with six servo-controlled plane walls (Zhao thesis
 * Ch. 4.3.1): isotropic compression to p0, then constant lateral stress
 * and constant axial strain rate.  The servo is the one of Itasca's PFC
 * (PFC3D manual, "servo-controlled walls"): each update sets the wall's
 * inward velocity to G (sigma_target - sigma) with
 * G = alpha A / (kn N_c dt_u), so that the stress error shrinks by the
 * factor (1 - alpha) per update if the sample were a bed of N_c springs of
 * stiffness kn behind the wall.  A proportional servo following a wall
 * that must keep moving (a dilating sample under shear) lags by v / G,
 * which for the thesis's stiff contacts is several times p0; an integral
 * term (gain 0.1 G per update) removes that lag.  In isotropic
 * compression the target is static and the integral gain is 0.01 G. */
#include "scene_internal.h"

#include <string.h>

struct granula_triaxial {
  granula_particles *ps;
  granula_ctx *ctx;
  int walls[6];
  double pos[6];    /* plane coordinate of each wall along its axis */
  double vin[6];    /* current inward speed */
  double vint[6];   /* integral part of the servo speed */
  double target[6]; /* stress target of servo walls */
  int servo[6];     /* 1 if servo-controlled */
  double sig[6];    /* wall stresses of the last step, compression positive */
  double kn, alpha, vmax;
  double ki;        /* integral gain per update, in units of G */
  int64_t interval;
  double dt_u;      /* simulated time of one servo interval (measured) */
  double rate;      /* axial strain rate in shear */
  int shearing;
  double L0[3], V0;
  double vsolid;
  double dmin;
  int64_t *cids;
  int64_t ccap;
  int nwc[6];       /* contacts of each wall at the last count */
  double sigc[6];   /* wall stresses at the last count */
  int64_t updates;  /* servo updates since the last count */
};

/* The wall contact counts N_c of the gain are refreshed every
 * COUNT_EVERY servo updates: counting copies out and sorts every contact
 * of the sample (granula_particles_get_contacts), which cost more than
 * the two steps of an update.  N_c only scales the gain (the stiffness of
 * the bed behind the wall) and changes by a few percent over 50 steps of
 * a quasi-static test.  They are counted at once when a servo wall has
 * no contact or its stress has moved by more than a quarter of its target
 * since the last count (a compressing sample gains contacts fast, and a
 * gain computed from too few contacts would overshoot). */
#define COUNT_EVERY 25

static const double PI = 3.14159265358979323846;

static double area(const granula_triaxial *t, int w) {
  int ax = w / 2, a = (ax + 1) % 3, b = (ax + 2) % 3;
  return (t->pos[2 * a + 1] - t->pos[2 * a]) * (t->pos[2 * b + 1] - t->pos[2 * b]);
}

int granula_triaxial_create(granula_particles *ps, const double lo[3], const double hi[3], int wall_mat, double kn,
                            granula_triaxial **out) {
  if (out) *out = NULL;
  if (!ps) return GRANULA_E_INVALID;
  granula_ctx *ctx = granula__scene_ctx(ps);
  if (!out || !lo || !hi) return granula__error(ctx, GRANULA_E_INVALID, "granula_triaxial_create: NULL argument");
  if (!(kn > 0) || !isfinite(kn)) return granula__error(ctx, GRANULA_E_INVALID, "granula_triaxial_create: kn = %g <= 0", kn);
  for (int k = 0; k < 3; k++)
    if (!(hi[k] > lo[k]))
      return granula__error(ctx, GRANULA_E_INVALID, "granula_triaxial_create: box side %d empty (%g .. %g)", k, lo[k], hi[k]);
  granula_triaxial *t = granula__calloc(ctx, 1, sizeof *t);
  if (!t) return granula__error(ctx, GRANULA_E_NOMEM, "granula_triaxial_create: out of memory");
  t->ps = ps;
  t->ctx = ctx;
  t->kn = kn;
  t->alpha = 0.5;
  t->interval = 2;
  /* solid volume and smallest diameter of the free particles */
  int64_t n;
  int st = granula_particles_count(ps, &n);
  double *r = NULL, *fx = NULL;
  if (!st) st = granula__scene_fetch(ps, GRANULA_P_RADIUS, 1, n, &r);
  if (!st) st = granula__scene_fetch(ps, GRANULA_P_FIXED, 1, n, &fx);
  if (st) {
    granula__free(ctx, r);
    granula__free(ctx, fx);
    granula__free(ctx, t);
    return st;
  }
  t->dmin = INFINITY;
  for (int64_t i = 0; i < n; i++) {
    if (fx[i] != 0) continue;
    t->vsolid += 4.0 / 3.0 * PI * r[i] * r[i] * r[i];
    if (2 * r[i] < t->dmin) t->dmin = 2 * r[i];
  }
  granula__free(ctx, r);
  granula__free(ctx, fx);
  if (n == 0) t->dmin = 0;
  int added = 0;
  for (int w = 0; w < 6; w++) {
    int ax = w / 2;
    double p[3] = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])}, nrm[3] = {0, 0, 0};
    p[ax] = (w & 1) ? hi[ax] : lo[ax];
    nrm[ax] = (w & 1) ? -1.0 : 1.0;
    t->pos[w] = p[ax];
    st = granula_particles_add_wall(ps, p, nrm, wall_mat, &t->walls[w]);
    if (st) break;
    added++;
  }
  if (st) {
    for (int w = added - 1; w >= 0; w--) granula_particles_wall_remove(ps, t->walls[w]);
    granula__free(ctx, t);
    return st;
  }
  for (int k = 0; k < 3; k++) t->L0[k] = hi[k] - lo[k];
  t->V0 = t->L0[0] * t->L0[1] * t->L0[2];
  granula__ctx_retain(ctx);
  *out = t;
  return GRANULA_OK;
}

int granula_triaxial_destroy(granula_triaxial *t) {
  if (!t) return GRANULA_OK;
  granula_ctx *ctx = t->ctx;
  const double zero[3] = {0, 0, 0};
  for (int w = 0; w < 6; w++) granula_particles_wall_set_velocity(t->ps, t->walls[w], zero);
  granula__free(ctx, t->cids);
  granula__free(ctx, t);
  granula__ctx_release(ctx);
  return GRANULA_OK;
}

int granula_triaxial_set_servo(granula_triaxial *t, double alpha, int64_t interval, double vmax) {
  if (!t) return GRANULA_E_INVALID;
  if (!(alpha > 0 && alpha <= 1) || interval < 1 || !(vmax >= 0))
    return granula__error(t->ctx, GRANULA_E_INVALID,
                          "granula_triaxial_set_servo: need 0 < alpha <= 1, interval >= 1, vmax >= 0 (got %g, %lld, %g)",
                          alpha, (long long)interval, vmax);
  t->alpha = alpha;
  t->interval = interval;
  t->vmax = vmax;
  t->dt_u = 0;
  return GRANULA_OK;
}

static int apply_velocities(granula_triaxial *t) {
  for (int w = 0; w < 6; w++) {
    double v[3] = {0, 0, 0};
    v[w / 2] = (w & 1) ? -t->vin[w] : t->vin[w];
    int st = granula_particles_wall_set_velocity(t->ps, t->walls[w], v);
    if (st) return st;
  }
  return GRANULA_OK;
}

/* count the contacts of each wall into t->nwc */
static int count_wall_contacts(granula_triaxial *t) {
  granula_ctx *ctx = t->ctx;
  double d;
  int st = granula_particles_measure(t->ps, GRANULA_M_CONTACTS, &d);
  if (st) return st;
  int64_t nc = (int64_t)d;
  if (nc > t->ccap) {
    int64_t *p = granula__malloc(ctx, (size_t)nc * 2 * sizeof *p);
    if (!p) return granula__error(ctx, GRANULA_E_NOMEM, "granula_triaxial: out of memory for %lld contacts", (long long)nc);
    granula__free(ctx, t->cids);
    t->cids = p;
    t->ccap = nc;
  }
  if (nc > 0) {
    st = granula_particles_get_contacts(t->ps, 0, nc, t->cids, NULL);
    if (st) return st;
  }
  int nwc[6] = {0};
  for (int64_t c = 0; c < nc; c++) {
    int64_t j = t->cids[2 * c + 1];
    if (j >= 0) continue;
    int wi = (int)(-1 - j);
    for (int w = 0; w < 6; w++)
      if (t->walls[w] == wi) nwc[w]++;
  }
  memcpy(t->nwc, nwc, sizeof nwc);
  memcpy(t->sigc, t->sig, sizeof t->sig);
  t->updates = 0;
  return GRANULA_OK;
}

/* read wall stresses (and, now and then, contact counts); set servo velocities */
static int servo_update(granula_triaxial *t) {
  int st, stale = t->updates >= COUNT_EVERY;
  for (int w = 0; w < 6; w++) {
    double f[3];
    st = granula_particles_wall_force(t->ps, t->walls[w], f);
    if (st) return st;
    double fn = (w & 1) ? f[w / 2] : -f[w / 2]; /* push outward = compression */
    t->sig[w] = fn / area(t, w);
    if (t->servo[w] && (t->nwc[w] == 0 || fabs(t->sig[w] - t->sigc[w]) > 0.25 * t->target[w])) stale = 1;
  }
  if (stale && (st = count_wall_contacts(t))) return st;
  t->updates++;
  const int *nwc = t->nwc;
  double vcap = t->vmax > 0 ? t->vmax : (t->dt_u > 0 ? 0.01 * t->dmin / t->dt_u : 0);
  for (int w = 0; w < 6; w++) {
    if (!t->servo[w]) continue;
    double G = t->dt_u > 0 ? t->alpha * area(t, w) / (t->kn * (nwc[w] > 0 ? nwc[w] : 1) * t->dt_u) : 0;
    double e = t->target[w] - t->sig[w];
    /* PI: the integral part (10% of the proportional gain per update)
     * learns the steady speed of a dilating or contracting sample, which a
     * pure proportional servo only reaches with a lag error v / G */
    t->vint[w] += t->ki * G * e;
    if (vcap > 0) t->vint[w] = t->vint[w] > vcap ? vcap : t->vint[w] < -vcap ? -vcap : t->vint[w];
    double v = t->vint[w] + G * e;
    if (vcap > 0) v = v > vcap ? vcap : v < -vcap ? -vcap : v;
    t->vin[w] = v;
  }
  return apply_velocities(t);
}

/* one servo interval */
static int chunk(granula_triaxial *t) {
  double t0, t1;
  int st = granula_particles_measure(t->ps, GRANULA_M_TIME, &t0);
  if (!st) st = granula_particles_step(t->ps, t->interval);
  if (!st) st = granula_particles_measure(t->ps, GRANULA_M_TIME, &t1);
  if (st) return st;
  double el = t1 - t0;
  t->dt_u = el;
  for (int w = 0; w < 6; w++) t->pos[w] += ((w & 1) ? -t->vin[w] : t->vin[w]) * el;
  return servo_update(t);
}

int granula_triaxial_compress(granula_triaxial *t, double p0, double rel_tol, double ke_threshold, int64_t max_steps,
                              int *reached) {
  if (!t) return GRANULA_E_INVALID;
  if (!(p0 > 0) || !(rel_tol > 0) || !(ke_threshold >= 0) || max_steps < 1)
    return granula__error(t->ctx, GRANULA_E_INVALID,
                          "granula_triaxial_compress: need p0 > 0, rel_tol > 0, ke_threshold >= 0, max_steps >= 1");
  for (int w = 0; w < 6; w++) {
    t->servo[w] = 1;
    t->target[w] = p0;
    t->vint[w] = 0;
  }
  t->shearing = 0;
  /* a weak integral term (0.01 G per update, a tenth of the shear's): a
   * static target needs none, but a loose sample that keeps creeping
   * under a proportional servo lags by v / G (6% of p0 after 150000 steps
   * of a 300-grain frictional sample, tests/test_scene.c); with the
   * shear's 0.1 G the wall was carried past the target and a compressed
   * 1000-grain sample kept ringing (kinetic energy above the elastic
   * energy of its contacts) */
  t->ki = 0.01;
  int ok = 0, st = GRANULA_OK;
  for (int64_t s = 0; s < max_steps; s += t->interval) {
    st = chunk(t);
    if (st) break;
    int good = 1;
    for (int w = 0; w < 6; w++)
      if (fabs(t->sig[w] - p0) > rel_tol * p0) good = 0;
    if (good) {
      /* translational energy only, as granula_scene_deposit: a grain
       * spinning about its contact normal meets no resistance (no
       * twisting moment) and would hold a rotational criterion off for
       * ever (measured: after friction is restored the rotational energy
       * of a compressed 1000-grain sample decays by 1% per 5000 steps) */
      double kt;
      granula_particles_measure(t->ps, GRANULA_M_KINETIC_TRANSLATIONAL, &kt);
      if (kt < ke_threshold) {
        ok = 1;
        break;
      }
    }
  }
  memset(t->vin, 0, sizeof t->vin);
  memset(t->vint, 0, sizeof t->vint);
  int st2 = apply_velocities(t);
  if (reached) *reached = ok;
  return st ? st : st2;
}

int granula_triaxial_start_shear(granula_triaxial *t, double rate, double sigma3) {
  if (!t) return GRANULA_E_INVALID;
  if (!(rate > 0) || !(sigma3 > 0))
    return granula__error(t->ctx, GRANULA_E_INVALID, "granula_triaxial_start_shear: need rate > 0, sigma3 > 0 (got %g, %g)",
                          rate, sigma3);
  for (int k = 0; k < 3; k++) t->L0[k] = t->pos[2 * k + 1] - t->pos[2 * k];
  t->V0 = t->L0[0] * t->L0[1] * t->L0[2];
  for (int w = 0; w < 4; w++) {
    t->servo[w] = 1;
    t->target[w] = sigma3;
  }
  t->servo[4] = t->servo[5] = 0;
  t->vin[4] = t->vin[5] = 0.5 * rate * t->L0[2];
  t->rate = rate;
  t->shearing = 1;
  t->ki = 0.1;
  return apply_velocities(t);
}

int granula_triaxial_step(granula_triaxial *t, int64_t nsteps) {
  if (!t) return GRANULA_E_INVALID;
  if (nsteps < 0) return granula__error(t->ctx, GRANULA_E_INVALID, "granula_triaxial_step: nsteps = %lld", (long long)nsteps);
  for (int64_t s = 0; s < nsteps; s += t->interval) {
    int st = chunk(t);
    if (st) return st;
  }
  return GRANULA_OK;
}

int granula_triaxial_state(const granula_triaxial *t, double *out) {
  if (!t) return GRANULA_E_INVALID;
  if (!out) return granula__error(t->ctx, GRANULA_E_INVALID, "granula_triaxial_state: NULL state");
  double L[3], s[3];
  for (int k = 0; k < 3; k++) {
    L[k] = t->pos[2 * k + 1] - t->pos[2 * k];
    s[k] = 0.5 * (t->sig[2 * k] + t->sig[2 * k + 1]);
  }
  double V = L[0] * L[1] * L[2];
  double s3 = 0.5 * (s[0] + s[1]);
  out[GRANULA_TX_SXX] = s[0];
  out[GRANULA_TX_SYY] = s[1];
  out[GRANULA_TX_SZZ] = s[2];
  out[GRANULA_TX_P] = (s[0] + s[1] + s[2]) / 3.0;
  out[GRANULA_TX_Q] = s[2] - s3;
  out[GRANULA_TX_EPS_AXIAL] = -(L[2] - t->L0[2]) / t->L0[2];
  out[GRANULA_TX_EPS_VOL] = -(V - t->V0) / t->V0;
  out[GRANULA_TX_SIN_PHI] = (s[2] + s3) != 0 ? (s[2] - s3) / (s[2] + s3) : 0;
  out[GRANULA_TX_POROSITY] = 1.0 - t->vsolid / V;
  out[GRANULA_TX_VOLUME] = V;
  out[GRANULA_TX_LX] = L[0];
  out[GRANULA_TX_LX + 1] = L[1];
  out[GRANULA_TX_LX + 2] = L[2];
  for (int k = 0; k < 3; k++) {
    out[GRANULA_TX_LO + k] = t->pos[2 * k];
    out[GRANULA_TX_HI + k] = t->pos[2 * k + 1];
  }
  return GRANULA_OK;
}

int granula_triaxial_walls(const granula_triaxial *t, int walls[6]) {
  if (!t) return GRANULA_E_INVALID;
  if (!walls) return granula__error(t->ctx, GRANULA_E_INVALID, "granula_triaxial_walls: NULL walls");
  memcpy(walls, t->walls, sizeof t->walls);
  return GRANULA_OK;
}
