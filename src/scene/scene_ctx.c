/* The scene helpers need a particle system's context for allocation and
 * error messages; they take it from the public granula_particles_context()
 * (no look inside the particle handle). */
#include "scene_internal.h"

granula_ctx *granula__scene_ctx(const granula_particles *ps) { return granula_particles_context(ps); }
