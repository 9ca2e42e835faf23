/* Porosity of a box holding spheres: 1 - sum_i V(B_i & box) / V_box with
 * the exact closed-form sphere-box intersection volume of the coupler
 * (src/coupler/overlap_sphere_box.c, exact to rounding).  Until 0.1 this
 * file subtracted the face caps and reported a bound on the dropped
 * edge and corner terms, which on boxes a few grains wide (triaxial cell
 * interiors) over-stated the porosity by ~0.04. */
#include "scene_internal.h"
#include "../coupler/coupler_internal.h"

#include <math.h>

int granula_porosity_spheres(granula_ctx *ctx, size_t n, const double *pos, const double *radius,
                             const double lo[3], const double hi[3], double *porosity, double *error_bound) {
  if (!ctx) return GRANULA_E_INVALID;
  if ((n && (!pos || !radius)) || !lo || !hi || !porosity)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_porosity_spheres: NULL %s",
                          !lo ? "lo" : !hi ? "hi" : !porosity ? "porosity" : !pos ? "pos" : "radius");
  double vbox = 1;
  for (int k = 0; k < 3; k++) {
    if (!(hi[k] > lo[k]))
      return granula__error(ctx, GRANULA_E_INVALID, "granula_porosity_spheres: box side %d is empty (%g .. %g)", k, lo[k],
                            hi[k]);
    vbox *= hi[k] - lo[k];
  }
  /* exact volume of each sphere inside the box (closed form of the
   * coupler's porosity, src/coupler/overlap_sphere_box.c), summed in
   * input order */
  double vs = 0;
  for (size_t i = 0; i < n; i++) {
    double r = radius[i];
    if (!(r > 0) || !isfinite(r))
      return granula__error(ctx, GRANULA_E_INVALID, "granula_porosity_spheres: radius %zu is %g", i, r);
    vs += granula__sphere_box_volume(pos + 3 * i, r, lo, hi);
  }
  *porosity = 1.0 - vs / vbox;
  if (error_bound) *error_bound = 0.0;
  return GRANULA_OK;
}
