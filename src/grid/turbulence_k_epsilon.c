/* Standard k-epsilon model (Launder & Spalding 1974; Zhao thesis Eqs. 3.49-3.51). */
#include "grid_internal.h"

int granula__keps_alloc(granula_grid *g) {
  (void)g;
  return GRANULA_E_UNSUPPORTED;
}
void granula__keps_free(granula_grid *g) { (void)g; }
void granula__keps_init(granula_grid *g) { (void)g; }
void granula__keps_step(granula_grid *g) { (void)g; }
void granula__keps_viscosity(granula_grid *g) { (void)g; }
