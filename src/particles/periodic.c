/* Periodic boundaries: wrapping and ghost images.
 *
 * A ghost is a read-only copy of a particle that lives outside the owned
 * set: its geometry and velocities are refreshed every step from a source
 * ("forward" communication) and the reactions computed on it are gathered
 * back into the source ("reverse" communication, through the reverse list
 * of the pair arrays).  Periodic images are produced by ghost_import() from
 * records (source, shift); a subdomain decomposition would feed the same
 * function with records received from a neighbour (src = -1 and the
 * particle's data in place of a local source), so the pair search, the
 * contact kernels and the gather never know where a ghost came from. */
#include "particles_internal.h"

#include <math.h>
#include <string.h>

/* Append ghost slots built from records (periodic images of local slots). */
static int ghost_import(granula_particles *ps, const gr_ghost_rec *rec, int64_t n, const char *fn) {
  int64_t base = ps->nlocal + ps->nghost;
  /* headroom: the ghost count fluctuates as particles move */
  int64_t want = ps->nghost + n, room = want + want / 4 + ps->nlocal / 8 + 64;
  if (granula__ps_grow_all(ps, base + n) ||
      (want > ps->cap_ghost && granula__grow(ps->ctx, (void **)&ps->ghost_src, &ps->cap_ghost, room, sizeof(int64_t))))
    return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for %lld ghost particles", fn, (long long)(ps->nghost + n));
  if (want > ps->cap_ghost_shift &&
      granula__grow(ps->ctx, (void **)&ps->ghost_shift, &ps->cap_ghost_shift, room, 4 * sizeof(double)))
    return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for ghost shifts", fn);
  int c = ps->cur;
  for (int64_t k = 0; k < n; k++) {
    int64_t g = base + k, s = rec[k].src;
    int64_t gi = ps->nghost + k;
    ps->ghost_src[gi] = s;
    for (int d = 0; d < 3; d++) ps->ghost_shift[4 * gi + d] = rec[k].shift[d];
    ps->ghost_shift[4 * gi + 3] = 0.0; /* the radius lane: r + 0 = r */
    for (int b = 0; b < 2; b++) {
      for (int d = 0; d < 3; d++) {
        ps->x[b][4 * g + d] = ps->x[c][4 * s + d] + rec[k].shift[d];
        ps->v[b][3 * g + d] = ps->v[c][3 * s + d];
        ps->w[b][3 * g + d] = ps->w[c][3 * s + d];
      }
      ps->x[b][4 * g + 3] = ps->x[c][4 * s + 3];
    }
    ps->mass[g] = ps->mass[s];
    ps->inv_mass[g] = ps->inv_mass[s];
    ps->matid[g] = ps->matid[s];
    ps->id[g] = ps->id[s];
  }
  ps->nghost += n;
  return GRANULA_OK;
}

/* Build the periodic images of every particle within the interaction cutoff
 * of a periodic face, axis by axis (images of images give the edges and
 * corners).  Locals must be wrapped into the box. */
int granula__periodic_ghosts(granula_particles *ps, const char *fn) {
  ps->nghost = 0;
  if (!ps->has_box) return GRANULA_OK;
  double cut = ps->cutoff_max;
  for (int d = 0; d < 3; d++) {
    if (!ps->periodic[d]) continue;
    double L = ps->hi[d] - ps->lo[d];
    int64_t nitems = ps->nlocal + ps->nghost;
    int64_t count = 0;
    const double *x = ps->x[ps->cur];
    for (int64_t s = 0; s < nitems; s++) {
      double p = x[4 * s + d];
      if (p - ps->lo[d] < cut) count++;
      if (ps->hi[d] - p < cut) count++;
    }
    if (count == 0) continue;
    size_t bytes = (size_t)count * sizeof(gr_ghost_rec);
    if (ps->cap_scratch < bytes) {
      void *q = granula__realloc(ps->ctx, ps->scratch, bytes);
      if (!q) return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for ghost records", fn);
      ps->scratch = q;
      ps->cap_scratch = bytes;
    }
    gr_ghost_rec *rec = ps->scratch;
    int64_t k = 0;
    for (int64_t s = 0; s < nitems; s++) {
      double p = x[4 * s + d];
      int64_t src = s < ps->nlocal ? s : ps->ghost_src[s - ps->nlocal];
      const double *base = s < ps->nlocal ? NULL : ps->ghost_shift + 4 * (s - ps->nlocal);
      for (int side = 0; side < 2; side++) {
        int hit = side == 0 ? (p - ps->lo[d] < cut) : (ps->hi[d] - p < cut);
        if (!hit) continue;
        rec[k].src = src;
        for (int e = 0; e < 3; e++) rec[k].shift[e] = base ? base[e] : 0.0;
        rec[k].shift[d] += side == 0 ? L : -L;
        k++;
      }
    }
    int st = ghost_import(ps, rec, k, fn);
    if (st) {
      ps->nghost = 0;
      return st;
    }
  }
  return GRANULA_OK;
}

/* Forward communication: periodic images of the sources in slots [b, e) into the state arrays x,
 * v, w (and the predicted velocities of the damping kernels): a pass that
 * moved the owned slots [b, e) brings their images along, so no other
 * worker waits for it. */
void granula__ghost_forward_range(granula_particles *ps, double *restrict x, double *restrict v, double *restrict w,
                                  int64_t b, int64_t e) {
  const int64_t *restrict src = ps->ghost_src;
  const double *restrict sh = ps->ghost_shift;
  const int64_t n0 = ps->nlocal, ng = ps->nghost;
  const int all = b == 0 && e >= n0;
  double *restrict vp = ps->use_damping ? ps->vp : NULL, *restrict wp = ps->use_damping ? ps->wp : NULL;
  for (int64_t k = 0; k < ng; k++) {
    const int64_t g = n0 + k, s = src[k];
    if (!all && (s < b || s >= e)) continue;
    /* the position plus the shift, and the radius (the spare buffer has none of its own) plus
     * the shift's zero fourth lane: one 4-wide add */
#if defined(__GNUC__)
    typedef double gr_x4 __attribute__((vector_size(4 * sizeof(double))));
    gr_x4 xg, sg;
    memcpy(&xg, x + 4 * s, sizeof xg); /* (loaded first: x[g] and x[s] are the same array) */
    memcpy(&sg, sh + 4 * k, sizeof sg);
    xg += sg;
    memcpy(x + 4 * g, &xg, sizeof xg);
#else
    double xg[4];
    memcpy(xg, x + 4 * s, sizeof xg);
    for (int d = 0; d < 4; d++) xg[d] += sh[4 * k + d];
    memcpy(x + 4 * g, xg, sizeof xg);
#endif
    memcpy(v + 3 * g, v + 3 * s, 3 * sizeof *v);
    memcpy(w + 3 * g, w + 3 * s, 3 * sizeof *w);
    if (vp) {
      memcpy(vp + 3 * g, vp + 3 * s, 3 * sizeof *vp);
      memcpy(wp + 3 * g, wp + 3 * s, 3 * sizeof *wp);
    }
  }
}

/* All periodic images in buffer b. */
void granula__ghost_forward(granula_particles *ps, int b) {
  granula__ghost_forward_range(ps, ps->x[b], ps->v[b], ps->w[b], 0, ps->nlocal);
}

/* Wrap owned positions into [lo, hi) along periodic axes (both buffers'
 * committed copy; x_build follows so that displacements stay meaningful). */
void granula__periodic_wrap(granula_particles *ps) {
  if (!ps->has_box) return;
  double *x = ps->x[ps->cur];
  for (int d = 0; d < 3; d++) {
    if (!ps->periodic[d]) continue;
    double lo = ps->lo[d], L = ps->hi[d] - ps->lo[d];
    for (int64_t s = 0; s < ps->nlocal; s++) {
      double p = x[4 * s + d];
      if (p >= lo && p < lo + L) continue;
      double q = p - L * floor((p - lo) / L);
      if (q >= lo + L || q < lo) q = lo;
      x[4 * s + d] = q;
    }
  }
}

/* A periodic axis must be at least two cutoffs long (each pair then meets
 * through one image at most). */
int granula__periodic_check(granula_particles *ps, const char *fn) {
  if (!ps->has_box) return GRANULA_OK;
  for (int d = 0; d < 3; d++)
    if (ps->periodic[d] && ps->hi[d] - ps->lo[d] < 2.0 * ps->cutoff_max)
      return granula__error(ps->ctx, GRANULA_E_INVALID,
                            "%s: periodic axis %d is %g m long, shorter than twice the interaction range 2 R_max + skin = %g m",
                            fn, d, ps->hi[d] - ps->lo[d], ps->cutoff_max);
  return GRANULA_OK;
}
