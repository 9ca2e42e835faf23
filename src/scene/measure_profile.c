/* Column-collapse measurements on caller arrays (Zhao thesis Ch. 5): the
 * flow front at a mass split (Ch. 5.1), the origin of the outermost grains
 * (Eq. 5.19), the deposit profile from contact points (Ch. 5.3.1), the
 * energies (Eqs. 5.8-5.11) and the fluxes through a section
 * (Eqs. 5.13-5.16). */
#include "scene_internal.h"

#include <stdlib.h>
#include <string.h>

typedef struct {
  double x, m;
} xm;

static int cmp_xm_desc(const void *a, const void *b) {
  double x = ((const xm *)a)->x, y = ((const xm *)b)->x;
  return (x < y) - (x > y);
}

static int front_core(granula_ctx *ctx, const char *fn, size_t n, const double *pos, const double *mass, int axis,
                      double fraction, double *x_front) {
  if (!ctx) return GRANULA_E_INVALID;
  if (!pos || !mass || !x_front) return granula__error(ctx, GRANULA_E_INVALID, "%s: NULL array", fn);
  if (n == 0) return granula__error(ctx, GRANULA_E_INVALID, "%s: no particles", fn);
  if (axis < 0 || axis > 2) return granula__error(ctx, GRANULA_E_INVALID, "%s: axis %d not in 0..2", fn, axis);
  if (!(fraction > 0 && fraction < 1))
    return granula__error(ctx, GRANULA_E_INVALID, "%s: fraction %g not in (0, 1)", fn, fraction);
  xm *a = granula__malloc(ctx, n * sizeof *a);
  if (!a) return granula__error(ctx, GRANULA_E_NOMEM, "%s: out of memory for %zu particles", fn, n);
  double M = 0;
  for (size_t i = 0; i < n; i++) {
    a[i].x = pos[3 * i + axis];
    a[i].m = mass[i];
    if (!(mass[i] >= 0)) {
      granula__free(ctx, a);
      return granula__error(ctx, GRANULA_E_INVALID, "%s: mass[%zu] = %g < 0", fn, i, mass[i]);
    }
    M += mass[i];
  }
  qsort(a, n, sizeof *a, cmp_xm_desc);
  double target = fraction * M, acc = 0;
  size_t k = 0;
  for (; k < n; k++) {
    acc += a[k].m;
    if (acc >= target) break;
  }
  if (k == n) k = n - 1;
  *x_front = a[k].x;
  granula__free(ctx, a);
  return GRANULA_OK;
}

int granula_front_position(granula_ctx *ctx, size_t n, const double *pos, const double *mass, int axis,
                           double fraction, double *x_front) {
  return front_core(ctx, "granula_front_position", n, pos, mass, axis, fraction, x_front);
}

int granula_front_origin(granula_ctx *ctx, size_t n, const double *pos_final, const double *mass, const double *h0,
                         int axis, double fraction, double z_base, double height, double *hbar, size_t *count) {
  if (!ctx) return GRANULA_E_INVALID;
  if (!h0 || !hbar || !count) return granula__error(ctx, GRANULA_E_INVALID, "granula_front_origin: NULL array");
  if (!(height > 0)) return granula__error(ctx, GRANULA_E_INVALID, "granula_front_origin: height %g <= 0", height);
  double xf = 0;
  int st = front_core(ctx, "granula_front_origin", n, pos_final, mass, axis, fraction, &xf);
  if (st) return st;
  size_t m = 0;
  for (size_t i = 0; i < n; i++)
    if (pos_final[3 * i + axis] > xf) hbar[m++] = (h0[i] - z_base) / height;
  *count = m;
  return GRANULA_OK;
}

int granula_profile_from_contacts(granula_ctx *ctx, size_t nc, const int64_t *ids, const double *data, int axis,
                                  int up, double x0, double x1, size_t nbins, double *height) {
  if (!ctx) return GRANULA_E_INVALID;
  if ((nc && (!ids || !data)) || !height || nbins == 0)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_profile_from_contacts: %s",
                          nbins == 0 ? "nbins = 0" : "NULL array");
  if (axis < 0 || axis > 2 || up < 0 || up > 2 || up == axis)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_profile_from_contacts: axes (%d, %d) must differ, in 0..2", axis,
                          up);
  if (!(x1 > x0)) return granula__error(ctx, GRANULA_E_INVALID, "granula_profile_from_contacts: x1 %g <= x0 %g", x1, x0);
  for (size_t b = 0; b < nbins; b++) height[b] = NAN;
  double w = (x1 - x0) / (double)nbins;
  for (size_t c = 0; c < nc; c++) {
    if (ids[2 * c + 1] < 0) continue; /* wall contact */
    const double *xc = data + (size_t)GRANULA_CONTACT_DATA * c;
    double x = xc[axis];
    if (x < x0 || x >= x1) continue;
    size_t b = (size_t)((x - x0) / w);
    if (b >= nbins) b = nbins - 1;
    if (isnan(height[b]) || xc[up] > height[b]) height[b] = xc[up];
  }
  return GRANULA_OK;
}

int granula_energies(granula_ctx *ctx, size_t n, const double *pos, const double *vel, const double *omega,
                     const double *mass, const double *radius, const double g[3], const double ref[3], double H,
                     double *out) {
  if (!ctx) return GRANULA_E_INVALID;
  if ((n && (!pos || !vel || !mass || !radius)) || !g || !ref || !out)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_energies: NULL array");
  double gm = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  if (!(gm > 0) || !isfinite(gm)) return granula__error(ctx, GRANULA_E_INVALID, "granula_energies: |g| = %g", gm);
  if (!(H >= 0)) return granula__error(ctx, GRANULA_E_INVALID, "granula_energies: height %g < 0", H);
  double M = 0, ep = 0, kt = 0, kr = 0;
  for (size_t i = 0; i < n; i++) {
    const double *x = pos + 3 * i, *v = vel + 3 * i;
    double m = mass[i];
    M += m;
    /* Eq. 5.8: m g h, h the height along -g above ref */
    ep -= m * (g[0] * (x[0] - ref[0]) + g[1] * (x[1] - ref[1]) + g[2] * (x[2] - ref[2]));
    /* Eq. 5.9 */
    kt += 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (omega) {
      const double *w = omega + 3 * i;
      kr += 0.5 * 0.4 * m * radius[i] * radius[i] * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    }
  }
  out[GRANULA_ENERGY_E0] = 0.5 * M * gm * H; /* Eq. 5.11 */
  out[GRANULA_ENERGY_EP] = ep;
  out[GRANULA_ENERGY_EK_TRANS] = kt;
  out[GRANULA_ENERGY_EK_ROT] = kr;
  out[GRANULA_ENERGY_DISS] = out[GRANULA_ENERGY_E0] - ep - kt - kr; /* Eq. 5.10 */
  return GRANULA_OK;
}

int granula_section_flux(granula_ctx *ctx, size_t n, const double *x_before, const double *pos, const double *vel,
                         const double *omega, const double *mass, const double *radius, int axis, double xs, int up,
                         double z_lo, double z_hi, size_t nlayers, double dt, double M, double H, double g,
                         double *out) {
  if (!ctx) return GRANULA_E_INVALID;
  if ((n && (!x_before || !pos || !vel || !mass || (omega && !radius))) || !out)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_section_flux: NULL array");
  if (axis < 0 || axis > 2 || up < 0 || up > 2 || up == axis)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_section_flux: axes (%d, %d) must differ, in 0..2", axis, up);
  if (!(dt > 0) || !(M > 0) || !(H > 0) || !(g > 0))
    return granula__error(ctx, GRANULA_E_INVALID, "granula_section_flux: dt, M, H, g must be > 0 (got %g, %g, %g, %g)", dt,
                          M, H, g);
  if (nlayers > 0 && !(z_hi > z_lo))
    return granula__error(ctx, GRANULA_E_INVALID, "granula_section_flux: z_hi %g <= z_lo %g", z_hi, z_lo);
  size_t rows = nlayers + 1;
  memset(out, 0, rows * GRANULA_FLUX_COUNT * sizeof *out);
  double wl = nlayers ? (z_hi - z_lo) / (double)nlayers : 0;
  for (size_t i = 0; i < n; i++) {
    double xa = pos[3 * i + axis], xb = x_before[i];
    double sgn = (xb < xs && xa >= xs) ? 1.0 : (xb >= xs && xa < xs) ? -1.0 : 0.0;
    if (sgn == 0) continue;
    const double *v = vel + 3 * i;
    double m = mass[i];
    double e = 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (omega) {
      const double *w = omega + 3 * i;
      e += 0.2 * m * radius[i] * radius[i] * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    }
    double add[GRANULA_FLUX_COUNT] = {sgn * e, sgn * m * v[0], sgn * m * v[1], sgn * m * v[2], sgn * m};
    for (int q = 0; q < GRANULA_FLUX_COUNT; q++) out[q] += add[q];
    if (nlayers) {
      double z = pos[3 * i + up];
      if (z >= z_lo && z < z_hi) {
        size_t b = (size_t)((z - z_lo) / wl);
        if (b >= nlayers) b = nlayers - 1;
        for (int q = 0; q < GRANULA_FLUX_COUNT; q++) out[(b + 1) * GRANULA_FLUX_COUNT + q] += add[q];
      }
    }
  }
  /* normalisations: Eq. 5.14, Eq. 5.16, and the mass rate of Fig. 5-29(c) */
  double kP = 2.0 / (M * sqrt(g * g * g * H)) / dt;
  double kF = 1.0 / (M * g) / dt;
  double kQ = sqrt(H / g) / M / dt;
  for (size_t r = 0; r < rows; r++) {
    double *o = out + r * GRANULA_FLUX_COUNT;
    o[GRANULA_FLUX_P] *= kP;
    o[GRANULA_FLUX_FX] *= kF;
    o[GRANULA_FLUX_FY] *= kF;
    o[GRANULA_FLUX_FZ] *= kF;
    o[GRANULA_FLUX_MASS] *= kQ;
  }
  return GRANULA_OK;
}
