/* Energy bookkeeping when a contact opens.  The kernels count the work of
 * the non-conservative parts trapezoidally, -1/2 (F_old + F_new) . u per
 * step; when the pair separates, the last half term and the energy still
 * held by the tangential and rolling springs (released, not returned) are
 * added here.  Called only on the step a contact breaks (cold path). */
#ifndef GRANULA_CONTACT_RELEASE_H
#define GRANULA_CONTACT_RELEASE_H

#include <math.h>

#if defined(__GNUC__)
#define GR_COLD static __attribute__((noinline))
#else
#define GR_COLD static
#endif

/* u: relative contact velocity of i (tangential part used for springs, all
 * of it for damping) times dt; dth: (w_i - w_j) dt.  s, m, fd may be NULL.
 * ks, kr <= 0 skip the spring-energy terms. */
GR_COLD double gr_release(const double n[3], const double vr[3], const double arm[3], const double dw[3], double dt,
                          const double *s, double ks, const double *m, double kr, const double *fd) {
  double vn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
  double vc[3] = {vr[0] - (arm[1] * n[2] - arm[2] * n[1]), vr[1] - (arm[2] * n[0] - arm[0] * n[2]),
                  vr[2] - (arm[0] * n[1] - arm[1] * n[0])};
  double vt[3] = {vc[0] - vn * n[0], vc[1] - vn * n[1], vc[2] - vn * n[2]};
  double d = 0;
  if (s && ks > 0)
    d += -0.5 * dt * (s[0] * vt[0] + s[1] * vt[1] + s[2] * vt[2]) + (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]) / (2 * ks);
  if (m && kr > 0) {
    double dn = dw[0] * n[0] + dw[1] * n[1] + dw[2] * n[2];
    double th[3] = {(dw[0] - dn * n[0]) * dt, (dw[1] - dn * n[1]) * dt, (dw[2] - dn * n[2]) * dt};
    d += -0.5 * (m[0] * th[0] + m[1] * th[1] + m[2] * th[2]) + (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) / (2 * kr);
  }
  if (fd) d += -0.5 * dt * (fd[0] * vc[0] + fd[1] * vc[1] + fd[2] * vc[2]);
  return d;
}

#endif
