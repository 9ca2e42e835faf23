/* The one point where the scene module looks inside the particle handle:
 * the public API has no accessor for a handle's context, which the scene
 * helpers need for allocation and error messages.  (A public
 * granula_particles_context() would remove this file.) */
#include "scene_internal.h"
#include "../particles/particles_internal.h"

granula_ctx *granula__scene_ctx(const granula_particles *ps) { return ps->ctx; }
