/* One PISO step (Issa 1986) for the porosity-weighted equations:
 *   1. momentum predictor with the pressure of the last step (momentum.c);
 *   2. >= 2 correctors: HbyA = (b + sum a_nb u_nb) / a_P from the latest
 *      velocities, then the pressure equation that continuity demands,
 *        div( n_f^2 / a_P grad p ) = div( n_f HbyA ) + (n^new - n^old) / dt,
 *      (pressure.c), then u = HbyA - (n_f / a_P) grad p on every face.
 * After the last corrector div(n u) + dn/dt equals the residual of the
 * pressure solve. */
#include "grid_internal.h"

#include <string.h>

typedef struct {
  granula_grid *g;
} piso_job;

typedef struct {
  granula_grid *g;
  int d;
} face_job;

/* rows (j, k) of all real faces of component d: j in 1..n1(+1), k in 1..n2(+1) */
static int64_t face_rows(const granula_grid *g, int d, int64_t *cnt1) {
  *cnt1 = g->n[1] + (d == 1);
  return *cnt1 * (g->n[2] + (d == 2));
}

static void phi_rows(void *arg, int64_t rb, int64_t re, int w) {
  (void)w;
  face_job *J = arg;
  granula_grid *g = J->g;
  int d = J->d;
  int64_t cnt1, sd = g->s[d];
  face_rows(g, d, &cnt1);
  const double *u = g->u[d], *por = g->por;
  double *ph = g->phi[d];
  for (int64_t r = rb; r < re; r++) {
    int64_t j = 1 + r % cnt1, k = 1 + r / cnt1;
    int64_t base = grid_idx(g, 0, j, k);
    for (int64_t i = 1; i <= g->n[0] + (d == 0); i++) {
      int64_t c = base + i;
      ph[c] = 0.5 * (por[c] + por[c - sd]) * u[c];
    }
  }
}

/* flux n_f u of the last step, the convecting field of this step */
static void make_phi(granula_grid *g) {
  for (int d = 0; d < 3; d++) {
    face_job J = {g, d};
    int64_t cnt1, nr = face_rows(g, d, &cnt1);
    granula__parallel_for(g->ctx, nr, grid_grain(g->n[0]), phi_rows, &J);
    granula__grid_fill_face(g, d, g->phi[d], 0);
  }
}

static inline int is_dir(const granula_grid *g, int f) {
  return g->bc[f] == GRANULA_BC_PRESSURE || g->bc[f] == GRANULA_BC_OUTFLOW;
}

/* right-hand side of the pressure equation (conductance form, A p = b) */
static void rhs_rows(void *arg, int64_t rb, int64_t re, int w) {
  (void)w;
  piso_job *J = arg;
  granula_grid *g = J->g;
  const int64_t *n = g->n, *s = g->s;
  const double idt = 1.0 / g->dt;
  const double *por = g->por, *poro = g->poro;
  const double *t0 = g->lev[0].t[0], *t1 = g->lev[0].t[1], *t2 = g->lev[0].t[2];
  const double *tt[3] = {t0, t1, t2};
  double *b = g->cg_b;
  for (int64_t r = rb; r < re; r++) {
    int64_t j = 1 + r % n[1], k = 1 + r / n[1];
    double m2 = 0.0;
    for (int64_t i = 1; i <= n[0]; i++) {
      int64_t c = grid_idx(g, i, j, k);
      int64_t ijk[3] = {i, j, k};
      double div = (por[c] - poro[c]) * idt, extra = 0.0, mag = fabs(div);
      for (int d = 0; d < 3; d++) {
        const double *hb = g->hb[d];
        int64_t sd = s[d];
        double nlo = 0.5 * (por[c] + por[c - sd]), nhi = 0.5 * (por[c] + por[c + sd]);
        div += (nhi * hb[c + sd] - nlo * hb[c]) / g->h[d];
        mag += (fabs(nhi * hb[c + sd]) + fabs(nlo * hb[c])) / g->h[d];
        if (!g->periodic[d]) {
          if (ijk[d] == 1 && is_dir(g, 2 * d)) extra += tt[d][c] * g->bcv[2 * d][0];
          if (ijk[d] == n[d] && is_dir(g, 2 * d + 1)) extra += tt[d][c + sd] * g->bcv[2 * d + 1][0];
        }
      }
      b[c] = -div + extra;
      m2 += mag * mag;
    }
    g->rowbuf[r] = m2;
  }
}

typedef struct {
  granula_grid *g;
  int d;
  int64_t lo[3], hi[3], cnt1;
} corr_job;

static void correct_rows(void *arg, int64_t rb, int64_t re, int w) {
  (void)w;
  corr_job *J = arg;
  granula_grid *g = J->g;
  int d = J->d;
  int64_t sd = g->s[d];
  double ih = 1.0 / g->h[d];
  const double *p = g->p, *por = g->por, *hb = g->hb[d], *ap = g->ap[d];
  double *u = g->u[d];
  for (int64_t r = rb; r < re; r++) {
    int64_t j = J->lo[1] + r % J->cnt1, k = J->lo[2] + r / J->cnt1;
    int64_t base = grid_idx(g, 0, j, k);
    for (int64_t i = J->lo[0]; i <= J->hi[0]; i++) {
      int64_t c = base + i;
      double nf = 0.5 * (por[c] + por[c - sd]);
      u[c] = hb[c] - nf / ap[c] * (p[c] - p[c - sd]) * ih;
    }
  }
}

/* u = HbyA - (n_f / a_P) grad p on unknown and Dirichlet faces */
static void correct(granula_grid *g) {
  const int64_t *n = g->n, *s = g->s;
  const double *p = g->p, *por = g->por;
  for (int d = 0; d < 3; d++) {
    double *u = g->u[d];
    const double *hb = g->hb[d], *ap = g->ap[d];
    int64_t sd = s[d];
    double ih = 1.0 / g->h[d];
    corr_job J = {.g = g, .d = d};
    if (granula__grid_face_unknown_range(g, d, J.lo, J.hi)) {
      J.cnt1 = J.hi[1] - J.lo[1] + 1;
      granula__parallel_for(g->ctx, J.cnt1 * (J.hi[2] - J.lo[2] + 1), grid_grain(g->n[0]), correct_rows, &J);
    }
    if (!g->periodic[d]) {
      int e1 = (d + 1) % 3, e2 = (d + 2) % 3;
      for (int side = 0; side < 2; side++) {
        int f = 2 * d + side;
        if (!is_dir(g, f)) continue;
        double pb = g->bcv[f][0];
        int64_t id = side ? n[d] + 1 : 1;
        for (int64_t q2 = 1; q2 <= n[e2]; q2++)
          for (int64_t q1 = 1; q1 <= n[e1]; q1++) {
            int64_t base = q1 * s[e1] + q2 * s[e2];
            int64_t c = base + id * sd, cell = base + (side ? n[d] : 1) * sd;
            double nb = por[cell];
            double grad = side ? (pb - p[cell]) * 2.0 * ih : (p[cell] - pb) * 2.0 * ih;
            u[c] = hb[c] - nb / ap[c] * grad;
          }
      }
    }
    granula__grid_fill_face(g, d, u, 1);
  }
}

static void div_rows(void *arg, int64_t rb, int64_t re, int w) {
  (void)w;
  piso_job *J = arg;
  granula_grid *g = J->g;
  const int64_t *n = g->n, *s = g->s;
  const double *por = g->por, *poro = g->poro;
  for (int64_t r = rb; r < re; r++) {
    int64_t j = 1 + r % n[1], k = 1 + r / n[1];
    double m = 0.0;
    for (int64_t i = 1; i <= n[0]; i++) {
      int64_t c = grid_idx(g, i, j, k);
      double div = (por[c] - poro[c]) / g->dt;
      for (int d = 0; d < 3; d++) {
        int64_t sd = s[d];
        double nlo = 0.5 * (por[c] + por[c - sd]), nhi = 0.5 * (por[c] + por[c + sd]);
        div += (nhi * g->u[d][c + sd] - nlo * g->u[d][c]) / g->h[d];
      }
      double a = fabs(div) * g->dt;
      if (!(a <= m)) m = a; /* NaN propagates */
    }
    g->rowbuf[r] = m;
  }
}

/* max |div(n u) + dn/dt| dt, boundary mass fluxes, finiteness */
void granula__grid_divergence(granula_grid *g, double *maxdiv) {
  const int64_t *n = g->n, *s = g->s;
  const double *por = g->por;
  piso_job J = {g};
  granula__parallel_for(g->ctx, g->nrows, grid_grain(n[0]), div_rows, &J);
  double m = 0.0;
  for (int64_t r = 0; r < g->nrows; r++)
    if (!(g->rowbuf[r] <= m)) m = g->rowbuf[r];
  *maxdiv = m;
  double V = g->h[0] * g->h[1] * g->h[2];
  for (int d = 0; d < 3; d++) {
    int e1 = (d + 1) % 3, e2 = (d + 2) % 3;
    double A = V / g->h[d];
    for (int side = 0; side < 2; side++) {
      int64_t id = side ? n[d] + 1 : 1;
      double sum = 0.0;
      for (int64_t q2 = 1; q2 <= n[e2]; q2++)
        for (int64_t q1 = 1; q1 <= n[e1]; q1++) {
          int64_t base = q1 * s[e1] + q2 * s[e2];
          int64_t c = base + id * s[d], cell = base + (side ? n[d] : 1) * s[d];
          double nf = 0.5 * (por[cell] + por[side ? cell + s[d] : cell - s[d]]);
          sum += nf * g->u[d][c];
        }
      g->bflux[2 * d + side] = (side ? 1.0 : -1.0) * g->rho * A * sum;
    }
  }
}

int granula__piso_step(granula_grid *g) {
  size_t bytes = g->ntot * sizeof(double);
  granula__grid_fill_cell(g, g->por, 1);
  granula__grid_fill_cell(g, g->poro, 1);
  granula__grid_apply_bc_normal(g, g->u);
  for (int d = 0; d < 3; d++) {
    granula__grid_fill_face(g, d, g->u[d], 1);
    memcpy(g->uo[d], g->u[d], bytes);
  }
  memcpy(g->po, g->p, bytes);
  if (g->turb == GRANULA_TURB_K_EPSILON) {
    memcpy(g->ko, g->k, bytes);
    memcpy(g->epso, g->eps, bytes);
    granula__keps_viscosity(g);
  }
  make_phi(g);
  granula__mom_assemble(g);
  int st = granula__mom_solve(g);
  if (st != GRANULA_OK)
    return granula__error(g->ctx, st, "granula_grid_step: momentum predictor diverged at step %lld", (long long)g->step);
  granula__pressure_coefficients(g);
  int itsum = 0;
  double rel = 0.0;
  piso_job J = {g};
  for (int corr = 0; corr < g->piso_corr; corr++) {
    granula__mom_hbya(g);
    granula__parallel_for(g->ctx, g->nrows, grid_grain(g->n[0]), rhs_rows, &J);
    /* the right-hand side is a sum of terms of this size: its round-off floor */
    g->p_floor = 1e-13 * sqrt(granula__grid_row_sum(g, g->nrows, g->rowbuf));
    int it = 0;
    st = granula__pressure_solve(g, &it, &rel);
    itsum += it;
    if (st == GRANULA_E_UNSTABLE)
      return granula__error(g->ctx, st, "granula_grid_step: non-finite pressure at step %lld; rolled back", (long long)g->step);
    if (st != GRANULA_OK) return st;
    correct(g);
  }
  g->last_piters = itsum;
  g->last_pres = rel;
  if (g->turb == GRANULA_TURB_K_EPSILON) granula__keps_step(g);
  double md;
  granula__grid_divergence(g, &md);
  g->last_div = md;
  if (!isfinite(md))
    return granula__error(g->ctx, GRANULA_E_UNSTABLE, "granula_grid_step: non-finite velocity at step %lld; rolled back",
                          (long long)g->step);
  return GRANULA_OK;
}
