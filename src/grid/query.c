/* Read-only queries of a grid's configuration: fluid properties, gravity
 * and boundary conditions (granula.h, grid section).  Kept apart from
 * grid.c so that the fluid solver's files are untouched. */
#include "grid_internal.h"

int granula_grid_get_fluid(const granula_grid *g, double *density, double *viscosity) {
  if (!g) return GRANULA_E_INVALID;
  if (density) *density = g->rho;
  if (viscosity) *viscosity = g->mu;
  return GRANULA_OK;
}

int granula_grid_get_gravity(const granula_grid *g, double gravity[3]) {
  if (!g) return GRANULA_E_INVALID;
  if (!gravity) return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_get_gravity: gravity is NULL");
  for (int d = 0; d < 3; d++) gravity[d] = g->grav[d];
  return GRANULA_OK;
}

int granula_grid_get_bc(const granula_grid *g, int face, int *type, double value[3]) {
  if (!g) return GRANULA_E_INVALID;
  if (face < 0 || face > 5)
    return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_get_bc: face %d is not in 0..5", face);
  if (type) *type = g->bc[face];
  if (value)
    for (int d = 0; d < 3; d++) value[d] = g->bcv[face][d];
  return GRANULA_OK;
}
