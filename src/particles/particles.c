/* The particle handle: creation, configuration setters, adding, removing and
 * fixing particles, field access by rank (ascending id), counts. */
#include "particles_internal.h"

#include <math.h>
#include <string.h>
#include <time.h>

double granula__now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Grow-only buffer: on failure *p and *cap are unchanged. */
int granula__grow(granula_ctx *ctx, void **p, int64_t *cap, int64_t need, size_t elsize) {
  if (need <= *cap && *p) return GRANULA_OK;
  int64_t nc = *cap > 0 ? *cap : 16;
  while (nc < need) nc = nc + nc / 2 + 16;
  size_t bytes;
  if (granula__mul_size((size_t)nc, elsize, &bytes)) return GRANULA_E_NOMEM;
  void *q = granula__realloc(ctx, *p, bytes);
  if (!q) return GRANULA_E_NOMEM;
  *p = q;
  *cap = nc;
  return GRANULA_OK;
}

/* Every per-slot array, for growing, permuting and compacting uniformly. */
typedef struct {
  void **p;
  size_t el;
} gr_arr;

static int slot_arrays(granula_particles *ps, gr_arr *a) {
  int k = 0;
#define A(ptr, size) (a[k].p = (void **)&(ptr), a[k].el = (size), k++)
  for (int b = 0; b < 2; b++) {
    A(ps->x[b], 4 * sizeof(double));
    A(ps->v[b], 3 * sizeof(double));
    A(ps->w[b], 3 * sizeof(double));
    A(ps->f[b], 3 * sizeof(double));
    A(ps->t[b], 3 * sizeof(double));
    A(ps->diss[b], sizeof(double));
  }
  A(ps->xs, 4 * sizeof(double));
  A(ps->vs, 3 * sizeof(double));
  A(ps->ws, 3 * sizeof(double));
  A(ps->wpart, sizeof(double)); /* 3 per GR_WBLOCK slots used: cap_all >= 65 holds them */
  A(ps->mass, sizeof(double));
  A(ps->inv_mass, sizeof(double));
  A(ps->inv_inertia, sizeof(double));
  A(ps->matid, sizeof(int));
  A(ps->id, sizeof(int64_t));
  A(ps->fixed, 1);
  A(ps->xbuild, 3 * sizeof(double));
  A(ps->own, 8 * sizeof(double));
  A(ps->ncontact, sizeof(int));
  A(ps->rank_id, sizeof(int64_t));
  if (ps->has_pred) {
    A(ps->vp, 3 * sizeof(double));
    A(ps->wp, 3 * sizeof(double));
  }
  if (ps->has_fluid) {
    A(ps->fext, 3 * sizeof(double));
    A(ps->dragc, sizeof(double));
    A(ps->dragu, 3 * sizeof(double));
    A(ps->ffluid, 3 * sizeof(double));
    A(ps->dragk, 2 * sizeof(double));
  }
#undef A
  return k;
}

#define GR_MAXARR 48

/* The spare state buffer (contents dead outside granula__integrate). */
static int gr_spare(const granula_particles *ps, const void *p) {
  return p == (const void *)ps->xs || p == (const void *)ps->vs || p == (const void *)ps->ws ||
         p == (const void *)ps->wpart;
}

/* Make every per-slot array hold at least `need` slots.  Arrays are grown
 * one by one; a failure leaves the larger ones larger (harmless) and the
 * capacity unchanged. */
int granula__ps_grow_all(granula_particles *ps, int64_t need) {
  if (need <= ps->cap_all && ps->x[0]) return GRANULA_OK;
  /* first allocation: the request plus room for periodic ghosts; later 1.5x */
  int64_t nc = ps->cap_all > 0 ? ps->cap_all : need + need / 8 + 64;
  while (nc < need) nc = nc + nc / 2 + 64;
  gr_arr a[GR_MAXARR];
  int na = slot_arrays(ps, a);
  for (int i = 0; i < na; i++) {
    size_t bytes;
    if (granula__mul_size((size_t)nc, a[i].el, &bytes)) return GRANULA_E_NOMEM;
    void *q = granula__realloc(ps->ctx, *a[i].p, bytes);
    if (!q) return GRANULA_E_NOMEM;
    *a[i].p = q;
  }
  ps->cap_all = nc;
  ps->cap_local = nc;
  return GRANULA_OK;
}

int granula__ps_grow_local(granula_particles *ps, int64_t need) { return granula__ps_grow_all(ps, need); }

/* Allocate the optional fluid-force arrays (zeroed). */
static int ensure_fluid(granula_particles *ps) {
  if (ps->has_fluid) return GRANULA_OK;
  if (ps->cap_all == 0) {
    /* keep capacities consistent: the other arrays do not exist yet */
    int st = granula__ps_grow_all(ps, 1);
    if (st) return st;
  }
  size_t cap = (size_t)ps->cap_all;
  double **arr[5] = {&ps->fext, &ps->dragc, &ps->dragu, &ps->ffluid, &ps->dragk};
  const size_t el[5] = {3 * sizeof(double), sizeof(double), 3 * sizeof(double), 3 * sizeof(double), 2 * sizeof(double)};
  double *q[5];
  for (int i = 0; i < 5; i++) {
    q[i] = granula__calloc(ps->ctx, cap, el[i]);
    if (!q[i]) {
      for (int k = 0; k < i; k++) granula__free(ps->ctx, q[k]);
      return GRANULA_E_NOMEM;
    }
  }
  for (int i = 0; i < 5; i++) *arr[i] = q[i];
  ps->has_fluid = 1;
  ps->ffluid_stale = 0;
  ps->drag_valid = 0;
  return GRANULA_OK;
}

int granula__ps_ensure_pred(granula_particles *ps) {
  if (ps->has_pred) return GRANULA_OK;
  if (ps->cap_all == 0) {
    int st = granula__ps_grow_all(ps, 1);
    if (st) return st;
  }
  double *a = granula__calloc(ps->ctx, (size_t)ps->cap_all, 3 * sizeof(double));
  double *b = granula__calloc(ps->ctx, (size_t)ps->cap_all, 3 * sizeof(double));
  if (!a || !b) {
    granula__free(ps->ctx, a);
    granula__free(ps->ctx, b);
    return GRANULA_E_NOMEM;
  }
  ps->vp = a;
  ps->wp = b;
  ps->has_pred = 1;
  return GRANULA_OK;
}

void granula__ps_fluid_force(const granula_particles *ps, int64_t s, double out[3]) {
  if (!ps->has_fluid) {
    out[0] = out[1] = out[2] = 0.0;
  } else if (ps->ffluid_stale) {
    const double *v = ps->v[ps->cur] + 3 * s;
    for (int d = 0; d < 3; d++) out[d] = ps->fext[3 * s + d] + ps->dragc[s] * (ps->dragu[3 * s + d] - v[d]);
  } else {
    memcpy(out, ps->ffluid + 3 * s, 3 * sizeof(double));
  }
}

void granula__ps_fluid_freeze(granula_particles *ps) {
  if (!ps->has_fluid || !ps->ffluid_stale) return;
  for (int64_t s = 0; s < ps->nlocal; s++) {
    double f[3];
    granula__ps_fluid_force(ps, s, f);
    memcpy(ps->ffluid + 3 * s, f, sizeof f);
  }
  ps->ffluid_stale = 0;
}

/* Permute local slots: new slot s holds old slot perm[s].  scratch must hold
 * nlocal * 64 bytes (the largest element). */
void granula__ps_permute(granula_particles *ps, const int64_t *perm, void *scratch);
void granula__ps_permute(granula_particles *ps, const int64_t *perm, void *scratch) {
  gr_arr a[GR_MAXARR];
  int na = slot_arrays(ps, a);
  int64_t n = ps->nlocal;
  for (int i = 0; i < na; i++) {
    if (*a[i].p == (void *)ps->rank_id) continue; /* rank order is not slot order */
    if (gr_spare(ps, *a[i].p)) continue;           /* dead between runs of steps */
    char *src = *a[i].p, *dst = scratch;
    size_t el = a[i].el;
    /* constant sizes: the copies are inlined */
#define GR_PERM(E)                                                                               \
  for (int64_t s = 0; s < n; s++) memcpy(dst + (size_t)s * (E), src + (size_t)perm[s] * (E), (E))
    switch (el) {
      case 1: GR_PERM(1); break;
      case 4: GR_PERM(4); break;
      case 8: GR_PERM(8); break;
      case 16: GR_PERM(16); break;
      case 24: GR_PERM(24); break;
      case 32: GR_PERM(32); break;
      case 64: GR_PERM(64); break;
      default: GR_PERM(el); break;
    }
#undef GR_PERM
    memcpy(src, dst, (size_t)n * el);
  }
  for (int64_t s = 0; s < n; s++) ps->slot_of_id[ps->id[s]] = (int32_t)s;
}

/* Drop local slots with keep[s] == 0 (order preserved). */
void granula__ps_compact(granula_particles *ps, const unsigned char *keep);
void granula__ps_compact(granula_particles *ps, const unsigned char *keep) {
  gr_arr a[GR_MAXARR];
  int na = slot_arrays(ps, a);
  int64_t n = ps->nlocal, m = 0;
  for (int64_t s = 0; s < n; s++) {
    if (!keep[s]) {
      ps->slot_of_id[ps->id[s]] = -1;
      ps->diss_removed += ps->diss[ps->cur][s];
    }
  }
  for (int i = 0; i < na; i++) {
    if (*a[i].p == (void *)ps->rank_id || gr_spare(ps, *a[i].p)) continue;
    char *p = *a[i].p;
    size_t el = a[i].el;
    m = 0;
    for (int64_t s = 0; s < n; s++)
      if (keep[s]) {
        if (m != s) memmove(p + (size_t)m * el, p + (size_t)s * el, el);
        m++;
      }
  }
  /* rank list: keep ids still alive */
  int64_t r2 = 0;
  for (int64_t r = 0; r < n; r++)
    if (ps->slot_of_id[ps->rank_id[r]] >= 0) ps->rank_id[r2++] = ps->rank_id[r];
  ps->nlocal = m;
  ps->nghost = 0;
  for (int64_t s = 0; s < m; s++) ps->slot_of_id[ps->id[s]] = (int32_t)s;
}

void granula__ps_invalidate(granula_particles *ps) {
  ps->committed = 0;
}

/* ------------------------------------------------------------------ create / destroy */

int granula_particles_create(granula_ctx *ctx, granula_particles **out) {
  if (out) *out = NULL;
  if (!ctx) return GRANULA_E_INVALID;
  if (!out) return granula__error(ctx, GRANULA_E_INVALID, "granula_particles_create: ps is NULL");
  granula_particles *ps = granula__calloc(ctx, 1, sizeof *ps);
  if (!ps) return granula__error(ctx, GRANULA_E_NOMEM, "granula_particles_create: out of memory (%zu bytes)", sizeof *ps);
  ps->ctx = ctx;
  ps->law = GRANULA_CONTACT_LINEAR;
  granula__ctx_retain(ctx);
  *out = ps;
  return GRANULA_OK;
}

int granula__particles_use(granula_particles *ps, int delta) {
  ps->users += delta;
  return ps->users;
}

int granula_particles_destroy(granula_particles *ps) {
  if (!ps) return GRANULA_OK;
  granula_ctx *ctx = ps->ctx;
  if (ps->users > 0)
    return granula__error(ctx, GRANULA_E_STATE, "granula_particles_destroy: %d coupler(s) still use this particle system",
                          ps->users);
  gr_arr a[GR_MAXARR];
  int na = slot_arrays(ps, a);
  for (int i = 0; i < na; i++) granula__free(ctx, *a[i].p);
  granula__free(ctx, ps->mat);
  granula__free(ctx, ps->over);
  granula__free(ctx, ps->wall);
  granula__free(ctx, ps->pair);
  granula__free(ctx, ps->ghost_src);
  granula__free(ctx, ps->ghost_shift);
  granula__batches_free(ps);
  granula__free(ctx, ps->slot_of_id);
  granula__free(ctx, ps->pfirst);
  granula__free(ctx, ps->pj);
  granula__free(ctx, ps->pown);
  for (int b = 0; b < 2; b++) {
    granula__free(ctx, ps->touch[b]);
    granula__free(ctx, ps->hs[b]);
    granula__free(ctx, ps->hr[b]);
    granula__free(ctx, ps->hd[b]);
    granula__free(ctx, ps->whd[b]);
    granula__free(ctx, ps->wtouch[b]);
    granula__free(ctx, ps->whs[b]);
    granula__free(ctx, ps->whr[b]);
    granula__free(ctx, ps->wreact[b]);
  }
  granula__free(ctx, ps->rfirst);
  granula__free(ctx, ps->rreact);
  granula__free(ctx, ps->rflag);
  granula__free(ctx, ps->revpos);
  granula__free(ctx, ps->wfirst);
  granula__free(ctx, ps->wj);
  granula__free(ctx, ps->cell_first);
  granula__free(ctx, ps->cell_items);
  granula__free(ctx, ps->scratch_i64);
  granula__free(ctx, ps->scratch);
  granula__free(ctx, ps->carry);
  granula__free(ctx, ps->hash);
  granula__free(ctx, ps);
  granula__ctx_release(ctx);
  return GRANULA_OK;
}

/* ------------------------------------------------------------------ configuration */

static int finite3(const double *a) { return isfinite(a[0]) && isfinite(a[1]) && isfinite(a[2]); }

int granula_particles_set_timestep(granula_particles *ps, double dt) {
  if (!ps) return GRANULA_E_INVALID;
  if (!(dt > 0) || !isfinite(dt))
    return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_set_timestep: dt = %g must be > 0 and finite", dt);
  ps->dt = dt;
  return GRANULA_OK;
}

int granula_particles_set_gravity(granula_particles *ps, const double g[3]) {
  if (!ps) return GRANULA_E_INVALID;
  if (!g) return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_set_gravity: g is NULL");
  if (!finite3(g))
    return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_set_gravity: g = (%g, %g, %g) is not finite", g[0],
                          g[1], g[2]);
  memcpy(ps->g, g, sizeof ps->g);
  return GRANULA_OK;
}

int granula_particles_set_box(granula_particles *ps, const double lo[3], const double hi[3], const int periodic[3]) {
  if (!ps) return GRANULA_E_INVALID;
  if (!lo || !hi || !periodic)
    return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_set_box: lo, hi or periodic is NULL");
  for (int d = 0; d < 3; d++) {
    if (!isfinite(lo[d]) || !isfinite(hi[d]) || !(hi[d] > lo[d]))
      return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_set_box: axis %d: lo = %g, hi = %g (need hi > lo, finite)",
                            d, lo[d], hi[d]);
    if (periodic[d] != 0 && periodic[d] != 1)
      return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_set_box: periodic[%d] = %d must be 0 or 1", d,
                            periodic[d]);
  }
  if (ps->list_valid) {
    int st = granula__extract_history(ps, "granula_particles_set_box");
    if (st) return st;
  }
  ps->has_box = 1;
  for (int d = 0; d < 3; d++) {
    ps->lo[d] = lo[d];
    ps->hi[d] = hi[d];
    ps->periodic[d] = periodic[d];
  }
  ps->committed = 0;
  ps->forces_valid = 0;
  return GRANULA_OK;
}

int granula_particles_set_contact_law(granula_particles *ps, int law) {
  if (!ps) return GRANULA_E_INVALID;
  if (law != GRANULA_CONTACT_LINEAR && law != GRANULA_CONTACT_HERTZ_MINDLIN)
    return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_set_contact_law: unknown law %d", law);
  ps->law = law;
  ps->committed = 0;
  ps->forces_valid = 0;
  return GRANULA_OK;
}

int granula_particles_set_skin(granula_particles *ps, double skin) {
  if (!ps) return GRANULA_E_INVALID;
  if (!(skin >= 0) || !isfinite(skin))
    return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_set_skin: skin = %g must be >= 0 and finite", skin);
  if (ps->list_valid) {
    int st = granula__extract_history(ps, "granula_particles_set_skin");
    if (st) return st;
  }
  ps->skin_user = skin;
  ps->committed = 0;
  return GRANULA_OK;
}

/* ------------------------------------------------------------------ particles */

static double sphere_mass(double density, double r) { return density * (4.0 / 3.0) * GR_PI * r * r * r; }

/* Mass and inertia of slot s from its radius, material and fixed flag. */
void granula__ps_set_mass(granula_particles *ps, int64_t s) {
  double r = ps->x[0][4 * s + 3];
  double m = sphere_mass(ps->mat[ps->matid[s]].v[GRANULA_MAT_DENSITY], r);
  ps->mass[s] = m;
  ps->inv_mass[s] = ps->fixed[s] ? 0.0 : 1.0 / m;
  ps->inv_inertia[s] = ps->fixed[s] ? 0.0 : 1.0 / (0.4 * m * r * r);
  ps->drag_valid = 0; /* the drag factors depend on 1/m */
}

int granula_particles_add(granula_particles *ps, size_t n, const double *pos, const double *vel, const double *radius,
                          const int *mat, int64_t *ids_out) {
  static const char *fn = "granula_particles_add";
  if (!ps) return GRANULA_E_INVALID;
  if (n == 0) return GRANULA_OK;
  if (!pos || !radius || !mat) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: pos, radius or mat is NULL", fn);
  if (n > (size_t)INT32_MAX / 2 || ps->next_id + (int64_t)n > (int64_t)INT32_MAX)
    return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: n = %zu particles exceed the supported 2^31 ids", fn, n);
  for (size_t i = 0; i < n; i++) {
    if (!finite3(pos + 3 * i)) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: pos of particle %zu is not finite", fn, i);
    if (vel && !finite3(vel + 3 * i))
      return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: vel of particle %zu is not finite", fn, i);
    if (!(radius[i] > 0) || !isfinite(radius[i]))
      return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: radius[%zu] = %g must be > 0", fn, i, radius[i]);
    if (mat[i] < 0 || mat[i] >= ps->nmat)
      return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: mat[%zu] = %d is not a material (have %d)", fn, i, mat[i], ps->nmat);
  }
  int64_t n0 = ps->nlocal, n1 = n0 + (int64_t)n;
  /* allocate everything first: slots (ghosts are dropped, they are rebuilt),
   * the id map; then the history is extracted (needs the list) */
  if (granula__ps_grow_all(ps, n1) ||
      granula__grow(ps->ctx, (void **)&ps->slot_of_id, &ps->cap_slot_of_id, ps->next_id + (int64_t)n, sizeof(int32_t)))
    return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for %lld particles", fn, (long long)n1);
  if (ps->list_valid) {
    int st = granula__extract_history(ps, fn);
    if (st) return st;
  }
  ps->nghost = 0;
  int c = ps->cur;
  for (size_t i = 0; i < n; i++) {
    int64_t s = n0 + (int64_t)i;
    for (int b = 0; b < 2; b++) {
      for (int d = 0; d < 3; d++) {
        ps->x[b][4 * s + d] = pos[3 * i + d];
        ps->v[b][3 * s + d] = vel ? vel[3 * i + d] : 0.0;
        ps->w[b][3 * s + d] = 0.0;
        ps->f[b][3 * s + d] = 0.0;
        ps->t[b][3 * s + d] = 0.0;
      }
      ps->x[b][4 * s + 3] = radius[i];
      ps->diss[b][s] = 0.0;
    }
    ps->matid[s] = mat[i];
    ps->fixed[s] = 0;
    ps->id[s] = ps->next_id + (int64_t)i;
    ps->rank_id[s] = ps->id[s]; /* ids are appended in ascending order */
    ps->slot_of_id[ps->id[s]] = (int32_t)s;
    ps->ncontact[s] = 0;
    for (int d = 0; d < 3; d++) ps->xbuild[3 * s + d] = pos[3 * i + d];
    if (ps->has_fluid) {
      for (int d = 0; d < 3; d++) ps->fext[3 * s + d] = ps->dragu[3 * s + d] = ps->ffluid[3 * s + d] = 0.0;
      ps->dragc[s] = ps->dragk[2 * s] = ps->dragk[2 * s + 1] = 0.0;
    }
    granula__ps_set_mass(ps, s);
    if (ids_out) ids_out[i] = ps->id[s];
  }
  (void)c;
  ps->nlocal = n1;
  ps->next_id += (int64_t)n;
  ps->committed = 0;
  ps->forces_valid = 0;
  return GRANULA_OK;
}

/* Look up the slot of an id; -1 if unknown or removed. */
static int64_t slot_of(const granula_particles *ps, int64_t id) {
  if (id < 0 || id >= ps->next_id) return -1;
  return ps->slot_of_id[id];
}

int granula_particles_remove(granula_particles *ps, size_t n, const int64_t *ids) {
  static const char *fn = "granula_particles_remove";
  if (!ps) return GRANULA_E_INVALID;
  if (n == 0) return GRANULA_OK;
  if (!ids) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: ids is NULL", fn);
  for (size_t i = 0; i < n; i++)
    if (slot_of(ps, ids[i]) < 0)
      return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: id %lld (entry %zu) is not a live particle", fn, (long long)ids[i], i);
  unsigned char *keep = granula__malloc(ps->ctx, (size_t)ps->nlocal + 1);
  if (!keep) return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory", fn);
  if (ps->list_valid) {
    int st = granula__extract_history(ps, fn);
    if (st) {
      granula__free(ps->ctx, keep);
      return st;
    }
  }
  memset(keep, 1, (size_t)ps->nlocal);
  for (size_t i = 0; i < n; i++) keep[slot_of(ps, ids[i])] = 0;
  /* forces stay valid unless a removed particle was in contact */
  if (!ps->have_carry) ps->forces_valid = 0;
  for (int64_t e = 0; e < ps->ncarry && ps->forces_valid; e++) {
    int64_t sa = slot_of(ps, ps->carry[e].a), sb = ps->carry[e].b >= 0 ? slot_of(ps, ps->carry[e].b) : 0;
    if (sa < 0 || sb < 0 || !keep[sa] || !keep[sb]) ps->forces_valid = 0;
  }
  granula__ps_compact(ps, keep);
  granula__free(ps->ctx, keep);
  ps->committed = 0;
  return GRANULA_OK;
}

int granula_particles_set_fixed(granula_particles *ps, size_t n, const int64_t *ids, int fixed) {
  static const char *fn = "granula_particles_set_fixed";
  if (!ps) return GRANULA_E_INVALID;
  if (n == 0) return GRANULA_OK;
  if (!ids) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: ids is NULL", fn);
  for (size_t i = 0; i < n; i++)
    if (slot_of(ps, ids[i]) < 0)
      return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: id %lld (entry %zu) is not a live particle", fn, (long long)ids[i], i);
  granula__ps_fluid_freeze(ps); /* fixing zeroes velocities */
  for (size_t i = 0; i < n; i++) {
    int64_t s = slot_of(ps, ids[i]);
    ps->fixed[s] = fixed ? 1 : 0;
    if (fixed)
      for (int b = 0; b < 2; b++)
        for (int d = 0; d < 3; d++) ps->v[b][3 * s + d] = ps->w[b][3 * s + d] = 0.0;
    granula__ps_set_mass(ps, s);
  }
  ps->committed = 0; /* critical step and coordination depend on it */
  return GRANULA_OK;
}

int granula_particles_count(const granula_particles *ps, int64_t *n) {
  if (!ps) return GRANULA_E_INVALID;
  if (!n) return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_count: n is NULL");
  *n = ps->nlocal;
  return GRANULA_OK;
}

/* ------------------------------------------------------------------ fields */

static int field_ncomp(int field) {
  switch (field) {
    case GRANULA_P_POSITION:
    case GRANULA_P_VELOCITY:
    case GRANULA_P_OMEGA:
    case GRANULA_P_FORCE:
    case GRANULA_P_TORQUE:
    case GRANULA_P_EXTERNAL_FORCE:
    case GRANULA_P_DRAG_VELOCITY:
    case GRANULA_P_FLUID_FORCE: return 3;
    case GRANULA_P_RADIUS:
    case GRANULA_P_MASS:
    case GRANULA_P_MATERIAL:
    case GRANULA_P_FIXED:
    case GRANULA_P_DRAG_COEFF:
    case GRANULA_P_COORDINATION: return 1;
    default: return 0;
  }
}

static int check_range(const granula_particles *ps, const char *fn, int field, int64_t first, int64_t count, const void *buf) {
  if (field_ncomp(field) == 0) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: unknown field %d", fn, field);
  if (first < 0 || count < 0 || first > ps->nlocal || count > ps->nlocal - first)
    return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: range [%lld, %lld) is outside [0, %lld)", fn, (long long)first,
                          (long long)(first + count), (long long)ps->nlocal);
  if (count > 0 && !buf) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: buffer is NULL", fn);
  return GRANULA_OK;
}

void granula__count_contacts(const granula_particles *ps, int *per_slot);

int granula_particles_get(const granula_particles *ps, int field, int64_t first, int64_t count, double *out) {
  static const char *fn = "granula_particles_get";
  if (!ps) return GRANULA_E_INVALID;
  int st = check_range(ps, fn, field, first, count, out);
  if (st) return st;
  if (count == 0) return GRANULA_OK;
  int c = ps->cur;
  int nc = field_ncomp(field);
  if (field == GRANULA_P_COORDINATION) granula__count_contacts(ps, ps->ncontact);
  for (int64_t r = 0; r < count; r++) {
    int64_t s = ps->slot_of_id[ps->rank_id[first + r]];
    double *o = out + r * nc;
    switch (field) {
      case GRANULA_P_POSITION:
        for (int d = 0; d < 3; d++) {
          double x = ps->x[c][4 * s + d];
          if (ps->has_box && ps->periodic[d]) {
            double L = ps->hi[d] - ps->lo[d];
            if (x < ps->lo[d]) x += L * ceil((ps->lo[d] - x) / L);
            if (x >= ps->hi[d]) x -= L * floor((x - ps->lo[d]) / L);
            if (x >= ps->hi[d] || x < ps->lo[d]) x = ps->lo[d];
          }
          o[d] = x;
        }
        break;
      case GRANULA_P_VELOCITY: memcpy(o, ps->v[c] + 3 * s, 3 * sizeof(double)); break;
      case GRANULA_P_OMEGA: memcpy(o, ps->w[c] + 3 * s, 3 * sizeof(double)); break;
      case GRANULA_P_FORCE: memcpy(o, ps->f[c] + 3 * s, 3 * sizeof(double)); break;
      case GRANULA_P_TORQUE: memcpy(o, ps->t[c] + 3 * s, 3 * sizeof(double)); break;
      case GRANULA_P_RADIUS: o[0] = ps->x[c][4 * s + 3]; break;
      case GRANULA_P_MASS: o[0] = ps->mass[s]; break;
      case GRANULA_P_MATERIAL: o[0] = (double)ps->matid[s]; break;
      case GRANULA_P_FIXED: o[0] = ps->fixed[s] ? 1.0 : 0.0; break;
      case GRANULA_P_COORDINATION: o[0] = (double)ps->ncontact[s]; break;
      case GRANULA_P_EXTERNAL_FORCE:
        for (int d = 0; d < 3; d++) o[d] = ps->has_fluid ? ps->fext[3 * s + d] : 0.0;
        break;
      case GRANULA_P_DRAG_VELOCITY:
        for (int d = 0; d < 3; d++) o[d] = ps->has_fluid ? ps->dragu[3 * s + d] : 0.0;
        break;
      case GRANULA_P_FLUID_FORCE:
        granula__ps_fluid_force(ps, s, o);
        break;
      case GRANULA_P_DRAG_COEFF: o[0] = ps->has_fluid ? ps->dragc[s] : 0.0; break;
      default: break;
    }
  }
  return GRANULA_OK;
}

int granula_particles_set(granula_particles *ps, int field, int64_t first, int64_t count, const double *in) {
  static const char *fn = "granula_particles_set";
  if (!ps) return GRANULA_E_INVALID;
  int st = check_range(ps, fn, field, first, count, in);
  if (st) return st;
  int nc = field_ncomp(field);
  switch (field) {
    case GRANULA_P_FORCE:
    case GRANULA_P_TORQUE:
    case GRANULA_P_MASS:
    case GRANULA_P_FIXED:
    case GRANULA_P_FLUID_FORCE:
    case GRANULA_P_COORDINATION:
      return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: field %d is read only", fn, field);
    default: break;
  }
  /* validate all values first */
  for (int64_t i = 0; i < count * nc; i++)
    if (!isfinite(in[i])) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: value %lld is not finite", fn, (long long)i);
  for (int64_t r = 0; r < count; r++) {
    double x = in[r];
    if (field == GRANULA_P_RADIUS && !(x > 0))
      return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: radius %g (entry %lld) must be > 0", fn, x, (long long)r);
    if (field == GRANULA_P_DRAG_COEFF && !(x >= 0))
      return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: drag coefficient %g (entry %lld) must be >= 0", fn, x, (long long)r);
    if (field == GRANULA_P_MATERIAL && (x != floor(x) || x < 0 || x >= ps->nmat))
      return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: material %g (entry %lld) is not a material", fn, x, (long long)r);
  }
  if (count == 0) return GRANULA_OK;
  int geometry = field == GRANULA_P_POSITION || field == GRANULA_P_RADIUS || field == GRANULA_P_MATERIAL;
  if ((field == GRANULA_P_EXTERNAL_FORCE || field == GRANULA_P_DRAG_COEFF || field == GRANULA_P_DRAG_VELOCITY) &&
      !ps->has_fluid) {
    if (ensure_fluid(ps)) return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for the fluid-force fields", fn);
  }
  if (geometry && ps->list_valid) {
    st = granula__extract_history(ps, fn);
    if (st) return st;
  }
  if (field == GRANULA_P_VELOCITY || field == GRANULA_P_EXTERNAL_FORCE || field == GRANULA_P_DRAG_COEFF ||
      field == GRANULA_P_DRAG_VELOCITY)
    granula__ps_fluid_freeze(ps); /* GRANULA_P_FLUID_FORCE stays that of the last step */
  int c = ps->cur;
  for (int64_t r = 0; r < count; r++) {
    int64_t s = ps->slot_of_id[ps->rank_id[first + r]];
    const double *p = in + r * nc;
    switch (field) {
      case GRANULA_P_POSITION:
        for (int d = 0; d < 3; d++) ps->x[c][4 * s + d] = p[d];
        break;
      case GRANULA_P_VELOCITY:
        if (!ps->fixed[s]) memcpy(ps->v[c] + 3 * s, p, 3 * sizeof(double));
        break;
      case GRANULA_P_OMEGA:
        if (!ps->fixed[s]) memcpy(ps->w[c] + 3 * s, p, 3 * sizeof(double));
        break;
      case GRANULA_P_RADIUS:
        ps->x[0][4 * s + 3] = ps->x[1][4 * s + 3] = p[0];
        granula__ps_set_mass(ps, s);
        break;
      case GRANULA_P_MATERIAL:
        ps->matid[s] = (int)p[0];
        granula__ps_set_mass(ps, s);
        break;
      case GRANULA_P_EXTERNAL_FORCE:
        /* the stored total force changes by the change of F_ext only: no
         * re-evaluation of the contacts (a coupler sets it every exchange) */
        if (ps->forces_valid)
          for (int d = 0; d < 3; d++) ps->f[c][3 * s + d] += p[d] - ps->fext[3 * s + d];
        memcpy(ps->fext + 3 * s, p, 3 * sizeof(double));
        break;
      case GRANULA_P_DRAG_VELOCITY: memcpy(ps->dragu + 3 * s, p, 3 * sizeof(double)); break;
      case GRANULA_P_DRAG_COEFF: ps->dragc[s] = p[0]; break;
      default: break;
    }
  }
  if (field == GRANULA_P_DRAG_COEFF || field == GRANULA_P_EXTERNAL_FORCE) ps->drag_valid = 0;
  if (geometry) ps->committed = 0;
  /* F depends on positions and velocities (damping); F_ext was added above,
   * the drag fields do not enter F */
  if (field != GRANULA_P_EXTERNAL_FORCE && field != GRANULA_P_DRAG_COEFF && field != GRANULA_P_DRAG_VELOCITY)
    ps->forces_valid = 0;
  return GRANULA_OK;
}

int granula_particles_get_ids(const granula_particles *ps, int64_t first, int64_t count, int64_t *ids) {
  if (!ps) return GRANULA_E_INVALID;
  int st = check_range(ps, "granula_particles_get_ids", GRANULA_P_RADIUS, first, count, ids);
  if (st) return st;
  if (count > 0) memcpy(ids, ps->rank_id + first, (size_t)count * sizeof(int64_t));
  return GRANULA_OK;
}
