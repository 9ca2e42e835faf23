/* Momentum predictor on the staggered grid (Zhao thesis Eq. 3.42; Eq. 3.46
 * with the eddy viscosity of Eq. 3.51 when k-epsilon is on).
 *
 * Each face of component d is the centre of a control volume spanning the
 * two adjacent cells.  Per unit volume, with F the outward mass fluxes of
 * the control volume (from n_f u of the last step) and D = n_f mu / h^2:
 *   a_P u_P = sum_nb a_nb u_nb + b - n_f (p_P - p_W) / h
 *   a_P  = rho n_f^new / dt + beta_f + sum (max(F, 0) + D),
 *          beta_f = n_f^2 (beta_W / n_W^2 + beta_E / n_E^2) / 2
 *   a_nb = max(-F, 0) + D                          (implicit upwind + viscous)
 *   b    = rho n_f^old u^old / dt + n_f rho g + f_f + TVD deferred correction.
 * While a coupler borrows the grid (grid_exchange_lagged, grid_internal.h) the exchange term is
 * the coupler's stabilisation -beta_f (u - u^old): beta_f = (beta_W + beta_E) / 2 and
 * b += beta_f u^old, so the coupler's explicit reaction in f is all the fluid keeps in a steady
 * state.
 * The control-volume fluxes are averages of the cell-face fluxes, so the
 * momentum control volume satisfies the average of its two cells'
 * continuity equations and the convective fluxes telescope (momentum is
 * conserved up to sources, gravity and -n grad p).  The system is solved by
 * red-black Gauss-Seidel sweeps (independent of the thread count). */
#include "grid_internal.h"

/* Outward fluxes F[6] and diffusion coefficients D[6] of the control volume
 * of the face c of component d, ordered (-x, +x, -y, +y, -z, +z). */
static inline void cv_coeffs(const granula_grid *g, int d, int64_t c, double nf, double F[6], double D[6]) {
  const double rho = g->rho;
  const int64_t *s = g->s;
  const double *mue = g->mue;
  for (int e = 0; e < 3; e++) {
    const double *ph = g->phi[e];
    double ih = 1.0 / g->h[e], ih2 = ih * ih;
    double fm, fp, mm, mp;
    if (e == d) {
      fm = -0.5 * rho * (ph[c - s[d]] + ph[c]) * ih;
      fp = 0.5 * rho * (ph[c] + ph[c + s[d]]) * ih;
      if (mue) {
        mm = mue[c - s[d]];
        mp = mue[c];
      } else
        mm = mp = g->mu;
    } else {
      fm = -0.5 * rho * (ph[c] + ph[c - s[d]]) * ih;
      fp = 0.5 * rho * (ph[c + s[e]] + ph[c - s[d] + s[e]]) * ih;
      if (mue) {
        mm = 0.25 * (mue[c] + mue[c - s[d]] + mue[c - s[e]] + mue[c - s[d] - s[e]]);
        mp = 0.25 * (mue[c] + mue[c - s[d]] + mue[c + s[e]] + mue[c - s[d] + s[e]]);
      } else
        mm = mp = g->mu;
    }
    F[2 * e] = fm;
    F[2 * e + 1] = fp;
    D[2 * e] = nf * mm * ih2;
    D[2 * e + 1] = nf * mp * ih2;
  }
}

/* Boundary ghosts folded into the coefficients (so the predictor and the
 * pressure-velocity coupling see them implicitly): beyond a non-periodic
 * face a tangential ghost is 2 v_b - u_P (walls, inlets: a_P += a_nb,
 * b += 2 a_nb v_b), -u_P (pressure faces: a_P += a_nb) or u_P (slip, outflow:
 * a_P -= a_nb); along a periodic axis of one cell the neighbours are the face
 * itself (a_P -= a_nb).  The folded a_nb are zeroed.  Returns the change of
 * a_P; *db receives the change of b. */
static inline double fold_bc(const granula_grid *g, int d, const int64_t ijk[3], double an[6], double *db) {
  double dap = 0.0;
  *db = 0.0;
  for (int e = 0; e < 3; e++) {
    if (g->periodic[e]) {
      if (g->n[e] == 1) {
        dap -= an[2 * e] + an[2 * e + 1];
        an[2 * e] = an[2 * e + 1] = 0.0;
      }
      continue;
    }
    if (e == d) continue; /* normal neighbours are real boundary faces */
    for (int side = 0; side < 2; side++) {
      if (ijk[e] != (side ? g->n[e] : 1)) continue;
      int f = 2 * e + side;
      double a = an[2 * e + side];
      switch (g->bc[f]) {
      case GRANULA_BC_NOSLIP:
      case GRANULA_BC_VELOCITY:
        dap += a;
        *db += 2.0 * a * g->bcv[f][d];
        break;
      case GRANULA_BC_PRESSURE: dap += a; break;
      default: dap -= a; break;
      }
      an[2 * e + side] = 0.0;
    }
  }
  return dap;
}

/* Neighbour coefficients after folding; returns the a_P change, *db. */
static inline double nb_coeffs(const granula_grid *g, int d, int64_t c, const int64_t ijk[3], double nf, double F[6],
                               double an[6], double *db) {
  double D[6];
  cv_coeffs(g, d, c, nf, F, D);
  for (int q = 0; q < 6; q++) an[q] = (F[q] < 0.0 ? -F[q] : 0.0) + D[q];
  double base = 0.0;
  for (int q = 0; q < 6; q++) base += (F[q] > 0.0 ? F[q] : 0.0) + D[q];
  return base + fold_bc(g, d, ijk, an, db);
}

typedef struct {
  granula_grid *g;
  int d, colour;
  int64_t lo[3], hi[3], cnt1;
  double *partial, *partial2;
} mom_job;

static void job_rows(const mom_job *J, int64_t r, int64_t *j, int64_t *k) {
  *j = J->lo[1] + r % J->cnt1;
  *k = J->lo[2] + r / J->cnt1;
}

static int64_t njob_rows(mom_job *J, granula_grid *g, int d) {
  J->g = g;
  J->d = d;
  if (!granula__grid_face_unknown_range(g, d, J->lo, J->hi)) return 0;
  J->cnt1 = J->hi[1] - J->lo[1] + 1;
  return J->cnt1 * (J->hi[2] - J->lo[2] + 1);
}

/* ---- assembly */
static void assemble_rows(void *arg, int64_t rb, int64_t re, int w) {
  (void)w;
  const mom_job *J = arg;
  granula_grid *g = J->g;
  const int d = J->d;
  const int64_t *s = g->s, sd = s[d];
  const double rho = g->rho, idt = 1.0 / g->dt;
  const double *restrict por = g->por, *restrict poro = g->poro, *restrict uo = g->uo[d];
  const double *restrict beta = g->beta, *restrict src = g->src[d];
  const int lag = grid_exchange_lagged(g);
  double *restrict ap = g->ap[d], *restrict bm = g->bm[d], *restrict an6 = g->an[d];
  for (int64_t r = rb; r < re; r++) {
    int64_t j, k;
    job_rows(J, r, &j, &k);
    for (int64_t i = J->lo[0]; i <= J->hi[0]; i++) {
      int64_t c = grid_idx(g, i, j, k);
      int64_t ijk[3] = {i, j, k};
      double nf = 0.5 * (por[c] + por[c - sd]), nfo = 0.5 * (poro[c] + poro[c - sd]);
      double F[6], an[6], db;
      /* standalone: the face resistance such that a piecewise-uniform bed gives the exact
       * Darcy pressure drop n dp/dx = -beta u across a porosity jump; coupled: the mean, and
       * its explicit half beta_f u^old here (grid_exchange_lagged) */
      double betaf;
      if (lag) betaf = 0.5 * (beta[c - sd] + beta[c]);
      else {
        double nw = por[c - sd], ne = por[c];
        betaf = nf * nf * 0.5 * (beta[c - sd] / (nw * nw) + beta[c] / (ne * ne));
      }
      double a = rho * nf * idt + betaf + nb_coeffs(g, d, c, ijk, nf, F, an, &db);
      double b = rho * nfo * uo[c] * idt + nf * rho * g->grav[d] + 0.5 * (src[c] + src[c - sd]) + db;
      if (lag) b += betaf * uo[c];
      if (g->conv == GRANULA_CONV_VAN_LEER) b -= granula__conv_dc_cv(g, d, c, ijk, F, uo);
      ap[c] = a;
      bm[c] = b;
      for (int q = 0; q < 6; q++) an6[6 * c + q] = an[q];
    }
  }
}

/* Pressure and outflow boundary faces have no control volume of their own.
 * Their momentum equation is that of a half cell next to the boundary: its
 * own time derivative rho (n_b u_b - n_b^old u_b^old) / dt, exchange
 * beta_cell, gravity n_b rho g and source of the boundary cell (n_b = the
 * cell's porosity), plus the convective and viscous part of the adjacent
 * interior face of the same component (its a_P without the time and
 * exchange terms, Y, and its neighbour sum and deferred corrections, X):
 *   a_b = rho n_b / dt + beta_cell + Y_a,
 *   a_b HbyA_b = rho n_b^old u_b^old / dt + n_b rho g + f_cell + X_a.
 * The time terms cancel in a steady state, so the steady state does not
 * depend on dt, and the velocity change that a porosity change next to the
 * face produces is not amplified by rho n / dt into the pressure level; a
 * fluid at rest stays exactly hydrostatic.  (The adjacent face's a_P and
 * HbyA were copied before: a_P (u_adjacent - u_b) ~ rho n (u_a - u_b) / dt
 * then entered the boundary cell's pressure, see docs/theory-fluid.md §3.)
 * A single-cell axis has no adjacent face: X = Y = 0.  Coupled (grid_exchange_lagged) the
 * exchange term is beta_cell (u_b - u_b^old): b gets beta_cell u_b^old, and X_a excludes the
 * adjacent face's beta_f u_a^old as it excludes its source. */
static inline double face_betaf(const granula_grid *g, int64_t c, int64_t sd) {
  if (grid_exchange_lagged(g)) return 0.5 * (g->beta[c - sd] + g->beta[c]);
  double nw = g->por[c - sd], ne = g->por[c], nf = 0.5 * (nw + ne);
  return nf * nf * 0.5 * (g->beta[c - sd] / (nw * nw) + g->beta[c] / (ne * ne));
}

static void boundary_ap(granula_grid *g) {
  const int64_t *n = g->n, *s = g->s;
  const double rho = g->rho, idt = 1.0 / g->dt;
  for (int d = 0; d < 3; d++) {
    if (g->periodic[d]) continue;
    int e1 = (d + 1) % 3, e2 = (d + 2) % 3;
    for (int side = 0; side < 2; side++) {
      int f = 2 * d + side;
      if (g->bc[f] != GRANULA_BC_PRESSURE && g->bc[f] != GRANULA_BC_OUTFLOW) continue;
      int64_t id = side ? n[d] + 1 : 1, adj = side ? n[d] : 2;
      for (int64_t q2 = 1; q2 <= n[e2]; q2++)
        for (int64_t q1 = 1; q1 <= n[e1]; q1++) {
          int64_t base = q1 * s[e1] + q2 * s[e2];
          int64_t c = base + id * s[d];
          int64_t cell = base + (side ? n[d] : 1) * s[d];
          double a = rho * g->por[cell] * idt + g->beta[cell];
          if (n[d] >= 2) {
            int64_t ca = base + adj * s[d];
            double na = 0.5 * (g->por[ca] + g->por[ca - s[d]]);
            a += g->ap[d][ca] - rho * na * idt - face_betaf(g, ca, s[d]);
          }
          g->ap[d][c] = a;
        }
    }
  }
}

void granula__mom_assemble(granula_grid *g) {
  for (int d = 0; d < 3; d++) {
    mom_job J;
    int64_t nr = njob_rows(&J, g, d);
    if (nr) granula__parallel_for(g->ctx, nr, grid_grain(g->n[0]), assemble_rows, &J);
  }
  boundary_ap(g);
}

/* ---- Gauss-Seidel sweeps, residual and HbyA */
static inline double nb_sum(const granula_grid *g, int d, int64_t c, const double *u) {
  const double *a = g->an[d] + 6 * c;
  const int64_t *s = g->s;
  return a[0] * u[c - s[0]] + a[1] * u[c + s[0]] + a[2] * u[c - s[1]] + a[3] * u[c + s[1]] + a[4] * u[c - s[2]] +
         a[5] * u[c + s[2]];
}

static void sweep_rows(void *arg, int64_t rb, int64_t re, int w) {
  (void)w;
  const mom_job *J = arg;
  granula_grid *g = J->g;
  const int d = J->d;
  const int64_t sd = g->s[d];
  const double ih = 1.0 / g->h[d];
  const double *restrict por = g->por, *restrict p = g->p, *restrict ap = g->ap[d], *restrict bm = g->bm[d];
  double *u = g->u[d];
  for (int64_t r = rb; r < re; r++) {
    int64_t j, k;
    job_rows(J, r, &j, &k);
    int64_t i0 = J->lo[0] + ((J->lo[0] + j + k + J->colour) & 1);
    for (int64_t i = i0; i <= J->hi[0]; i += 2) {
      int64_t c = grid_idx(g, i, j, k);
      double nf = 0.5 * (por[c] + por[c - sd]);
      u[c] = (bm[c] - nf * (p[c] - p[c - sd]) * ih + nb_sum(g, d, c, u)) / ap[c];
    }
  }
}

static void resid_rows(void *arg, int64_t rb, int64_t re, int w) {
  (void)w;
  const mom_job *J = arg;
  granula_grid *g = J->g;
  const int d = J->d;
  const int64_t sd = g->s[d];
  const double ih = 1.0 / g->h[d];
  const double *por = g->por, *p = g->p, *ap = g->ap[d], *bm = g->bm[d], *u = g->u[d];
  for (int64_t r = rb; r < re; r++) {
    int64_t j, k;
    job_rows(J, r, &j, &k);
    double s2 = 0.0;
    for (int64_t i = J->lo[0]; i <= J->hi[0]; i++) {
      int64_t c = grid_idx(g, i, j, k);
      double nf = 0.5 * (por[c] + por[c - sd]);
      double res = bm[c] - nf * (p[c] - p[c - sd]) * ih + nb_sum(g, d, c, u) - ap[c] * u[c];
      s2 += res * res;
    }
    J->partial[r] = s2;
  }
}

static double mom_residual(granula_grid *g, mom_job *J, int64_t nr) {
  J->partial = g->rowbuf;
  granula__parallel_for(g->ctx, nr, grid_grain(g->n[0]), resid_rows, J);
  return sqrt(granula__grid_row_sum(g, nr, g->rowbuf));
}

int granula__mom_solve(granula_grid *g) {
  int total = 0;
  for (int d = 0; d < 3; d++) {
    mom_job J;
    int64_t nr = njob_rows(&J, g, d);
    if (!nr) continue;
    double r0 = mom_residual(g, &J, nr);
    if (!(r0 > 0.0)) continue;
    int it = 0;
    while (it < g->m_maxit) {
      for (int rep = 0; rep < 2 && it < g->m_maxit; rep++, it++) {
        for (int col = 0; col < 2; col++) {
          J.colour = col;
          granula__parallel_for(g->ctx, nr, grid_grain(g->n[0]), sweep_rows, &J);
          granula__grid_fill_face(g, d, g->u[d], 1);
        }
      }
      double rr = mom_residual(g, &J, nr);
      if (!isfinite(rr)) return GRANULA_E_UNSTABLE;
      if (rr <= g->m_rtol * r0) break;
    }
    if (it > total) total = it;
  }
  g->last_miters = total;
  return GRANULA_OK;
}

static void hbya_rows(void *arg, int64_t rb, int64_t re, int w) {
  (void)w;
  const mom_job *J = arg;
  granula_grid *g = J->g;
  const int d = J->d;
  const double *ap = g->ap[d], *bm = g->bm[d], *u = g->u[d];
  double *hb = g->hb[d];
  for (int64_t r = rb; r < re; r++) {
    int64_t j, k;
    job_rows(J, r, &j, &k);
    for (int64_t i = J->lo[0]; i <= J->hi[0]; i++) {
      int64_t c = grid_idx(g, i, j, k);
      hb[c] = (bm[c] + nb_sum(g, d, c, u)) / ap[c];
    }
  }
}

/* HbyA = (b + sum a_nb u_nb) / a_P (Issa 1986) on unknown faces; on boundary faces the
 * fixed velocity (walls, inlets) or, on pressure/outflow faces, the value
 * of the adjacent face corrected for the porosity difference so that a
 * fluid at rest stays hydrostatic. */
void granula__mom_hbya(granula_grid *g) {
  for (int d = 0; d < 3; d++) {
    mom_job J;
    int64_t nr = njob_rows(&J, g, d);
    if (nr) granula__parallel_for(g->ctx, nr, grid_grain(g->n[0]), hbya_rows, &J);
  }
  const int64_t *n = g->n, *s = g->s;
  const int lag = grid_exchange_lagged(g);
  for (int d = 0; d < 3; d++) {
    if (g->periodic[d]) continue;
    int e1 = (d + 1) % 3, e2 = (d + 2) % 3;
    for (int side = 0; side < 2; side++) {
      int f = 2 * d + side;
      int dir = g->bc[f] == GRANULA_BC_PRESSURE || g->bc[f] == GRANULA_BC_OUTFLOW;
      int64_t id = side ? n[d] + 1 : 1, adj = side ? n[d] : 2;
      for (int64_t q2 = 1; q2 <= n[e2]; q2++)
        for (int64_t q1 = 1; q1 <= n[e1]; q1++) {
          int64_t base = q1 * s[e1] + q2 * s[e2];
          int64_t c = base + id * s[d];
          int64_t cell = base + (side ? n[d] : 1) * s[d];
          if (!dir) {
            g->hb[d][c] = g->u[d][c];
            continue;
          }
          double nb = g->por[cell];
          double num = g->rho * g->poro[cell] * g->uo[d][c] / g->dt + nb * g->rho * g->grav[d] + g->src[d][cell];
          if (lag) num += g->beta[cell] * g->uo[d][c];
          if (n[d] >= 2) {
            /* X_a = a_P HbyA - (time, gravity, source and explicit exchange parts of b) at the
             * adjacent face */
            int64_t ca = base + adj * s[d];
            double na = 0.5 * (g->por[ca] + g->por[ca - s[d]]), nao = 0.5 * (g->poro[ca] + g->poro[ca - s[d]]);
            double xa = g->bm[d][ca] + nb_sum(g, d, ca, g->u[d]) -
                        (g->rho * nao * g->uo[d][ca] / g->dt + na * g->rho * g->grav[d] +
                         0.5 * (g->src[d][ca] + g->src[d][ca - s[d]]));
            if (lag) xa -= face_betaf(g, ca, s[d]) * g->uo[d][ca];
            num += xa;
          }
          g->hb[d][c] = num / g->ap[d][c];
        }
    }
  }
  for (int d = 0; d < 3; d++) granula__grid_fill_face(g, d, g->hb[d], 0);
}
