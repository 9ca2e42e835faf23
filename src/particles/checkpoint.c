/* Particle checkpoint: save and load the complete state of a DEM particle
 * system (docs/restart.md).
 *
 * Exact restart needs more than the physics: contact forces are summed in
 * the order of the storage slots and of the Verlet list, both fixed at the
 * last neighbour rebuild, and the next rebuild happens when a particle has
 * moved half the skin from its position at that rebuild.  So the checkpoint
 * keeps the particles in slot order with their positions at the last
 * rebuild (xbuild), the walls with their points at the last rebuild, and
 * the contact histories keyed by id pairs.  The loader rebuilds the list
 * from the positions and wall points of the last rebuild (which reproduces
 * the same slot order, pairs and wall pairs), puts the histories back
 * through the engine's carry table, and then restores the current
 * positions: the restarted run continues with the same list, rebuilds at
 * the same steps and sums in the same order.
 *
 * Chunks (kind particles, format 1.0):
 *   PCFG  dt, gravity[3], has_box, lo[3], hi[3], periodic[3], law (u32), skin
 *   PMAT  nmat, nmat x 11 material values, noverrides, (a, b, key, value)...
 *   PWAL  nwall, per wall: active, mat (u32), p0, n, v, t0, force[2], p_build, pcur
 *   PSTA  time, step, lost, dissipated and external work of removed particles,
 *         rebuilds, next id, count, list valid, forces valid, has fluid fields
 *   PPAR  per particle in slot order: id, material, fixed (i64), x y z R, v, w,
 *         F, T, dissipated, external work, xbuild (3) [+ F_ext, c, u, F_fluid]
 *         (the drag factors of the integrator are derived state, recomputed
 *         after a load)
 *   PHIS  count, per contact: id a, id b (or -1 - wall), spring, rolling, damping
 *   PRCT  (optional) valid flag, pair and wall-pair counts, the reactions of
 *         the last evaluation per listed pair (6) and wall pair (3)
 */
#include "particles_internal.h"

#include "../core/stream.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>


#define TAG_CFG GRANULA__TAG('P', 'C', 'F', 'G')
#define TAG_MAT GRANULA__TAG('P', 'M', 'A', 'T')
#define TAG_WAL GRANULA__TAG('P', 'W', 'A', 'L')
#define TAG_STA GRANULA__TAG('P', 'S', 'T', 'A')
#define TAG_PAR GRANULA__TAG('P', 'P', 'A', 'R')
#define TAG_HIS GRANULA__TAG('P', 'H', 'I', 'S')
#define TAG_RCT GRANULA__TAG('P', 'R', 'C', 'T')

#define CFG_BYTES (8 + 24 + 4 + 24 + 24 + 12 + 4 + 8)
#define WALL_BYTES (8 + 8 * (3 + 3 + 3 + 1 + 6 + 3 + 3))
#define STA_BYTES (8 * 6 + 8 + 8 + 4 * 3)
#define PREC_BASE (3 * 8 + 8 * (4 + 3 + 3 + 3 + 3 + 1 + 1 + 3))
#define PREC_FLUID (8 * (3 + 1 + 3 + 3))
#define HIS_BYTES (16 + 9 * 8)
#define MAX_PARTICLES ((int64_t)INT32_MAX / 2)

/* The contact histories of the committed state, as the engine's carry
 * records (the same selection as granula__extract_history). */
static int64_t count_history(const granula_particles *ps) {
  if (!ps->list_valid) return ps->have_carry ? ps->ncarry : 0;
  int c = ps->cur;
  int64_t m = 0;
  for (int64_t k = 0; k < ps->npairs; k++) m += ps->touch[c][k] != 0;
  for (int64_t k = 0; k < ps->nwpairs; k++) m += ps->wtouch[c][k] != 0;
  return m;
}

static void put_carry(granula__wstream *w, int64_t a, int64_t b, const double *s, const double *r, const double *fd) {
  static const double zero[3] = {0, 0, 0};
  granula__w_i64(w, a);
  granula__w_i64(w, b);
  granula__w_f64s(w, s, 3);
  granula__w_f64s(w, r ? r : zero, 3);
  granula__w_f64s(w, fd ? fd : zero, 3);
}

static int ps_write(const granula_particles *ps, granula__wstream *w) {
  granula__w_begin(w, TAG_CFG, CFG_BYTES);
  granula__w_f64(w, ps->dt);
  granula__w_f64s(w, ps->g, 3);
  granula__w_u32(w, (uint32_t)ps->has_box);
  granula__w_f64s(w, ps->lo, 3);
  granula__w_f64s(w, ps->hi, 3);
  for (int d = 0; d < 3; d++) granula__w_u32(w, (uint32_t)ps->periodic[d]);
  granula__w_u32(w, (uint32_t)ps->law);
  granula__w_f64(w, ps->skin_user);
  granula__w_end(w);

  granula__w_begin(w, TAG_MAT, 8 + (uint64_t)ps->nmat * GR_NKEYS * 8 + (uint64_t)ps->nover * 20);
  granula__w_u32(w, (uint32_t)ps->nmat);
  for (int m = 0; m < ps->nmat; m++) granula__w_f64s(w, ps->mat[m].v + 1, GR_NKEYS);
  granula__w_u32(w, (uint32_t)ps->nover);
  for (int o = 0; o < ps->nover; o++) {
    granula__w_u32(w, (uint32_t)ps->over[o].a);
    granula__w_u32(w, (uint32_t)ps->over[o].b);
    granula__w_u32(w, (uint32_t)ps->over[o].key);
    granula__w_f64(w, ps->over[o].value);
  }
  granula__w_end(w);

  granula__w_begin(w, TAG_WAL, 4 + (uint64_t)ps->nwall * WALL_BYTES);
  granula__w_u32(w, (uint32_t)ps->nwall);
  for (int k = 0; k < ps->nwall; k++) {
    const gr_wall *wl = &ps->wall[k];
    granula__w_u32(w, (uint32_t)wl->active);
    granula__w_u32(w, (uint32_t)wl->mat);
    granula__w_f64s(w, wl->p0, 3);
    granula__w_f64s(w, wl->n, 3);
    granula__w_f64s(w, wl->v, 3);
    granula__w_f64(w, wl->t0);
    granula__w_f64s(w, wl->force[ps->cur], 3);
    granula__w_f64s(w, wl->force[ps->cur ^ 1], 3);
    granula__w_f64s(w, wl->p_build, 3);
    granula__w_f64s(w, wl->pcur, 3);
  }
  granula__w_end(w);

  granula__w_begin(w, TAG_STA, STA_BYTES);
  granula__w_f64(w, ps->time);
  granula__w_i64(w, ps->step);
  granula__w_f64(w, ps->lost);
  granula__w_f64(w, ps->diss_removed);
  granula__w_f64(w, ps->wext_removed);
  granula__w_i64(w, ps->rebuilds);
  granula__w_i64(w, ps->next_id);
  granula__w_i64(w, ps->nlocal);
  granula__w_u32(w, (uint32_t)ps->list_valid);
  granula__w_u32(w, (uint32_t)ps->forces_valid);
  granula__w_u32(w, (uint32_t)ps->has_fluid);
  granula__w_end(w);

  int c = ps->cur;
  uint64_t rec = PREC_BASE + (ps->has_fluid ? PREC_FLUID : 0);
  granula__w_begin(w, TAG_PAR, (uint64_t)ps->nlocal * rec);
  for (int64_t s = 0; s < ps->nlocal && !w->status; s++) {
    granula__w_i64(w, ps->id[s]);
    granula__w_i64(w, ps->matid[s]);
    granula__w_i64(w, ps->fixed[s]);
    granula__w_f64s(w, ps->x[c] + 4 * s, 4);
    granula__w_f64s(w, ps->v[c] + 3 * s, 3);
    granula__w_f64s(w, ps->w[c] + 3 * s, 3);
    granula__w_f64s(w, ps->f[c] + 3 * s, 3);
    granula__w_f64s(w, ps->t[c] + 3 * s, 3);
    granula__w_f64(w, ps->diss[c][s]);
    granula__w_f64(w, 0.0); /* the per-particle external work of the format: all of it is in wext_removed */
    granula__w_f64s(w, ps->xbuild + 3 * s, 3);
    if (ps->has_fluid) {
      granula__w_f64s(w, ps->fext + 3 * s, 3);
      granula__w_f64(w, ps->dragc[s]);
      granula__w_f64s(w, ps->dragu + 3 * s, 3);
      double ff[3];
      granula__ps_fluid_force(ps, s, ff);
      granula__w_f64s(w, ff, 3);
    }
  }
  granula__w_end(w);

  int64_t nh = count_history(ps);
  granula__w_begin(w, TAG_HIS, 8 + (uint64_t)nh * HIS_BYTES);
  granula__w_i64(w, nh);
  if (!ps->list_valid) {
    for (int64_t e = 0; e < nh; e++) {
      const gr_carry *q = &ps->carry[e];
      put_carry(w, q->a, q->b, q->s, q->r, q->fd);
    }
  } else {
    for (int64_t i = 0; i < ps->nlocal && !w->status; i++) {
      for (int64_t k = ps->pfirst[i]; k < ps->pfirst[i + 1]; k++)
        if (ps->touch[c][k])
          put_carry(w, ps->id[i], ps->id[ps->pj[k]], ps->hs[c] + 3 * k, ps->hr[c] ? ps->hr[c] + 3 * k : NULL,
                    ps->hd[c] ? ps->hd[c] + 3 * k : NULL);
      for (int64_t k = ps->wfirst[i]; k < ps->wfirst[i + 1]; k++)
        if (ps->wtouch[c][k])
          put_carry(w, ps->id[i], -1 - (int64_t)ps->wj[k], ps->whs[c] + 3 * k, ps->whr[c] ? ps->whr[c] + 3 * k : NULL,
                    ps->whd[c] + 3 * k);
    }
  }
  granula__w_end(w);

  /* the reactions of the last evaluation, so that contact accessors answer
   * the same right after a load (they read these instead of re-evaluating) */
  int have_r = ps->list_valid && ps->contacts_valid && ps->rbuf == ps->cur && !ps->rflag_dirty;
  int64_t np = have_r ? ps->npairs : 0, nw = have_r ? ps->nwpairs : 0;
  granula__w_begin(w, TAG_RCT, 20 + 48 * (uint64_t)np + 24 * (uint64_t)nw);
  granula__w_u32(w, (uint32_t)have_r);
  granula__w_i64(w, np);
  granula__w_i64(w, nw);
  /* a pair that does not touch has no reaction: its slot is not written by
   * the kernels (whatever memory held), so zeros go to the stream */
  static const double z6[6];
  for (int64_t k = 0; k < np && !w->status; k++)
    granula__w_f64s(w, ps->touch[c][k] ? ps->rreact + 6 * (int64_t)ps->revpos[k] : z6, 6);
  for (int64_t k = 0; k < nw && !w->status; k++) granula__w_f64s(w, ps->wtouch[c][k] ? ps->wreact[c] + 3 * k : z6, 3);
  granula__w_end(w);
  return w->status;
}

int granula_particles_save(const granula_particles *ps, granula_write_fn write, void *user) {
  if (!ps) return GRANULA_E_INVALID;
  if (!write) return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_save: write is NULL");
  granula__wstream *w = granula__malloc(ps->ctx, sizeof *w);
  if (!w) return granula__error(ps->ctx, GRANULA_E_NOMEM, "granula_particles_save: out of memory (stream buffers)");
  int st = granula__wstream_open(w, ps->ctx, "granula_particles_save", GRANULA__CKPT_PARTICLES, write, user);
  if (!st) st = ps_write(ps, w);
  if (!st) st = granula__wstream_finish(w);
  granula__wstream_abort(w);
  granula__free(ps->ctx, w);
  return st;
}

/* ------------------------------------------------------------ load */

typedef struct {
  int64_t n, next_id;
  int list_valid, forces_valid, has_fluid;
  int have_r;
  int64_t rnp, rnw;
  double *rr, *rw; /* reactions, list order */
  double wext_slots; /* the per-particle external work of a checkpoint written before session 5 (its
                        steps kept the work per slot; now it is all in wext_removed), slot order */
} pload;

static int fin3(const double *a) { return isfinite(a[0]) && isfinite(a[1]) && isfinite(a[2]); }

static int nomem(granula__rstream *r, const char *what) {
  r->status = granula__error(r->ctx, GRANULA_E_NOMEM, "%s: out of memory (%s)", r->fn, what);
  return r->status;
}

static int read_cfg(granula__rstream *r, granula_particles *t, uint64_t len) {
  if (len < CFG_BYTES) return granula__r_fail(r, "payload of %llu bytes (expected >= %d)", (unsigned long long)len, CFG_BYTES);
  uint32_t hb, per[3], law;
  granula__r_f64(r, &t->dt);
  granula__r_f64s(r, t->g, 3);
  granula__r_u32(r, &hb);
  granula__r_f64s(r, t->lo, 3);
  granula__r_f64s(r, t->hi, 3);
  for (int d = 0; d < 3; d++) granula__r_u32(r, &per[d]);
  granula__r_u32(r, &law);
  granula__r_f64(r, &t->skin_user);
  if (r->status) return r->status;
  if (!isfinite(t->dt) || t->dt < 0 || !fin3(t->g) || !isfinite(t->skin_user) || hb > 1 ||
      (law != GRANULA_CONTACT_LINEAR && law != GRANULA_CONTACT_HERTZ_MINDLIN))
    return granula__r_fail(r, "invalid configuration (dt %g, law %u, box flag %u)", t->dt, (unsigned)law, (unsigned)hb);
  t->has_box = (int)hb;
  t->law = (int)law;
  for (int d = 0; d < 3; d++) {
    if (per[d] > 1) return granula__r_fail(r, "periodic[%d] = %u", d, (unsigned)per[d]);
    t->periodic[d] = (int)per[d];
    if (hb && !(isfinite(t->lo[d]) && isfinite(t->hi[d]) && t->hi[d] > t->lo[d]))
      return granula__r_fail(r, "box axis %d [%g, %g] is invalid", d, t->lo[d], t->hi[d]);
  }
  return GRANULA_OK;
}

static int read_mat(granula__rstream *r, granula_particles *t, uint64_t len) {
  uint32_t nm, no;
  if (granula__r_u32(r, &nm)) return r->status;
  if (nm > 1u << 16 || (uint64_t)nm * GR_NKEYS * 8 + 8 > len) return granula__r_fail(r, "%u materials do not fit", (unsigned)nm);
  for (uint32_t m = 0; m < nm; m++) {
    int idx;
    if (granula_particles_add_material(t, &idx) != GRANULA_OK) return nomem(r, "materials");
    double v[GR_NKEYS];
    if (granula__r_f64s(r, v, GR_NKEYS)) return r->status;
    for (int k = 1; k <= GR_NKEYS; k++) {
      if (!granula__material_value_ok(k, v[k - 1]))
        return granula__r_fail(r, "material %u: %s = %g is invalid", (unsigned)m, granula__material_key_name(k), v[k - 1]);
      t->mat[idx].v[k] = v[k - 1];
    }
  }
  if (granula__r_u32(r, &no)) return r->status;
  if (no > 1u << 20 || (uint64_t)no * 20 > r->left) return granula__r_fail(r, "%u pair overrides do not fit", (unsigned)no);
  for (uint32_t o = 0; o < no; o++) {
    uint32_t a, b, key;
    double v;
    granula__r_u32(r, &a);
    granula__r_u32(r, &b);
    granula__r_u32(r, &key);
    granula__r_f64(r, &v);
    if (r->status) return r->status;
    if (a >= nm || b >= nm || !granula__material_key_ok((int)key) || !granula__material_value_ok((int)key, v))
      return granula__r_fail(r, "pair override %u (%u, %u, key %u, %g) is invalid", (unsigned)o, (unsigned)a, (unsigned)b,
                             (unsigned)key, v);
    int st = granula_particles_set_pair(t, (int)a, (int)b, (int)key, v);
    if (st == GRANULA_E_NOMEM) return nomem(r, "pair overrides");
    if (st) return granula__r_fail(r, "pair override %u refused", (unsigned)o);
  }
  return GRANULA_OK;
}

static int read_wal(granula__rstream *r, granula_particles *t, uint64_t len) {
  uint32_t nw;
  if (granula__r_u32(r, &nw)) return r->status;
  if (nw > 1u << 20 || (uint64_t)nw * WALL_BYTES + 4 > len) return granula__r_fail(r, "%u walls do not fit", (unsigned)nw);
  for (uint32_t k = 0; k < nw; k++) {
    gr_wall wl;
    uint32_t act, mat;
    memset(&wl, 0, sizeof wl);
    granula__r_u32(r, &act);
    granula__r_u32(r, &mat);
    granula__r_f64s(r, wl.p0, 3);
    granula__r_f64s(r, wl.n, 3);
    granula__r_f64s(r, wl.v, 3);
    granula__r_f64(r, &wl.t0);
    granula__r_f64s(r, wl.force[0], 3);
    granula__r_f64s(r, wl.force[1], 3);
    granula__r_f64s(r, wl.p_build, 3);
    granula__r_f64s(r, wl.pcur, 3);
    if (r->status) return r->status;
    double nn = sqrt(wl.n[0] * wl.n[0] + wl.n[1] * wl.n[1] + wl.n[2] * wl.n[2]);
    if (act > 1 || (int64_t)mat >= t->nmat || !fin3(wl.p0) || !fin3(wl.v) || !isfinite(wl.t0) || !(fabs(nn - 1.0) < 1e-9) ||
        !fin3(wl.p_build) || !fin3(wl.pcur))
      return granula__r_fail(r, "wall %u is invalid", (unsigned)k);
    int idx;
    int st = granula_particles_add_wall(t, wl.p0, wl.n, (int)mat, &idx);
    if (st == GRANULA_E_NOMEM) return nomem(r, "walls");
    if (st) return granula__r_fail(r, "wall %u refused", (unsigned)k);
    wl.active = (int)act;
    wl.mat = (int)mat;
    t->wall[idx] = wl; /* exact normal and state (add_wall renormalised) */
  }
  return GRANULA_OK;
}

static int cmp_i64(const void *a, const void *b) {
  int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
  return x < y ? -1 : x > y;
}

static int read_par(granula__rstream *r, granula_particles *t, pload *L, uint64_t len) {
  const char *fn = r->fn;
  int64_t n = L->n;
  uint64_t rec = PREC_BASE + (L->has_fluid ? PREC_FLUID : 0);
  if ((uint64_t)n * rec != len) return granula__r_fail(r, "payload of %llu bytes for %lld particles", (unsigned long long)len, (long long)n);
  if (n == 0) return GRANULA_OK;
  if (granula__ps_grow_all(t, n) ||
      granula__grow(t->ctx, (void **)&t->slot_of_id, &t->cap_slot_of_id, L->next_id + 1, sizeof(int32_t)))
    return nomem(r, "particles");
  if (L->has_fluid) {
    /* allocates the optional fluid arrays (set with count 0 is not enough: use the setter on one particle) */
    t->nlocal = 1;
    t->rank_id[0] = 0;
    t->slot_of_id[0] = 0;
    t->id[0] = 0;
    double zero = 0.0;
    int st = granula_particles_set(t, GRANULA_P_DRAG_COEFF, 0, 1, &zero);
    t->nlocal = 0;
    if (st == GRANULA_E_NOMEM) return nomem(r, "fluid-force fields");
    if (st) return granula__r_fail(r, "cannot allocate the fluid-force fields (%s)", granula_status_name(st));
  }
  for (int64_t q = 0; q < L->next_id + 1; q++) t->slot_of_id[q] = -1;
  for (int64_t s = 0; s < n; s++) {
    int64_t id, mat, fx;
    double a[31];
    const int na = L->has_fluid ? 31 : 21;
    granula__r_i64(r, &id);
    granula__r_i64(r, &mat);
    granula__r_i64(r, &fx);
    if (granula__r_f64s(r, a, (size_t)na)) return r->status;
    if (id < 0 || id >= L->next_id || t->slot_of_id[id] >= 0) return granula__r_fail(r, "particle %lld: id %lld invalid or repeated", (long long)s, (long long)id);
    if (mat < 0 || mat >= t->nmat || (fx != 0 && fx != 1))
      return granula__r_fail(r, "particle %lld: material %lld or fixed flag %lld invalid", (long long)s, (long long)mat, (long long)fx);
    for (int k = 0; k < na; k++)
      if (!isfinite(a[k])) return granula__r_fail(r, "particle %lld: value %d is not finite", (long long)s, k);
    if (!(a[3] > 0)) return granula__r_fail(r, "particle %lld: radius %g", (long long)s, a[3]);
    for (int b = 0; b < 2; b++) {
      memcpy(t->x[b] + 4 * s, a, 4 * sizeof(double));
      memcpy(t->v[b] + 3 * s, a + 4, 3 * sizeof(double));
      memcpy(t->w[b] + 3 * s, a + 7, 3 * sizeof(double));
      memcpy(t->f[b] + 3 * s, a + 10, 3 * sizeof(double));
      memcpy(t->t[b] + 3 * s, a + 13, 3 * sizeof(double));
      t->diss[b][s] = a[16];
    }
    L->wext_slots += a[17];
    memcpy(t->xbuild + 3 * s, a + 18, 3 * sizeof(double));
    if (L->has_fluid) {
      memcpy(t->fext + 3 * s, a + 21, 3 * sizeof(double));
      t->dragc[s] = a[24];
      memcpy(t->dragu + 3 * s, a + 25, 3 * sizeof(double));
      memcpy(t->ffluid + 3 * s, a + 28, 3 * sizeof(double));
    }
    t->id[s] = id;
    t->matid[s] = (int)mat;
    t->fixed[s] = (unsigned char)fx;
    t->ncontact[s] = 0;
    t->slot_of_id[id] = (int32_t)s;
  }
  (void)fn;
  return GRANULA_OK;
}

static int read_sta(granula__rstream *r, granula_particles *t, pload *L, uint64_t len) {
  if (len < STA_BYTES) return granula__r_fail(r, "payload of %llu bytes (expected >= %d)", (unsigned long long)len, STA_BYTES);
  uint32_t lv, fv, hf;
  granula__r_f64(r, &t->time);
  granula__r_i64(r, &t->step);
  granula__r_f64(r, &t->lost);
  granula__r_f64(r, &t->diss_removed);
  granula__r_f64(r, &t->wext_removed);
  granula__r_i64(r, &t->rebuilds);
  granula__r_i64(r, &L->next_id);
  granula__r_i64(r, &L->n);
  granula__r_u32(r, &lv);
  granula__r_u32(r, &fv);
  granula__r_u32(r, &hf);
  if (r->status) return r->status;
  if (!isfinite(t->time) || t->step < 0 || !isfinite(t->lost) || !isfinite(t->diss_removed) || !isfinite(t->wext_removed) ||
      lv > 1 || fv > 1 || hf > 1)
    return granula__r_fail(r, "invalid counters or flags");
  if (L->next_id < 0 || L->next_id > (int64_t)INT32_MAX || L->n < 0 || L->n > L->next_id || L->n > MAX_PARTICLES)
    return granula__r_fail(r, "%lld particles with next id %lld", (long long)L->n, (long long)L->next_id);
  L->list_valid = (int)lv;
  L->forces_valid = (int)fv;
  L->has_fluid = (int)hf;
  return GRANULA_OK;
}

static int read_his(granula__rstream *r, granula_particles *t, uint64_t len) {
  int64_t nh;
  if (granula__r_i64(r, &nh)) return r->status;
  if (nh < 0 || (uint64_t)nh > (len - 8) / HIS_BYTES) return granula__r_fail(r, "%lld histories do not fit", (long long)nh);
  if (granula__grow(t->ctx, (void **)&t->carry, &t->cap_carry, nh + 1, sizeof(gr_carry))) return nomem(r, "contact histories");
  for (int64_t e = 0; e < nh; e++) {
    gr_carry *q = &t->carry[e];
    granula__r_i64(r, &q->a);
    granula__r_i64(r, &q->b);
    granula__r_f64s(r, q->s, 3);
    granula__r_f64s(r, q->r, 3);
    granula__r_f64s(r, q->fd, 3);
    if (r->status) return r->status;
    if (!fin3(q->s) || !fin3(q->r) || !fin3(q->fd)) return granula__r_fail(r, "history %lld is not finite", (long long)e);
  }
  t->ncarry = nh;
  t->have_carry = 1;
  return GRANULA_OK;
}

static int read_rct(granula__rstream *r, granula_particles *t, pload *L, uint64_t len) {
  uint32_t hv;
  granula__r_u32(r, &hv);
  granula__r_i64(r, &L->rnp);
  granula__r_i64(r, &L->rnw);
  if (r->status) return r->status;
  if (hv > 1 || L->rnp < 0 || L->rnw < 0 || (uint64_t)L->rnp > (len - 20) / 48 ||
      (uint64_t)L->rnw > (len - 20 - 48 * (uint64_t)L->rnp) / 24)
    return granula__r_fail(r, "reaction counts %lld, %lld do not fit", (long long)L->rnp, (long long)L->rnw);
  L->rr = granula__malloc(t->ctx, (size_t)L->rnp * 48 + 8);
  L->rw = granula__malloc(t->ctx, (size_t)L->rnw * 24 + 8);
  if (!L->rr || !L->rw) return nomem(r, "reactions");
  granula__r_f64s(r, L->rr, 6 * (size_t)L->rnp);
  granula__r_f64s(r, L->rw, 3 * (size_t)L->rnw);
  L->have_r = (int)hv;
  return r->status;
}

/* After all chunks: ranks, masses, and the neighbour list of the last
 * rebuild.  Returns a status (the target is not involved yet). */
static int ps_finish(granula__rstream *r, granula_particles *t, pload *L) {
  const char *fn = r->fn;
  int64_t n = L->n;
  t->nlocal = n;
  t->next_id = L->next_id;
  t->wext_removed += L->wext_slots;
  for (int64_t s = 0; s < n; s++) t->rank_id[s] = t->id[s];
  if (n > 1) qsort(t->rank_id, (size_t)n, sizeof(int64_t), cmp_i64);
  for (int64_t e = 0; e < t->ncarry; e++) {
    const gr_carry *q = &t->carry[e];
    int okb = q->b >= 0 ? (q->b < t->next_id && t->slot_of_id[q->b] >= 0) : (-1 - q->b < t->nwall);
    if (q->a < 0 || q->a >= t->next_id || t->slot_of_id[q->a] < 0 || !okb)
      return granula__r_fail(r, "contact history %lld names unknown particles or walls (%lld, %lld)", (long long)e,
                             (long long)q->a, (long long)q->b);
  }
  for (int64_t s = 0; s < n; s++) granula__ps_set_mass(t, s);
  int st;
  if (L->list_valid && n > 0) {
    /* a list was valid, so the scene was committed once: it commits again */
    st = granula__ps_commit(t, fn);
    if (st == GRANULA_E_NOMEM) return nomem(r, "pair tables");
    if (st) return granula__r_fail(r, "the scene of the checkpoint does not commit (%s)", granula_status_name(st));
    /* the list of the last rebuild: positions and wall points of then */
    int c = t->cur;
    double *xs = granula__malloc(t->ctx, (size_t)n * 3 * sizeof(double));
    double *ws = granula__malloc(t->ctx, (size_t)(t->nwall + 1) * 4 * sizeof(double));
    if (!xs || !ws) {
      granula__free(t->ctx, xs);
      granula__free(t->ctx, ws);
      return nomem(r, "list reconstruction");
    }
    for (int64_t s = 0; s < n; s++)
      for (int d = 0; d < 3; d++) {
        xs[3 * s + d] = t->x[c][4 * s + d];
        t->x[c][4 * s + d] = t->xbuild[3 * s + d];
      }
    for (int k = 0; k < t->nwall; k++) {
      gr_wall *wl = &t->wall[k];
      memcpy(ws + 4 * k, wl->p0, 3 * sizeof(double));
      ws[4 * k + 3] = wl->t0;
      memcpy(wl->p0, wl->p_build, 3 * sizeof(double));
      wl->t0 = t->time;
    }
    int64_t rebuilds = t->rebuilds;
    double pb[3];
    int64_t *ids0 = granula__malloc(t->ctx, (size_t)n * sizeof(int64_t));
    if (!ids0) {
      granula__free(t->ctx, xs);
      granula__free(t->ctx, ws);
      return nomem(r, "list reconstruction");
    }
    memcpy(ids0, t->id, (size_t)n * sizeof(int64_t));
    st = granula__neighbor_rebuild(t, fn);
    /* the rebuild must keep the saved slot order (it sorts, stably, what is sorted) */
    for (int64_t s = 0; s < n && !st; s++)
      if (t->id[s] != ids0[s]) st = GRANULA_E_STATE;
    for (int64_t s = 0; s < n; s++)
      for (int d = 0; d < 3; d++) t->x[c][4 * s + d] = t->x[c ^ 1][4 * s + d] = xs[3 * s + d];
    if (!st) granula__ghost_forward(t, c); /* periodic images at the current positions */
    for (int k = 0; k < t->nwall; k++) {
      gr_wall *wl = &t->wall[k];
      memcpy(pb, wl->p0, sizeof pb);
      memcpy(wl->p0, ws + 4 * k, 3 * sizeof(double));
      wl->t0 = ws[4 * k + 3];
      memcpy(wl->p_build, pb, sizeof pb);
    }
    granula__free(t->ctx, xs);
    granula__free(t->ctx, ws);
    granula__free(t->ctx, ids0);
    t->rebuilds = rebuilds;
    if (st == GRANULA_E_NOMEM) return nomem(r, "neighbour list");
    if (st) return granula__r_fail(r, "the neighbour list of the checkpoint cannot be rebuilt (%s)", granula_status_name(st));
  }
  t->forces_valid = L->forces_valid;
  t->contacts_valid = 0;
  if (L->have_r && t->list_valid) { /* as saved, also when the forces are to be recomputed (forces_valid 0) */
    if (L->rnp != t->npairs || L->rnw != t->nwpairs)
      return granula__r_fail(r, "%lld reactions for %lld listed pairs, %lld for %lld wall pairs", (long long)L->rnp,
                             (long long)t->npairs, (long long)L->rnw, (long long)t->nwpairs);
    for (int64_t k = 0; k < t->npairs; k++) memcpy(t->rreact + 6 * (int64_t)t->revpos[k], L->rr + 6 * k, 6 * sizeof(double));
    if (t->nwpairs) memcpy(t->wreact[t->cur], L->rw, (size_t)t->nwpairs * 3 * sizeof(double));
    t->contacts_valid = 1;
  }
  return GRANULA_OK;
}

/* ---- the loader, in pieces (src/core/stream.h): the coupler checkpoint
 * feeds it the particle chunks of its own stream ---- */

struct granula__ps_loader {
  granula_particles *ps; /* target */
  granula_particles *t;  /* new state, parsed */
  pload L;
  int next; /* chunks of `order` seen */
};

static const uint32_t order[6] = {TAG_CFG, TAG_MAT, TAG_WAL, TAG_STA, TAG_PAR, TAG_HIS};

int granula__ps_loader_new(granula_particles *ps, granula__ps_loader **out) {
  *out = NULL;
  granula__ps_loader *P = granula__calloc(ps->ctx, 1, sizeof *P);
  if (!P) return granula__error(ps->ctx, GRANULA_E_NOMEM, "granula_particles_load: out of memory (loader)");
  int st = granula_particles_create(ps->ctx, &P->t);
  if (st) {
    granula__free(ps->ctx, P);
    return st;
  }
  P->ps = ps;
  *out = P;
  return GRANULA_OK;
}

int granula__ps_loader_chunk(granula__ps_loader *P, granula__rstream *r, uint32_t tag, uint64_t len, int *handled) {
  granula_particles *t = P->t;
  pload *L = &P->L;
  int known = -1;
  for (int i = 0; i < 6; i++)
    if (tag == order[i]) known = i;
  *handled = known >= 0 || tag == TAG_RCT;
  if (tag == TAG_RCT) {
    if (P->next != 6 || L->rr) return granula__r_fail(r, "out of order or repeated");
    return read_rct(r, t, L, len);
  }
  if (known < 0) return GRANULA_OK;
  if (known != P->next) return granula__r_fail(r, "out of order or repeated");
  P->next++;
  return known == 0   ? read_cfg(r, t, len)
         : known == 1 ? read_mat(r, t, len)
         : known == 2 ? read_wal(r, t, len)
         : known == 3 ? read_sta(r, t, L, len)
         : known == 4 ? read_par(r, t, L, len)
                      : read_his(r, t, len);
}

int granula__ps_loader_finish(granula__ps_loader *P, granula__rstream *r) {
  if (P->next != 6) return granula__r_fail(r, "the checkpoint lacks particle chunk %d of 6", P->next + 1);
  return ps_finish(r, P->t, &P->L);
}

void granula__ps_loader_commit(granula__ps_loader *P) {
  /* swap the whole state; the handle's identity (users) stays */
  granula_particles *ps = P->ps, *t = P->t;
  struct granula_particles tmp = *ps;
  *ps = *t;
  *t = tmp;
  ps->users = t->users;
  t->users = 0;
}

void granula__ps_loader_free(granula__ps_loader *P) {
  if (!P) return;
  granula_ctx *ctx = P->ps->ctx;
  granula__free(ctx, P->L.rr);
  granula__free(ctx, P->L.rw);
  granula_particles_destroy(P->t);
  granula__free(ctx, P);
}

int granula__ps_ckpt_write(const granula_particles *ps, granula__wstream *w) { return ps_write(ps, w); }

int granula_particles_load(granula_particles *ps, granula_read_fn read, void *user) {
  if (!ps) return GRANULA_E_INVALID;
  static const char *fn = "granula_particles_load";
  if (!read) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: read is NULL", fn);
  if (ps->users > 0) return granula__error(ps->ctx, GRANULA_E_STATE, "%s: a coupler uses this particle system", fn);
  granula__rstream *r = granula__malloc(ps->ctx, sizeof *r);
  if (!r) return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory (stream buffers)", fn);
  granula__ps_loader *P = NULL;
  int st = granula__ps_loader_new(ps, &P);
  if (st) {
    granula__free(ps->ctx, r);
    return st;
  }
  st = granula__rstream_open(r, ps->ctx, fn, GRANULA__CKPT_PARTICLES, read, user);
  while (!st) {
    uint32_t tag;
    uint64_t len;
    int handled;
    if ((st = granula__r_next(r, &tag, &len)) || tag == 0) break;
    /* unknown chunks of this major version are skipped by r_end */
    if ((st = granula__ps_loader_chunk(P, r, tag, len, &handled)) || (st = granula__r_end(r))) break;
  }
  if (!st) st = granula__ps_loader_finish(P, r);
  granula__rstream_close(r);
  granula__free(ps->ctx, r);
  if (!st) granula__ps_loader_commit(P);
  granula__ps_loader_free(P);
  return st;
}

int granula_particles_save_file(const granula_particles *ps, const char *path) {
  if (!ps) return GRANULA_E_INVALID;
  granula__file f;
  int st = granula__file_open(&f, ps->ctx, "granula_particles_save_file", path, 1);
  if (st) return st;
  st = granula_particles_save(ps, granula__file_write, &f);
  return granula__file_close(&f, "granula_particles_save_file", st);
}

int granula_particles_load_file(granula_particles *ps, const char *path) {
  if (!ps) return GRANULA_E_INVALID;
  granula__file f;
  int st = granula__file_open(&f, ps->ctx, "granula_particles_load_file", path, 0);
  if (st) return st;
  st = granula_particles_load(ps, granula__file_read, &f);
  return granula__file_close(&f, "granula_particles_load_file", st);
}
