/* The fluid grid: shared layout and internal interfaces (not installed).
 *
 * Layout.  Every field lives in a padded array of (n0+3) x (n1+3) x (n2+3)
 * doubles, x fastest.  Cell (i, j, k), 1 <= i <= n0 ..., is interior; index 0
 * and n+1 are ghost layers.  A face array for component d stores at (i,j,k)
 * the face on the low side (along d) of cell (i,j,k): faces 1 .. n_d+1 are
 * real (1 and n_d+1 on the boundary), 0 and n_d+2 are outside copies.  Along
 * the other axes a face array behaves like a cell array (ghosts 0, n+1).
 *
 * Work is split in "rows" (fixed j, k; all i) handed to granula__parallel_for;
 * every reduction is a per-row partial sum added in row order, so results are
 * bitwise identical for any thread count. */
#ifndef GRANULA_GRID_INTERNAL_H
#define GRANULA_GRID_INTERNAL_H

#include "../core/core.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#define GRID_NLEV_MAX 24

/* One multigrid level of the pressure equation A x = b, in conductance form
 * (A x)_P = D_P x_P - sum_f T_f x_nb; T = 0 on Neumann faces, Dirichlet
 * faces contribute to D only (their ghost value is 0 in the homogeneous
 * problem). */
typedef struct grid_level {
  int64_t n[3], N[3];
  int64_t s[3]; /* strides */
  size_t ntot;
  int coarsened[3]; /* relative to the finer level */
  double *t[3];     /* face conductances */
  double *dg, *dinv;
  double *x, *b, *r;
  double *rowsum; /* one partial per row (ny*nz) */
  /* coarsest level only: CG work */
  double *cp, *cq, *cz;
  double *band;   /* banded Cholesky factor of the coarsest matrix, or NULL */
  int64_t bw;     /* its half bandwidth */
  int banded_ok;  /* factor valid for the current boundary set */
} grid_level;

struct granula_grid {
  granula_ctx *ctx;
  int users; /* couplers borrowing this grid (granula__grid_use) */
  int64_t n[3], N[3], s[3];
  size_t ntot;
  int64_t nrows; /* n1 * n2 */
  double lo[3], hi[3], h[3];
  double rho, mu, grav[3];
  int bc[6];
  double bcv[6][3];
  int periodic[3];
  int turb;
  double dt;
  double time;
  int64_t step;
  /* parameters */
  int piso_corr, p_maxit, m_maxit, conv;
  double p_rtol, m_rtol, cmax;
  /* fields (padded) */
  double *u[3], *uo[3];   /* face velocity, and at the last completed step */
  double *phi[3];         /* n_f u at the start of the step (convecting flux) */
  double *ap[3], *bm[3];  /* momentum diagonal and explicit part (no pressure) */
  double *an[3];          /* 6 neighbour coefficients per face (-x,+x,-y,+y,-z,+z) */
  double *hb[3];          /* HbyA on unknown faces, boundary values elsewhere */
  double *p, *po;         /* pressure, and at the last completed step */
  double *por, *poro;     /* porosity (new level) and at the last completed step */
  double *src[3], *beta;
  /* k-epsilon (allocated by set_turbulence) */
  double *k, *eps, *nut, *ko, *epso, *mue, *wk;
  /* multigrid */
  int nlev;
  grid_level lev[GRID_NLEV_MAX];
  int direct; /* a level above the coarsest with a banded factor (a thin column: it is solved
               * directly, the levels below it are not used while its factor is valid), or -1 */
  double *cg_b, *cg_r, *cg_z, *cg_p, *cg_q, *cg_rp;
  int singular; /* no Dirichlet face: pressure fixed by zero mean */
  double p_floor; /* round-off floor of the pressure residual, |r| scale */
  double *rowbuf; /* nrows partials, scratch */
  /* diagnostics of the last step */
  int last_piters, last_miters;
  double last_pres, last_div;
  double bflux[6];
};

/* The exchange term of a face (momentum.c).  Standalone, GRANULA_G_EXCHANGE has its public
 * meaning: the face equation gets -beta_f u^new with beta_f = n_f^2 (beta_W/n_W^2 + beta_E/n_E^2)/2,
 * the resistance for which a piecewise-uniform bed gives the exact Darcy drop across a porosity
 * jump.  While a coupler borrows the grid (users > 0, granula__grid_use) beta is the coupler's
 * linearisation of the drag reaction, whose value the coupler already gives in GRANULA_G_SOURCE
 * (evaluated at the old fluid velocity): the face term is then the stabilisation
 * -beta_f (u^new - u^old), which the grid completes itself with beta_f = (beta_W + beta_E)/2 (the
 * row sums of the reaction's Jacobian), so that the explicit and implicit halves use one face
 * weight, cancel exactly whenever u^new = u^old (a steady state, a uniform slip) and the fluid
 * receives exactly minus the particles' drag impulses (docs/theory-coupling.md, Sec. 5 and 9). */
static inline int grid_exchange_lagged(const granula_grid *g) { return g->users > 0; }

static inline int64_t grid_idx(const granula_grid *g, int64_t i, int64_t j, int64_t k) {
  return i + g->N[0] * (j + g->N[1] * k);
}

/* Number of doubles per padded array. */
static inline size_t grid_ntot(const int64_t N[3]) { return (size_t)(N[0] * N[1] * N[2]); }

/* Rows per parallel block: ~16k cells, so that small grids and coarse
 * multigrid levels run on the calling thread (no synchronisation cost). */
static inline int64_t grid_grain(int64_t row_len) { return 16384 / (row_len > 0 ? row_len : 1) + 1; }

/* grid.c: ghost fills and boundary values */
void granula__grid_fill_cell(const granula_grid *g, double *a, int zero_grad);
void granula__grid_fill_face(const granula_grid *g, int d, double *a, int tangential_bc);
void granula__grid_apply_bc_normal(granula_grid *g, double *const u[3]);
int granula__grid_face_unknown_range(const granula_grid *g, int d, int64_t lo[3], int64_t hi[3]);
double granula__grid_row_sum(granula_grid *g, int64_t nrows, const double *partials);

/* convection.c: van Leer deferred correction of one momentum control volume */
double granula__conv_dc_cv(const granula_grid *g, int d, int64_t c, const int64_t ijk[3], const double F[6],
                           const double *uo);

/* momentum.c */
void granula__mom_assemble(granula_grid *g);
int granula__mom_solve(granula_grid *g);
void granula__mom_hbya(granula_grid *g);

/* pressure.c */
int granula__pressure_setup(granula_grid *g);
void granula__pressure_free(granula_grid *g);
void granula__pressure_coefficients(granula_grid *g);
int granula__pressure_solve(granula_grid *g, int *iters, double *relres);

/* piso.c */
int granula__piso_step(granula_grid *g);
void granula__grid_divergence(granula_grid *g, double *maxdiv);

/* turbulence_k_epsilon.c, wall_functions.c */
int granula__keps_alloc(granula_grid *g);
void granula__keps_free(granula_grid *g);
void granula__keps_init(granula_grid *g);
void granula__keps_step(granula_grid *g);
void granula__keps_viscosity(granula_grid *g);
double granula__wall_ustar(double up, double y, double nu, double kappa);

/* Register (+1) or release (-1) a coupler that borrows the grid;
 * granula_grid_destroy refuses while the count is positive. */
int granula__grid_use(granula_grid *g, int delta);

#endif
