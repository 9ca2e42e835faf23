/* Drag-coefficient laws of a single sphere, C_d(Re), Re = rho_f d |u-v| / mu.
 * Each is evaluated as phi(Re) = C_d Re / 24 (drag over Stokes drag), which
 * stays finite as Re -> 0 so that Re = 0 needs no special case downstream
 * (ERRATA 2). */
#include "coupler_internal.h"

#include <math.h>

double granula__cd_ratio(int law, double re) {
  if (!(re > 0.0)) re = 0.0;
  switch (law) {
  case GRANULA_CD_DALLAVALLE: {
    /* Dallavalle (1948): C_d = (0.63 + 4.8 / sqrt(Re))^2  =>  phi = (0.63 sqrt(Re) + 4.8)^2 / 24
     * (-> 0.96 as Re -> 0: Dallavalle is 4% below Stokes there). */
    double s = 0.63 * sqrt(re) + 4.8;
    return s * s / 24.0;
  }
  case GRANULA_CD_SCHILLER_NAUMANN:
    /* Schiller & Naumann (1935): C_d = 24/Re (1 + 0.15 Re^0.687) for Re < 1000, 0.44 above */
    return re < 1000.0 ? 1.0 + 0.15 * pow(re, 0.687) : 0.44 * re / 24.0;
  case GRANULA_CD_BROWN_LAWLER:
  default:
    /* Brown & Lawler (2003), Zhao thesis Eq. 3.15:
     * C_d = 24/Re (1 + 0.150 Re^0.681) + 0.407 / (1 + 8710/Re) */
    return 1.0 + 0.150 * pow(re, 0.681) + 0.407 * re * re / (24.0 * (re + 8710.0));
  }
}

int granula_drag_coefficient(granula_ctx *ctx, int law, double re, double *cd) {
  if (!cd) return ctx ? granula__error(ctx, GRANULA_E_INVALID, "granula_drag_coefficient: cd is NULL")
                      : GRANULA_E_INVALID;
  if (law != GRANULA_CD_BROWN_LAWLER && law != GRANULA_CD_DALLAVALLE && law != GRANULA_CD_SCHILLER_NAUMANN)
    return ctx ? granula__error(ctx, GRANULA_E_INVALID, "granula_drag_coefficient: unknown law %d", law)
               : GRANULA_E_INVALID;
  if (!(re > 0.0) || !isfinite(re))
    return ctx ? granula__error(ctx, GRANULA_E_INVALID,
                                "granula_drag_coefficient: Re = %g must be finite and > 0 (C_d is infinite at 0)", re)
               : GRANULA_E_INVALID;
  *cd = 24.0 * granula__cd_ratio(law, re) / re;
  return GRANULA_OK;
}
