/* Internal interface of the coupler: geometry (sphere-box overlap),
 * porosity deposition, drag laws, interpolation.  Not installed.
 * Everything here is a pure function of its arguments, so it can be tested
 * without a particle system or a grid. */
#ifndef GRANULA_COUPLER_INTERNAL_H
#define GRANULA_COUPLER_INTERNAL_H

#include "../core/core.h"
#include <pthread.h>
#include <stdatomic.h>

/* ---- overlap_sphere_box.c ---- */

/* Volume of the ball of radius r centred at the origin intersected with
 * the orthant {x >= a, y >= b, z >= c}, for any signs of a, b, c
 * (closed form, exact to rounding). */
double granula__ball_orthant_volume(double a, double b, double c, double r);

/* Volume of the ball |x - ctr| <= r intersected with the axis-aligned box
 * [lo, hi] (closed form, exact to rounding; 0 if they do not meet). */
double granula__sphere_box_volume(const double ctr[3], double r, const double lo[3], const double hi[3]);

/* The pieces of the ball of radius r (centre 0) cut by at most one plane per
 * axis: axis d with cut[d] is cut by the plane x_d = s[d] (|s[d]| < r), an
 * axis without lies wholly on its lower side.  v[q] is the volume of the
 * piece on the upper side (x_d >= s[d]) of the axes d whose bit is set in q
 * and on the lower side of the others (0 for pieces that do not exist).
 * One corner, three wedges and three caps by inclusion-exclusion, each
 * closed form exact to rounding. */
void granula__ball_split_volumes(const double s[3], const int cut[3], double r, double v[8]);

/* ---- porosity.c ---- */

/* A uniform Cartesian grid as the coupler sees it (x fastest). */
typedef struct {
  int64_t n[3];
  double lo[3], h[3];
  int periodic[3];
} granula__cgrid;

/* Per-particle weights on cells in compressed rows: particle p deposits
 * fraction w[k] of its volume into cell cell[k], k in [off[p], off[p+1]).
 * The fractions of a particle sum to 1 (to rounding).  Buffers grow only. */
typedef struct {
  int64_t *off;  /* np + 1 */
  int64_t *cell; /* nnz */
  double *w;     /* nnz */
  size_t cap_p, cap_nz;
  int64_t np, nnz;
  double *scratch; /* node values of the orthant function */
  size_t cap_scratch;
} granula__weights;

#define GRANULA__POROSITY_CENTROID 1
#define GRANULA__POROSITY_OVERLAP 2

/* Build the weights of np spheres (pos 3np, radius np) on grid g.
 * method: centroid (the cell holding the centre, weight 1) or overlap
 * (the exact overlap volume of each cell, divided by the sum over the
 * cells inside the domain).  smoothing > 0 replaces each radius r by
 * max(r, smoothing) for the distribution only (the deposited volume is
 * still the particle's own volume).  Periodic axes wrap; the part of a
 * sphere outside a non-periodic face is given to the cells inside by the
 * renormalisation, so the deposited volume always equals the particle
 * volume.  A centre outside a non-periodic face is clamped to the
 * boundary cell.  Returns GRANULA_OK or GRANULA_E_NOMEM (weights then
 * unusable until the next successful call; earlier buffers kept). */
int granula__weights_build(granula_ctx *ctx, granula__weights *wt, const granula__cgrid *g, int method,
                           double smoothing, int64_t np, const double *pos, const double *radius);
void granula__weights_free(granula_ctx *ctx, granula__weights *wt);

/* Grow the buffers of wt so that granula__weights_build of np spheres of
 * radius at most rmax (after smoothing) allocates nothing: lets the build
 * run on the concurrent fluid thread with every allocation made on the
 * calling thread beforehand.  Returns GRANULA_OK or GRANULA_E_NOMEM
 * (buffers unchanged or grown, still valid). */
int granula__weights_reserve(granula_ctx *ctx, granula__weights *wt, const granula__cgrid *g, int method,
                             double smoothing, int64_t np, double rmax);

/* solid[c] = sum_p w_pc vol[p] / V_cell (solid volume fraction; NOT clamped). */
void granula__deposit(const granula__weights *wt, const granula__cgrid *g, const double *vol, double *solid);

/* porosity[c] = max(1 - solid[c], min_porosity). */
void granula__porosity_from_solid(int64_t ncells, const double *solid, double min_porosity, double *porosity);

/* ---- interpolate.c ---- */

/* out[p*nc + k] = sum_c w_pc field[c*nc + k]: the weights of the porosity
 * used as the interpolation kernel (the transpose of the deposition, so
 * that action and reaction use the same weights). */
void granula__gather(const granula__weights *wt, int nc, const double *field, double *out);

/* Cell-centred gradient of a scalar by central differences (one-sided at
 * non-periodic faces); grad has 3 per cell. */
void granula__gradient(const granula__cgrid *g, const double *f, double *grad);

/* ---- drag laws (drag_coefficient.c, drag_difelice.c, drag_ergun_wenyu.c) ---- */

/* phi(Re) = C_d(Re) Re / 24: the ratio of the drag to Stokes drag; finite
 * as Re -> 0 (the Re = 0 limit is returned for Re <= 0). */
double granula__cd_ratio(int law, double re);
/* The Di Felice (1994) exponent chi(Re); 3.7 for Re <= 0 (its limit). */
double granula__difelice_chi(double re);
/* Linear drag coefficient c (kg/s) of one sphere of diameter d at porosity
 * n and relative speed w = |u - v| (u interstitial): F = c (u - v).
 * Arguments are assumed valid (checked by the public entry points). */
double granula__drag_c(int model, int cd_law, double rho_f, double mu, double d, double n, double w);

/* ---- the coupler handle (coupler.c; checkpoint.c saves and loads it) ---- */

struct granula_coupler {
  granula_ctx *ctx;
  granula_particles *ps;
  granula_grid *g;
  int drag, cd, method, mode, substeps;
  double smoothing, min_porosity, rho_f, mu;
  granula__cgrid cg;
  int64_t ncells;
  double vcell, box[3];

  /* particles (capacity cap).  The snapshot S of the particle state at the latest exchange is
   * (ids, pos, vel) with the static rad, mass, matd, vol, alpha aligned to it; (ids0, pos0) is the
   * snapshot at the start of the interval just run.  cp, up, fext are the forces computed from a
   * snapshot (aligned to it); cpn, upn the drag coefficient and velocity applied to the DEM from
   * the latest exchange on (aligned to S), cp0, up0 those applied over the interval just run
   * (aligned to ids0). */
  int64_t np, np0;
  size_t cap;
  int64_t *ids, *ids0;
  double *pos, *pos0, *vel, *rad, *mass, *matd, *vol, *alpha;
  double *up, *cp, *cp0, *up0, *cpn, *upn, *fext, *nloc, *gpl;
  double rmax; /* largest radius of the snapshot (weights reserve) */

  /* grid fields */
  double *gu, *gp, *ggrad, *solid, *gn, *src, *beta, *fsrc, *fbeta;
  granula__weights w[2];
  int cur;

  /* material cache */
  double *mat_cg;
  int nmat_cap;

  int ready;      /* weights and forces of the current state computed */
  int fluid_bound; /* concurrent: the DEM waited for the fluid thread at the last exchange (load balance only) */
  int pending;    /* concurrent: fsrc/fbeta hold the reaction still to be given to the fluid */
  double dt_f;    /* last exchange interval */
  int64_t exchanges;
  double time;

  /* diagnostics of the last gather */
  double d_min_tau, d_st[2], d_re[2], d_vratio, d_por[2], d_solid[2], d_courant;
  double t_dem, t_fluid, t_couple; /* cumulative wall seconds */
  double last_imp[3];              /* momentum the last reaction gives the fluid (-sum of drag impulses) */

  /* concurrent mode: the fluid thread, started at the first pipelined exchange and kept until
   * granula_coupler_destroy, asleep on fgo between jobs (coupler.c, fluid_worker) */
  pthread_t fth;
  int fth_state; /* 0 not started, 1 running, -1 could not be started: the jobs run on the caller */
  pthread_mutex_t fmu;
  pthread_cond_t fgo, fdone;
  int fposted, fquit;       /* under fmu */
  atomic_int fdone_flag;    /* the posted job is finished (set under fmu, read spinning) */
  double job_dt;            /* the posted job: pipeline_job(c, job_dt, job_react, job_weighed) */
  int job_react, job_weighed, job_status;
};

#endif
