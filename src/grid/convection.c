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
static inline double vl(double F, double uUU, double uU, double uD, int have_uu) {
  if (!have_uu || F == 0.0) return 0.0;
  double a = uU - uUU, b = uD - uU;
  if (a * b <= 0.0) return 0.0;
  return F * (a * b / (a + b));
}

/* Far-upwind value off steps from face c along axis e (index ie along e):
 * wrapped on a periodic axis, else available only inside the padded array
 * (next to walls the scheme falls back to upwind).  *ok tells whether it
 * exists. */
static inline double upstream(const granula_grid *g, const double *u, int64_t c, int e, int d, int64_t ie, int off,
                              int *ok) {
  int64_t t = ie + off, ne = g->n[e];
  if (g->periodic[e]) {
    t = ((t - 1) % ne + ne) % ne + 1;
    *ok = 1;
    return u[c + (t - ie) * g->s[e]];
  }
  int64_t maxe = e == d ? ne + 2 : ne + 1;
  *ok = t >= 0 && t <= maxe;
  return *ok ? u[c + (t - ie) * g->s[e]] : 0.0;
}

/* Sum over the six faces of the momentum control volume of face c (index
 * ijk, component d) of the deferred correction, F = outward fluxes, uo =
 * velocities of the last step.  The result is subtracted from b. */
double granula__conv_dc_cv(const granula_grid *g, int d, int64_t c, const int64_t ijk[3], const double F[6],
                           const double *uo) {
  double sum = 0.0;
  for (int e = 0; e < 3; e++) {
    int64_t ie = ijk[e], se = g->s[e];
    double u0 = uo[c], up = uo[c + se], um = uo[c - se];
    int ok;
    double f = F[2 * e + 1]; /* + side */
    if (f >= 0.0) {
      double v = upstream(g, uo, c, e, d, ie, -1, &ok);
      sum += vl(f, v, u0, up, ok);
    } else {
      double v = upstream(g, uo, c, e, d, ie, 2, &ok);
      sum += vl(f, v, up, u0, ok);
    }
    f = F[2 * e]; /* - side */
    if (f >= 0.0) {
      double v = upstream(g, uo, c, e, d, ie, 1, &ok);
      sum += vl(f, v, u0, um, ok);
    } else {
      double v = upstream(g, uo, c, e, d, ie, -2, &ok);
      sum += vl(f, v, um, u0, ok);
    }
  }
  return sum;
}
