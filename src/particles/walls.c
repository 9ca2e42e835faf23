/* Plane walls: a point, a unit normal (particles live on the side it points
 * to), a velocity (the plane translates rigidly), a material.  Walls are
 * removable; indices are never reused.  The wall list of the neighbour
 * search holds, per owned particle, the walls within R + skin. */
#include "particles_internal.h"

#include <math.h>
#include <string.h>

void granula__wall_point(const granula_particles *ps, const gr_wall *wl, double t, double p[3]) {
  (void)ps;
  for (int d = 0; d < 3; d++) p[d] = wl->p0[d] + wl->v[d] * (t - wl->t0);
}

static int wall_ok(const granula_particles *ps, int wall) {
  return wall >= 0 && wall < ps->nwall && ps->wall[wall].active;
}

int granula_particles_add_wall(granula_particles *ps, const double point[3], const double normal[3], int mat, int *wall) {
  static const char *fn = "granula_particles_add_wall";
  if (!ps) return GRANULA_E_INVALID;
  if (!point || !normal || !wall) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: point, normal or wall is NULL", fn);
  double nn = sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  if (!isfinite(point[0]) || !isfinite(point[1]) || !isfinite(point[2]) || !(nn > 0) || !isfinite(nn))
    return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: point (%g, %g, %g) must be finite and normal (%g, %g, %g) nonzero", fn,
                          point[0], point[1], point[2], normal[0], normal[1], normal[2]);
  if (mat < 0 || mat >= ps->nmat)
    return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: material %d does not exist (have %d)", fn, mat, ps->nmat);
  if (ps->nwall >= 1 << 20) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: too many walls", fn);
  int64_t cap = ps->cap_wall;
  if (granula__grow(ps->ctx, (void **)&ps->wall, &cap, ps->nwall + 1, sizeof(gr_wall)))
    return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory", fn);
  ps->cap_wall = (int)cap;
  if (ps->list_valid) {
    int st = granula__extract_history(ps, fn);
    if (st) return st;
  }
  gr_wall *w = &ps->wall[ps->nwall];
  memset(w, 0, sizeof *w);
  w->active = 1;
  w->mat = mat;
  for (int d = 0; d < 3; d++) {
    w->p0[d] = point[d];
    w->n[d] = normal[d] / nn;
  }
  w->t0 = ps->time;
  *wall = ps->nwall++;
  ps->committed = 0;
  ps->forces_valid = 0;
  return GRANULA_OK;
}

int granula_particles_wall_set_velocity(granula_particles *ps, int wall, const double v[3]) {
  static const char *fn = "granula_particles_wall_set_velocity";
  if (!ps) return GRANULA_E_INVALID;
  if (!wall_ok(ps, wall)) return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: wall %d does not exist", fn, wall);
  if (!v || !isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2]))
    return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: v is NULL or not finite", fn);
  gr_wall *w = &ps->wall[wall];
  double p[3];
  granula__wall_point(ps, w, ps->time, p);
  memcpy(w->p0, p, sizeof p);
  w->t0 = ps->time;
  memcpy(w->v, v, 3 * sizeof(double));
  return GRANULA_OK;
}

int granula_particles_wall_remove(granula_particles *ps, int wall) {
  static const char *fn = "granula_particles_wall_remove";
  if (!ps) return GRANULA_E_INVALID;
  if (!wall_ok(ps, wall)) return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: wall %d does not exist", fn, wall);
  if (ps->list_valid) {
    int st = granula__extract_history(ps, fn);
    if (st) return st;
  }
  ps->wall[wall].active = 0;
  ps->committed = 0;
  ps->forces_valid = 0;
  return GRANULA_OK;
}

int granula_particles_wall_force(const granula_particles *ps, int wall, double f[3]) {
  static const char *fn = "granula_particles_wall_force";
  if (!ps) return GRANULA_E_INVALID;
  if (!f) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: f is NULL", fn);
  if (!wall_ok(ps, wall)) return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: wall %d does not exist", fn, wall);
  memcpy(f, ps->wall[wall].force[ps->cur], 3 * sizeof(double));
  return GRANULA_OK;
}

