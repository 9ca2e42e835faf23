/* Ergun (1952) / Wen & Yu (1966) in the usual Gidaspow (1994) form
 * (Zhao thesis Eqs. 3.11-3.12, cross-checked as ERRATA 7 asks):
 *   n <  0.8: beta = 150 (1-n)^2 mu / (n d^2) + 1.75 (1-n) rho_f |u-v| / d
 *   n >= 0.8: beta = 3/4 C_d n (1-n) rho_f |u-v| / d  n^-2.65,
 *             C_d = 24/Re_s (1 + 0.15 Re_s^0.687) (Re_s < 1000), 0.44 above, Re_s = n rho_f d |u-v| / mu
 * beta is per unit mixture volume; per particle c = beta V_p / (1 - n):
 *   n <  0.8: c = 25 pi (1-n) mu d / n + (1.75 pi / 6) rho_f d^2 |u-v|
 *   n >= 0.8: c = 3 pi mu d phi_SN(Re_s) n^-2.65.
 * The thesis's Eq. 3.12 writes the viscous Ergun term without the 1/n of
 * Gidaspow's form and uses Re without n; the switch at n = 0.8 is
 * discontinuous either way (which is why the thesis moved to Di Felice). */
#include "coupler_internal.h"

#include <math.h>

#define PI 3.14159265358979323846

double granula__drag_ergun_wenyu(double rho_f, double mu, double d, double n, double w);
double granula__drag_ergun_wenyu(double rho_f, double mu, double d, double n, double w) {
  if (n < 0.8) return 25.0 * PI * (1.0 - n) * mu * d / n + (1.75 * PI / 6.0) * rho_f * d * d * w;
  double res = n * rho_f * d * w / mu;
  return 3.0 * PI * mu * d * granula__cd_ratio(GRANULA_CD_SCHILLER_NAUMANN, res) * pow(n, -2.65);
}
