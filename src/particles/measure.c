/* Measures (energies, momentum, contacts, coordination) and the contact
 * accessor.  Sums run serially in slot order, which is the same for every
 * thread count, so measures are bitwise reproducible.  A contact is a pair
 * (or particle-wall pair) that overlaps at the committed positions. */
#include "particles_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int granula__prepare(granula_particles *ps, const char *fn, int check, int contacts);

/* Geometry of pair k (owner i): overlap, unit normal from j to i. */
static double pair_geom(const granula_particles *ps, int64_t i, int64_t k, double n[3], double *rbar, double *rstar) {
  const double *x = ps->x[ps->cur];
  int64_t j = ps->pj[k];
  double d[3], r2 = 0;
  for (int e = 0; e < 3; e++) {
    d[e] = x[4 * i + e] - x[4 * j + e];
    r2 += d[e] * d[e];
  }
  double r = sqrt(r2), rs = x[4 * i + 3] + x[4 * j + 3];
  for (int e = 0; e < 3; e++) n[e] = r > 0 ? d[e] / r : 0.0;
  *rbar = 0.5 * rs;
  *rstar = x[4 * i + 3] * x[4 * j + 3] / rs;
  return rs - r;
}

static double wall_geom(const granula_particles *ps, int64_t i, int64_t k, double *dist) {
  const double *x = ps->x[ps->cur];
  const gr_wall *wl = &ps->wall[ps->wj[k]];
  double p[3];
  granula__wall_point(ps, wl, ps->time, p);
  double d = 0;
  for (int e = 0; e < 3; e++) d += (x[4 * i + e] - p[e]) * wl->n[e];
  *dist = d;
  return x[4 * i + 3] - d;
}

/* Elastic energy of one contact: normal spring + tangential + rolling. */
static double contact_energy(const granula_particles *ps, const gr_pair *p, double delta, double rbar, double rstar,
                             const double *s, const double *m) {
  double e = 0, st;
  if (ps->law == GRANULA_CONTACT_LINEAR) {
    e += 0.5 * p->kn * delta * delta;
    st = p->ks;
  } else {
    double srd = sqrt(rstar * delta);
    e += 0.4 * (4.0 / 3.0) * p->estar * srd * delta * delta; /* 2/5 F_n delta */
    st = 8.0 * p->gstar * srd;
  }
  if (s && st > 0) e += (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]) / (2.0 * st);
  if (m) {
    double kr = (ps->law == GRANULA_CONTACT_LINEAR ? p->beta_ks : p->beta * st) * rbar * rbar;
    if (kr > 0) e += (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) / (2.0 * kr);
  }
  return e;
}

static double elastic(const granula_particles *ps) {
  int b = ps->rbuf;
  double e = 0;
  int nm = ps->nmat_table;
  for (int64_t i = 0; i < ps->nlocal; i++) {
    const gr_pair *row = ps->pair + (int64_t)ps->matid[i] * nm;
    for (int64_t k = ps->pfirst[i]; k < ps->pfirst[i + 1]; k++) {
      double n[3], rbar, rstar;
      double delta = pair_geom(ps, i, k, n, &rbar, &rstar);
      if (!(delta > 0)) continue;
      int t = ps->touch[b][k];
      e += contact_energy(ps, row + ps->matid[ps->pj[k]], delta, rbar, rstar, t ? ps->hs[b] + 3 * k : NULL,
                          t && ps->hr[b] ? ps->hr[b] + 3 * k : NULL);
    }
    for (int64_t k = ps->wfirst[i]; k < ps->wfirst[i + 1]; k++) {
      double dist;
      double delta = wall_geom(ps, i, k, &dist);
      if (!(delta > 0)) continue;
      int t = ps->wtouch[b][k];
      double r = ps->x[ps->cur][4 * i + 3];
      e += contact_energy(ps, row + ps->wall[ps->wj[k]].mat, delta, r, r, t ? ps->whs[b] + 3 * k : NULL,
                          t && ps->use_rolling ? ps->whr[b] + 3 * k : NULL);
    }
  }
  return e;
}

/* Contacts per owned slot (each pair counts for both particles). */
void granula__count_contacts(const granula_particles *cps, int *per);
void granula__count_contacts(const granula_particles *cps, int *per) {
  granula_particles *ps = (granula_particles *)cps;
  if (granula__prepare(ps, "granula_particles_get", 0, 1)) {
    memset(per, 0, (size_t)ps->nlocal * sizeof(int));
    return;
  }
  int64_t n = ps->nlocal;
  memset(per, 0, (size_t)n * sizeof(int));
  for (int64_t i = 0; i < n; i++) {
    for (int64_t k = ps->pfirst[i]; k < ps->pfirst[i + 1]; k++) {
      double nn[3], rbar, rstar;
      if (!(pair_geom(ps, i, k, nn, &rbar, &rstar) > 0)) continue;
      int64_t j = ps->pj[k];
      per[i]++;
      per[j < n ? j : ps->ghost_src[j - n]]++;
    }
    for (int64_t k = ps->wfirst[i]; k < ps->wfirst[i + 1]; k++) {
      double dist;
      if (wall_geom(ps, i, k, &dist) > 0) per[i]++;
    }
  }
}

int granula_particles_measure(const granula_particles *cps, int q, double *out) {
  static const char *fn = "granula_particles_measure";
  if (!cps) return GRANULA_E_INVALID;
  granula_particles *ps = (granula_particles *)cps;
  if (!out) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: out is NULL", fn);
  int c = ps->cur;
  const double *x = ps->x[c], *v = ps->v[c], *w = ps->w[c];
  int64_t n = ps->nlocal;
  switch (q) {
    case GRANULA_M_TIME: *out = ps->time; return GRANULA_OK;
    case GRANULA_M_STEP: *out = (double)ps->step; return GRANULA_OK;
    case GRANULA_M_LOST: *out = ps->lost; return GRANULA_OK;
    case GRANULA_M_REBUILDS: *out = (double)ps->rebuilds; return GRANULA_OK;
    case GRANULA_M_TIMING:
      out[0] = ps->t_neigh;
      out[1] = ps->t_force;
      out[2] = ps->t_integ;
      return GRANULA_OK;
    case GRANULA_M_KINETIC_TRANSLATIONAL: {
      double e = 0;
      for (int64_t s = 0; s < n; s++)
        e += 0.5 * ps->mass[s] * (v[3 * s] * v[3 * s] + v[3 * s + 1] * v[3 * s + 1] + v[3 * s + 2] * v[3 * s + 2]);
      *out = e;
      return GRANULA_OK;
    }
    case GRANULA_M_KINETIC_ROTATIONAL: {
      double e = 0;
      for (int64_t s = 0; s < n; s++) {
        double r = x[4 * s + 3];
        e += 0.5 * 0.4 * ps->mass[s] * r * r * (w[3 * s] * w[3 * s] + w[3 * s + 1] * w[3 * s + 1] + w[3 * s + 2] * w[3 * s + 2]);
      }
      *out = e;
      return GRANULA_OK;
    }
    case GRANULA_M_POTENTIAL: {
      double e = 0;
      for (int64_t s = 0; s < n; s++)
        e -= ps->mass[s] * (ps->g[0] * x[4 * s] + ps->g[1] * x[4 * s + 1] + ps->g[2] * x[4 * s + 2]);
      *out = e;
      return GRANULA_OK;
    }
    case GRANULA_M_MOMENTUM: {
      double p[3] = {0, 0, 0};
      for (int64_t s = 0; s < n; s++)
        for (int d = 0; d < 3; d++) p[d] += ps->mass[s] * v[3 * s + d];
      memcpy(out, p, sizeof p);
      return GRANULA_OK;
    }
    case GRANULA_M_DISSIPATED: {
      double e = ps->diss_removed;
      for (int64_t s = 0; s < n; s++) e += ps->diss[c][s];
      *out = e;
      return GRANULA_OK;
    }
    case GRANULA_M_EXTERNAL_WORK: {
      *out = ps->wext_removed; /* all of it: the steps add their block sums at each commit */
      return GRANULA_OK;
    }
    case GRANULA_M_NEIGHBOR_PAIRS: {
      int st = granula__prepare(ps, fn, 0, 1);
      if (st) return st;
      *out = (double)ps->npairs;
      return GRANULA_OK;
    }
    case GRANULA_M_ELASTIC: {
      int st = granula__prepare(ps, fn, 0, 1);
      if (st) return st;
      *out = elastic(ps);
      return GRANULA_OK;
    }
    case GRANULA_M_CONTACTS:
    case GRANULA_M_COORDINATION: {
      int st = granula__prepare(ps, fn, 0, 1);
      if (st) return st;
      granula__count_contacts(ps, ps->ncontact);
      double total = 0, nfree = 0, sum = 0;
      for (int64_t i = 0; i < n; i++) {
        for (int64_t k = ps->pfirst[i]; k < ps->pfirst[i + 1]; k++) {
          double nn[3], rbar, rstar;
          if (pair_geom(ps, i, k, nn, &rbar, &rstar) > 0) total += 1;
        }
        for (int64_t k = ps->wfirst[i]; k < ps->wfirst[i + 1]; k++) {
          double dist;
          if (wall_geom(ps, i, k, &dist) > 0) total += 1;
        }
        if (!ps->fixed[i]) {
          nfree += 1;
          sum += ps->ncontact[i];
        }
      }
      *out = q == GRANULA_M_CONTACTS ? total : (nfree > 0 ? sum / nfree : 0.0);
      return GRANULA_OK;
    }
    default: return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: unknown quantity %d", fn, q);
  }
}

typedef struct {
  int64_t a, b; /* ids, a < b; walls b = -1 - wall, sorted after */
  int64_t k;    /* pair or wall-pair index */
  int64_t i;    /* owner slot */
  int wall;
} contact_rec;

static int cmp_contact(const void *pa, const void *pb) {
  const contact_rec *x = pa, *y = pb;
  if (x->wall != y->wall) return x->wall - y->wall;
  if (x->a != y->a) return x->a < y->a ? -1 : 1;
  if (x->wall) {
    /* walls: by id, then wall index ascending (b = -1 - wall descending) */
    return x->b == y->b ? 0 : (x->b > y->b ? -1 : 1);
  }
  return x->b == y->b ? 0 : (x->b < y->b ? -1 : 1);
}

int granula_particles_get_contacts(const granula_particles *cps, int64_t first, int64_t count, int64_t *ids, double *data) {
  static const char *fn = "granula_particles_get_contacts";
  if (!cps) return GRANULA_E_INVALID;
  granula_particles *ps = (granula_particles *)cps;
  if (first < 0 || count < 0) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: first = %lld, count = %lld must be >= 0", fn,
                                                    (long long)first, (long long)count);
  int st = granula__prepare(ps, fn, 0, 1);
  if (st) return st;
  int64_t n = ps->nlocal, total = 0;
  for (int64_t i = 0; i < n; i++) {
    for (int64_t k = ps->pfirst[i]; k < ps->pfirst[i + 1]; k++) {
      double nn[3], rbar, rstar;
      if (pair_geom(ps, i, k, nn, &rbar, &rstar) > 0) total++;
    }
    for (int64_t k = ps->wfirst[i]; k < ps->wfirst[i + 1]; k++) {
      double dist;
      if (wall_geom(ps, i, k, &dist) > 0) total++;
    }
  }
  if (first > total || count > total - first)
    return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: range [%lld, %lld) is outside the %lld contacts", fn, (long long)first,
                          (long long)(first + count), (long long)total);
  if (count == 0) return GRANULA_OK;
  contact_rec *rec = granula__malloc(ps->ctx, (size_t)total * sizeof *rec);
  if (!rec) return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for %lld contacts", fn, (long long)total);
  int64_t m = 0;
  for (int64_t i = 0; i < n; i++) {
    for (int64_t k = ps->pfirst[i]; k < ps->pfirst[i + 1]; k++) {
      double nn[3], rbar, rstar;
      if (!(pair_geom(ps, i, k, nn, &rbar, &rstar) > 0)) continue;
      int64_t a = ps->id[i], b = ps->id[ps->pj[k]];
      rec[m++] = (contact_rec){a < b ? a : b, a < b ? b : a, k, i, 0};
    }
    for (int64_t k = ps->wfirst[i]; k < ps->wfirst[i + 1]; k++) {
      double dist;
      if (!(wall_geom(ps, i, k, &dist) > 0)) continue;
      rec[m++] = (contact_rec){ps->id[i], -1 - (int64_t)ps->wj[k], k, i, 1};
    }
  }
  qsort(rec, (size_t)m, sizeof *rec, cmp_contact);
  const double *x = ps->x[ps->cur];
  int b = ps->rbuf;
  for (int64_t q = 0; q < count; q++) {
    const contact_rec *r = &rec[first + q];
    if (ids) {
      ids[2 * q] = r->a;
      ids[2 * q + 1] = r->b;
    }
    if (!data) continue;
    double *o = data + GRANULA_CONTACT_DATA * q;
    int64_t i = r->i, k = r->k;
    double F[3], nrm[3], cp[3], br[3];
    if (!r->wall) {
      int64_t j = ps->pj[k];
      double rbar, rstar;
      double delta = pair_geom(ps, i, k, nrm, &rbar, &rstar);
      int touch = ps->touch[b][k];
      double sg = ps->id[i] == r->a ? 1.0 : -1.0; /* +1: owner is the lower id */
      for (int d = 0; d < 3; d++) {
        double fo = touch ? -ps->rreact[6 * (int64_t)ps->revpos[k] + d] : 0.0; /* force on the owner */
        F[d] = sg * fo;
        cp[d] = x[4 * i + d] - (x[4 * i + 3] - 0.5 * delta) * nrm[d];
        double bo = x[4 * j + d] - x[4 * i + d]; /* owner -> partner */
        br[d] = sg * bo;
      }
    } else {
      double dist;
      wall_geom(ps, i, k, &dist);
      const double *wn = ps->wall[ps->wj[k]].n;
      int touch = ps->wtouch[b][k];
      for (int d = 0; d < 3; d++) {
        nrm[d] = wn[d];
        F[d] = touch ? -ps->wreact[b][3 * k + d] : 0.0;
        cp[d] = x[4 * i + d] - dist * wn[d];
        br[d] = -dist * wn[d];
      }
    }
    double fnn = F[0] * nrm[0] + F[1] * nrm[1] + F[2] * nrm[2];
    for (int d = 0; d < 3; d++) {
      o[d] = cp[d];
      o[3 + d] = br[d];
      o[6 + d] = fnn * nrm[d];
      o[9 + d] = F[d] - fnn * nrm[d];
    }
  }
  granula__free(ps->ctx, rec);
  return GRANULA_OK;
}
