/* Measurements read from a particle system (public particles API only,
 * plus the handle's context for allocation and messages). */
#include "scene_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int granula__scene_fetch(const granula_particles *ps, int field, int comps, int64_t n, double **out) {
  granula_ctx *ctx = granula__scene_ctx(ps);
  *out = granula__malloc(ctx, (size_t)(n > 0 ? n : 1) * (size_t)comps * sizeof(double));
  if (!*out) return granula__error(ctx, GRANULA_E_NOMEM, "scene: out of memory copying %lld particles", (long long)n);
  if (n == 0) return GRANULA_OK;
  int st = granula_particles_get(ps, field, 0, n, *out);
  if (st) {
    granula__free(ctx, *out);
    *out = NULL;
  }
  return st;
}

/* contacts of the last step: ids (2 per contact) and/or data (may be NULL) */
static int fetch_contacts(const granula_particles *ps, int want_ids, int want_data, int64_t *nc, int64_t **ids,
                          double **data) {
  granula_ctx *ctx = granula__scene_ctx(ps);
  double d;
  int st = granula_particles_measure(ps, GRANULA_M_CONTACTS, &d);
  if (st) return st;
  *nc = (int64_t)d;
  size_t n1 = (size_t)(*nc > 0 ? *nc : 1);
  if (ids) *ids = want_ids ? granula__malloc(ctx, 2 * n1 * sizeof **ids) : NULL;
  if (data) *data = want_data ? granula__malloc(ctx, GRANULA_CONTACT_DATA * n1 * sizeof **data) : NULL;
  if ((want_ids && !*ids) || (want_data && !*data)) {
    if (ids) granula__free(ctx, *ids), *ids = NULL;
    if (data) granula__free(ctx, *data), *data = NULL;
    return granula__error(ctx, GRANULA_E_NOMEM, "scene: out of memory copying %lld contacts", (long long)*nc);
  }
  if (*nc > 0) st = granula_particles_get_contacts(ps, 0, *nc, want_ids ? *ids : NULL, want_data ? *data : NULL);
  if (st) {
    if (ids) granula__free(ctx, *ids), *ids = NULL;
    if (data) granula__free(ctx, *data), *data = NULL;
  }
  return st;
}

int granula_measure_stress(const granula_particles *ps, const double lo[3], const double hi[3], double sigma[9]) {
  if (!ps) return GRANULA_E_INVALID;
  granula_ctx *ctx = granula__scene_ctx(ps);
  int64_t nc;
  double *data;
  int st = fetch_contacts(ps, 0, 1, &nc, NULL, &data);
  if (st) return st;
  st = granula_stress_from_contacts(ctx, (size_t)nc, data, lo, hi, sigma);
  granula__free(ctx, data);
  return st;
}

int granula_measure_porosity(const granula_particles *ps, const double lo[3], const double hi[3], double *porosity,
                             double *error_bound) {
  if (!ps) return GRANULA_E_INVALID;
  granula_ctx *ctx = granula__scene_ctx(ps);
  int64_t n;
  int st = granula_particles_count(ps, &n);
  if (st) return st;
  double *x = NULL, *r = NULL;
  st = granula__scene_fetch(ps, GRANULA_P_POSITION, 3, n, &x);
  if (!st) st = granula__scene_fetch(ps, GRANULA_P_RADIUS, 1, n, &r);
  if (!st) st = granula_porosity_spheres(ctx, (size_t)n, x, r, lo, hi, porosity, error_bound);
  granula__free(ctx, x);
  granula__free(ctx, r);
  return st;
}

/* free particles only: positions, and optionally velocities, omegas,
 * masses, radii and ids, compacted */
typedef struct {
  int64_t n;
  double *x, *v, *w, *m, *r;
  int64_t *ids;
} freeset;

static void freeset_free(granula_ctx *ctx, freeset *f) {
  granula__free(ctx, f->x);
  granula__free(ctx, f->v);
  granula__free(ctx, f->w);
  granula__free(ctx, f->m);
  granula__free(ctx, f->r);
  granula__free(ctx, f->ids);
  memset(f, 0, sizeof *f);
}

static int freeset_get(const granula_particles *ps, int want_vel, int want_ids, freeset *f) {
  granula_ctx *ctx = granula__scene_ctx(ps);
  memset(f, 0, sizeof *f);
  int64_t n;
  int st = granula_particles_count(ps, &n);
  if (st) return st;
  double *fx = NULL;
  st = granula__scene_fetch(ps, GRANULA_P_POSITION, 3, n, &f->x);
  if (!st) st = granula__scene_fetch(ps, GRANULA_P_MASS, 1, n, &f->m);
  if (!st) st = granula__scene_fetch(ps, GRANULA_P_RADIUS, 1, n, &f->r);
  if (!st) st = granula__scene_fetch(ps, GRANULA_P_FIXED, 1, n, &fx);
  if (!st && want_vel) st = granula__scene_fetch(ps, GRANULA_P_VELOCITY, 3, n, &f->v);
  if (!st && want_vel) st = granula__scene_fetch(ps, GRANULA_P_OMEGA, 3, n, &f->w);
  if (!st && want_ids) {
    f->ids = granula__malloc(ctx, (size_t)(n > 0 ? n : 1) * sizeof *f->ids);
    if (!f->ids) st = granula__error(ctx, GRANULA_E_NOMEM, "scene: out of memory for %lld ids", (long long)n);
    else if (n > 0) st = granula_particles_get_ids(ps, 0, n, f->ids);
  }
  if (st) {
    granula__free(ctx, fx);
    freeset_free(ctx, f);
    return st;
  }
  int64_t m = 0;
  for (int64_t i = 0; i < n; i++) {
    if (fx[i] != 0) continue;
    memmove(f->x + 3 * m, f->x + 3 * i, 3 * sizeof(double));
    f->m[m] = f->m[i];
    f->r[m] = f->r[i];
    if (want_vel) {
      memmove(f->v + 3 * m, f->v + 3 * i, 3 * sizeof(double));
      memmove(f->w + 3 * m, f->w + 3 * i, 3 * sizeof(double));
    }
    if (want_ids) f->ids[m] = f->ids[i];
    m++;
  }
  f->n = m;
  granula__free(ctx, fx);
  return GRANULA_OK;
}

int granula_measure_front(const granula_particles *ps, int axis, double fraction, double *x_front) {
  if (!ps) return GRANULA_E_INVALID;
  granula_ctx *ctx = granula__scene_ctx(ps);
  freeset f;
  int st = freeset_get(ps, 0, 0, &f);
  if (st) return st;
  st = granula_front_position(ctx, (size_t)f.n, f.x, f.m, axis, fraction, x_front);
  freeset_free(ctx, &f);
  return st;
}

int granula_measure_energies(const granula_particles *ps, const double g[3], const double ref[3], double height,
                             double *out) {
  if (!ps) return GRANULA_E_INVALID;
  granula_ctx *ctx = granula__scene_ctx(ps);
  freeset f;
  int st = freeset_get(ps, 1, 0, &f);
  if (st) return st;
  st = granula_energies(ctx, (size_t)f.n, f.x, f.v, f.w, f.m, f.r, g, ref, height, out);
  freeset_free(ctx, &f);
  return st;
}

int granula_measure_profile(const granula_particles *ps, int axis, int up, double x0, double x1, size_t nbins,
                            double *height) {
  if (!ps) return GRANULA_E_INVALID;
  granula_ctx *ctx = granula__scene_ctx(ps);
  int64_t nc, *ids;
  double *data;
  int st = fetch_contacts(ps, 1, 1, &nc, &ids, &data);
  if (st) return st;
  st = granula_profile_from_contacts(ctx, (size_t)nc, ids, data, axis, up, x0, x1, nbins, height);
  granula__free(ctx, ids);
  granula__free(ctx, data);
  return st;
}

static int64_t rank_of(const int64_t *ids, int64_t n, int64_t id) {
  int64_t lo = 0, hi = n - 1;
  while (lo <= hi) {
    int64_t mid = (lo + hi) / 2;
    if (ids[mid] == id) return mid;
    if (ids[mid] < id) lo = mid + 1;
    else hi = mid - 1;
  }
  return -1;
}

/* p in the half-open box [lo, hi) */
static int in_box(const double p[3], const double lo[3], const double hi[3]) {
  return !(p[0] < lo[0] || p[0] >= hi[0] || p[1] < lo[1] || p[1] >= hi[1] || p[2] < lo[2] || p[2] >= hi[2]);
}

int granula_measure_coordination(const granula_particles *ps, const double lo[3], const double hi[3], int with_walls,
                                 double *coordination, int64_t *n_particles) {
  if (!ps) return GRANULA_E_INVALID;
  granula_ctx *ctx = granula__scene_ctx(ps);
  if (!lo || !hi || !coordination)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_measure_coordination: NULL %s", !lo ? "lo" : !hi ? "hi" : "coordination");
  int64_t n, nc, *cids = NULL, *ids = NULL;
  int st = granula_particles_count(ps, &n);
  if (st) return st;
  double *x = NULL, *fx = NULL;
  int64_t *cnt = granula__calloc(ctx, (size_t)(n > 0 ? n : 1), sizeof *cnt);
  ids = granula__malloc(ctx, (size_t)(n > 0 ? n : 1) * sizeof *ids);
  if (!cnt || !ids) {
    granula__free(ctx, cnt);
    granula__free(ctx, ids);
    return granula__error(ctx, GRANULA_E_NOMEM, "granula_measure_coordination: out of memory for %lld particles", (long long)n);
  }
  if (n > 0) st = granula_particles_get_ids(ps, 0, n, ids);
  if (!st) st = granula__scene_fetch(ps, GRANULA_P_POSITION, 3, n, &x);
  if (!st) st = granula__scene_fetch(ps, GRANULA_P_FIXED, 1, n, &fx);
  if (!st) st = fetch_contacts(ps, 1, 0, &nc, &cids, NULL);
  if (!st) {
    for (int64_t c = 0; c < nc; c++) {
      int64_t i = rank_of(ids, n, cids[2 * c]), j = cids[2 * c + 1];
      if (j >= 0) {
        int64_t rj = rank_of(ids, n, j);
        if (i >= 0) cnt[i]++;
        if (rj >= 0) cnt[rj]++;
      } else if (with_walls && i >= 0) {
        cnt[i]++;
      }
    }
    int64_t np = 0, tot = 0;
    for (int64_t i = 0; i < n; i++) {
      const double *p = x + 3 * i;
      if (fx[i] != 0) continue;
      if (!in_box(p, lo, hi)) continue;
      np++;
      tot += cnt[i];
    }
    *coordination = np ? (double)tot / (double)np : 0.0;
    if (n_particles) *n_particles = np;
  }
  granula__free(ctx, cnt);
  granula__free(ctx, ids);
  granula__free(ctx, x);
  granula__free(ctx, fx);
  granula__free(ctx, cids);
  return st;
}

int granula_measure_fluid_load(const granula_particles *ps, double rho_f, const double lo[3], const double hi[3],
                               double out[GRANULA_LOAD_COUNT]) {
  if (!ps) return GRANULA_E_INVALID;
  granula_ctx *ctx = granula__scene_ctx(ps);
  if (!lo || !hi || !out)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_measure_fluid_load: NULL %s", !lo ? "lo" : !hi ? "hi" : "out");
  if (!(rho_f >= 0) || !isfinite(rho_f))
    return granula__error(ctx, GRANULA_E_INVALID, "granula_measure_fluid_load: rho_f = %g must be >= 0 and finite", rho_f);
  for (int d = 0; d < 3; d++)
    if (!isfinite(lo[d]) || !isfinite(hi[d]))
      return granula__error(ctx, GRANULA_E_INVALID, "granula_measure_fluid_load: lo and hi must be finite");
  double g[3];
  int st = granula_particles_get_gravity(ps, g);
  if (st) return st;
  const double gn = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  if (!(gn > 0))
    return granula__error(ctx, GRANULA_E_STATE, "granula_measure_fluid_load: the gravity is zero (no vertical to load along)");
  const double e[3] = {-g[0] / gn, -g[1] / gn, -g[2] / gn};
  int64_t n;
  if ((st = granula_particles_count(ps, &n))) return st;
  /* in blocks through stack buffers: no allocation, so that a call every fluid step stays cheap */
  enum { B = 256 };
  double x[3 * B], ff[3 * B], r[B], m[B], fx[B], force = 0, weight = 0;
  int64_t np = 0;
  for (int64_t i0 = 0; i0 < n; i0 += B) {
    const int64_t k = n - i0 < B ? n - i0 : B;
    if ((st = granula_particles_get(ps, GRANULA_P_POSITION, i0, k, x)) ||
        (st = granula_particles_get(ps, GRANULA_P_RADIUS, i0, k, r)) ||
        (st = granula_particles_get(ps, GRANULA_P_MASS, i0, k, m)) ||
        (st = granula_particles_get(ps, GRANULA_P_FIXED, i0, k, fx)) ||
        (st = granula_particles_get(ps, GRANULA_P_FLUID_FORCE, i0, k, ff)))
      return st;
    for (int64_t i = 0; i < k; i++) {
      const double *p = x + 3 * i, *f = ff + 3 * i;
      if (fx[i] != 0) continue;
      if (!in_box(p, lo, hi)) continue;
      const double vb = rho_f * (4.0 / 3.0) * 3.14159265358979323846 * r[i] * r[i] * r[i] * gn; /* hydrostatic buoyancy */
      force += f[0] * e[0] + f[1] * e[1] + f[2] * e[2] - vb;
      weight += m[i] * gn - vb;
      np++;
    }
  }
  out[GRANULA_LOAD_FORCE] = force, out[GRANULA_LOAD_WEIGHT] = weight;
  out[GRANULA_LOAD_SHARE] = weight > 0 ? force / weight : 0.0;
  out[GRANULA_LOAD_PARTICLES] = (double)np;
  return GRANULA_OK;
}

/* ------------------------------------------------------------ section */

struct granula_section {
  granula_particles *ps;
  granula_ctx *ctx;
  int axis, up;
  double xs, z_lo, z_hi, M, H, g;
  size_t nlayers;
  int64_t n, cap;
  int64_t *ids;
  double *x;
  double t;
};

static int section_take(granula_section *s, freeset *f) {
  if (f->n > s->cap) {
    int64_t *ni = granula__malloc(s->ctx, (size_t)f->n * sizeof *ni);
    double *nx = granula__malloc(s->ctx, (size_t)f->n * sizeof *nx);
    if (!ni || !nx) {
      granula__free(s->ctx, ni);
      granula__free(s->ctx, nx);
      return granula__error(s->ctx, GRANULA_E_NOMEM, "granula_section: out of memory for %lld particles", (long long)f->n);
    }
    granula__free(s->ctx, s->ids);
    granula__free(s->ctx, s->x);
    s->ids = ni;
    s->x = nx;
    s->cap = f->n;
  }
  for (int64_t i = 0; i < f->n; i++) {
    s->ids[i] = f->ids[i];
    s->x[i] = f->x[3 * i + s->axis];
  }
  s->n = f->n;
  return granula_particles_measure(s->ps, GRANULA_M_TIME, &s->t);
}

int granula_section_create(granula_particles *ps, int axis, double xs, int up, double z_lo, double z_hi,
                           size_t nlayers, double M, double H, double g, granula_section **out) {
  if (out) *out = NULL;
  if (!ps) return GRANULA_E_INVALID;
  granula_ctx *ctx = granula__scene_ctx(ps);
  if (!out) return granula__error(ctx, GRANULA_E_INVALID, "granula_section_create: NULL sec");
  if (axis < 0 || axis > 2 || up < 0 || up > 2 || up == axis)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_section_create: axes (%d, %d) must differ, in 0..2", axis, up);
  if (!(M > 0) || !(H > 0) || !(g > 0) || (nlayers && !(z_hi > z_lo)))
    return granula__error(ctx, GRANULA_E_INVALID, "granula_section_create: need M, H, g > 0 and z_hi > z_lo");
  granula_section *s = granula__calloc(ctx, 1, sizeof *s);
  if (!s) return granula__error(ctx, GRANULA_E_NOMEM, "granula_section_create: out of memory");
  s->ps = ps;
  s->ctx = ctx;
  s->axis = axis, s->up = up, s->xs = xs, s->z_lo = z_lo, s->z_hi = z_hi, s->nlayers = nlayers;
  s->M = M, s->H = H, s->g = g;
  freeset f;
  int st = freeset_get(ps, 0, 1, &f);
  if (!st) st = section_take(s, &f);
  freeset_free(ctx, &f);
  if (st) {
    granula__free(ctx, s->ids);
    granula__free(ctx, s->x);
    granula__free(ctx, s);
    return st;
  }
  granula__ctx_retain(ctx);
  *out = s;
  return GRANULA_OK;
}

int granula_section_destroy(granula_section *s) {
  if (!s) return GRANULA_OK;
  granula_ctx *ctx = s->ctx;
  granula__free(ctx, s->ids);
  granula__free(ctx, s->x);
  granula__free(ctx, s);
  granula__ctx_release(ctx);
  return GRANULA_OK;
}

int granula_section_sample(granula_section *s, double *out) {
  if (!s) return GRANULA_E_INVALID;
  if (!out) return granula__error(s->ctx, GRANULA_E_INVALID, "granula_section_sample: NULL out");
  double t;
  int st = granula_particles_measure(s->ps, GRANULA_M_TIME, &t);
  if (st) return st;
  if (!(t > s->t))
    return granula__error(s->ctx, GRANULA_E_STATE, "granula_section_sample: no time has passed since the last sample (t = %g)", t);
  freeset f;
  st = freeset_get(s->ps, 1, 1, &f);
  if (st) return st;
  double *xb = granula__malloc(s->ctx, (size_t)(f.n > 0 ? f.n : 1) * sizeof *xb);
  if (!xb) {
    freeset_free(s->ctx, &f);
    return granula__error(s->ctx, GRANULA_E_NOMEM, "granula_section_sample: out of memory");
  }
  /* merge by ascending id; a particle new since the last sample has not crossed */
  int64_t j = 0;
  for (int64_t i = 0; i < f.n; i++) {
    while (j < s->n && s->ids[j] < f.ids[i]) j++;
    xb[i] = (j < s->n && s->ids[j] == f.ids[i]) ? s->x[j] : f.x[3 * i + s->axis];
  }
  st = granula_section_flux(s->ctx, (size_t)f.n, xb, f.x, f.v, f.w, f.m, f.r, s->axis, s->xs, s->up, s->z_lo, s->z_hi,
                            s->nlayers, t - s->t, s->M, s->H, s->g, out);
  if (!st) st = section_take(s, &f);
  granula__free(s->ctx, xb);
  freeset_free(s->ctx, &f);
  return st;
}
