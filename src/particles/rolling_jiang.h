/* Rolling resistance in the manner of Jiang et al. (2005), as used by the
 * Zhao thesis (Eqs. 3.5-3.6, ERRATA 10).  Inlined into the contact kernels
 * that a scene with rolling resistance selects at commit.
 *
 *   dtheta_r = (w_i - w_j) dt projected on the tangent plane (twist removed)
 *   M_r^n    = M_r^{n-1} (projected on the current tangent plane)
 *              - K_r dtheta_r,              K_r = beta K_s rbar^2  (Eq. 3.5)
 *   |M_r|   <= M_p = eta rbar |F_n|                                 (Eq. 3.6)
 *   rbar = (R_i + R_j)/2 between particles, R_i against a wall.
 * M_r is the moment on particle i; j receives -M_r.  When the cap acts the
 * energy not stored in the rolling spring is counted as
 * dissipated (rolling plasticity), evaluated as the work balance of the step. */
#ifndef GRANULA_ROLLING_JIANG_H
#define GRANULA_ROLLING_JIANG_H

#include <math.h>

/* Rotate a history vector h into the plane normal to n: the component along
 * the new normal is removed (as LAMMPS's gran/hooke/history does).  The
 * length changes by O((w dt)^2) per step (the normal turns by w dt), far
 * below the integration error, so it is not rescaled (that would cost a
 * square root and a division per contact). */
static inline void gr_rotate_history(double *hx, double *hy, double *hz, double nx, double ny, double nz) {
  double hn = *hx * nx + *hy * ny + *hz * nz;
  *hx -= hn * nx;
  *hy -= hn * ny;
  *hz -= hn * nz;
}

/* One rolling update.  m: moment on i (in: previous, rotated; out: new);
 * dw = w_i - w_j; returns the energy dissipated by the plastic cap. */
static inline double gr_rolling_jiang(double *mx, double *my, double *mz, double dwx, double dwy, double dwz, double nx,
                                      double ny, double nz, double dt, double kr, double mp) {
  /* Eq. 3.5 with ERRATA 10: relative rolling rotation of the step, twist removed */
  double dn = dwx * nx + dwy * ny + dwz * nz;
  double ax = (dwx - dn * nx) * dt, ay = (dwy - dn * ny) * dt, az = (dwz - dn * nz) * dt;
  double x = *mx - kr * ax, y = *my - kr * ay, z = *mz - kr * az;
  double m2 = x * x + y * y + z * z;
  double diss = 0.0;
  if (m2 > mp * mp) {
    /* Eq. 3.6: plastic cap; dissipated = -(work of the mean moment on the
     * rolling rotation) - (change of the rolling-spring energy) */
    double sc = mp / sqrt(m2);
    x *= sc;
    y *= sc;
    z *= sc;
    double m0x = *mx, m0y = *my, m0z = *mz;
    diss = -0.5 * ((m0x + x) * ax + (m0y + y) * ay + (m0z + z) * az) -
           ((x * x + y * y + z * z) - (m0x * m0x + m0y * m0y + m0z * m0z)) / (2.0 * kr);
  }
  *mx = x;
  *my = y;
  *mz = z;
  return diss;
}

#endif
