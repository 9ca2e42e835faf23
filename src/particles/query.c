/* Read-only queries of a particle system's configuration: box, time step,
 * gravity and the context it was made from (granula.h, particles section).
 * Kept apart from particles.c so that the setters and their getters can be
 * read side by side in the header without touching the engine's files. */
#include "particles_internal.h"

#include <math.h>

int granula_particles_get_box(const granula_particles *ps, double lo[3], double hi[3], int periodic[3]) {
  if (!ps) return GRANULA_E_INVALID;
  for (int d = 0; d < 3; d++) {
    /* no box: unbounded and non-periodic (the default of granula_particles_create) */
    if (lo) lo[d] = ps->has_box ? ps->lo[d] : -INFINITY;
    if (hi) hi[d] = ps->has_box ? ps->hi[d] : INFINITY;
    if (periodic) periodic[d] = ps->has_box ? ps->periodic[d] : 0;
  }
  return GRANULA_OK;
}

int granula_particles_get_timestep(const granula_particles *ps, double *dt) {
  if (!ps) return GRANULA_E_INVALID;
  if (!dt) return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_get_timestep: dt is NULL");
  *dt = ps->dt;
  return GRANULA_OK;
}

int granula_particles_get_gravity(const granula_particles *ps, double g[3]) {
  if (!ps) return GRANULA_E_INVALID;
  if (!g) return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_get_gravity: g is NULL");
  for (int d = 0; d < 3; d++) g[d] = ps->g[d];
  return GRANULA_OK;
}

granula_ctx *granula_particles_context(const granula_particles *ps) { return ps ? ps->ctx : NULL; }
