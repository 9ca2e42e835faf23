/* Wall functions (Launder & Spalding 1974) in the three-layer form of the
 * Zhao thesis Eqs. 3.55-3.57:
 *   u+ = y+                          y+ <= 5     (viscous sublayer, Eq. 3.55)
 *   u+ = 5 ln y+ - 3.05              5 < y+ <= 30 (buffer layer, Eq. 3.57)
 *   u+ = (1/kappa) ln(E y+)          y+ > 30      (log layer, Eq. 3.56)
 * with kappa = 0.41, E = 9.8.  u+ is continuous to 0.1 % at the joins and
 * increasing, so u+ y+ = u_P y / nu is increasing in y+ and the friction
 * velocity follows from the cell's tangential speed by bisection. */
#include "grid_internal.h"

#define WF_KAPPA 0.41
#define WF_E 9.8

static double uplus(double yp) {
  if (yp <= 5.0) return yp;
  if (yp <= 30.0) return 5.0 * log(yp) - 3.05;
  return log(WF_E * yp) / WF_KAPPA;
}

/* Friction velocity u* for tangential speed up at distance y from the wall
 * (kinematic viscosity nu).  Deterministic: a fixed 80 bisection steps in
 * log(y+). */
double granula__wall_ustar(double up, double y, double nu, double kappa) {
  (void)kappa;
  if (!(up > 0.0) || !(y > 0.0)) return 0.0;
  double rey = up * y / nu; /* = u+ y+ */
  if (rey <= 25.0) return sqrt(up * nu / y); /* y+ <= 5: viscous */
  double lo = log(5.0), hi = log(fmax(rey, 10.0)); /* u+ y+ >= y+ for u+ >= 1 */
  for (int it = 0; it < 80; it++) {
    double mid = 0.5 * (lo + hi), yp = exp(mid);
    if (uplus(yp) * yp > rey)
      hi = mid;
    else
      lo = mid;
  }
  double yp = exp(0.5 * (lo + hi));
  return yp * nu / y;
}
