/* Bounded convection: first-order upwind made implicit, and the van Leer
 * (1974) TVD limiter applied by deferred correction (Khosla & Rubin 1974):
 * the difference between the limited and the upwind face value is evaluated
 * with the velocities of the last completed step and moved to the explicit
 * side.  The limited face value lies between the upwind and downwind
 * values, so the scheme adds no new extrema. */
#include "grid_internal.h"

/* Explicit correction to the outward convective flux F (per unit volume)
 * through one control-volume face: F * (u_face_TVD - u_upwind), with uU
 * the upwind, uD the downwind and uUU the far-upwind value (uniform
 * spacing).  With the van Leer limiter psi(r) = (r + |r|) / (1 + |r|),
 * u_face - uU = psi(r) (uD - uU) / 2 = a b / (a + b) for a = uU - uUU,
 * b = uD - uU of equal sign, and 0 otherwise. */
double granula__conv_dc(int scheme, double F, double uUU, double uU, double uD, int have_uu) {
  if (scheme != GRANULA_CONV_VAN_LEER || !have_uu || F == 0.0) return 0.0;
  double a = uU - uUU, b = uD - uU;
  if (a * b <= 0.0) return 0.0;
  return F * (a * b / (a + b));
}
