/* The fluid grid handle: creation, fields, boundary conditions, validation,
 * measures and the step driver (rollback on failure).  The numerics are in
 * momentum.c, convection.c, pressure.c, piso.c and the k-epsilon files. */
#include "grid_internal.h"

#include <string.h>

static const char *face_name[6] = {"x-", "x+", "y-", "y+", "z-", "z+"};

/* ------------------------------------------------------------ ghost fills */

/* Fill the ghost layers of a padded cell array: periodic copies, otherwise a
 * zero-gradient copy (zero_grad) or 0.  Axes are done in order with the ranges
 * of the finished axes extended, so edges and corners are consistent. */
void granula__grid_fill_cell(const granula_grid *g, double *a, int zero_grad) {
  const int64_t *n = g->n, *s = g->s;
  for (int d = 0; d < 3; d++) {
    int e1 = (d + 1) % 3, e2 = (d + 2) % 3;
    int64_t lo1 = e1 < d ? 0 : 1, hi1 = e1 < d ? n[e1] + 1 : n[e1];
    int64_t lo2 = e2 < d ? 0 : 1, hi2 = e2 < d ? n[e2] + 1 : n[e2];
    for (int64_t b = lo2; b <= hi2; b++)
      for (int64_t q = lo1; q <= hi1; q++) {
        int64_t base = q * s[e1] + b * s[e2];
        int64_t g0 = base, g1 = base + (n[d] + 1) * s[d];
        int64_t i1 = base + s[d], in = base + n[d] * s[d];
        if (g->periodic[d]) {
          a[g0] = a[in];
          a[g1] = a[i1];
        } else if (zero_grad) {
          a[g0] = a[i1];
          a[g1] = a[in];
        } else {
          a[g0] = 0.0;
          a[g1] = 0.0;
        }
      }
  }
}

/* Ghost value of a tangential velocity component d beyond boundary face f
 * (axis e), given the adjacent interior value ain. */
static inline double tangential_ghost(const granula_grid *g, int f, int d, double ain) {
  switch (g->bc[f]) {
  case GRANULA_BC_NOSLIP:
  case GRANULA_BC_VELOCITY:
    return 2.0 * g->bcv[f][d] - ain; /* Dirichlet at the face, linear through it */
  case GRANULA_BC_PRESSURE:
    return -ain; /* tangential velocity zero at the face */
  default:
    return ain; /* SLIP, OUTFLOW: zero gradient */
  }
}

/* Ghosts of a face array of component d.  Along d: periodic copies or
 * zero-gradient copies of the boundary faces; along the other axes:
 * periodic copies, the boundary condition (tangential_bc) or zero gradient. */
void granula__grid_fill_face(const granula_grid *g, int d, double *a, int tangential_bc) {
  const int64_t *n = g->n, *s = g->s;
  int order[3] = {d, (d + 1) % 3, (d + 2) % 3};
  int done[3] = {0, 0, 0};
  for (int o = 0; o < 3; o++) {
    int ax = order[o];
    int e1 = (ax + 1) % 3, e2 = (ax + 2) % 3;
    int64_t lo[3], hi[3];
    for (int b = 0; b < 3; b++) {
      if (b == ax) continue;
      if (done[b]) {
        lo[b] = 0;
        hi[b] = b == d ? n[b] + 2 : n[b] + 1;
      } else {
        lo[b] = 1;
        hi[b] = b == d ? n[b] + 1 : n[b];
      }
    }
    for (int64_t q2 = lo[e2]; q2 <= hi[e2]; q2++)
      for (int64_t q1 = lo[e1]; q1 <= hi[e1]; q1++) {
        int64_t base = q1 * s[e1] + q2 * s[e2];
        if (ax == d) {
          int64_t nd = n[d];
          if (g->periodic[d]) {
            a[base] = a[base + nd * s[d]];
            a[base + (nd + 1) * s[d]] = a[base + s[d]];
            a[base + (nd + 2) * s[d]] = a[base + 2 * s[d]];
          } else {
            a[base] = a[base + s[d]];
            a[base + (nd + 2) * s[d]] = a[base + (nd + 1) * s[d]];
          }
        } else {
          int64_t g0 = base, g1 = base + (n[ax] + 1) * s[ax];
          int64_t i1 = base + s[ax], in = base + n[ax] * s[ax];
          if (g->periodic[ax]) {
            a[g0] = a[in];
            a[g1] = a[i1];
          } else if (tangential_bc) {
            a[g0] = tangential_ghost(g, 2 * ax, d, a[i1]);
            a[g1] = tangential_ghost(g, 2 * ax + 1, d, a[in]);
          } else {
            a[g0] = a[i1];
            a[g1] = a[in];
          }
        }
      }
    done[ax] = 1;
  }
}

/* Normal velocity on non-periodic boundary faces: 0 on walls, the inflow on
 * velocity faces; pressure and outflow faces are computed by the correctors. */
void granula__grid_apply_bc_normal(granula_grid *g, double *const u[3]) {
  const int64_t *n = g->n, *s = g->s;
  for (int d = 0; d < 3; d++) {
    if (g->periodic[d]) continue;
    int e1 = (d + 1) % 3, e2 = (d + 2) % 3;
    for (int side = 0; side < 2; side++) {
      int f = 2 * d + side;
      int t = g->bc[f];
      if (t == GRANULA_BC_PRESSURE || t == GRANULA_BC_OUTFLOW) continue;
      double v = t == GRANULA_BC_VELOCITY ? g->bcv[f][d] : 0.0;
      int64_t id = side ? n[d] + 1 : 1;
      for (int64_t q2 = 1; q2 <= n[e2]; q2++)
        for (int64_t q1 = 1; q1 <= n[e1]; q1++) u[d][id * s[d] + q1 * s[e1] + q2 * s[e2]] = v;
    }
  }
}

/* Index ranges (inclusive) of the faces of component d solved by the
 * momentum predictor.  Returns the number of such faces' rows (0 = none). */
int granula__grid_face_unknown_range(const granula_grid *g, int d, int64_t lo[3], int64_t hi[3]) {
  for (int a = 0; a < 3; a++) {
    lo[a] = 1;
    hi[a] = g->n[a];
  }
  if (!g->periodic[d]) lo[d] = 2;
  return hi[d] >= lo[d];
}

double granula__grid_row_sum(granula_grid *g, int64_t nrows, const double *partials) {
  (void)g;
  double s = 0.0;
  for (int64_t r = 0; r < nrows; r++) s += partials[r];
  return s;
}

/* ------------------------------------------------------------ lifetime */

static void grid_free(granula_grid *g) {
  granula_ctx *ctx = g->ctx;
  for (int d = 0; d < 3; d++) {
    granula__free(ctx, g->u[d]);
    granula__free(ctx, g->uo[d]);
    granula__free(ctx, g->phi[d]);
    granula__free(ctx, g->ap[d]);
    granula__free(ctx, g->bm[d]);
    granula__free(ctx, g->hb[d]);
    granula__free(ctx, g->src[d]);
    granula__free(ctx, g->an[d]);
  }
  granula__free(ctx, g->p);
  granula__free(ctx, g->po);
  granula__free(ctx, g->por);
  granula__free(ctx, g->poro);
  granula__free(ctx, g->beta);
  granula__free(ctx, g->rowbuf);
  granula__keps_free(g);
  granula__pressure_free(g);
  granula__free(ctx, g);
}

int granula_grid_create(granula_ctx *ctx, const int64_t n[3], const double lo[3], const double hi[3],
                        granula_grid **out) {
  if (!ctx) return GRANULA_E_INVALID;
  if (!out) return granula__error(ctx, GRANULA_E_INVALID, "granula_grid_create: g is NULL");
  *out = NULL;
  if (!n || !lo || !hi) return granula__error(ctx, GRANULA_E_INVALID, "granula_grid_create: n, lo or hi is NULL");
  double total = 1.0;
  for (int d = 0; d < 3; d++) {
    if (n[d] < 1 || n[d] > (1 << 20))
      return granula__error(ctx, GRANULA_E_INVALID, "granula_grid_create: n[%d] = %lld is not in [1, 2^20]", d,
                            (long long)n[d]);
    if (!isfinite(lo[d]) || !isfinite(hi[d]) || !(hi[d] > lo[d]))
      return granula__error(ctx, GRANULA_E_INVALID, "granula_grid_create: axis %d has lo = %g, hi = %g (need hi > lo)",
                            d, lo[d], hi[d]);
    total *= (double)(n[d] + 3);
  }
  if (total > 4.0e9) return granula__error(ctx, GRANULA_E_INVALID, "granula_grid_create: %g padded cells is too many", total);
  granula_grid *g = granula__calloc(ctx, 1, sizeof *g);
  if (!g) return granula__error(ctx, GRANULA_E_NOMEM, "granula_grid_create: out of memory (handle)");
  g->ctx = ctx;
  for (int d = 0; d < 3; d++) {
    g->n[d] = n[d];
    g->N[d] = n[d] + 3;
    g->lo[d] = lo[d];
    g->hi[d] = hi[d];
    g->h[d] = (hi[d] - lo[d]) / (double)n[d];
  }
  g->s[0] = 1;
  g->s[1] = g->N[0];
  g->s[2] = g->N[0] * g->N[1];
  g->ntot = grid_ntot(g->N);
  g->nrows = n[1] * n[2];
  g->rho = 1000.0;
  g->mu = 1.0e-3;
  for (int f = 0; f < 6; f++) g->bc[f] = GRANULA_BC_NOSLIP;
  g->turb = GRANULA_TURB_LAMINAR;
  g->piso_corr = 2;
  g->p_rtol = 1e-9;
  g->p_maxit = 200;
  g->m_rtol = 1e-8;
  g->m_maxit = 100;
  g->cmax = 1.0;
  g->conv = GRANULA_CONV_VAN_LEER;
  size_t nt = g->ntot;
  int ok = 1;
  for (int d = 0; d < 3 && ok; d++) {
    ok = (g->u[d] = granula__calloc(ctx, nt, sizeof(double))) && (g->uo[d] = granula__calloc(ctx, nt, sizeof(double))) &&
         (g->phi[d] = granula__calloc(ctx, nt, sizeof(double))) && (g->ap[d] = granula__calloc(ctx, nt, sizeof(double))) &&
         (g->bm[d] = granula__calloc(ctx, nt, sizeof(double))) && (g->hb[d] = granula__calloc(ctx, nt, sizeof(double))) &&
         (g->src[d] = granula__calloc(ctx, nt, sizeof(double))) && (g->an[d] = granula__calloc(ctx, 6 * nt, sizeof(double)));
  }
  ok = ok && (g->p = granula__calloc(ctx, nt, sizeof(double))) && (g->po = granula__calloc(ctx, nt, sizeof(double))) &&
       (g->por = granula__malloc(ctx, nt * sizeof(double))) && (g->poro = granula__malloc(ctx, nt * sizeof(double))) &&
       (g->beta = granula__calloc(ctx, nt, sizeof(double))) &&
       (g->rowbuf = granula__calloc(ctx, (size_t)((n[1] + 3) * (n[2] + 3)), sizeof(double)));
  if (ok && granula__pressure_setup(g) != GRANULA_OK) ok = 0;
  if (!ok) {
    grid_free(g);
    return granula__error(ctx, GRANULA_E_NOMEM, "granula_grid_create: out of memory (%lld x %lld x %lld cells)",
                          (long long)n[0], (long long)n[1], (long long)n[2]);
  }
  for (size_t c = 0; c < nt; c++) g->por[c] = g->poro[c] = 1.0;
  granula__ctx_retain(ctx);
  *out = g;
  return GRANULA_OK;
}

int granula__grid_use(granula_grid *g, int delta) {
  g->users += delta;
  return g->users;
}

int granula_grid_destroy(granula_grid *g) {
  if (!g) return GRANULA_OK;
  granula_ctx *ctx = g->ctx;
  if (g->users > 0)
    return granula__error(ctx, GRANULA_E_STATE, "granula_grid_destroy: %d coupler(s) still use this grid", g->users);
  grid_free(g);
  granula__ctx_release(ctx);
  return GRANULA_OK;
}

/* ------------------------------------------------------------ setters */

int granula_grid_set_fluid(granula_grid *g, double density, double viscosity) {
  if (!g) return GRANULA_E_INVALID;
  if (!isfinite(density) || !(density > 0.0))
    return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_set_fluid: density %g must be finite and > 0", density);
  if (!isfinite(viscosity) || !(viscosity > 0.0))
    return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_set_fluid: viscosity %g must be finite and > 0",
                          viscosity);
  g->rho = density;
  g->mu = viscosity;
  return GRANULA_OK;
}

int granula_grid_set_gravity(granula_grid *g, const double gravity[3]) {
  if (!g) return GRANULA_E_INVALID;
  if (!gravity) return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_set_gravity: gravity is NULL");
  for (int d = 0; d < 3; d++)
    if (!isfinite(gravity[d]))
      return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_set_gravity: gravity[%d] = %g is not finite", d,
                            gravity[d]);
  for (int d = 0; d < 3; d++) g->grav[d] = gravity[d];
  return GRANULA_OK;
}

int granula_grid_set_bc(granula_grid *g, int face, int type, const double value[3]) {
  if (!g) return GRANULA_E_INVALID;
  if (face < 0 || face > 5)
    return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_set_bc: face %d is not in 0..5", face);
  if (type < GRANULA_BC_NOSLIP || type > GRANULA_BC_OUTFLOW)
    return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_set_bc: type %d is not a GRANULA_BC_* value", type);
  double v[3] = {0, 0, 0};
  if (value)
    for (int d = 0; d < 3; d++) {
      if (!isfinite(value[d]))
        return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_set_bc: value[%d] = %g on face %s is not finite",
                              d, value[d], face_name[face]);
      v[d] = value[d];
    }
  if (type == GRANULA_BC_NOSLIP) v[face / 2] = 0.0; /* only the tangential part of a wall velocity */
  g->bc[face] = type;
  for (int d = 0; d < 3; d++) g->bcv[face][d] = v[d];
  for (int d = 0; d < 3; d++) g->periodic[d] = g->bc[2 * d] == GRANULA_BC_PERIODIC && g->bc[2 * d + 1] == GRANULA_BC_PERIODIC;
  return GRANULA_OK;
}

int granula_grid_set_turbulence(granula_grid *g, int model) {
  if (!g) return GRANULA_E_INVALID;
  if (model != GRANULA_TURB_LAMINAR && model != GRANULA_TURB_K_EPSILON)
    return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_set_turbulence: model %d is not a GRANULA_TURB_* value",
                          model);
  if (model == g->turb) return GRANULA_OK;
  if (model == GRANULA_TURB_K_EPSILON) {
    int st = granula__keps_alloc(g);
    if (st != GRANULA_OK)
      return granula__error(g->ctx, st, "granula_grid_set_turbulence: %s for the k-epsilon fields",
                            st == GRANULA_E_NOMEM ? "out of memory" : granula_strerror(st));
    g->turb = model;
    granula__keps_init(g);
  } else {
    granula__keps_free(g);
    g->turb = model;
  }
  return GRANULA_OK;
}

int granula_grid_set_timestep(granula_grid *g, double dt) {
  if (!g) return GRANULA_E_INVALID;
  if (!isfinite(dt) || !(dt > 0.0))
    return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_set_timestep: dt = %g must be finite and > 0", dt);
  g->dt = dt;
  return GRANULA_OK;
}

int granula_grid_set_param(granula_grid *g, int key, double v) {
  if (!g) return GRANULA_E_INVALID;
  const char *fn = "granula_grid_set_param";
  if (!isfinite(v)) return granula__error(g->ctx, GRANULA_E_INVALID, "%s: value %g for key %d is not finite", fn, v, key);
  switch (key) {
  case GRANULA_GP_PISO_CORRECTORS:
    if (v != floor(v) || v < 2 || v > 20)
      return granula__error(g->ctx, GRANULA_E_INVALID, "%s: PISO correctors %g not an integer in 2..20", fn, v);
    g->piso_corr = (int)v;
    return GRANULA_OK;
  case GRANULA_GP_PRESSURE_RTOL:
    if (v < 1e-14 || v > 1e-2) return granula__error(g->ctx, GRANULA_E_INVALID, "%s: pressure rtol %g not in [1e-14, 1e-2]", fn, v);
    g->p_rtol = v;
    return GRANULA_OK;
  case GRANULA_GP_PRESSURE_MAXITER:
    if (v != floor(v) || v < 1 || v > 10000)
      return granula__error(g->ctx, GRANULA_E_INVALID, "%s: pressure max iterations %g not an integer in 1..10000", fn, v);
    g->p_maxit = (int)v;
    return GRANULA_OK;
  case GRANULA_GP_MOMENTUM_RTOL:
    if (v < 1e-14 || v > 1e-1) return granula__error(g->ctx, GRANULA_E_INVALID, "%s: momentum rtol %g not in [1e-14, 0.1]", fn, v);
    g->m_rtol = v;
    return GRANULA_OK;
  case GRANULA_GP_MOMENTUM_MAXITER:
    if (v != floor(v) || v < 1 || v > 100000)
      return granula__error(g->ctx, GRANULA_E_INVALID, "%s: momentum max sweeps %g not an integer in 1..100000", fn, v);
    g->m_maxit = (int)v;
    return GRANULA_OK;
  case GRANULA_GP_COURANT_MAX:
    if (!(v > 0) || v > 10) return granula__error(g->ctx, GRANULA_E_INVALID, "%s: Courant limit %g not in (0, 10]", fn, v);
    g->cmax = v;
    return GRANULA_OK;
  case GRANULA_GP_CONVECTION:
    if (v != GRANULA_CONV_UPWIND && v != GRANULA_CONV_VAN_LEER)
      return granula__error(g->ctx, GRANULA_E_INVALID, "%s: convection scheme %g is not a GRANULA_CONV_* value", fn, v);
    g->conv = (int)v;
    return GRANULA_OK;
  default:
    return granula__error(g->ctx, GRANULA_E_NOTFOUND, "%s: no parameter key %d", fn, key);
  }
}

int granula_grid_get_param(const granula_grid *g, int key, double *v) {
  if (!g) return GRANULA_E_INVALID;
  if (!v) return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_get_param: value is NULL");
  switch (key) {
  case GRANULA_GP_PISO_CORRECTORS: *v = g->piso_corr; break;
  case GRANULA_GP_PRESSURE_RTOL: *v = g->p_rtol; break;
  case GRANULA_GP_PRESSURE_MAXITER: *v = g->p_maxit; break;
  case GRANULA_GP_MOMENTUM_RTOL: *v = g->m_rtol; break;
  case GRANULA_GP_MOMENTUM_MAXITER: *v = g->m_maxit; break;
  case GRANULA_GP_COURANT_MAX: *v = g->cmax; break;
  case GRANULA_GP_CONVECTION: *v = g->conv; break;
  default: return granula__error(g->ctx, GRANULA_E_NOTFOUND, "granula_grid_get_param: no parameter key %d", key);
  }
  return GRANULA_OK;
}

/* ------------------------------------------------------------ fields */

static int field_components(int field) {
  switch (field) {
  case GRANULA_G_VELOCITY:
  case GRANULA_G_SOURCE: return 3;
  case GRANULA_G_PRESSURE:
  case GRANULA_G_POROSITY:
  case GRANULA_G_EXCHANGE:
  case GRANULA_G_K:
  case GRANULA_G_EPSILON:
  case GRANULA_G_NU_T: return 1;
  default: return 0;
  }
}

static void copy_out(const granula_grid *g, const double *a, double *out, int ncomp, int comp) {
  int64_t m = 0;
  for (int64_t k = 1; k <= g->n[2]; k++)
    for (int64_t j = 1; j <= g->n[1]; j++) {
      int64_t b = grid_idx(g, 0, j, k);
      for (int64_t i = 1; i <= g->n[0]; i++, m++) out[m * ncomp + comp] = a ? a[b + i] : 0.0;
    }
}

static void copy_in(const granula_grid *g, double *a, const double *in, int ncomp, int comp) {
  int64_t m = 0;
  for (int64_t k = 1; k <= g->n[2]; k++)
    for (int64_t j = 1; j <= g->n[1]; j++) {
      int64_t b = grid_idx(g, 0, j, k);
      for (int64_t i = 1; i <= g->n[0]; i++, m++) a[b + i] = in[m * ncomp + comp];
    }
}

int granula_grid_get(const granula_grid *g, int field, double *out) {
  if (!g) return GRANULA_E_INVALID;
  int nc = field_components(field);
  if (!nc) return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_get: field %d is not a GRANULA_G_* value", field);
  if (!out) return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_get: out is NULL");
  switch (field) {
  case GRANULA_G_VELOCITY: {
    int64_t m = 0;
    for (int64_t k = 1; k <= g->n[2]; k++)
      for (int64_t j = 1; j <= g->n[1]; j++)
        for (int64_t i = 1; i <= g->n[0]; i++, m++) {
          int64_t c = grid_idx(g, i, j, k);
          for (int d = 0; d < 3; d++) out[3 * m + d] = 0.5 * (g->u[d][c] + g->u[d][c + g->s[d]]);
        }
    return GRANULA_OK;
  }
  case GRANULA_G_PRESSURE: copy_out(g, g->p, out, 1, 0); return GRANULA_OK;
  case GRANULA_G_POROSITY: copy_out(g, g->por, out, 1, 0); return GRANULA_OK;
  case GRANULA_G_SOURCE:
    for (int d = 0; d < 3; d++) copy_out(g, g->src[d], out, 3, d);
    return GRANULA_OK;
  case GRANULA_G_EXCHANGE: copy_out(g, g->beta, out, 1, 0); return GRANULA_OK;
  case GRANULA_G_NU_T: copy_out(g, g->turb == GRANULA_TURB_K_EPSILON ? g->nut : NULL, out, 1, 0); return GRANULA_OK;
  default: /* K, EPSILON */
    if (g->turb != GRANULA_TURB_K_EPSILON)
      return granula__error(g->ctx, GRANULA_E_STATE, "granula_grid_get: field %d needs GRANULA_TURB_K_EPSILON", field);
    copy_out(g, field == GRANULA_G_K ? g->k : g->eps, out, 1, 0);
    return GRANULA_OK;
  }
}

int granula_grid_set(granula_grid *g, int field, const double *in) {
  if (!g) return GRANULA_E_INVALID;
  const char *fn = "granula_grid_set";
  int nc = field_components(field);
  if (!nc) return granula__error(g->ctx, GRANULA_E_INVALID, "%s: field %d is not a GRANULA_G_* value", fn, field);
  if (!in) return granula__error(g->ctx, GRANULA_E_INVALID, "%s: in is NULL", fn);
  if (field == GRANULA_G_NU_T) return granula__error(g->ctx, GRANULA_E_INVALID, "%s: GRANULA_G_NU_T is read only", fn);
  if ((field == GRANULA_G_K || field == GRANULA_G_EPSILON) && g->turb != GRANULA_TURB_K_EPSILON)
    return granula__error(g->ctx, GRANULA_E_STATE, "%s: field %d needs GRANULA_TURB_K_EPSILON", fn, field);
  int64_t ncell = g->n[0] * g->n[1] * g->n[2];
  for (int64_t m = 0; m < ncell * nc; m++) {
    double v = in[m];
    if (!isfinite(v))
      return granula__error(g->ctx, GRANULA_E_INVALID, "%s: field %d value %lld is %g (not finite)", fn, field, (long long)m, v);
    if (field == GRANULA_G_POROSITY && !(v > 0.0 && v <= 1.0))
      return granula__error(g->ctx, GRANULA_E_INVALID, "%s: porosity %g of cell %lld is not in (0, 1]", fn, v, (long long)m);
    if (field == GRANULA_G_EXCHANGE && v < 0.0)
      return granula__error(g->ctx, GRANULA_E_INVALID, "%s: exchange coefficient %g of cell %lld is negative", fn, v,
                            (long long)m);
    if (field == GRANULA_G_K && v < 0.0)
      return granula__error(g->ctx, GRANULA_E_INVALID, "%s: k = %g of cell %lld is negative", fn, v, (long long)m);
    if (field == GRANULA_G_EPSILON && !(v > 0.0))
      return granula__error(g->ctx, GRANULA_E_INVALID, "%s: epsilon = %g of cell %lld is not > 0", fn, v, (long long)m);
  }
  switch (field) {
  case GRANULA_G_VELOCITY: {
    double *tmp = g->hb[0]; /* scratch: a padded cell array */
    for (int d = 0; d < 3; d++) {
      copy_in(g, tmp, in, 3, d);
      granula__grid_fill_cell(g, tmp, 1);
      double *u = g->u[d];
      int64_t sd = g->s[d];
      for (int64_t k = 1; k <= g->n[2] + (d == 2); k++)
        for (int64_t j = 1; j <= g->n[1] + (d == 1); j++)
          for (int64_t i = 1; i <= g->n[0] + (d == 0); i++) {
            int64_t c = grid_idx(g, i, j, k);
            u[c] = 0.5 * (tmp[c] + tmp[c - sd]);
          }
    }
    granula__grid_apply_bc_normal(g, g->u);
    for (int d = 0; d < 3; d++) granula__grid_fill_face(g, d, g->u[d], 1);
    memset(tmp, 0, g->ntot * sizeof(double));
    return GRANULA_OK;
  }
  case GRANULA_G_PRESSURE:
    copy_in(g, g->p, in, 1, 0);
    granula__grid_fill_cell(g, g->p, 1);
    return GRANULA_OK;
  case GRANULA_G_POROSITY:
    copy_in(g, g->por, in, 1, 0);
    granula__grid_fill_cell(g, g->por, 1);
    if (g->step == 0) memcpy(g->poro, g->por, g->ntot * sizeof(double));
    return GRANULA_OK;
  case GRANULA_G_SOURCE:
    for (int d = 0; d < 3; d++) {
      copy_in(g, g->src[d], in, 3, d);
      granula__grid_fill_cell(g, g->src[d], 1);
    }
    return GRANULA_OK;
  case GRANULA_G_EXCHANGE:
    copy_in(g, g->beta, in, 1, 0);
    granula__grid_fill_cell(g, g->beta, 1);
    return GRANULA_OK;
  case GRANULA_G_K:
    copy_in(g, g->k, in, 1, 0);
    granula__grid_fill_cell(g, g->k, 1);
    granula__keps_viscosity(g);
    return GRANULA_OK;
  default:
    copy_in(g, g->eps, in, 1, 0);
    granula__grid_fill_cell(g, g->eps, 1);
    granula__keps_viscosity(g);
    return GRANULA_OK;
  }
}

/* ------------------------------------------------------------ measures */

static double courant(const granula_grid *g, double dt) {
  double c = 0.0;
  for (int d = 0; d < 3; d++) {
    const double *u = g->u[d];
    for (int64_t k = 1; k <= g->n[2] + (d == 2); k++)
      for (int64_t j = 1; j <= g->n[1] + (d == 1); j++)
        for (int64_t i = 1; i <= g->n[0] + (d == 0); i++) {
          double v = fabs(u[grid_idx(g, i, j, k)]) * dt / g->h[d];
          if (!(v <= c)) c = v; /* NaN propagates */
        }
  }
  return c;
}

/* sum over faces of w * rho n_f u^pow V_face, boundary faces of
 * non-periodic axes weighted 1/2. */
static double face_sum(const granula_grid *g, int d, int power) {
  double V = g->h[0] * g->h[1] * g->h[2], s = 0.0;
  const double *u = g->u[d], *n = g->por;
  int64_t nd = g->n[d], hi = g->periodic[d] ? nd : nd + 1;
  for (int64_t k = 1; k <= (d == 2 ? hi : g->n[2]); k++)
    for (int64_t j = 1; j <= (d == 1 ? hi : g->n[1]); j++)
      for (int64_t i = 1; i <= (d == 0 ? hi : g->n[0]); i++) {
        int64_t c = grid_idx(g, i, j, k);
        int64_t id = d == 0 ? i : (d == 1 ? j : k);
        double w = (!g->periodic[d] && (id == 1 || id == nd + 1)) ? 0.5 : 1.0;
        double nf = 0.5 * (n[c] + n[c - g->s[d]]);
        double v = u[c];
        s += w * nf * (power == 1 ? v : 0.5 * v * v);
      }
  return s * g->rho * V;
}

int granula_grid_measure(const granula_grid *g, int q, double *out) {
  if (!g) return GRANULA_E_INVALID;
  if (!out) return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_measure: out is NULL");
  switch (q) {
  case GRANULA_GM_TIME: *out = g->time; return GRANULA_OK;
  case GRANULA_GM_STEP: *out = (double)g->step; return GRANULA_OK;
  case GRANULA_GM_COURANT: *out = courant(g, g->dt); return GRANULA_OK;
  case GRANULA_GM_DIVERGENCE: *out = g->last_div; return GRANULA_OK;
  case GRANULA_GM_KINETIC_ENERGY: *out = face_sum(g, 0, 2) + face_sum(g, 1, 2) + face_sum(g, 2, 2); return GRANULA_OK;
  case GRANULA_GM_PRESSURE_ITERS: *out = g->last_piters; return GRANULA_OK;
  case GRANULA_GM_MOMENTUM:
    for (int d = 0; d < 3; d++) out[d] = face_sum(g, d, 1);
    return GRANULA_OK;
  case GRANULA_GM_MASS: {
    double s = 0.0;
    for (int64_t k = 1; k <= g->n[2]; k++)
      for (int64_t j = 1; j <= g->n[1]; j++)
        for (int64_t i = 1; i <= g->n[0]; i++) s += g->por[grid_idx(g, i, j, k)];
    *out = s * g->rho * g->h[0] * g->h[1] * g->h[2];
    return GRANULA_OK;
  }
  case GRANULA_GM_PRESSURE_RESIDUAL: *out = g->last_pres; return GRANULA_OK;
  case GRANULA_GM_MOMENTUM_ITERS: *out = g->last_miters; return GRANULA_OK;
  default: return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_measure: quantity %d is not a GRANULA_GM_* value", q);
  }
}

int granula_grid_get_geometry(const granula_grid *g, int64_t n[3], double lo[3], double hi[3], double h[3]) {
  if (!g) return GRANULA_E_INVALID;
  for (int d = 0; d < 3; d++) {
    if (n) n[d] = g->n[d];
    if (lo) lo[d] = g->lo[d];
    if (hi) hi[d] = g->hi[d];
    if (h) h[d] = g->h[d];
  }
  return GRANULA_OK;
}

int granula_grid_boundary_flux(const granula_grid *g, int face, double *flux) {
  if (!g) return GRANULA_E_INVALID;
  if (face < 0 || face > 5) return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_boundary_flux: face %d not in 0..5", face);
  if (!flux) return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_boundary_flux: mass_flux is NULL");
  *flux = g->bflux[face];
  return GRANULA_OK;
}

/* ------------------------------------------------------------ stepping */

static int has_dirichlet(const granula_grid *g) {
  for (int f = 0; f < 6; f++)
    if (g->bc[f] == GRANULA_BC_PRESSURE || g->bc[f] == GRANULA_BC_OUTFLOW) return 1;
  return 0;
}

static int check_config(granula_grid *g) {
  const char *fn = "granula_grid_step";
  for (int d = 0; d < 3; d++) {
    int a = g->bc[2 * d] == GRANULA_BC_PERIODIC, b = g->bc[2 * d + 1] == GRANULA_BC_PERIODIC;
    if (a != b)
      return granula__error(g->ctx, GRANULA_E_STATE, "%s: face %s is periodic but face %s is not (set both faces of an axis)",
                            fn, face_name[a ? 2 * d : 2 * d + 1], face_name[a ? 2 * d + 1 : 2 * d]);
  }
  if (!(g->dt > 0.0)) return granula__error(g->ctx, GRANULA_E_STATE, "%s: the time step is not set", fn);
  if (!has_dirichlet(g)) {
    /* no pressure reference: the volume balance must close by itself */
    double V = g->h[0] * g->h[1] * g->h[2], qout = 0.0, qabs = 0.0, dv = 0.0, dvabs = 0.0;
    for (int d = 0; d < 3; d++) {
      if (g->periodic[d]) continue;
      int e1 = (d + 1) % 3, e2 = (d + 2) % 3;
      double A = V / g->h[d];
      for (int side = 0; side < 2; side++) {
        int f = 2 * d + side;
        if (g->bc[f] != GRANULA_BC_VELOCITY) continue;
        int64_t id = side ? g->n[d] : 1;
        for (int64_t q2 = 1; q2 <= g->n[e2]; q2++)
          for (int64_t q1 = 1; q1 <= g->n[e1]; q1++) {
            double nb = g->por[id * g->s[d] + q1 * g->s[e1] + q2 * g->s[e2]];
            double q = nb * g->bcv[f][d] * A * (side ? 1.0 : -1.0);
            qout += q;
            qabs += fabs(q);
          }
      }
    }
    for (int64_t k = 1; k <= g->n[2]; k++)
      for (int64_t j = 1; j <= g->n[1]; j++)
        for (int64_t i = 1; i <= g->n[0]; i++) {
          int64_t c = grid_idx(g, i, j, k);
          double r = (g->por[c] - g->poro[c]) * V / g->dt;
          dv += r;
          dvabs += fabs(r);
        }
    double tot = qout + dv, scale = qabs + dvabs;
    if (fabs(tot) > 1e-9 * scale + 1e-300)
      return granula__error(g->ctx, GRANULA_E_STATE,
                            "%s: no pressure or outflow boundary, but the boundary inflow and the porosity change leave a "
                            "net volume rate %g m^3/s (incompressible fluid cannot do this; add a pressure reference)",
                            fn, tot);
  }
  return GRANULA_OK;
}

static void rollback(granula_grid *g) {
  size_t bytes = g->ntot * sizeof(double);
  for (int d = 0; d < 3; d++) memcpy(g->u[d], g->uo[d], bytes);
  memcpy(g->p, g->po, bytes);
  if (g->turb == GRANULA_TURB_K_EPSILON) {
    memcpy(g->k, g->ko, bytes);
    memcpy(g->eps, g->epso, bytes);
    granula__keps_viscosity(g);
  }
}

int granula_grid_step(granula_grid *g, int64_t nsteps) {
  if (!g) return GRANULA_E_INVALID;
  if (nsteps < 0) return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_step: nsteps = %lld < 0", (long long)nsteps);
  int st = check_config(g);
  if (st) return st;
  for (int64_t s = 0; s < nsteps; s++) {
    double c = courant(g, g->dt);
    if (!(c <= g->cmax))
      return granula__error(g->ctx, GRANULA_E_UNSTABLE,
                            "granula_grid_step: Courant number %g exceeds the limit %g at step %lld (reduce dt)", c, g->cmax,
                            (long long)g->step);
    /* diagnostics of the last good step survive a rolled-back one */
    int sv_pit = g->last_piters, sv_mit = g->last_miters;
    double sv_pres = g->last_pres, sv_div = g->last_div, sv_flux[6];
    memcpy(sv_flux, g->bflux, sizeof sv_flux);
    st = granula__piso_step(g);
    if (st == GRANULA_OK) {
      c = courant(g, g->dt);
      /* a runaway: far beyond what one step of a stable scheme can produce */
      if (!(c <= 10.0 * g->cmax + 10.0))
        st = granula__error(g->ctx, GRANULA_E_UNSTABLE,
                            "granula_grid_step: blow-up at step %lld (Courant number %g after the step); rolled back",
                            (long long)g->step, c);
    }
    if (st != GRANULA_OK) {
      rollback(g);
      g->last_piters = sv_pit;
      g->last_miters = sv_mit;
      g->last_pres = sv_pres;
      g->last_div = sv_div;
      memcpy(g->bflux, sv_flux, sizeof sv_flux);
      return st;
    }
    memcpy(g->poro, g->por, g->ntot * sizeof(double));
    g->time += g->dt;
    g->step++;
  }
  return GRANULA_OK;
}
