/* Neighbour search: cell grid + Verlet list with a skin, rebuilt when a
 * particle (plus the fastest wall) has moved half the skin since the last
 * build.  At each rebuild the owned particles are wrapped into the periodic
 * box, the ones that left a non-periodic box are removed, the rest are
 * re-sorted in cell order (locality for the kernels), ghosts are imported,
 * and the half list is built: partner j > owner i for owned pairs, and
 * id(owner) < id(source) for pairs with a ghost, so each physical pair
 * appears exactly once.  Contact histories are carried over by id pair
 * through a hash table, so they survive sorting, removal and wrapping. */
#include "particles_internal.h"

#include <math.h>
#include <string.h>

void granula__ps_permute(granula_particles *ps, const int64_t *perm, void *scratch);
void granula__ps_compact(granula_particles *ps, const unsigned char *keep);

/* ------------------------------------------------------------------ history carry */

static uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

static uint64_t key_hash(int64_t a, int64_t b) { return mix64((uint64_t)a * 0x9E3779B97F4A7C15ULL ^ mix64((uint64_t)b)); }

/* Rows of the history extraction go out in at most GR_XBLOCKS blocks
 * (their counts on the stack): count per block (parallel), prefix sum,
 * copy per block (parallel); the entries land in row order, as a serial
 * pass would write them. */
#define GR_XBLOCKS 4096

typedef struct {
  granula_particles *ps;
  int fill;
  int64_t rows; /* rows per block */
  int64_t *base; /* per block: count, then the first entry */
} extract_arg;

static void extract_fn(void *arg, int64_t begin, int64_t end, int worker) {
  (void)worker;
  const extract_arg *xa = arg;
  granula_particles *ps = xa->ps;
  const int c = ps->cur;
  const unsigned char *tp = ps->touch[c], *tw = ps->wtouch[c];
  const double *hs = ps->hs[c], *hr = ps->hr[c], *hd = ps->hd[c];
  for (int64_t blk = begin; blk < end; blk++) {
    const int64_t i0 = blk * xa->rows, i1 = i0 + xa->rows < ps->nlocal ? i0 + xa->rows : ps->nlocal;
    if (!xa->fill) {
      int64_t count = 0;
      for (int64_t k = ps->pfirst[i0]; k < ps->pfirst[i1]; k++) count += tp[k] != 0;
      for (int64_t k = ps->wfirst[i0]; k < ps->wfirst[i1]; k++) count += tw[k] != 0;
      xa->base[blk] = count;
      continue;
    }
    int64_t m = xa->base[blk];
    for (int64_t i = i0; i < i1; i++) {
      for (int64_t k = ps->pfirst[i]; k < ps->pfirst[i + 1]; k++) {
        if (!tp[k]) continue;
        int64_t j = ps->pj[k];
        gr_carry *e = &ps->carry[m++];
        e->a = ps->id[i];
        e->b = ps->id[j];
        for (int d = 0; d < 3; d++) {
          e->s[d] = hs[3 * k + d];
          e->r[d] = hr ? hr[3 * k + d] : 0.0;
          e->fd[d] = hd ? hd[3 * k + d] : 0.0;
        }
      }
      for (int64_t k = ps->wfirst[i]; k < ps->wfirst[i + 1]; k++) {
        if (!tw[k]) continue;
        gr_carry *e = &ps->carry[m++];
        e->a = ps->id[i];
        e->b = -1 - (int64_t)ps->wj[k];
        for (int d = 0; d < 3; d++) {
          e->s[d] = ps->whs[c][3 * k + d];
          e->r[d] = ps->whr[c] ? ps->whr[c][3 * k + d] : 0.0;
          e->fd[d] = ps->whd[c][3 * k + d];
        }
      }
    }
  }
}

/* Copy every active contact history out of the list into the carry table
 * (keyed by ids).  Afterwards the list is invalid.  Allocates first. */
int granula__extract_history(granula_particles *ps, const char *fn) {
  if (!ps->list_valid) return GRANULA_OK;
  int64_t base[GR_XBLOCKS];
  const int64_t n = ps->nlocal;
  int64_t rows = 1024;
  if ((n + rows - 1) / rows > GR_XBLOCKS) rows = (n + GR_XBLOCKS - 1) / GR_XBLOCKS;
  const int64_t nb = (n + rows - 1) / rows;
  extract_arg xa = {ps, 0, rows, base};
  granula__parallel_for_dynamic(ps->ctx, nb, 1, extract_fn, &xa);
  int64_t count = 0;
  for (int64_t b = 0; b < nb; b++) {
    const int64_t c = base[b];
    base[b] = count;
    count += c;
  }
  if (granula__grow(ps->ctx, (void **)&ps->carry, &ps->cap_carry, count + 1, sizeof(gr_carry)))
    return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for %lld contact histories", fn, (long long)count);
  xa.fill = 1;
  granula__parallel_for_dynamic(ps->ctx, nb, 1, extract_fn, &xa);
  ps->ncarry = count;
  ps->have_carry = 1;
  ps->list_valid = 0;
  ps->nghost = 0;
  return GRANULA_OK;
}

/* Hash of the carried histories by (min id, max id) (walls: (id, -1-w)). */
static int carry_hash(granula_particles *ps, const char *fn, int64_t *mask_out) {
  int64_t cap = 16;
  while (cap < 2 * ps->ncarry + 2) cap *= 2;
  if (cap > ps->cap_hash || !ps->hash) {
    /* powers of two, with one doubling of headroom */
    int64_t *h = granula__realloc(ps->ctx, ps->hash, (size_t)(2 * cap) * sizeof(int64_t));
    if (!h) return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for the contact-history table", fn);
    ps->hash = h;
    ps->cap_hash = 2 * cap;
  }
  cap = ps->cap_hash; /* use the whole table: fewer probes */
  int64_t mask = cap - 1;
  for (int64_t h = 0; h < cap; h++) ps->hash[h] = -1;
  for (int64_t e = 0; e < ps->ncarry; e++) {
    int64_t a = ps->carry[e].a, b = ps->carry[e].b;
    int64_t lo = b < 0 ? a : (a < b ? a : b), hi = b < 0 ? b : (a < b ? b : a);
    uint64_t h = key_hash(lo, hi) & (uint64_t)mask;
    while (ps->hash[h] >= 0) h = (h + 1) & (uint64_t)mask;
    ps->hash[h] = e;
  }
  *mask_out = mask;
  return GRANULA_OK;
}

static const gr_carry *carry_find(const granula_particles *ps, int64_t mask, int64_t a, int64_t b) {
  int64_t lo = b < 0 ? a : (a < b ? a : b), hi = b < 0 ? b : (a < b ? b : a);
  uint64_t h = key_hash(lo, hi) & (uint64_t)mask;
  while (ps->hash[h] >= 0) {
    const gr_carry *e = &ps->carry[ps->hash[h]];
    int64_t elo = e->b < 0 ? e->a : (e->a < e->b ? e->a : e->b);
    int64_t ehi = e->b < 0 ? e->b : (e->a < e->b ? e->b : e->a);
    if (elo == lo && ehi == hi) return e;
    h = (h + 1) & (uint64_t)mask;
  }
  return NULL;
}

/* ------------------------------------------------------------------ storage */

static int grow_pairs(granula_particles *ps, int64_t need) {
  void **arr[13] = {(void **)&ps->pj,      (void **)&ps->touch[0], (void **)&ps->touch[1], (void **)&ps->hs[0],
                    (void **)&ps->hs[1],   (void **)&ps->rreact,   (void **)&ps->rflag,    (void **)&ps->hr[0],
                    (void **)&ps->hr[1],   (void **)&ps->hd[0],    (void **)&ps->hd[1],    (void **)&ps->revpos,
                    (void **)&ps->pown};
  size_t el[13] = {sizeof(int32_t),    1, 1, 3 * sizeof(double), 3 * sizeof(double), 6 * sizeof(double), 1,
                   3 * sizeof(double), 3 * sizeof(double), 3 * sizeof(double), 3 * sizeof(double), sizeof(int32_t),
                   sizeof(int32_t)};
  int on[13] = {1, 1, 1, 1, 1, 1, 1, ps->use_rolling, ps->use_rolling, ps->use_damping, ps->use_damping, 1, 1};
  int complete = ps->pj != NULL;
  for (int i = 0; i < 13; i++) {
    if (!on[i] && *arr[i]) {
      granula__free(ps->ctx, *arr[i]);
      *arr[i] = NULL;
    }
    if (on[i] && !*arr[i]) complete = 0;
  }
  if (need <= ps->cap_pairs && complete) return GRANULA_OK;
  int64_t nc = ps->cap_pairs > 0 ? ps->cap_pairs : 1024;
  while (nc < need) nc = nc + nc / 4 + 1024;
  if (nc > INT32_MAX) return GRANULA_E_NOMEM;
  for (int i = 0; i < 13; i++) {
    if (!on[i]) continue;
    void *q = granula__realloc(ps->ctx, *arr[i], (size_t)nc * el[i]);
    if (!q) return GRANULA_E_NOMEM;
    *arr[i] = q;
  }
  ps->cap_pairs = nc;
  return GRANULA_OK;
}

static int grow_wpairs(granula_particles *ps, int64_t need) {
  if (need <= ps->cap_wpairs && ps->wj) return GRANULA_OK;
  int64_t nc = ps->cap_wpairs > 0 ? ps->cap_wpairs : 256;
  while (nc < need) nc = nc + nc / 2;
  void **arr[11] = {(void **)&ps->wj,      (void **)&ps->wtouch[0], (void **)&ps->wtouch[1],
                    (void **)&ps->whs[0],  (void **)&ps->whs[1],    (void **)&ps->wreact[0],
                    (void **)&ps->wreact[1], (void **)&ps->whr[0],  (void **)&ps->whr[1],
                    (void **)&ps->whd[0],  (void **)&ps->whd[1]};
  size_t el[11] = {sizeof(int32_t), 1, 1, 3 * sizeof(double), 3 * sizeof(double), 3 * sizeof(double),
                   3 * sizeof(double), 3 * sizeof(double), 3 * sizeof(double), 3 * sizeof(double), 3 * sizeof(double)};
  for (int i = 0; i < 11; i++) {
    void *q = granula__realloc(ps->ctx, *arr[i], (size_t)nc * el[i]);
    if (!q) return GRANULA_E_NOMEM;
    *arr[i] = q;
  }
  ps->cap_wpairs = nc;
  return GRANULA_OK;
}

/* Wall list: for each free owned slot the active walls whose plane is
 * within R + skin in front of its centre.  A particle whose centre is behind
 * a plane at build time is on the far side and never interacts with it; one
 * that crosses the plane between builds is caught by the kernel as a
 * runaway overlap (delta > R/2). */
#define GR_WALLPT 32 /* walls whose build-time point is computed once per build */

typedef struct {
  granula_particles *ps;
  int fill; /* 0: count into wfirst[i]; 1: write wj from wfirst[i] */
  int npt;
  double pt[GR_WALLPT][3];
} wall_arg;

static void wall_rows_fn(void *arg, int64_t begin, int64_t end, int worker) {
  (void)worker;
  const wall_arg *wa = arg;
  granula_particles *ps = wa->ps;
  const double *x = ps->x[ps->cur];
  for (int64_t i = begin; i < end; i++) {
    int64_t m = wa->fill ? ps->wfirst[i] : 0;
    if (!ps->fixed[i]) { /* a fixed particle never feels a wall */
      const double r = x[4 * i + 3];
      for (int w = 0; w < ps->nwall; w++) {
        const gr_wall *wl = &ps->wall[w];
        if (!wl->active) continue;
        double pw[3];
        const double *p = wa->pt[w < wa->npt ? w : 0];
        if (w >= wa->npt) {
          granula__wall_point(ps, wl, ps->time, pw);
          p = pw;
        }
        double d = (x[4 * i] - p[0]) * wl->n[0] + (x[4 * i + 1] - p[1]) * wl->n[1] + (x[4 * i + 2] - p[2]) * wl->n[2];
        if (d >= r + ps->skin || d <= 0) continue;
        if (wa->fill) ps->wj[m] = (int32_t)w;
        m++;
      }
    }
    if (!wa->fill) ps->wfirst[i] = m;
  }
}

static int wall_list(granula_particles *ps, const char *fn) {
  const int64_t n = ps->nlocal;
  wall_arg wa;
  wa.ps = ps;
  wa.fill = 0;
  wa.npt = ps->nwall < GR_WALLPT ? ps->nwall : GR_WALLPT;
  for (int w = 0; w < wa.npt; w++) granula__wall_point(ps, &ps->wall[w], ps->time, wa.pt[w]);
  /* count (parallel), prefix sum, fill (parallel): rows are independent */
  granula__parallel_for_dynamic(ps->ctx, n, 512, wall_rows_fn, &wa);
  int64_t m = 0;
  for (int64_t i = 0; i < n; i++) {
    const int64_t c = ps->wfirst[i];
    ps->wfirst[i] = m;
    m += c;
  }
  ps->wfirst[n] = m;
  if (grow_wpairs(ps, m > 64 ? m : 64)) return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for the wall list", fn);
  wa.fill = 1;
  granula__parallel_for_dynamic(ps->ctx, n, 512, wall_rows_fn, &wa);
  ps->nwpairs = m;
  return GRANULA_OK;
}

/* ------------------------------------------------------------------ grid */

static inline int64_t cell_coord(double x, double lo, double inv, int64_t n) {
  double c = (x - lo) * inv;
  if (!(c >= 0)) return 0;
  if (c >= (double)(n - 1)) return n - 1;
  return (int64_t)c;
}

static inline int64_t cell_of(const granula_particles *ps, const double *p) {
  int64_t ix = cell_coord(p[0], ps->glo[0], ps->ginv, ps->gn[0]);
  int64_t iy = cell_coord(p[1], ps->glo[1], ps->ginv, ps->gn[1]);
  int64_t iz = cell_coord(p[2], ps->glo[2], ps->ginv, ps->gn[2]);
  return ix + ps->gn[0] * (iy + ps->gn[1] * iz);
}

/* Grid over the bounding box of the owned particles, widened by one cutoff
 * (ghosts live there), bins of at least one cutoff. */
static int setup_grid(granula_particles *ps, const char *fn) {
  const double *x = ps->x[ps->cur];
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (int64_t s = 0; s < ps->nlocal; s++)
    for (int d = 0; d < 3; d++) {
      lo[d] = fmin(lo[d], x[4 * s + d]);
      hi[d] = fmax(hi[d], x[4 * s + d]);
    }
  double cut = ps->cutoff_max;
  double bin = cut;
  int64_t n_all_est = ps->nlocal * 2 + 64;
  for (;;) {
    int64_t total = 1;
    for (int d = 0; d < 3; d++) {
      ps->glo[d] = lo[d] - cut;
      double ext = hi[d] - lo[d] + 2 * cut;
      /* saturated before the cast and the product (far particles: ext beyond the range of int64_t,
       * or infinite; a NaN, inf / inf, gives 1 bin): past 64 n_all_est the branch is the same */
      const double q = ext / bin;
      const int64_t cap = 64 * n_all_est + 1;
      int64_t n = q < (double)cap ? (int64_t)q + 1 : (q == q ? cap : 1);
      if (n < 1) n = 1;
      ps->gn[d] = n;
      if (n > cap / total) {
        total = cap;
        break;
      }
      total *= n;
      if (total > 64 * n_all_est) break;
    }
    if (total <= 8 * n_all_est || total <= 4096) {
      ps->ncell = total;
      break;
    }
    bin *= 1.5;
  }
  ps->ginv = 1.0 / bin;
  if (granula__grow(ps->ctx, (void **)&ps->cell_first, &ps->cap_cell, ps->ncell + 2, sizeof(int64_t)))
    return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for %lld cells", fn, (long long)ps->ncell);
  return GRANULA_OK;
}

/* Counting sort of items [0, n) into cells (cell_first, cell_items). */
static int bin_items(granula_particles *ps, int64_t n, const char *fn) {
  if (granula__grow(ps->ctx, (void **)&ps->cell_items, &ps->cap_items, n + 1, sizeof(int32_t)) ||
      granula__grow(ps->ctx, (void **)&ps->scratch_i64, &ps->cap_scratch_i64, n + 1, sizeof(int64_t)))
    return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for the cell list", fn);
  int64_t *cf = ps->cell_first, *cell = ps->scratch_i64;
  const double *x = ps->x[ps->cur];
  memset(cf, 0, (size_t)(ps->ncell + 2) * sizeof(int64_t));
  for (int64_t s = 0; s < n; s++) {
    cell[s] = cell_of(ps, x + 4 * s);
    cf[cell[s] + 2]++;
  }
  for (int64_t c = 0; c < ps->ncell; c++) cf[c + 2] += cf[c + 1];
  for (int64_t s = 0; s < n; s++) ps->cell_items[cf[cell[s] + 1]++] = (int32_t)s;
  /* now cf[c] .. cf[c+1] is cell c */
  return GRANULA_OK;
}

/* ------------------------------------------------------------------ pair rows */

typedef struct {
  granula_particles *ps;
  int fill; /* 0: count into pfirst[i]; 1: write pj from pfirst[i] */
  int32_t *keep; /* GR_ROWKEEP partners per slot kept by the count pass (the rebuild's scratch) */
} row_arg;

/* Partners the count pass keeps per row, so that the fill pass copies
 * instead of searching again (rows hold ~3 partners; a longer row is
 * searched again).  The rebuild's scratch holds 64 bytes per slot. */
#define GR_ROWKEEP 16

/* The half-list row of owner i: partners j > i (owned) or ghosts whose
 * source id is larger, within R_i + R_j + skin, in ascending slot order. */
static void rows_fn(void *arg, int64_t begin, int64_t end, int worker) {
  (void)worker;
  row_arg *ra = arg;
  granula_particles *ps = ra->ps;
  const double *restrict x = ps->x[ps->cur];
  const int64_t *restrict id = ps->id;
  const int64_t *restrict cf = ps->cell_first;
  const int32_t *restrict items = ps->cell_items;
  const double skin = ps->skin;
  const double *restrict im = ps->inv_mass; /* 0 for fixed particles (and their images) */
  const int64_t n = ps->nlocal, gx = ps->gn[0], gy = ps->gn[1], gz = ps->gn[2];
  int32_t *restrict pj = ps->pj;
  for (int64_t i = begin; i < end; i++) {
    const double xi = x[4 * i], yi = x[4 * i + 1], zi = x[4 * i + 2], ri = x[4 * i + 3];
    const int64_t ix = cell_coord(xi, ps->glo[0], ps->ginv, gx), iy = cell_coord(yi, ps->glo[1], ps->ginv, gy),
                  iz = cell_coord(zi, ps->glo[2], ps->ginv, gz);
    const int fixed_i = im[i] == 0.0;
    const int64_t ci = ix + gx * (iy + gy * iz);
    int64_t a = ra->fill ? ps->pfirst[i] : 0, np = a;
    int32_t *restrict kp = ra->keep + GR_ROWKEEP * i;
    if (ra->fill && ps->pfirst[i + 1] - a <= GR_ROWKEEP) {
      /* the count pass kept the whole row */
      for (int64_t u = a; u < ps->pfirst[i + 1]; u++) pj[u] = kp[u - a];
      np = ps->pfirst[i + 1];
      goto sort;
    }
    for (int64_t cz = iz - 1; cz <= iz + 1; cz++) {
      if (cz < 0 || cz >= gz) continue;
      for (int64_t cy = iy - 1; cy <= iy + 1; cy++) {
        if (cy < 0 || cy >= gy) continue;
        for (int64_t cx = ix - 1; cx <= ix + 1; cx++) {
          if (cx < 0 || cx >= gx) continue;
          const int64_t c = cx + gx * (cy + gy * cz);
          int64_t q0 = cf[c];
          if (c < ci) {
            /* owned slots are in cell order: every owned item of a lower
             * cell is below i, so only its ghosts (binned after the owned
             * items of the cell) can be partners */
            int64_t q = cf[c + 1];
            while (q > q0 && items[q - 1] >= n) q--;
            q0 = q;
          }
          for (int64_t q = q0; q < cf[c + 1]; q++) {
            const int64_t j = items[q];
            if (j < n) {
              if (j <= i) continue;
            } else if (!(id[i] < id[j])) {
              continue;
            }
            if (fixed_i && im[j] == 0.0) continue; /* two fixed particles: no contact */
            const double dx = xi - x[4 * j], dy = yi - x[4 * j + 1], dz = zi - x[4 * j + 2];
            const double rc = ri + x[4 * j + 3] + skin;
            if (dx * dx + dy * dy + dz * dz >= rc * rc) continue;
            if (ra->fill)
              pj[np] = (int32_t)j;
            else if (np < GR_ROWKEEP)
              kp[np] = (int32_t)j;
            np++;
          }
        }
      }
    }
    if (!ra->fill) {
      ps->pfirst[i] = np;
      continue;
    }
  sort:
    for (int64_t u = a; u < np; u++) ps->pown[u] = (int32_t)i;
    /* deterministic order inside the row: ascending partner slot */
    for (int64_t u = a + 1; u < np; u++) {
      const int32_t v = pj[u];
      int64_t w = u - 1;
      while (w >= a && pj[w] > v) {
        pj[w + 1] = pj[w];
        w--;
      }
      pj[w + 1] = v;
    }
  }
}

/* Carried histories into the slots of rows [begin, end) of the new list
 * (rows are independent: the same for any thread count). */
typedef struct {
  granula_particles *ps;
  int64_t mask;
} carry_arg;

static void carry_fn(void *arg, int64_t begin, int64_t end, int worker) {
  (void)worker;
  const carry_arg *ca = arg;
  granula_particles *ps = ca->ps;
  const int c = ps->cur;
  const int64_t *id = ps->id;
  for (int64_t i = begin; i < end; i++) {
    for (int64_t k = ps->pfirst[i]; k < ps->pfirst[i + 1]; k++) {
      const gr_carry *e = ps->ncarry ? carry_find(ps, ca->mask, id[i], id[ps->pj[k]]) : NULL;
      double sg = e && e->a == id[i] ? 1.0 : -1.0;
      ps->touch[c][k] = e != NULL;
      for (int d = 0; d < 3; d++) {
        ps->hs[c][3 * k + d] = e ? sg * e->s[d] : 0.0;
        if (ps->hr[c]) ps->hr[c][3 * k + d] = e ? sg * e->r[d] : 0.0;
        if (ps->hd[c]) ps->hd[c][3 * k + d] = e ? sg * e->fd[d] : 0.0;
      }
    }
    for (int64_t k = ps->wfirst[i]; k < ps->wfirst[i + 1]; k++) {
      const gr_carry *e = ps->ncarry ? carry_find(ps, ca->mask, id[i], -1 - (int64_t)ps->wj[k]) : NULL;
      ps->wtouch[c][k] = e != NULL;
      for (int d = 0; d < 3; d++) {
        ps->whs[c][3 * k + d] = e ? e->s[d] : 0.0;
        ps->whr[c][3 * k + d] = e ? e->r[d] : 0.0;
        ps->whd[c][3 * k + d] = e ? e->fd[d] : 0.0;
        ps->wreact[c][3 * k + d] = 0.0;
      }
    }
  }
}

/* ------------------------------------------------------------------ rebuild */

static void remove_lost(granula_particles *ps, unsigned char *keep) {
  const double *x = ps->x[ps->cur];
  int64_t nlost = 0;
  for (int64_t s = 0; s < ps->nlocal; s++) {
    keep[s] = 1;
    for (int d = 0; d < 3; d++)
      if (!ps->periodic[d] && (x[4 * s + d] < ps->lo[d] || x[4 * s + d] > ps->hi[d])) keep[s] = 0;
    if (!keep[s]) {
      nlost++;
      granula__log(ps->ctx, GRANULA_LOG_WARN,
                   "granula_particles_step: particle id %lld left the box at (%g, %g, %g), t = %g s; removed",
                   (long long)ps->id[s], x[4 * s], x[4 * s + 1], x[4 * s + 2], ps->time);
    }
  }
  if (nlost) {
    granula__ps_compact(ps, keep);
    ps->lost += (double)nlost;
  }
}

/* Task partition of the owned particles, contiguous ranges with balanced
 * kernel cost.  Weights (units of a few instructions): 8 per owner, 5 per
 * listed pair (the distance filter), +30 per pair that overlaps at the
 * current positions (append, law, scatter), 5 per listed wall and +30 per
 * touching one; chosen so that the two threads of the flowing-column bench
 * execute the same number of instructions in the kernel (callgrind
 * --separate-threads: 584M against 576M over 200 steps; the pair-count
 * partition gave 702M against 440M, the dense lower half holding most
 * contacts).  A pair or wall "overlaps" if it touched in the committed
 * state (touch flags of buffer rbuf; after a rebuild the carried
 * contacts): no distance pass.  Only the speed depends on it: every owner's arithmetic is the
 * same for any partition. */
typedef struct {
  granula_particles *ps;
  double *cost; /* 2 per slot: kernel, kick */
} part_arg;

static void part_cost(const granula_particles *ps, int64_t s, double *c_out, double *g_out) {
  const unsigned char *tp = ps->touch[ps->rbuf], *tw = ps->wtouch[ps->rbuf];
  double c = 8, g = 100;
  if (ps->list_valid) {
    c += 5.0 * (double)(ps->pfirst[s + 1] - ps->pfirst[s]) + 5.0 * (double)(ps->wfirst[s + 1] - ps->wfirst[s]);
    int64_t nt = 0;
    for (int64_t k = ps->pfirst[s]; k < ps->pfirst[s + 1]; k++) nt += tp[k];
    /* kick pass: ~100 per slot, 3 per reverse-list entry and ~25 per
     * reaction (its partner is near in slot order) */
    g += 3.0 * (double)(ps->rfirst[s + 1] - ps->rfirst[s]) + 25.0 * (double)nt;
    for (int64_t k = ps->wfirst[s]; k < ps->wfirst[s + 1]; k++) nt += tw[k];
    c += 30.0 * (double)nt;
  }
  *c_out = c;
  *g_out = g;
}

static void part_fn(void *arg, int64_t b, int64_t e, int worker) {
  (void)worker;
  const part_arg *pa = arg;
  for (int64_t s = b; s < e; s++) part_cost(pa->ps, s, &pa->cost[2 * s], &pa->cost[2 * s + 1]);
}

void granula__partition(granula_particles *ps);
void granula__partition(granula_particles *ps) {
  int T = granula__threads(ps->ctx);
  if (T > GR_MAXWORKERS) T = GR_MAXWORKERS;
  if (T < 1) T = 1;
  ps->ntasks = T;
  const int64_t n = ps->nlocal;
  ps->task_first[0] = ps->gather_first[0] = 0;
  ps->task_first[T] = ps->gather_first[T] = n;
  if (T == 1 || n == 0) return;
  /* the contacts of the committed state (after a rebuild: the carried
   * ones, i.e. those of the last step) stand for the overlaps.  The costs
   * are integers, so the sums are exact in any order. */
  double *cost = NULL;
  if (ps->cap_scratch >= (size_t)n * 2 * sizeof(double)) {
    cost = ps->scratch;
    part_arg pa = {ps, cost};
    granula__parallel_for(ps->ctx, n, 1024, part_fn, &pa);
  }
  double total = 0, gtotal = 0;
  for (int pass = 0; pass < 2; pass++) {
    double acc = 0, gacc = 0;
    int task = 1, gtask = 1;
    for (int64_t s = 0; s < n; s++) {
      double c, g;
      if (cost) {
        c = cost[2 * s];
        g = cost[2 * s + 1];
      } else {
        part_cost(ps, s, &c, &g);
      }
      if (pass == 1) {
        while (task < T && acc >= total * task / T) ps->task_first[task++] = s;
        while (gtask < T && gacc >= gtotal * gtask / T) ps->gather_first[gtask++] = s;
      }
      acc += c;
      gacc += g;
    }
    if (pass == 0) {
      total = acc;
      gtotal = gacc;
    } else {
      while (task < T) ps->task_first[task++] = n;
      while (gtask < T) ps->gather_first[gtask++] = n;
    }
  }
}

int granula__neighbor_rebuild(granula_particles *ps, const char *fn) {
  double t0 = granula__now();
  int st = granula__extract_history(ps, fn);
  if (st) return st;
  ps->nghost = 0;
  int64_t n = ps->nlocal;
  /* scratch for the array permutation */
  size_t need = (size_t)(n + 1) * 64; /* the largest per-slot element (8 doubles) */
  if (ps->cap_scratch < need) {
    void *q = granula__realloc(ps->ctx, ps->scratch, need);
    if (!q) return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for the spatial sort", fn);
    ps->scratch = q;
    ps->cap_scratch = need;
  }
  if (granula__grow(ps->ctx, (void **)&ps->scratch_i64, &ps->cap_scratch_i64, n + 1, sizeof(int64_t)))
    return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for the spatial sort", fn);
  /* 1. wrap, drop lost particles */
  if (ps->has_box) {
    granula__periodic_wrap(ps);
    remove_lost(ps, ps->scratch);
    n = ps->nlocal;
  }
  /* 2. spatial sort in cell order */
  if (n > 0) {
    st = setup_grid(ps, fn);
    if (st) return st;
    st = bin_items(ps, n, fn);
    if (st) return st;
    int64_t *perm = ps->scratch_i64;
    for (int64_t s = 0; s < n; s++) perm[s] = ps->cell_items[s];
    granula__ps_permute(ps, perm, ps->scratch);
  }
  /* 3. ghosts, then bin everything */
  st = granula__periodic_ghosts(ps, fn);
  if (st) return st;
  int64_t nall = n + ps->nghost;
  if (n > 0) {
    st = bin_items(ps, nall, fn);
    if (st) return st;
  }
  /* 4. half list */
  if (granula__grow(ps->ctx, (void **)&ps->pfirst, &ps->cap_pfirst, n + 1, sizeof(int64_t)) ||
      granula__grow(ps->ctx, (void **)&ps->rfirst, &ps->cap_rfirst, n + 1, sizeof(int64_t)) ||
      granula__grow(ps->ctx, (void **)&ps->wfirst, &ps->cap_wfirst, n + 1, sizeof(int64_t)))
    return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for the neighbour list", fn);
  /* count pass (parallel), prefix sum, fill pass (parallel): rows are
   * independent, so the list is the same for any thread count */
  row_arg ra = {ps, 0, ps->scratch}; /* the scratch is free again after the sort */
  granula__parallel_for_dynamic(ps->ctx, n, 128, rows_fn, &ra);
  int64_t np = 0;
  for (int64_t i = 0; i < n; i++) {
    int64_t cnt = ps->pfirst[i];
    ps->pfirst[i] = np;
    np += cnt;
  }
  ps->pfirst[n] = np;
  if (grow_pairs(ps, np + 16)) return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for the neighbour list", fn);
  ra.fill = 1;
  granula__parallel_for_dynamic(ps->ctx, n, 128, rows_fn, &ra);
  ps->npairs = np;
  /* 5. reverse list: pairs whose partner is slot p or an image of p */
  int64_t *rf = ps->rfirst;
  memset(rf, 0, (size_t)(n + 1) * sizeof(int64_t));
  for (int64_t k = 0; k < np; k++) {
    int64_t j = ps->pj[k];
    int64_t tgt = j < n ? j : ps->ghost_src[j - n];
    rf[tgt + 1]++;
  }
  for (int64_t p = 0; p < n; p++) rf[p + 1] += rf[p];
  {
    int64_t *fill = ps->scratch_i64;
    for (int64_t p = 0; p < n; p++) fill[p] = rf[p];
    for (int64_t k = 0; k < np; k++) {
      int64_t j = ps->pj[k];
      int64_t tgt = j < n ? j : ps->ghost_src[j - n];
      ps->revpos[k] = (int32_t)fill[tgt]++;
    }
  }
  /* 6. wall list */
  st = wall_list(ps, fn);
  if (st) return st;
  /* 7. carried histories into the new slots */
  const double *x = ps->x[ps->cur];
  int64_t mask = 0;
  if (ps->have_carry && ps->ncarry > 0) {
    st = carry_hash(ps, fn, &mask);
    if (st) return st;
  }
  carry_arg ca = {ps, mask};
  granula__parallel_for_dynamic(ps->ctx, n, 128, carry_fn, &ca);
  /* 8. reference positions for the displacement trigger */
  for (int64_t s = 0; s < n; s++)
    for (int d = 0; d < 3; d++) ps->xbuild[3 * s + d] = x[4 * s + d];
  for (int w = 0; w < ps->nwall; w++) granula__wall_point(ps, &ps->wall[w], ps->time, ps->wall[w].p_build);
  ps->have_carry = 0;
  ps->ncarry = 0;
  ps->list_valid = 1;
  ps->contacts_valid = 0; /* reactions are recomputed on demand */
  memset(ps->rflag, 0, (size_t)np + 1);
  ps->rflag_dirty = 0;
  ps->rbuf = ps->cur;
  ps->rebuilds++;
  granula__partition(ps);
  ps->t_neigh += granula__now() - t0;
  return GRANULA_OK;
}
