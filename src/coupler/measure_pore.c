/* Excess pore pressure from the grid's pressure field (Zhao thesis
 * Ch. 6.2.2, 7.5.4, 7.6.2.4): u_e = p - p_h with the hydrostatic pressure
 * p_h(x) = p_datum + rho_f g . (x - datum) of the grid's own fluid density
 * and gravity (the grid's pressure includes the hydrostatic part: gravity
 * is a body force of its momentum equation, docs/theory-fluid.md).  Reads
 * the cell-centred pressure and porosity in place; allocates nothing. */
#include "../grid/grid_internal.h"

#include <math.h>

static int check_datum(const granula_grid *g, const char *fn, const double datum[3], double p_datum) {
  if (!datum) return granula__error(g->ctx, GRANULA_E_INVALID, "%s: datum is NULL", fn);
  for (int d = 0; d < 3; d++)
    if (!isfinite(datum[d]))
      return granula__error(g->ctx, GRANULA_E_INVALID, "%s: datum[%d] = %g is not finite", fn, d, datum[d]);
  if (!isfinite(p_datum)) return granula__error(g->ctx, GRANULA_E_INVALID, "%s: p_datum = %g is not finite", fn, p_datum);
  return GRANULA_OK;
}

/* hydrostatic pressure at the centre of interior cell (i, j, k), 1-based */
static double hydrostatic(const granula_grid *g, const double datum[3], double p_datum, int64_t i, int64_t j,
                          int64_t k) {
  const int64_t ijk[3] = {i, j, k};
  double s = 0;
  for (int d = 0; d < 3; d++) s += g->grav[d] * (g->lo[d] + ((double)ijk[d] - 0.5) * g->h[d] - datum[d]);
  return p_datum + g->rho * s;
}

int granula_excess_pressure_field(const granula_grid *g, const double datum[3], double p_datum, double *excess) {
  if (!g) return GRANULA_E_INVALID;
  int st = check_datum(g, "granula_excess_pressure_field", datum, p_datum);
  if (st) return st;
  if (!excess) return granula__error(g->ctx, GRANULA_E_INVALID, "granula_excess_pressure_field: excess is NULL");
  int64_t m = 0;
  for (int64_t k = 1; k <= g->n[2]; k++)
    for (int64_t j = 1; j <= g->n[1]; j++)
      for (int64_t i = 1; i <= g->n[0]; i++, m++)
        excess[m] = g->p[grid_idx(g, i, j, k)] - hydrostatic(g, datum, p_datum, i, j, k);
  return GRANULA_OK;
}

int granula_measure_excess_pressure(const granula_grid *g, const double datum[3], double p_datum, const double lo[3],
                                    const double hi[3], double max_porosity, double out[GRANULA_PORE_COUNT]) {
  static const char fn[] = "granula_measure_excess_pressure";
  if (!g) return GRANULA_E_INVALID;
  int st = check_datum(g, fn, datum, p_datum);
  if (st) return st;
  if (!lo || !hi || !out)
    return granula__error(g->ctx, GRANULA_E_INVALID, "%s: %s is NULL", fn, !lo ? "lo" : !hi ? "hi" : "out");
  for (int d = 0; d < 3; d++)
    if (!isfinite(lo[d]) || !isfinite(hi[d]) || !(hi[d] > lo[d]))
      return granula__error(g->ctx, GRANULA_E_INVALID, "%s: box axis %d is [%g, %g), need finite lo < hi", fn, d,
                            lo[d], hi[d]);
  if (!(max_porosity > 0 && max_porosity <= 1))
    return granula__error(g->ctx, GRANULA_E_INVALID, "%s: max_porosity = %g is not in (0, 1]", fn, max_porosity);
  double mn = HUGE_VAL, mx = -HUGE_VAL, sum = 0;
  int64_t cnt = 0;
  for (int64_t k = 1; k <= g->n[2]; k++) {
    double z = g->lo[2] + ((double)k - 0.5) * g->h[2];
    if (z < lo[2] || z >= hi[2]) continue;
    for (int64_t j = 1; j <= g->n[1]; j++) {
      double y = g->lo[1] + ((double)j - 0.5) * g->h[1];
      if (y < lo[1] || y >= hi[1]) continue;
      for (int64_t i = 1; i <= g->n[0]; i++) {
        double x = g->lo[0] + ((double)i - 0.5) * g->h[0];
        if (x < lo[0] || x >= hi[0]) continue;
        int64_t c = grid_idx(g, i, j, k);
        if (!(g->por[c] <= max_porosity)) continue;
        double e = g->p[c] - hydrostatic(g, datum, p_datum, i, j, k);
        mn = e < mn ? e : mn;
        mx = e > mx ? e : mx;
        sum += e;
        cnt++;
      }
    }
  }
  out[GRANULA_PORE_MIN] = cnt ? mn : 0.0;
  out[GRANULA_PORE_MAX] = cnt ? mx : 0.0;
  out[GRANULA_PORE_MEAN] = cnt ? sum / (double)cnt : 0.0;
  out[GRANULA_PORE_CELLS] = (double)cnt;
  return GRANULA_OK;
}
