/* Fluid quantities at the particles: the transpose of the porosity
 * deposition (same weights, so that the force on a particle and its
 * reaction on the fluid are distributed identically, ERRATA 3), and the
 * cell-centred pressure gradient. */
#include "coupler_internal.h"

void granula__gather(const granula__weights *wt, int nc, const double *field, double *out) {
  for (int64_t p = 0; p < wt->np; p++) {
    double acc[8] = {0};
    for (int64_t q = wt->off[p]; q < wt->off[p + 1]; q++) {
      const double *f = field + wt->cell[q] * nc;
      for (int k = 0; k < nc; k++) acc[k] += wt->w[q] * f[k];
    }
    for (int k = 0; k < nc; k++) out[p * nc + k] = acc[k];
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
