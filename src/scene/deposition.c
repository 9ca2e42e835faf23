/* Rough floors of fixed particles and gravity deposition. */
#include "scene_internal.h"

#include <string.h>

int granula_scene_add_floor(granula_particles *ps, granula_psd *psd, const double lo[2], const double hi[2],
                            const int periodic[2], double z_floor, int mat, int64_t *first_id, int64_t *count) {
  if (!ps) return GRANULA_E_INVALID;
  granula_ctx *ctx = granula__scene_ctx(ps);
  if (!psd || !lo || !hi)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_scene_add_floor: NULL %s", !psd ? "psd" : !lo ? "lo" : "hi");
  double dmin, dmax;
  granula_psd_range(psd, &dmin, &dmax);
  double s = dmax * (1 + 1e-6), sy0 = s * sqrt(3.0) / 2;
  int per[2] = {periodic ? periodic[0] != 0 : 0, periodic ? periodic[1] != 0 : 0};
  double L[2] = {hi[0] - lo[0], hi[1] - lo[1]};
  if (!(L[0] >= dmax) || !(L[1] >= dmax) || !isfinite(z_floor))
    return granula__error(ctx, GRANULA_E_INVALID, "granula_scene_add_floor: floor %g x %g m is smaller than dmax = %g m",
                          L[0], L[1], dmax);
  /* columns along x, rows along y; odd rows shifted by half a spacing */
  int64_t nx, ny;
  double sx, sy, x0, y0;
  if (per[0]) {
    nx = (int64_t)floor(L[0] / s);
    sx = L[0] / (double)nx;
    x0 = lo[0];
  } else {
    nx = (int64_t)floor((L[0] - dmax - 0.5 * s) / s) + 1;
    if (nx < 1) nx = 1;
    sx = s;
    x0 = lo[0] + 0.5 * dmax;
  }
  if (per[1]) {
    ny = (int64_t)floor(L[1] / sy0);
    if (ny % 2) ny--;
    if (ny < 2)
      return granula__error(ctx, GRANULA_E_INVALID, "granula_scene_add_floor: periodic y side %g m holds < 2 rows", L[1]);
    sy = L[1] / (double)ny;
    y0 = lo[1];
  } else {
    ny = (int64_t)floor((L[1] - dmax) / sy0) + 1;
    sy = sy0;
    y0 = lo[1] + 0.5 * dmax;
  }
  int64_t n = nx * ny;
  double *pos = granula__malloc(ctx, (size_t)n * 3 * sizeof *pos);
  double *rad = granula__malloc(ctx, (size_t)n * sizeof *rad);
  int *mats = granula__malloc(ctx, (size_t)n * sizeof *mats);
  int64_t *ids = granula__malloc(ctx, (size_t)n * sizeof *ids);
  if (!pos || !rad || !mats || !ids) {
    granula__free(ctx, pos), granula__free(ctx, rad), granula__free(ctx, mats), granula__free(ctx, ids);
    return granula__error(ctx, GRANULA_E_NOMEM, "granula_scene_add_floor: out of memory for %lld particles", (long long)n);
  }
  int64_t m = 0;
  for (int64_t j = 0; j < ny; j++)
    for (int64_t i = 0; i < nx; i++) {
      double x = x0 + (double)i * sx + ((j & 1) ? 0.5 * sx : 0.0);
      if (!per[0] && x > hi[0] - 0.5 * dmax) continue;
      double r = 0.5 * granula__psd_draw(psd);
      pos[3 * m] = x;
      pos[3 * m + 1] = y0 + (double)j * sy;
      pos[3 * m + 2] = z_floor + r;
      rad[m] = r;
      mats[m] = mat;
      m++;
    }
  int st = granula_particles_add(ps, (size_t)m, pos, NULL, rad, mats, ids);
  if (!st) {
    st = granula_particles_set_fixed(ps, (size_t)m, ids, 1);
    if (st) granula_particles_remove(ps, (size_t)m, ids);
  }
  if (!st) {
    if (first_id) *first_id = m ? ids[0] : -1;
    if (count) *count = m;
  }
  granula__free(ctx, pos), granula__free(ctx, rad), granula__free(ctx, mats), granula__free(ctx, ids);
  return st;
}

int granula_scene_deposit(granula_particles *ps, double ke_threshold, double t_max, int64_t check_every,
                          const double box_lo[3], const double box_hi[3], double *porosity, int *settled) {
  if (!ps) return GRANULA_E_INVALID;
  granula_ctx *ctx = granula__scene_ctx(ps);
  if (!(ke_threshold >= 0) || !(t_max > 0) || check_every < 1)
    return granula__error(ctx, GRANULA_E_INVALID,
                          "granula_scene_deposit: need ke_threshold >= 0, t_max > 0, check_every >= 1 (got %g, %g, %lld)",
                          ke_threshold, t_max, (long long)check_every);
  if ((box_lo || box_hi) && (!box_lo || !box_hi || !porosity))
    return granula__error(ctx, GRANULA_E_INVALID, "granula_scene_deposit: box_lo, box_hi and porosity go together");
  double t0, t;
  int st = granula_particles_measure(ps, GRANULA_M_TIME, &t0);
  if (st) return st;
  int done = 0;
  double kprev = INFINITY;
  for (;;) {
    st = granula_particles_step(ps, check_every);
    if (st) return st;
    /* translational only: a grain spinning in place about its contact
     * normal meets no resistance in these contact laws (no twisting
     * moment) and would hold a rotational criterion off for ever */
    double kt, kr = 0;
    granula_particles_measure(ps, GRANULA_M_KINETIC_TRANSLATIONAL, &kt);
    granula_particles_measure(ps, GRANULA_M_TIME, &t);
    /* below the threshold and no longer accelerating (at the start of a
     * fall from rest the energy is small but growing) */
    if (kt + kr < ke_threshold && kt + kr <= kprev) {
      done = 1;
      break;
    }
    kprev = kt + kr;
    if (t - t0 >= t_max) break;
  }
  if (settled) *settled = done;
  if (box_lo) return granula_measure_porosity(ps, box_lo, box_hi, porosity, NULL);
  return GRANULA_OK;
}
