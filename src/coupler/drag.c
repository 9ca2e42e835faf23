/* Drag-model dispatch and the public pure drag functions. */
#include "coupler_internal.h"

#include <math.h>

#define PI 3.14159265358979323846

double granula__drag_difelice_thesis(int cd_law, double rho_f, double mu, double d, double n, double w);
double granula__drag_difelice(int cd_law, double rho_f, double mu, double d, double n, double w);
double granula__drag_ergun_wenyu(double rho_f, double mu, double d, double n, double w);

double granula__drag_c(int model, int cd_law, double rho_f, double mu, double d, double n, double w) {
  switch (model) {
  case GRANULA_DRAG_NONE:
    return 0.0;
  case GRANULA_DRAG_STOKES: /* Stokes (1851): F = 3 pi mu d (u - v), no voidage correction */
    return 3.0 * PI * mu * d;
  case GRANULA_DRAG_DIFELICE:
    return granula__drag_difelice(cd_law, rho_f, mu, d, n, w);
  case GRANULA_DRAG_ERGUN_WENYU:
    return granula__drag_ergun_wenyu(rho_f, mu, d, n, w);
  case GRANULA_DRAG_DIFELICE_THESIS:
  default:
    return granula__drag_difelice_thesis(cd_law, rho_f, mu, d, n, w);
  }
}

static int bad(granula_ctx *ctx, const char *what, double v) {
  return ctx ? granula__error(ctx, GRANULA_E_INVALID, "granula_drag_particle: %s = %g is invalid", what, v)
             : GRANULA_E_INVALID;
}

int granula_drag_particle(granula_ctx *ctx, int model, int cd_law, double rho_f, double mu, double d, double n,
                          double w, double *c) {
  if (!c) return bad(ctx, "c (NULL pointer)", 0.0);
  if (model < GRANULA_DRAG_NONE || model > GRANULA_DRAG_ERGUN_WENYU) return bad(ctx, "model", (double)model);
  if (cd_law < GRANULA_CD_BROWN_LAWLER || cd_law > GRANULA_CD_SCHILLER_NAUMANN) return bad(ctx, "cd_law", (double)cd_law);
  if (!(rho_f > 0.0) || !isfinite(rho_f)) return bad(ctx, "rho_f", rho_f);
  if (!(mu > 0.0) || !isfinite(mu)) return bad(ctx, "mu", mu);
  if (!(d > 0.0) || !isfinite(d)) return bad(ctx, "d", d);
  if (!(n > 0.0) || !(n <= 1.0)) return bad(ctx, "n (porosity, must be in (0, 1])", n);
  if (!(w >= 0.0) || !isfinite(w)) return bad(ctx, "w (relative speed)", w);
  *c = granula__drag_c(model, cd_law, rho_f, mu, d, n, w);
  return GRANULA_OK;
}
