/* Standard k-epsilon model (Launder & Spalding 1974; Zhao thesis Eqs.
 * 3.49-3.51 with the constants listed there, after Pope 2000):
 *   d(n k)/dt + div(n u k)   = div(n (nu + nu_t/sigma_k) grad k) + n (P - eps)
 *   d(n eps)/dt + div(n u eps) = div(n (nu + nu_t/sigma_e) grad eps)
 *                              + n (C1 P - C2 eps) eps / k
 *   nu_t = C_mu k^2 / eps,  P = nu_t 2 S:S,  S = (grad u + grad u^T) / 2.
 * The porosity weighting matches the fluid equations (n = 1 gives the
 * thesis's form; its Eq. 3.50 prints the C1 term with a minus sign, the
 * source, Launder & Spalding 1974, has plus).  Cells next to no-slip walls
 * take k and eps from the wall functions (Eqs. 3.58-3.59, wall_functions.c),
 * and the wall shear stress rho u*^2 enters the momentum equation through
 * the face viscosity at the wall.  Cell-centred finite volumes, implicit
 * upwind convection with the fluxes n u of the new velocity, implicit
 * diffusion, destruction terms linearised implicitly (eps/k of the last
 * step), red-black Gauss-Seidel sweeps. */
#include "grid_internal.h"

#include <string.h>

#define C1 1.44
#define C2 1.92
#define CMU 0.09
#define SIGMA_K 1.0
#define SIGMA_E 1.3
#define KAPPA 0.41
#define K_MIN 1e-14
#define E_MIN 1e-14

int granula__keps_alloc(granula_grid *g) {
  granula_ctx *ctx = g->ctx;
  size_t nt = g->ntot;
  double **f[7] = {&g->k, &g->eps, &g->nut, &g->ko, &g->epso, &g->mue, &g->wk};
  for (int i = 0; i < 7; i++) {
    *f[i] = granula__calloc(ctx, nt, sizeof(double));
    if (!*f[i]) {
      granula__keps_free(g);
      return GRANULA_E_NOMEM;
    }
  }
  return GRANULA_OK;
}

void granula__keps_free(granula_grid *g) {
  double **f[7] = {&g->k, &g->eps, &g->nut, &g->ko, &g->epso, &g->mue, &g->wk};
  for (int i = 0; i < 7; i++) {
    granula__free(g->ctx, *f[i]);
    *f[i] = NULL;
  }
}

static inline int is_wall(const granula_grid *g, int f) { return g->bc[f] == GRANULA_BC_NOSLIP; }

/* Cell-centred velocity (3 padded arrays) with ghosts: zero gradient, the
 * wall velocity at no-slip faces (ghost 2 u_w - u), periodic copies. */
static void cell_velocity(granula_grid *g, double *U[3]) {
  const int64_t *n = g->n, *s = g->s;
  for (int d = 0; d < 3; d++) {
    const double *u = g->u[d];
    double *a = U[d];
    for (int64_t k = 0; k <= n[2] + 1; k++)
      for (int64_t j = 0; j <= n[1] + 1; j++)
        for (int64_t i = 0; i <= n[0] + 1; i++) {
          int64_t c = grid_idx(g, i, j, k);
          a[c] = 0.5 * (u[c] + u[c + s[d]]);
        }
    granula__grid_fill_cell(g, a, 1);
  }
  for (int e = 0; e < 3; e++) {
    if (g->periodic[e]) continue;
    int e1 = (e + 1) % 3, e2 = (e + 2) % 3;
    for (int side = 0; side < 2; side++) {
      int f = 2 * e + side;
      if (!is_wall(g, f)) continue;
      int64_t gid = side ? n[e] + 1 : 0, iid = side ? n[e] : 1;
      for (int64_t q2 = 0; q2 <= n[e2] + 1; q2++)
        for (int64_t q1 = 0; q1 <= n[e1] + 1; q1++) {
          int64_t base = q1 * s[e1] + q2 * s[e2];
          for (int d = 0; d < 3; d++) U[d][base + gid * s[e]] = 2.0 * g->bcv[f][d] - U[d][base + iid * s[e]];
        }
    }
  }
}

/* friction velocity at the wall cell c (interior index iid along e) of face f */
static double cell_ustar(const granula_grid *g, double *const U[3], int f, int64_t c) {
  int e = f / 2;
  double ut2 = 0.0;
  for (int d = 0; d < 3; d++) {
    if (d == e) continue;
    double v = U[d][c] - g->bcv[f][d];
    ut2 += v * v;
  }
  return granula__wall_ustar(sqrt(ut2), 0.5 * g->h[e], g->mu / g->rho, KAPPA);
}

/* nu_t and the effective viscosity mu + rho nu_t; at no-slip walls the
 * ghost viscosity makes the face viscosity mu_w = rho u*^2 (h/2) / |u_t|, so
 * that the wall stress is the wall function's rho u*^2. */
void granula__keps_viscosity(granula_grid *g) {
  if (g->turb != GRANULA_TURB_K_EPSILON) return;
  const int64_t *n = g->n, *s = g->s;
  for (size_t c = 0; c < g->ntot; c++) {
    double e = g->eps[c] > E_MIN ? g->eps[c] : E_MIN;
    g->nut[c] = CMU * g->k[c] * g->k[c] / e;
    g->mue[c] = g->mu + g->rho * g->nut[c];
  }
  granula__grid_fill_cell(g, g->nut, 1);
  granula__grid_fill_cell(g, g->mue, 1);
  double *U[3] = {g->hb[0], g->hb[1], g->hb[2]}; /* scratch outside PISO */
  cell_velocity(g, U);
  for (int e = 0; e < 3; e++) {
    if (g->periodic[e]) continue;
    int e1 = (e + 1) % 3, e2 = (e + 2) % 3;
    for (int side = 0; side < 2; side++) {
      int f = 2 * e + side;
      if (!is_wall(g, f)) continue;
      int64_t gid = side ? n[e] + 1 : 0, iid = side ? n[e] : 1;
      for (int64_t q2 = 0; q2 <= n[e2] + 1; q2++)
        for (int64_t q1 = 0; q1 <= n[e1] + 1; q1++) {
          int64_t base = q1 * s[e1] + q2 * s[e2], ci = base + iid * s[e];
          double ut2 = 0.0;
          for (int d = 0; d < 3; d++)
            if (d != e) ut2 += (U[d][ci] - g->bcv[f][d]) * (U[d][ci] - g->bcv[f][d]);
          double ut = sqrt(ut2), us = cell_ustar(g, U, f, ci);
          double muw = ut > 0.0 ? g->rho * us * us * 0.5 * g->h[e] / ut : g->mu;
          if (muw < g->mu) muw = g->mu;
          g->mue[base + gid * s[e]] = 2.0 * muw - g->mue[ci];
        }
    }
  }
}

/* Thesis Eqs. 3.60-3.61: k = 3/2 (|U| I)^2, eps = C_mu k^1.5 / l, with
 * I = 0.05, l = 0.07 of the smallest box extent, |U| the largest speed (or
 * 1e-3 m/s at rest); eps >= 1e-6 m^2/s^3 (thesis Ch. 3.4.4). */
void granula__keps_init(granula_grid *g) {
  double umax = 0.0;
  for (int d = 0; d < 3; d++)
    for (size_t c = 0; c < g->ntot; c++) umax = fmax(umax, fabs(g->u[d][c]));
  if (!(umax > 0.0)) umax = 1e-3;
  double L = fmin(g->hi[0] - g->lo[0], fmin(g->hi[1] - g->lo[1], g->hi[2] - g->lo[2]));
  double I = 0.05, l = 0.07 * L;
  double k0 = 1.5 * (umax * I) * (umax * I), e0 = fmax(CMU * pow(k0, 1.5) / l, 1e-6);
  for (size_t c = 0; c < g->ntot; c++) {
    g->k[c] = k0;
    g->eps[c] = e0;
  }
  granula__keps_viscosity(g);
}

/* ---- one implicit scalar transport solve (k or eps) */

typedef struct {
  granula_grid *g;
  double *phi; /* the transported field */
  int colour;
} sc_job;

static void sc_sweep(void *arg, int64_t rb, int64_t re, int w) {
  (void)w;
  sc_job *J = arg;
  granula_grid *g = J->g;
  const int64_t *n = g->n, *s = g->s;
  const double *ap = g->ap[0], *an = g->an[0], *b = g->bm[0], *mask = g->wk;
  double *x = J->phi;
  for (int64_t r = rb; r < re; r++) {
    int64_t j = 1 + r % n[1], k = 1 + r / n[1];
    for (int64_t i = 1 + ((1 + j + k + J->colour) & 1); i <= n[0]; i += 2) {
      int64_t c = grid_idx(g, i, j, k);
      if (mask[c] > 0.0) continue;
      const double *a = an + 6 * c;
      x[c] = (b[c] + a[0] * x[c - s[0]] + a[1] * x[c + s[0]] + a[2] * x[c - s[1]] + a[3] * x[c + s[1]] +
              a[4] * x[c - s[2]] + a[5] * x[c + s[2]]) /
             ap[c];
    }
  }
}

static void sc_resid(void *arg, int64_t rb, int64_t re, int w) {
  (void)w;
  sc_job *J = arg;
  granula_grid *g = J->g;
  const int64_t *n = g->n, *s = g->s;
  const double *ap = g->ap[0], *an = g->an[0], *b = g->bm[0], *mask = g->wk, *x = J->phi;
  for (int64_t r = rb; r < re; r++) {
    int64_t j = 1 + r % n[1], k = 1 + r / n[1];
    double s2 = 0.0;
    for (int64_t i = 1; i <= n[0]; i++) {
      int64_t c = grid_idx(g, i, j, k);
      if (mask[c] > 0.0) continue;
      const double *a = an + 6 * c;
      double res = b[c] + a[0] * x[c - s[0]] + a[1] * x[c + s[0]] + a[2] * x[c - s[1]] + a[3] * x[c + s[1]] +
                   a[4] * x[c - s[2]] + a[5] * x[c + s[2]] - ap[c] * x[c];
      s2 += res * res;
    }
    g->rowbuf[r] = s2;
  }
}

/* coefficients: sigma = Prandtl number, which = 0 (k) or 1 (eps); P = production */
static void sc_assemble(granula_grid *g, int which, const double *P) {
  const int64_t *n = g->n, *s = g->s;
  const double nu = g->mu / g->rho, idt = 1.0 / g->dt, sig = which ? SIGMA_E : SIGMA_K;
  const double *por = g->por, *poro = g->poro, *old = which ? g->epso : g->ko;
  for (int64_t k = 1; k <= n[2]; k++)
    for (int64_t j = 1; j <= n[1]; j++)
      for (int64_t i = 1; i <= n[0]; i++) {
        int64_t c = grid_idx(g, i, j, k), ijk[3] = {i, j, k};
        double nc = por[c], a = nc * idt, b = poro[c] * old[c] * idt;
        double *an = g->an[0] + 6 * c;
        for (int e = 0; e < 3; e++) {
          double ih = 1.0 / g->h[e], ih2 = ih * ih;
          for (int side = 0; side < 2; side++) {
            int64_t cn = side ? c + s[e] : c - s[e];
            double nf = 0.5 * (nc + por[cn]);
            double F = side ? g->phi[e][c + s[e]] * ih : -g->phi[e][c] * ih;
            double D = nf * (nu + 0.5 * (g->nut[c] + g->nut[cn]) / sig) * ih2;
            double anb = (F < 0.0 ? -F : 0.0) + D;
            a += (F > 0.0 ? F : 0.0) + D;
            if (!g->periodic[e] && ijk[e] == (side ? n[e] : 1)) {
              int f = 2 * e + side;
              if (g->bc[f] == GRANULA_BC_VELOCITY) {
                /* inlet: k, eps of Eqs. 3.60-3.61 with the inflow speed */
                double U = fabs(g->bcv[f][e]), kin = 1.5 * (0.05 * U) * (0.05 * U);
                double L = fmin(g->hi[0] - g->lo[0], fmin(g->hi[1] - g->lo[1], g->hi[2] - g->lo[2]));
                double vin = which ? fmax(CMU * pow(kin, 1.5) / (0.07 * L), 1e-6) : kin;
                a += anb;
                b += 2.0 * anb * vin;
              } else {
                a -= anb; /* zero gradient (walls: zero flux) */
              }
              anb = 0.0;
            }
            an[2 * e + side] = anb;
          }
        }
        double ko = g->ko[c] > K_MIN ? g->ko[c] : K_MIN, eo = g->epso[c] > E_MIN ? g->epso[c] : E_MIN;
        if (which == 0) {
          b += nc * P[c];
          a += nc * eo / ko;
        } else {
          b += nc * C1 * eo / ko * P[c];
          a += nc * C2 * eo / ko;
        }
        g->ap[0][c] = a;
        g->bm[0][c] = b;
      }
}

static void sc_solve(granula_grid *g, double *x) {
  sc_job J = {g, x, 0};
  int64_t nr = g->nrows, gr = grid_grain(g->n[0]);
  granula__parallel_for(g->ctx, nr, gr, sc_resid, &J);
  double r0 = sqrt(granula__grid_row_sum(g, nr, g->rowbuf));
  if (!(r0 > 0.0)) return;
  for (int it = 0; it < 200; it += 4) {
    for (int rep = 0; rep < 4; rep++)
      for (int col = 0; col < 2; col++) {
        J.colour = col;
        granula__parallel_for(g->ctx, nr, gr, sc_sweep, &J);
        granula__grid_fill_cell(g, x, 1);
      }
    granula__parallel_for(g->ctx, nr, gr, sc_resid, &J);
    double rr = sqrt(granula__grid_row_sum(g, nr, g->rowbuf));
    if (!(rr > 1e-10 * r0)) break;
  }
}

void granula__keps_step(granula_grid *g) {
  const int64_t *n = g->n, *s = g->s;
  double *U[3] = {g->hb[0], g->hb[1], g->hb[2]};
  cell_velocity(g, U);
  /* production P = nu_t 2 S:S from central differences of the cell velocity */
  double *P = g->cg_z;
  for (int64_t k = 1; k <= n[2]; k++)
    for (int64_t j = 1; j <= n[1]; j++)
      for (int64_t i = 1; i <= n[0]; i++) {
        int64_t c = grid_idx(g, i, j, k);
        double G[3][3];
        for (int a = 0; a < 3; a++)
          for (int b = 0; b < 3; b++)
            G[a][b] = a == b ? (g->u[a][c + s[a]] - g->u[a][c]) / g->h[a]
                             : (U[a][c + s[b]] - U[a][c - s[b]]) / (2.0 * g->h[b]);
        double ss = 0.0;
        for (int a = 0; a < 3; a++)
          for (int b = 0; b < 3; b++) {
            double sab = 0.5 * (G[a][b] + G[b][a]);
            ss += sab * sab;
          }
        P[c] = g->nut[c] * 2.0 * ss;
      }
  /* wall cells: k and eps from the wall functions (averaged over walls) */
  double *mask = g->wk, *kw = g->bm[1], *ew = g->bm[2];
  memset(mask, 0, g->ntot * sizeof(double));
  memset(kw, 0, g->ntot * sizeof(double));
  memset(ew, 0, g->ntot * sizeof(double));
  for (int e = 0; e < 3; e++) {
    if (g->periodic[e]) continue;
    int e1 = (e + 1) % 3, e2 = (e + 2) % 3;
    for (int side = 0; side < 2; side++) {
      int f = 2 * e + side;
      if (!is_wall(g, f)) continue;
      int64_t iid = side ? n[e] : 1;
      double y = 0.5 * g->h[e];
      for (int64_t q2 = 1; q2 <= n[e2]; q2++)
        for (int64_t q1 = 1; q1 <= n[e1]; q1++) {
          int64_t c = q1 * s[e1] + q2 * s[e2] + iid * s[e];
          double us = cell_ustar(g, U, f, c);
          mask[c] += 1.0;
          kw[c] += us * us / sqrt(CMU);       /* Eq. 3.58 */
          ew[c] += us * us * us / (KAPPA * y); /* Eq. 3.59 */
        }
    }
  }
  for (size_t c = 0; c < g->ntot; c++)
    if (mask[c] > 0.0) {
      g->k[c] = fmax(kw[c] / mask[c], K_MIN);
      g->eps[c] = fmax(ew[c] / mask[c], E_MIN);
    }
  /* fluxes n u of the new velocity */
  for (int d = 0; d < 3; d++) {
    int64_t sd = s[d];
    for (int64_t k = 1; k <= n[2] + (d == 2); k++)
      for (int64_t j = 1; j <= n[1] + (d == 1); j++)
        for (int64_t i = 1; i <= n[0] + (d == 0); i++) {
          int64_t c = grid_idx(g, i, j, k);
          g->phi[d][c] = 0.5 * (g->por[c] + g->por[c - sd]) * g->u[d][c];
        }
    granula__grid_fill_face(g, d, g->phi[d], 0);
  }
  granula__grid_fill_cell(g, g->k, 1);
  granula__grid_fill_cell(g, g->eps, 1);
  sc_assemble(g, 0, P);
  sc_solve(g, g->k);
  sc_assemble(g, 1, P);
  sc_solve(g, g->eps);
  for (size_t c = 0; c < g->ntot; c++) {
    if (!(g->k[c] >= K_MIN)) g->k[c] = isnan(g->k[c]) ? g->k[c] : K_MIN;
    if (!(g->eps[c] >= E_MIN)) g->eps[c] = isnan(g->eps[c]) ? g->eps[c] : E_MIN;
  }
  granula__grid_fill_cell(g, g->k, 1);
  granula__grid_fill_cell(g, g->eps, 1);
  granula__keps_viscosity(g);
}
