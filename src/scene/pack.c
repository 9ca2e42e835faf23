/* Random non-overlapping insertion into a box (random sequential addition),
 * and nothing else: the caller adds the result to a particle system.
 *
 * A uniform cell grid with cells no smaller than the largest diameter (plus
 * the gap) holds the placed spheres as linked lists, so that a trial
 * position is checked against the 27 surrounding cells only. */
#include "scene_internal.h"

#include <stdlib.h>
#include <string.h>

typedef struct {
  double lo[3], len[3];
  int per[3];
  int64_t nc[3];
  double inv[3]; /* cells per metre */
  int64_t *head; /* per cell: last sphere placed there, -1 if none */
  int64_t *next;
  const double *pos;
  const double *rad;
} grid;

static int64_t cell_of(const grid *g, const double *x, int64_t c[3]) {
  for (int k = 0; k < 3; k++) {
    int64_t i = (int64_t)floor((x[k] - g->lo[k]) * g->inv[k]);
    if (i < 0) i = 0;
    if (i >= g->nc[k]) i = g->nc[k] - 1;
    c[k] = i;
  }
  return (c[2] * g->nc[1] + c[1]) * g->nc[0] + c[0];
}

/* 1 if a sphere of radius r at x is at least `gap` from every placed sphere */
static int fits(const grid *g, const double *x, double r, double gap) {
  int64_t c[3];
  cell_of(g, x, c);
  int64_t lo[3], hi[3];
  for (int k = 0; k < 3; k++) {
    lo[k] = c[k] - 1;
    hi[k] = c[k] + 1;
    if (!g->per[k]) {
      if (lo[k] < 0) lo[k] = 0;
      if (hi[k] >= g->nc[k]) hi[k] = g->nc[k] - 1;
    } else if (g->nc[k] < 3) {
      lo[k] = 0;
      hi[k] = g->nc[k] - 1;
    }
  }
  for (int64_t iz = lo[2]; iz <= hi[2]; iz++) {
    int64_t cz = (iz + g->nc[2]) % g->nc[2];
    for (int64_t iy = lo[1]; iy <= hi[1]; iy++) {
      int64_t cy = (iy + g->nc[1]) % g->nc[1];
      for (int64_t ix = lo[0]; ix <= hi[0]; ix++) {
        int64_t cx = (ix + g->nc[0]) % g->nc[0];
        for (int64_t j = g->head[(cz * g->nc[1] + cy) * g->nc[0] + cx]; j >= 0; j = g->next[j]) {
          double d2 = 0;
          for (int k = 0; k < 3; k++) {
            double d = x[k] - g->pos[3 * j + k];
            if (g->per[k]) d -= g->len[k] * nearbyint(d / g->len[k]);
            d2 += d * d;
          }
          double s = r + g->rad[j] + gap;
          if (d2 < s * s) return 0;
        }
      }
    }
  }
  return 1;
}

static int cmp_desc(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x < y) - (x > y);
}

int granula_pack_random(granula_psd *psd, int64_t seed, const double lo[3], const double hi[3],
                        const int periodic[3], size_t n, int max_tries, double gap, double *pos, double *radius,
                        size_t *placed, double *porosity) {
  if (!psd) return GRANULA_E_INVALID;
  granula_ctx *ctx = granula__psd_ctx(psd);
  if (!lo || !hi || (n && (!pos || !radius)))
    return granula__error(ctx, GRANULA_E_INVALID, "granula_pack_random: NULL %s", !lo ? "lo" : !hi ? "hi" : !pos ? "pos" : "radius");
  if (max_tries < 1) return granula__error(ctx, GRANULA_E_INVALID, "granula_pack_random: max_tries = %d < 1", max_tries);
  if (!(gap >= 0) || !isfinite(gap)) return granula__error(ctx, GRANULA_E_INVALID, "granula_pack_random: gap = %g < 0", gap);
  double dmin, dmax;
  granula_psd_range(psd, &dmin, &dmax);
  grid g;
  memset(&g, 0, sizeof g);
  double cell = dmax + gap;
  double vbox = 1;
  for (int k = 0; k < 3; k++) {
    g.per[k] = periodic ? periodic[k] != 0 : 0;
    g.lo[k] = lo[k];
    g.len[k] = hi[k] - lo[k];
    if (!(g.len[k] > 0) || !isfinite(g.len[k]))
      return granula__error(ctx, GRANULA_E_INVALID, "granula_pack_random: box side %d has length %g", k, g.len[k]);
    if (!g.per[k] && g.len[k] < dmax)
      return granula__error(ctx, GRANULA_E_INVALID, "granula_pack_random: box side %d (%g m) is shorter than dmax = %g m", k,
                            g.len[k], dmax);
    vbox *= g.len[k];
  }
  /* cells of at least `cell`; coarsen so that the grid stays near 2n cells
   * (a sparse box does not pay memory for empty cells) */
  double target = (double)(n > 0 ? 2 * n : 1) + 27;
  for (;;) {
    double tot = 1;
    for (int k = 0; k < 3; k++) {
      g.nc[k] = (int64_t)floor(g.len[k] / cell);
      if (g.nc[k] < 1) g.nc[k] = 1;
      tot *= (double)g.nc[k];
    }
    if (tot <= target || tot <= 27) break;
    cell *= 1.25;
  }
  for (int k = 0; k < 3; k++) g.inv[k] = (double)g.nc[k] / g.len[k];
  size_t ncell = (size_t)(g.nc[0] * g.nc[1] * g.nc[2]);
  double *diam = granula__malloc(ctx, (n ? n : 1) * sizeof *diam);
  int64_t *head = granula__malloc(ctx, ncell * sizeof *head);
  int64_t *next = granula__malloc(ctx, (n ? n : 1) * sizeof *next);
  if (!diam || !head || !next) {
    granula__free(ctx, diam);
    granula__free(ctx, head);
    granula__free(ctx, next);
    return granula__error(ctx, GRANULA_E_NOMEM, "granula_pack_random: out of memory for %zu spheres", n);
  }
  for (size_t c = 0; c < ncell; c++) head[c] = -1;
  g.head = head;
  g.next = next;
  g.pos = pos;
  g.rad = radius;
  granula_psd_sample(psd, n, diam);
  qsort(diam, n, sizeof *diam, cmp_desc);
  granula__rng rng;
  granula__rng_seed(&rng, seed);
  size_t m = 0;
  double vsolid = 0;
  const double pi = 3.14159265358979323846;
  for (size_t i = 0; i < n; i++) {
    double r = 0.5 * diam[i];
    for (int t = 0; t < max_tries; t++) {
      double x[3];
      for (int k = 0; k < 3; k++) {
        double u = granula__rng_uniform(&rng);
        x[k] = g.per[k] ? lo[k] + u * g.len[k] : lo[k] + r + u * (g.len[k] - 2 * r);
      }
      if (!fits(&g, x, r, gap)) continue;
      memcpy(pos + 3 * m, x, sizeof x);
      radius[m] = r;
      int64_t c[3];
      int64_t ci = cell_of(&g, x, c);
      next[m] = head[ci];
      head[ci] = (int64_t)m;
      m++;
      vsolid += 4.0 / 3.0 * pi * r * r * r;
      break;
    }
  }
  granula__free(ctx, diam);
  granula__free(ctx, head);
  granula__free(ctx, next);
  if (placed) *placed = m;
  if (porosity) *porosity = 1.0 - vsolid / vbox;
  return GRANULA_OK;
}
