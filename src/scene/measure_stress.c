/* Love-Weber average stress (Zhao thesis Eq. 3.7 in the form of ERRATA 5;
 * Thornton and Antony 2000) and closed-form principal values. */
#include "scene_internal.h"

#include <string.h>

int granula_stress_from_contacts(granula_ctx *ctx, size_t nc, const double *data, const double lo[3],
                                 const double hi[3], double sigma[9]) {
  if (!ctx) return GRANULA_E_INVALID;
  if ((nc && !data) || !lo || !hi || !sigma)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_stress_from_contacts: NULL %s",
                          !lo ? "lo" : !hi ? "hi" : !sigma ? "sigma" : "data");
  double V = 1;
  for (int k = 0; k < 3; k++) {
    if (!(hi[k] > lo[k]))
      return granula__error(ctx, GRANULA_E_INVALID, "granula_stress_from_contacts: box side %d is empty (%g .. %g)", k,
                            lo[k], hi[k]);
    V *= hi[k] - lo[k];
  }
  double s[9] = {0};
  for (size_t c = 0; c < nc; c++) {
    const double *d = data + (size_t)GRANULA_CONTACT_DATA * c;
    const double *xc = d, *l = d + 3, *fn = d + 6, *ft = d + 9;
    if (xc[0] < lo[0] || xc[0] >= hi[0] || xc[1] < lo[1] || xc[1] >= hi[1] || xc[2] < lo[2] || xc[2] >= hi[2]) continue;
    /* force on i is -f_ij; a compressive contact pushes i away from j, so
     * -f_i l_j > 0: compression positive */
    for (int i = 0; i < 3; i++) {
      double f = fn[i] + ft[i];
      for (int j = 0; j < 3; j++) s[3 * i + j] -= f * l[j];
    }
  }
  for (int k = 0; k < 9; k++) sigma[k] = s[k] / V;
  return GRANULA_OK;
}

/* Eigenvalues of a real symmetric 3x3 matrix, descending (Smith 1961:
 * A = q I + p B, det(B) / 2 = cos(3 phi)). */
static void sym_eigenvalues(const double a[9], double ev[3]) {
  double p1 = a[1] * a[1] + a[2] * a[2] + a[5] * a[5];
  double q = (a[0] + a[4] + a[8]) / 3.0;
  if (p1 <= 1e-30 * (a[0] * a[0] + a[4] * a[4] + a[8] * a[8])) {
    double d[3] = {a[0], a[4], a[8]};
    for (int i = 0; i < 3; i++)
      for (int j = i + 1; j < 3; j++)
        if (d[j] > d[i]) {
          double t = d[i];
          d[i] = d[j];
          d[j] = t;
        }
    memcpy(ev, d, sizeof d);
    return;
  }
  double b0 = a[0] - q, b4 = a[4] - q, b8 = a[8] - q;
  double p2 = b0 * b0 + b4 * b4 + b8 * b8 + 2.0 * p1;
  double p = sqrt(p2 / 6.0);
  double B[9] = {b0 / p, a[1] / p, a[2] / p, a[3] / p, b4 / p, a[5] / p, a[6] / p, a[7] / p, b8 / p};
  double detB = B[0] * (B[4] * B[8] - B[5] * B[7]) - B[1] * (B[3] * B[8] - B[5] * B[6]) + B[2] * (B[3] * B[7] - B[4] * B[6]);
  double r = detB / 2.0;
  double phi;
  if (r <= -1) phi = 3.14159265358979323846 / 3.0;
  else if (r >= 1) phi = 0;
  else phi = acos(r) / 3.0;
  ev[0] = q + 2.0 * p * cos(phi);
  ev[2] = q + 2.0 * p * cos(phi + 2.0 * 3.14159265358979323846 / 3.0);
  ev[1] = 3.0 * q - ev[0] - ev[2];
}

static void cross(const double *u, const double *v, double *w) {
  w[0] = u[1] * v[2] - u[2] * v[1];
  w[1] = u[2] * v[0] - u[0] * v[2];
  w[2] = u[0] * v[1] - u[1] * v[0];
}

static double norm3(const double *v) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/* any unit vector orthogonal to the unit vector u */
static void any_orthogonal(const double *u, double *v) {
  double e[3] = {0, 0, 0};
  double ax = fabs(u[0]), ay = fabs(u[1]), az = fabs(u[2]);
  if (ax <= ay && ax <= az) e[0] = 1;
  else if (ay <= az) e[1] = 1;
  else e[2] = 1;
  cross(u, e, v);
  double n = norm3(v);
  for (int i = 0; i < 3; i++) v[i] /= n;
}

/* A direction in the eigenspace of l (not normalised; zero if A = l I):
 * the largest cross product of two rows of A - l I (orthogonal to the
 * row space); if A - l I has rank <= 1, a vector orthogonal to its
 * largest row. */
static void eig_direction(const double a[9], double l, double *v) {
  double m[9];
  memcpy(m, a, sizeof m);
  m[0] -= l;
  m[4] -= l;
  m[8] -= l;
  double best = 0, w[3], rr = 0;
  int kr = 0;
  const int rows[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  v[0] = v[1] = v[2] = 0;
  for (int k = 0; k < 3; k++) {
    cross(m + 3 * rows[k][0], m + 3 * rows[k][1], w);
    double n2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    if (n2 > best) best = n2, memcpy(v, w, sizeof w);
    double r2 = m[3 * k] * m[3 * k] + m[3 * k + 1] * m[3 * k + 1] + m[3 * k + 2] * m[3 * k + 2];
    if (r2 > rr) rr = r2, kr = k;
  }
  double scale = a[0] * a[0] + a[4] * a[4] + a[8] * a[8] + 2 * (a[1] * a[1] + a[2] * a[2] + a[5] * a[5]);
  if (best > 1e-20 * rr * rr && best > 1e-30 * scale * scale) return;
  if (rr <= 1e-30 * scale) {
    v[0] = v[1] = v[2] = 0;
    return;
  }
  double u[3] = {m[3 * kr], m[3 * kr + 1], m[3 * kr + 2]};
  double n = sqrt(rr);
  for (int i = 0; i < 3; i++) u[i] /= n;
  any_orthogonal(u, v);
}

/* Orthonormal eigenvectors (rows of vec) for the descending values ev:
 * the best-separated extreme value first, the middle one orthogonalised
 * against it, the third as their cross product. */
static void sym_eigenvectors(const double a[9], const double ev[3], double vec[9]) {
  int first = (ev[0] - ev[1] >= ev[1] - ev[2]) ? 0 : 2, third = 2 - first;
  double *u = vec + 3 * first, *w = vec + 3, *t = vec + 3 * third;
  eig_direction(a, ev[first], u);
  double n = norm3(u);
  if (n == 0) { /* A = l I */
    memset(vec, 0, 9 * sizeof *vec);
    vec[0] = vec[4] = vec[8] = 1;
    return;
  }
  for (int i = 0; i < 3; i++) u[i] /= n;
  eig_direction(a, ev[1], w);
  double d = u[0] * w[0] + u[1] * w[1] + u[2] * w[2];
  for (int i = 0; i < 3; i++) w[i] -= d * u[i];
  n = norm3(w);
  if (n < 1e-6 * (norm3(w) + fabs(d)) || n == 0) any_orthogonal(u, w);
  else
    for (int i = 0; i < 3; i++) w[i] /= n;
  if (first == 0) cross(u, w, t);
  else cross(w, u, t);
}

int granula_principal_values(granula_ctx *ctx, const double s[9], double values[3], double *vectors) {
  if (!s || !values) {
    if (ctx) return granula__error(ctx, GRANULA_E_INVALID, "granula_principal_values: NULL %s", !s ? "s" : "values");
    return GRANULA_E_INVALID;
  }
  for (int k = 0; k < 9; k++)
    if (!isfinite(s[k])) {
      if (ctx) return granula__error(ctx, GRANULA_E_INVALID, "granula_principal_values: s[%d] = %g", k, s[k]);
      return GRANULA_E_INVALID;
    }
  double a[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) a[3 * i + j] = 0.5 * (s[3 * i + j] + s[3 * j + i]);
  double ev[3];
  sym_eigenvalues(a, ev);
  memcpy(values, ev, sizeof ev);
  if (vectors) {
    double v[9];
    sym_eigenvectors(a, ev, v);
    memcpy(vectors, v, sizeof v);
  }
  return GRANULA_OK;
}
