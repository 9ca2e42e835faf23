/* Fluid quantities at the particles: the transpose of the porosity
 * deposition (same weights, so that the force on a particle and its
 * reaction on the fluid are distributed identically, ERRATA 3), and the
 * cell-centred pressure gradient. */
#include "coupler_internal.h"

void granula__gather(const granula__weights *wt, int nc, const double *field, double *out) {
  const int64_t *restrict off = wt->off, *restrict cell = wt->cell;
  const double *restrict w = wt->w;
  if (nc == 1) {
    for (int64_t p = 0; p < wt->np; p++) {
      double a = 0;
      for (int64_t q = off[p]; q < off[p + 1]; q++) a += w[q] * field[cell[q]];
      out[p] = a;
    }
    return;
  }
  if (nc == 3) {
    for (int64_t p = 0; p < wt->np; p++) {
      double a0 = 0, a1 = 0, a2 = 0;
      for (int64_t q = off[p]; q < off[p + 1]; q++) {
        const double *f = field + 3 * cell[q];
        a0 += w[q] * f[0], a1 += w[q] * f[1], a2 += w[q] * f[2];
      }
      out[3 * p] = a0, out[3 * p + 1] = a1, out[3 * p + 2] = a2;
    }
    return;
  }
  for (int64_t p = 0; p < wt->np; p++)
    for (int k = 0; k < nc; k++) {
      double a = 0;
      for (int64_t q = off[p]; q < off[p + 1]; q++) a += w[q] * field[cell[q] * nc + k];
      out[p * nc + k] = a;
    }
}

void granula__gradient(const granula__cgrid *g, const double *f, double *grad) {
  const int64_t nx = g->n[0], ny = g->n[1], nz = g->n[2];
  const int64_t st[3] = {1, nx, nx * ny};
  for (int64_t k = 0; k < nz; k++)
    for (int64_t j = 0; j < ny; j++)
      for (int64_t i = 0; i < nx; i++) {
        const int64_t idx[3] = {i, j, k};
        const int64_t c = i + nx * (j + ny * k);
        for (int d = 0; d < 3; d++) {
          const int64_t n = g->n[d], a = idx[d];
          double gr;
          if (n < 2) {
            gr = 0.0;
          } else if (g->periodic[d]) {
            int64_t cm = a == 0 ? c + (n - 1) * st[d] : c - st[d];
            int64_t cp = a == n - 1 ? c - (n - 1) * st[d] : c + st[d];
            gr = (f[cp] - f[cm]) / (2.0 * g->h[d]);
          } else if (a == 0) {
            gr = (f[c + st[d]] - f[c]) / g->h[d];
          } else if (a == n - 1) {
            gr = (f[c] - f[c - st[d]]) / g->h[d];
          } else {
            gr = (f[c + st[d]] - f[c - st[d]]) / (2.0 * g->h[d]);
          }
          grad[3 * c + d] = gr;
        }
      }
}
