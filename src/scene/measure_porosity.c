/* Porosity of a box holding spheres: each sphere's volume minus the exact
 * spherical caps (V_cap = pi h^2 (3r - h) / 3) cut off by the box faces.
 * By inclusion-exclusion the volume inside is
 *   V - sum_faces C_f + sum_edges W_e - sum_corners T_c,
 * W_e the part beyond two perpendicular faces at once, T_c beyond three.
 * We drop W and T; since 0 <= T_c <= W_e, the dropped amount lies in
 * [0, sum W_e], and each W_e is bounded by the bounding box of its region
 * (see edge_bound).  The result is thus a lower bound on the solid volume
 * (an upper bound on the porosity) with a computed error bound. */
#include "scene_internal.h"

static const double PI = 3.14159265358979323846;

static double cap(double r, double h) { /* cap of height h in (0, 2r] */
  if (h <= 0) return 0;
  if (h >= 2 * r) return 4.0 / 3.0 * PI * r * r * r;
  return PI * h * h * (3 * r - h) / 3.0;
}

/* bound on the volume of {|x| <= r, x_a >= da, x_b >= db} (da, db the
 * signed distances from the centre to two perpendicular faces, positive
 * when the centre is inside): the region lies in the box
 * [max(da,-r), sqrt(r^2 - db+^2)] x [max(db,-r), sqrt(r^2 - da+^2)] x
 * [-h, h], h = sqrt(r^2 - da+^2 - db+^2), with x+ = max(x, 0). */
static double edge_bound(double r, double da, double db) {
  double pa = da > 0 ? da : 0, pb = db > 0 ? db : 0;
  double h2 = r * r - pa * pa - pb * pb;
  if (h2 <= 0) return 0;
  double la = sqrt(r * r - pb * pb) - (da > -r ? da : -r);
  double lb = sqrt(r * r - pa * pa) - (db > -r ? db : -r);
  if (la <= 0 || lb <= 0) return 0;
  return la * lb * 2.0 * sqrt(h2);
}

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
  double vs = 0, err = 0;
  for (size_t i = 0; i < n; i++) {
    const double *c = pos + 3 * i;
    double r = radius[i];
    /* squared distance from the centre to the box */
    double d2 = 0;
    for (int k = 0; k < 3; k++) {
      double e = c[k] < lo[k] ? lo[k] - c[k] : c[k] > hi[k] ? c[k] - hi[k] : 0;
      d2 += e * e;
    }
    /* a sphere touching the box from outside to rounding (1e-9 r) is out:
     * a cap of height 1e-9 r holds 3e-18 of the sphere */
    const double tol = 1e-9 * r;
    if (d2 >= (r - tol) * (r - tol)) continue;
    double dist[6]; /* signed distances to the faces x-, x+, y-, y+, z-, z+ */
    for (int k = 0; k < 3; k++) {
      if (hi[k] - lo[k] < 2 * r)
        return granula__error(ctx, GRANULA_E_INVALID,
                              "granula_porosity_spheres: box side %d (%g m) is thinner than sphere %zu's diameter %g m", k,
                              hi[k] - lo[k], i, 2 * r);
      dist[2 * k] = c[k] - lo[k];
      dist[2 * k + 1] = hi[k] - c[k];
    }
    double v = 4.0 / 3.0 * PI * r * r * r;
    for (int f = 0; f < 6; f++) {
      if (dist[f] >= r - tol) dist[f] = r; /* not cut (to rounding) */
      v -= cap(r, r - dist[f]);
    }
    vs += v;
    /* perpendicular face pairs both cut */
    for (int fa = 0; fa < 6; fa++) {
      if (dist[fa] >= r) continue;
      for (int fb = fa + 1; fb < 6; fb++) {
        if (fb / 2 == fa / 2 || dist[fb] >= r) continue;
        err += edge_bound(r, dist[fa], dist[fb]);
      }
    }
  }
  *porosity = 1.0 - vs / vbox;
  if (error_bound) *error_bound = err / vbox;
  return GRANULA_OK;
}
