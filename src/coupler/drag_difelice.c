/* Di Felice (1994) voidage function and the two drag models built on it.
 *
 * Thesis variant (Zhao thesis Eq. 3.13 as its results require, ERRATA 1):
 *   F = 1/2 C_d(Re) rho_f (pi d^2/4) |u-v| (u-v) n^-chi(Re),  Re = rho_f d |u-v| / mu
 *   -> c = 3 pi mu d phi(Re) n^-chi(Re);  Stokes limit 3 pi mu d n^-3.7.
 * Published form (Di Felice 1994, used with a separate pressure-gradient
 * force, as CFDEM's DiFelice model):
 *   F = 1/2 C_d(Re_s) rho_f (pi d^2/4) n^(3-chi(Re_s)) |u-v| (u-v),  Re_s = n Re
 *   -> c = 3 pi mu d phi(Re_s) n^(2-chi(Re_s));  Stokes limit 3 pi mu d n^-1.7.
 * chi (Zhao thesis Eq. 3.14, Di Felice 1994):
 *   chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2)  -> 3.7 as Re -> 0. */
#include "coupler_internal.h"

#include <math.h>

#define PI 3.14159265358979323846

double granula__difelice_chi(double re) {
  if (!(re > 1e-300)) return 3.7;
  double t = 1.5 - log10(re);
  return 3.7 - 0.65 * exp(-0.5 * t * t);
}

/* thesis variant */
double granula__drag_difelice_thesis(int cd_law, double rho_f, double mu, double d, double n, double w);
double granula__drag_difelice_thesis(int cd_law, double rho_f, double mu, double d, double n, double w) {
  double re = rho_f * d * w / mu;
  return 3.0 * PI * mu * d * granula__cd_ratio(cd_law, re) * pow(n, -granula__difelice_chi(re));
}

/* published form */
double granula__drag_difelice(int cd_law, double rho_f, double mu, double d, double n, double w);
double granula__drag_difelice(int cd_law, double rho_f, double mu, double d, double n, double w) {
  double res = n * rho_f * d * w / mu;
  return 3.0 * PI * mu * d * granula__cd_ratio(cd_law, res) * pow(n, 2.0 - granula__difelice_chi(res));
}
