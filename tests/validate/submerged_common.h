/* Shared set-up of the submerged column collapses of Zhao thesis Ch. 7
 * (SS1/SS2 small scale, LS1/LS2 coarse-grained large scale, Appendix C) and
 * of their dry counterparts, for `make validate` (tests/validate/submerged_*.c)
 * and the reduced check in `make check` (tests/test_submerged.c).  The
 * readable version is examples/submerged_collapse.c.
 *
 * One plane-strain column (y periodic, a slice a few grains thick) of width
 * L0 and height H0 = a L0 between a frictionless back wall (x = 0) and a
 * gate (x = L0) on a rough floor of fixed grains (the largest 15% of the size range), prepared either
 *   dense: random loose insertion, gravity deposition with a little contact
 *          damping, grains above H0 removed, re-settled (as Ch. 5 and 7.6 (ii));
 *   loose: the target porosity (0.49 for LS1) reached without gravity by
 *          random insertion at reduced radii followed by a slow inflation to
 *          the drawn radii between the walls and a lid (few contacts, as the
 *          thesis's generated loose prism, Ch. 7.6 (i));
 * then (fluid != 0) immersed in a fluid filling a grid with an open top, slip
 * walls at x = 0 and x = xmax and a no-slip floor (Ch. 7.1), and released by
 * removing the gate.  Every sample records the runout, the excess pore
 * pressure (granula_measure_excess_pressure) in the bottom row of cells under
 * the initial column and over all cells holding grains, the effective
 * (contact) stress at the base, and the kinetic energy.
 */
#ifndef SUBMERGED_COMMON_H
#define SUBMERGED_COMMON_H

#include "granula.h"
#include "report.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define SM_PI 3.14159265358979323846
#define SM_TRY(call)                                                                       \
  do {                                                                                     \
    int st_ = (call);                                                                      \
    if (st_) {                                                                             \
      char m_[512];                                                                        \
      granula_ctx_last_error(ctx, m_, sizeof m_);                                          \
      fprintf(stderr, "%s:%d %s: %s (%s)\n", __FILE__, __LINE__, #call, granula_status_name(st_), m_); \
      goto fail;                                                                           \
    }                                                                                      \
  } while (0)

typedef struct {
  const char *name;
  /* grains */
  int psd_table;        /* 1: the thesis's sand curve (Fig. 4-1, by mass) scaled by dscale; 0: uniform [dmin, dmax] */
  double dscale, dmin, dmax;
  double rho_s, kn, ks, theta_deg, beta, eta;
  double g;             /* |gravity|, m/s^2 */
  double L0, a;         /* column width and aspect ratio H0 / L0 */
  int ny_pitch;         /* slice width W = ny_pitch * dmax */
  double xmax_factor;   /* box length xmax = L0 * xmax_factor */
  int loose;            /* 1: inflation to porosity n_loose without gravity; 0: deposition */
  int dense_from_loose; /* deposition (loose = 0) starting from an inflated loose prism of 1.45 H0 instead of
                           an insertion at solid fraction 0.3 (soft contacts: a long free fall would overlap) */
  double n_loose;
  uint64_t seed;
  double dt;            /* DEM step, s */
  double dt_prep;       /* DEM step of the (damped) preparation, s (0: dt) */
  /* fluid (ignored if fluid == 0) */
  int fluid;
  double rho_f, mu, cg;  /* density, viscosity, coarse-graining factor alpha */
  int substeps;          /* DEM steps per fluid step */
  int cells_y;           /* cells across the slice (cubic cells of h = W / cells_y) */
  double depth_factor;   /* water surface at z_top = depth_factor * H0 */
  double smoothing;      /* porosity smoothing length / h */
  /* run */
  double T_min, T_max;   /* in units of sqrt(H0 / g): stop after T_min when E_k < 1% of its peak, or at T_max */
  double T_sample;       /* sampling interval, same units */
  const char *csv;       /* time series (may be NULL) */
  int verbose;
  /* optional (0 / NULL: off) */
  const char *prep_cache; /* path: the prepared column (before immersion) is loaded from it if it exists, else
                             saved to it, so that variants of one column skip the preparation */
  int prep_frictionless;  /* 1: deposit (dense) with zero friction and rolling resistance, restored before
                             immersion (denser packing, as the thesis's dense triaxial samples, Ch. 4.3.1.1) */
  double n_interior;      /* porosity bound of the "interior" cells (inside the soil mass); 0: 0.6 */
  double rest_T;          /* immersion rest of a dense column before release, in T = t (g/H0)^(1/2); 0: 0.3 */
  const char *rest_csv;   /* time series of that rest (NULL: none; the rest then runs as one call) */
  int cells_z;            /* vertical refinement: cells of height h / cells_z (0, 1: cubic cells) */
  double rest_mu, rest_mu_T; /* viscosity (Pa s) during the first rest_mu_T (T) of the rest, then mu again (0: off):
                                a more permeable bed drains the consolidation excess of the immersion faster */
  int drag;               /* drag model GRANULA_DRAG_* (0: the coupler's default, GRANULA_DRAG_DIFELICE_THESIS) */
} sm_params;

typedef struct {
  int ok;
  int64_t ngrains, nfloor, ncells[3];
  double W, H0, n0, p0, h, hz; /* hz: cell height */
  double runout, height;   /* (L_f - L0)/L0 and H_f/L0 at the end */
  double t_end, T_end;
  double base_max, base_min;  /* extremes over time of the base-probe excess pressure / p0 (cell max / min) */
  double mass_max, mass_min;  /* the same over all cells with porosity <= 0.9 */
  double sig_base0, sig_base_max; /* effective sigma_zz at the base / p0: at release, largest later */
  double wall, wall_prep, cpu; /* wall seconds (all, preparation), CPU seconds of the process so far */
  double base_smooth_max, base_smooth_min; /* extremes of the base-row mean excess / p0 averaged over 0.5 T */
  double timing[3]; /* coupler wall split DEM / fluid / coupling, s */
  double cour_max, resp_ratio; /* largest fluid Courant number, exchange interval / min response time */
  double re_micro, eps_char, S, tv_scale; /* dimensionless groups of Ch. 7.3 */
  int settled;
  /* excess pore pressure / p0, resolved in time and space (cells with grains: porosity <= 0.9;
   * interior: porosity <= n_interior) */
  double ex_max, ex_min;         /* every exchange, cells with grains (the finest time sampling) */
  double exi_max, exi_min;       /* every exchange, interior cells */
  double inti_max, inti_min;     /* at the samples (every T_sample), interior cells */
  double avg_max, avg_min;       /* field averaged over each sample interval, cells with grains (interval mean
                                    porosity <= 0.9) */
  double avgi_max, avgi_min;     /* the same, interior cells */
  double at_max[4], at_min[4];   /* where the every-exchange extremes (cells with grains) were: T, x / L0,
                                    z / H0, cell porosity */
  double ref0;                   /* largest |excess| / p0 over the cells with grains at release (the hydrostatic
                                    reference check: ~0 for a column at rest) */
  double ov_max0, ov_max;        /* largest contact overlap / (half the smaller radius) at release and later: the
                                    particle engine stops a run (GRANULA_E_UNSTABLE) when it reaches 1 */
  int64_t nexch;                 /* exchanges after release */
  double snap_max, snap_min;     /* cells with grains, only at the snapshots T = 1, 2, 3, ... (a coarse sampling) */
  double frac_over;              /* fraction of the sample instants with some |u_e| > 0.04 p0 in a cell with grains */
  /* the state at release (dense columns: after the immersion rest), excess / p0 */
  double rest_T;                 /* the rest used, T */
  double rel_base_mean, rel_base_max, rel_mass_max, rel_mass_min; /* base-row mean and largest cell; cells with grains */
  double rel_ke, rel_vrms, rel_n; /* kinetic energy (J), sqrt(2 E_k / M) of the free grains (m/s), interior porosity */
  double rest_settle;            /* settlement of the free grains' centre of mass during the rest, m (rest_csv only) */
  double rest_efold;             /* e-folding time (T) of the base-row mean excess over the second half of the
                                    rest (rest_csv only; 0: not measured or not decaying) */
  /* the field averaged over each sample interval (as avg_*), at the bottom of the sample only (cells with grains):
   * the bottom cell row under the initial column (x < L0), and the two bottom rows anywhere; T of the minimum */
  double avgb_min, avgb2_min, avgb_minT, avgb2_minT;
  /* relative speed of the free grains to the fluid at their centres, |v - u| over the terminal settling speed of
   * the same grain alone in the fluid (sm_terminal), at the samples after release (fluid, alpha = 1 only; else 0):
   * the largest over the samples of the 99th percentile over the grains, of the maximum, and of the fraction of
   * grains above 0.5; T of the largest percentile; the terminal speed of a D10 grain (m/s) */
  double slip_p99, slip_max, slip_frac, slip_p99T, slip_wt10;
  double vmax, vmaxT; /* the largest grain speed |v| at the samples after release (m/s; fluid, alpha = 1 only) and its T */
  /* the load the water carries (fluid only): the vertical fluid force on the free grains beyond the hydrostatic
   * buoyancy rho_f V g (drag plus the excess-pressure gradient), averaged over each sample interval (every
   * exchange), then the largest interval mean: over all free grains as a share of their buoyant weight; over the
   * grains above the initial column's footprint (x < L0) per footprint area over p0, next to the bottom-row mean
   * excess under the column over p0 (the same load if the water passes the grains' weight straight down to the
   * floor); T at the end of the interval of each maximum; the largest |difference| of the two footprint means
   * over the intervals, and the share of the free grains' buoyant weight of the grains above the footprint at
   * the interval of the footprint maximum */
  double wl_all, wl_col, wl_base, wl_allT, wl_colT, wl_baseT, wl_diff, wl_colw;
  double wl_all_min, wl_all_minT; /* the smallest interval mean of the all-grain share (negative: the water pulls the
                                     grains down, as into a dilating mass) and T at the end of its interval */
} sm_result;

static inline double sm_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The thesis's sand (Fig. 4-1, by mass, D10 = 2 mm), diameters times dscale / 2 mm. */
static const double SM_D[5] = {1.8e-3, 2.0e-3, 2.4e-3, 3.0e-3, 3.6e-3}, SM_P[5] = {0, 10, 50, 85, 100};

static inline int sm_make_psd(granula_ctx *ctx, const sm_params *P, double scale, uint64_t seed, granula_psd **psd) {
  if (P->psd_table) {
    double d[5];
    for (int i = 0; i < 5; i++) d[i] = SM_D[i] * P->dscale / 2e-3 * scale;
    return granula_psd_create_table(ctx, 5, d, SM_P, GRANULA_PSD_BY_MASS, (int64_t)seed, psd);
  }
  return granula_psd_create_uniform(ctx, P->dmin * scale, P->dmax * scale, (int64_t)seed, psd);
}

/* Surface height: largest contact point above z_base over [x0, x1) (thesis Ch. 5.3.1). */
static inline int sm_height(granula_particles *ps, double x0, double x1, double dbin, double z_base, double *hmax) {
  enum { NB = 512 };
  double hb[NB];
  size_t nb = (size_t)ceil((x1 - x0) / dbin);
  if (nb < 1) nb = 1;
  if (nb > NB) nb = NB;
  int st = granula_measure_profile(ps, 0, 2, x0, x1, nb, hb);
  if (st) return st;
  double m = 0;
  for (size_t b = 0; b < nb; b++)
    if (hb[b] == hb[b] && hb[b] - z_base > m) m = hb[b] - z_base;
  *hmax = m;
  return 0;
}

/* remove the free grains whose top is above zb + H0 */
static inline int sm_trim(granula_particles *ps, double zb, double H0) {
  int64_t n;
  int st = granula_particles_count(ps, &n);
  if (st) return st;
  double *pos = malloc(sizeof(double) * 3 * (size_t)n), *rad = malloc(sizeof(double) * (size_t)n);
  double *fix = malloc(sizeof(double) * (size_t)n);
  int64_t *ids = malloc(sizeof(int64_t) * (size_t)n);
  if (!pos || !rad || !fix || !ids) st = GRANULA_E_NOMEM;
  if (!st) st = granula_particles_get(ps, GRANULA_P_POSITION, 0, n, pos);
  if (!st) st = granula_particles_get(ps, GRANULA_P_RADIUS, 0, n, rad);
  if (!st) st = granula_particles_get(ps, GRANULA_P_FIXED, 0, n, fix);
  if (!st) st = granula_particles_get_ids(ps, 0, n, ids);
  size_t nrem = 0;
  if (!st)
    for (int64_t i = 0; i < n; i++)
      if (fix[i] == 0 && pos[3 * i + 2] + rad[i] - zb > H0) ids[nrem++] = ids[i];
  if (!st && nrem) st = granula_particles_remove(ps, nrem, ids);
  free(pos), free(rad), free(fix), free(ids);
  return st;
}

/* Largest contact overlap relative to the particle engine's runaway guard (half the smaller radius,
 * src/particles/integrate.c): the linear law's overlap is |F_n| / K_n (undamped contacts). */
static inline int sm_overlap_ratio(granula_particles *ps, double kn, double *ratio) {
  double nc;
  int64_t n;
  *ratio = 0;
  int st = granula_particles_measure(ps, GRANULA_M_CONTACTS, &nc);
  if (!st) st = granula_particles_count(ps, &n);
  if (st || nc < 1 || n < 1) return st;
  int64_t m = (int64_t)nc;
  int64_t *cid = malloc(sizeof(int64_t) * 2 * (size_t)m), *ids = malloc(sizeof(int64_t) * (size_t)n);
  double *cd = malloc(sizeof(double) * GRANULA_CONTACT_DATA * (size_t)m), *rad = malloc(sizeof(double) * (size_t)n);
  if (!cid || !ids || !cd || !rad) st = GRANULA_E_NOMEM;
  if (!st) st = granula_particles_get_contacts(ps, 0, m, cid, cd);
  if (!st) st = granula_particles_get_ids(ps, 0, n, ids);
  if (!st) st = granula_particles_get(ps, GRANULA_P_RADIUS, 0, n, rad);
  for (int64_t c = 0; !st && c < m; c++) {
    double r = HUGE_VAL;
    for (int e = 0; e < 2; e++) {
      int64_t id = cid[2 * c + e];
      if (id < 0) continue; /* a wall */
      int64_t lo = 0, hi = n - 1;
      while (lo < hi) { /* ranks are in ascending id order */
        int64_t mid = (lo + hi) / 2;
        if (ids[mid] < id) lo = mid + 1;
        else hi = mid;
      }
      if (ids[lo] == id && rad[lo] < r) r = rad[lo];
    }
    const double *f = cd + GRANULA_CONTACT_DATA * c + 6;
    double fn = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    if (r < HUGE_VAL && fn / kn / (0.5 * r) > *ratio) *ratio = fn / kn / (0.5 * r);
  }
  free(cid), free(ids), free(cd), free(rad);
  return st;
}

/* mass-weighted mean height of the free (not fixed) grains, and their mass */
static inline int sm_zcm(granula_particles *ps, double rho_s, double *zcm, double *mass) {
  int64_t n;
  int st = granula_particles_count(ps, &n);
  if (st) return st;
  double *pos = malloc(sizeof(double) * 3 * (size_t)n), *rad = malloc(sizeof(double) * (size_t)n);
  double *fix = malloc(sizeof(double) * (size_t)n);
  if (!pos || !rad || !fix) st = GRANULA_E_NOMEM;
  if (!st) st = granula_particles_get(ps, GRANULA_P_POSITION, 0, n, pos);
  if (!st) st = granula_particles_get(ps, GRANULA_P_RADIUS, 0, n, rad);
  if (!st) st = granula_particles_get(ps, GRANULA_P_FIXED, 0, n, fix);
  double m = 0, mz = 0;
  for (int64_t i = 0; !st && i < n; i++)
    if (fix[i] == 0) {
      const double mi = rho_s * 4.0 / 3.0 * SM_PI * rad[i] * rad[i] * rad[i];
      m += mi, mz += mi * pos[3 * i + 2];
    }
  *zcm = m > 0 ? mz / m : 0, *mass = m;
  free(pos), free(rad), free(fix);
  return st;
}

/* extremes of field f (n cells) over the cells with porosity por <= pmax; returns the cell of the max
 * and of the min in *imax / *imin (-1 if none) */
static inline void sm_extremes(const double *f, const double *por, int64_t n, double pmax, double *mx, double *mn,
                               int64_t *imax, int64_t *imin) {
  *imax = *imin = -1;
  for (int64_t c = 0; c < n; c++) {
    if (!(por[c] <= pmax)) continue;
    if (*imax < 0 || f[c] > *mx) *mx = f[c], *imax = c;
    if (*imin < 0 || f[c] < *mn) *mn = f[c], *imin = c;
  }
}

/* Settling speed w of one sphere of diameter d, relative to the fluid, in a uniform suspension of porosity n
 * under the coupler's default drag (GRANULA_DRAG_DIFELICE_THESIS with the Brown-Lawler C_d, Eq. 3.15): the root
 * of c(w, n) w = n (rho_s - rho_f) g pi d^3 / 6, the drag's share of the buoyant weight when the excess-pressure
 * gradient of the suspension, (1 - n)(rho_s - rho_f) g, carries the rest (at this speed the water carries the
 * grain's whole weight).  n = 1: the terminal velocity of one grain alone (thesis Eq. 6.20).  c(w) >= c(0, n) >=
 * 3 pi mu d, so the Stokes speed bounds the root from above; bisection to 1e-12 of it. */
static inline int sm_settling(double rho_s, double rho_f, double mu, double g, double d, double n, double *w_out) {
  const double Wb = n * (rho_s - rho_f) * g * SM_PI * d * d * d / 6;
  double lo = 0, hi = Wb / (3 * SM_PI * mu * d), c;
  for (int it = 0; it < 60; it++) {
    double w = 0.5 * (lo + hi);
    int st = granula_drag_particle(NULL, GRANULA_DRAG_DIFELICE_THESIS, GRANULA_CD_BROWN_LAWLER, rho_f, mu, d, n, w, &c);
    if (st) return st;
    if (c * w > Wb) hi = w;
    else lo = w;
  }
  *w_out = 0.5 * (lo + hi);
  return 0;
}

/* Terminal settling speed wt of one sphere of diameter d alone in the fluid (porosity 1). */
static inline int sm_terminal(double rho_s, double rho_f, double mu, double g, double d, double *wt) {
  return sm_settling(rho_s, rho_f, mu, g, d, 1.0, wt);
}

static int sm_cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

/* |v - u| / wt(d) over the free grains (u: GRANULA_P_DRAG_VELOCITY, the fluid velocity the coupler interpolated
 * to the grain's centre): its 99th percentile, maximum and the fraction above 0.5; *vmax: the largest grain
 * speed |v| (m/s) */
static inline int sm_slip(granula_particles *ps, const sm_params *P, double *p99, double *mx, double *frac,
                          double *vmax) {
  int64_t n;
  int st = granula_particles_count(ps, &n);
  if (st) return st;
  *p99 = *mx = *frac = *vmax = 0;
  if (n <= 0) return 0;
  double *v = malloc(sizeof(double) * 3 * (size_t)n), *u = malloc(sizeof(double) * 3 * (size_t)n);
  double *r = malloc(sizeof(double) * (size_t)n), *fx = malloc(sizeof(double) * (size_t)n);
  double *q = malloc(sizeof(double) * (size_t)n);
  st = GRANULA_E_NOMEM;
  if (!v || !u || !r || !fx || !q) goto done;
  if ((st = granula_particles_get(ps, GRANULA_P_VELOCITY, 0, n, v)) ||
      (st = granula_particles_get(ps, GRANULA_P_DRAG_VELOCITY, 0, n, u)) ||
      (st = granula_particles_get(ps, GRANULA_P_RADIUS, 0, n, r)) ||
      (st = granula_particles_get(ps, GRANULA_P_FIXED, 0, n, fx)))
    goto done;
  int64_t m = 0, over = 0;
  for (int64_t i = 0; i < n; i++) {
    if (fx[i] != 0) continue;
    double wt, dx = v[3 * i] - u[3 * i], dy = v[3 * i + 1] - u[3 * i + 1], dz = v[3 * i + 2] - u[3 * i + 2];
    if ((st = sm_terminal(P->rho_s, P->rho_f, P->mu, P->g, 2 * r[i], &wt))) goto done;
    q[m] = sqrt(dx * dx + dy * dy + dz * dz) / wt;
    *vmax = fmax(*vmax, sqrt(v[3 * i] * v[3 * i] + v[3 * i + 1] * v[3 * i + 1] + v[3 * i + 2] * v[3 * i + 2]));
    over += q[m] > 0.5;
    m++;
  }
  if (m > 0) {
    qsort(q, (size_t)m, sizeof *q, sm_cmp_double);
    *p99 = q[(int64_t)floor(0.99 * (double)(m - 1))], *mx = q[m - 1], *frac = (double)over / (double)m;
  }
  st = 0;
done:
  free(v), free(u), free(r), free(fx), free(q);
  return st;
}

static inline int sm_run(const sm_params *P, sm_result *R) {
  memset(R, 0, sizeof *R);
  double t_start = sm_now();
  granula_ctx *ctx = NULL;
  granula_particles *ps = NULL;
  granula_grid *grid = NULL;
  granula_coupler *cp = NULL;
  granula_psd *psd = NULL, *psd_small = NULL, *psd_floor = NULL;
  double *pos = NULL, *rad = NULL, *fix = NULL, *f_ex = NULL, *f_por = NULL, *f_acc = NULL, *f_nacc = NULL;
  int *mats = NULL;
  int64_t *ids = NULL;
  FILE *csv = NULL;
  int rc = 1;
  if (granula_ctx_create(NULL, NULL, &ctx)) return 1;
  SM_TRY(granula_ctx_set_threads(ctx, 1));
  SM_TRY(sm_make_psd(ctx, P, 1.0, P->seed, &psd));
  double dlo, dhi, vmean;
  SM_TRY(granula_psd_range(psd, &dlo, &dhi));
  SM_TRY(granula_psd_mean_volume(psd, &vmean));
  const double L0 = P->L0, H0 = P->a * L0, W = P->ny_pitch * dhi, G = P->g;
  const double tau = sqrt(H0 / G);
  const double h = W / (P->cells_y > 0 ? P->cells_y : 1);
  const int64_t nx = (int64_t)ceil(P->xmax_factor * L0 / h);
  const double xmax = (double)nx * h;
  const double hz = h / (P->cells_z > 1 ? P->cells_z : 1); /* cell height (h: cubic cells) */
  const int64_t nz = (int64_t)ceil(P->depth_factor * H0 / hz);
  const double ztop = (double)nz * hz;
  const double d10 = P->psd_table ? P->dscale : P->dmin;
  R->W = W, R->H0 = H0, R->h = h, R->hz = hz;

  SM_TRY(granula_particles_create(ctx, &ps));
  {
    const double lo[3] = {-0.2 * L0, 0, -0.2 * L0}, hi[3] = {xmax, W, fmax(ztop, 2.4 * H0) + 2 * dhi};
    const int per[3] = {0, 1, 0};
    SM_TRY(granula_particles_set_box(ps, lo, hi, per));
  }
  const double g3[3] = {0, 0, -G}, g0[3] = {0, 0, 0};
  const double dtp = P->dt_prep > 0 ? P->dt_prep : P->dt;
  SM_TRY(granula_particles_set_timestep(ps, dtp));
  int grain, smooth;
  SM_TRY(granula_particles_add_material(ps, &grain));
  SM_TRY(granula_particles_add_material(ps, &smooth));
  for (int k = 0; k < 2; k++) {
    int m = k ? smooth : grain;
    SM_TRY(granula_particles_set_material(ps, m, GRANULA_MAT_DENSITY, P->rho_s));
    SM_TRY(granula_particles_set_material(ps, m, GRANULA_MAT_KN, P->kn));
    SM_TRY(granula_particles_set_material(ps, m, GRANULA_MAT_KS, P->ks));
    SM_TRY(granula_particles_set_material(ps, m, GRANULA_MAT_FRICTION, k ? 0.0 : tan(P->theta_deg * SM_PI / 180)));
    SM_TRY(granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_BETA, k ? 0.0 : P->beta));
    SM_TRY(granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_ETA, k ? 0.0 : P->eta));
  }
  if (P->fluid && P->cg > 1) SM_TRY(granula_particles_set_material(ps, grain, GRANULA_MAT_CG_FACTOR, P->cg));
  int w_floor, w_back, w_gate, w_lid = -1;
  {
    const double o[3] = {0, 0, 0}, ez[3] = {0, 0, 1}, ex[3] = {1, 0, 0}, pg[3] = {L0, 0, 0}, mx[3] = {-1, 0, 0};
    SM_TRY(granula_particles_add_wall(ps, o, ez, smooth, &w_floor));
    SM_TRY(granula_particles_add_wall(ps, o, ex, smooth, &w_back));
    SM_TRY(granula_particles_add_wall(ps, pg, mx, smooth, &w_gate));
  }
  (void)w_floor, (void)w_back;
  /* rough floor in two pieces, so that no grain straddles the gate (a fixed grain never feels a
   * wall).  All of it exists before the fluid does: a grain appearing in a cell later would
   * change its porosity within one fluid step and expel the water at ~h/dt_f. */
  int64_t nfl, nf2;
  /* floor grains from the top of the size range, D in [0.85, 1] dmax: the holes of the lattice
   * then stop the smallest grains (a grain wedged between the floor grains and the plane under
   * them would carry a column's weight on one contact) */
  SM_TRY(granula_psd_create_uniform(ctx, 0.85 * dhi, dhi, (int64_t)P->seed + 2, &psd_floor));
  {
    const double flo[2] = {0, 0}, fhi[2] = {L0, W}, flo2[2] = {L0, 0}, fhi2[2] = {xmax, W};
    const int fper[2] = {0, 1};
    SM_TRY(granula_scene_add_floor(ps, psd_floor, flo, fhi, fper, 0.0, grain, NULL, &nfl));
    SM_TRY(granula_scene_add_floor(ps, psd_floor, flo2, fhi2, fper, 0.0, grain, NULL, &nf2));
    nfl += nf2;
  }
  int64_t n;
  SM_TRY(granula_particles_count(ps, &n));
  rad = malloc(sizeof(double) * (size_t)n);
  if (!rad) goto fail;
  SM_TRY(granula_particles_get(ps, GRANULA_P_RADIUS, 0, n, rad));
  double zb = 0;
  for (int64_t i = 0; i < n; i++) zb += 2 * rad[i] / (double)n; /* mean top of the floor grains */
  free(rad);
  rad = NULL;

  int cached = 0;
  if (P->prep_cache) {
    FILE *cf = fopen(P->prep_cache, "rb");
    if (cf) {
      fclose(cf);
      SM_TRY(granula_particles_load_file(ps, P->prep_cache));
      cached = 1;
      if (P->verbose) fprintf(stderr, "%s: prepared column loaded from %s\n", P->name, P->prep_cache);
    }
  }
  const int64_t check = (int64_t)fmax(1.0, round(0.05 * tau / dtp));
  const double damp = 0.3;
  size_t placed = 0;
  double M = 0;
  int settled = 1;
  R->settled = 1;
  if (!cached) {
  if (P->prep_frictionless)
    for (int k = 0; k < 3; k++)
      SM_TRY(granula_particles_set_material(ps, grain, k == 0 ? GRANULA_MAT_FRICTION
                                                       : k == 1 ? GRANULA_MAT_ROLLING_BETA
                                                                : GRANULA_MAT_ROLLING_ETA, 0.0));
  SM_TRY(granula_particles_set_material(ps, grain, GRANULA_MAT_DAMPING_NORMAL, damp));
  SM_TRY(granula_particles_set_material(ps, grain, GRANULA_MAT_DAMPING_TANGENTIAL, damp));
  if (!P->loose && !P->dense_from_loose) {
    /* dense: insertion at solid fraction ~0.3, deposition, trim, re-settle */
    size_t N = (size_t)(0.62 * L0 * H0 * W / vmean);
    const double lo[3] = {0, 0, zb + 1e-3 * dlo}, hi[3] = {L0, W, zb + H0 * 0.62 / 0.30};
    const int per[3] = {0, 1, 0};
    pos = malloc(sizeof(double) * 3 * N), rad = malloc(sizeof(double) * N), mats = malloc(sizeof(int) * N);
    if (!pos || !rad || !mats) goto fail;
    SM_TRY(granula_pack_random(psd, (int64_t)P->seed + 1, lo, hi, per, N, 200, 0.0, pos, rad, &placed, NULL));
    for (size_t i = 0; i < placed; i++) mats[i] = grain;
    SM_TRY(granula_particles_add(ps, placed, pos, NULL, rad, mats, NULL));
    SM_TRY(granula_particles_set_gravity(ps, g3));
    for (size_t i = 0; i < placed; i++) M += P->rho_s * 4.0 / 3.0 * SM_PI * rad[i] * rad[i] * rad[i];
    SM_TRY(granula_scene_deposit(ps, 1e-5 * M * G * H0, 6 * tau, check, NULL, NULL, NULL, &settled));
    SM_TRY(sm_trim(ps, zb, H0));
    SM_TRY(granula_scene_deposit(ps, 1e-5 * M * G * H0, 1.5 * tau, check, NULL, NULL, NULL, &settled));
    R->settled = settled;
  } else {
    /* loose: insertion at radii s r inside [0, L0] x W x [zb, zb + H0], then inflation to r
     * between the walls, the floor and a lid, without gravity */
    const double s = 0.8, Hp = P->loose ? H0 : 1.45 * H0;
    size_t N = (size_t)((1 - P->n_loose) * L0 * Hp * W / vmean);
    SM_TRY(sm_make_psd(ctx, P, s, P->seed, &psd_small));
    const double lo[3] = {0, 0, zb}, hi[3] = {L0, W, zb + Hp};
    const int per[3] = {0, 1, 0};
    pos = malloc(sizeof(double) * 3 * N), rad = malloc(sizeof(double) * N), mats = malloc(sizeof(int) * N);
    if (!pos || !rad || !mats) goto fail;
    SM_TRY(granula_pack_random(psd_small, (int64_t)P->seed + 1, lo, hi, per, N, 2000, 0.0, pos, rad, &placed,
                               NULL));
    if (placed < N && P->verbose) fprintf(stderr, "%s: loose insertion placed %zu of %zu\n", P->name, placed, N);
    for (size_t i = 0; i < placed; i++) mats[i] = grain;
    SM_TRY(granula_particles_add(ps, placed, pos, NULL, rad, mats, NULL));
    const double pl[3] = {0, 0, zb + Hp}, mz[3] = {0, 0, -1};
    SM_TRY(granula_particles_add_wall(ps, pl, mz, smooth, &w_lid));
    SM_TRY(granula_particles_set_gravity(ps, g0));
    SM_TRY(granula_particles_count(ps, &n));
    free(rad);
    rad = malloc(sizeof(double) * (size_t)n), fix = malloc(sizeof(double) * (size_t)n);
    if (!rad || !fix) goto fail;
    SM_TRY(granula_particles_get(ps, GRANULA_P_FIXED, 0, n, fix));
    const int K = 20;
    const int64_t relax = (int64_t)ceil(3.0 * sqrt(P->rho_s * vmean / P->kn) / dtp); /* ~3 contact times */
    for (int k = 1; k <= K + 5; k++) {
      if (k <= K) {
        double f = (s + (1 - s) * k / K) / (s + (1 - s) * (k - 1) / K);
        SM_TRY(granula_particles_get(ps, GRANULA_P_RADIUS, 0, n, rad));
        for (int64_t i = 0; i < n; i++)
          if (fix[i] == 0) rad[i] *= f;
        SM_TRY(granula_particles_set(ps, GRANULA_P_RADIUS, 0, n, rad));
      }
      SM_TRY(granula_particles_step(ps, 10 * relax));
    }
    /* at rest, lid removed */
    pos = realloc(pos, sizeof(double) * 3 * (size_t)n);
    if (!pos) goto fail;
    memset(pos, 0, sizeof(double) * 3 * (size_t)n);
    SM_TRY(granula_particles_set(ps, GRANULA_P_VELOCITY, 0, n, pos));
    SM_TRY(granula_particles_set(ps, GRANULA_P_OMEGA, 0, n, pos));
    SM_TRY(granula_particles_wall_remove(ps, w_lid));
    R->settled = 1;
    if (!P->loose) { /* dense from the loose prism: deposition under gravity, trim, re-settle */
      /* under the buoyant weight (the deposition happens under water), which also halves the
       * overlaps of these soft contacts ([eps] ~ 0.1) */
      const double gb[3] = {0, 0, -G * (P->rho_s - P->rho_f) / P->rho_s};
      M = P->rho_s * (1 - P->n_loose) * L0 * Hp * W;
      /* gravity ramped up as (k/8)^2 over 8 x 1.5 tau: the top of a loose prism falling freely
       * onto the compacted base would reach overlaps beyond half a radius */
      for (int k = 1; k <= 8; k++) {
        const double gk[3] = {0, 0, gb[2] * (k * k) / 64.0};
        SM_TRY(granula_particles_set_gravity(ps, gk));
        SM_TRY(granula_particles_step(ps, (int64_t)ceil(1.5 * tau / dtp)));
      }
      SM_TRY(granula_particles_set_gravity(ps, gb));
      SM_TRY(granula_scene_deposit(ps, 1e-5 * M * G * H0, 8 * tau, check, NULL, NULL, NULL, &settled));
      SM_TRY(sm_trim(ps, zb, H0));
      SM_TRY(granula_scene_deposit(ps, 1e-5 * M * G * H0, 2 * tau, check, NULL, NULL, NULL, &settled));
      R->settled = settled;
    }
  }
  if (P->prep_frictionless) { /* the real contact parameters back, and a short re-settle with them */
    SM_TRY(granula_particles_set_material(ps, grain, GRANULA_MAT_FRICTION, tan(P->theta_deg * SM_PI / 180)));
    SM_TRY(granula_particles_set_material(ps, grain, GRANULA_MAT_ROLLING_BETA, P->beta));
    SM_TRY(granula_particles_set_material(ps, grain, GRANULA_MAT_ROLLING_ETA, P->eta));
    SM_TRY(granula_scene_deposit(ps, 1e-5 * M * G * H0, 1.0 * tau, check, NULL, NULL, NULL, &settled));
  }
  if (P->prep_cache) SM_TRY(granula_particles_save_file(ps, P->prep_cache));
  } /* !cached */
  SM_TRY(granula_particles_set_timestep(ps, P->dt));
  SM_TRY(granula_particles_count(ps, &n));
  R->nfloor = nfl;
  R->ngrains = n - nfl;
  {
    const double blo[3] = {0.1 * L0, 0, zb + 0.1 * H0}, bhi[3] = {0.9 * L0, W, zb + 0.9 * H0};
    SM_TRY(granula_measure_porosity(ps, blo, bhi, &R->n0, NULL));
  }
  const double rho_f = P->fluid ? P->rho_f : 0.0;
  R->p0 = (1 - R->n0) * (P->rho_s - rho_f) * G * H0;
  R->S = H0 / d10;
  R->eps_char = (1 - R->n0) * (P->rho_s - rho_f) * G * H0 * d10 / P->kn;
  if (P->fluid) {
    R->re_micro = sqrt(P->rho_f * G * (P->rho_s - P->rho_f) / 18) * pow(d10 / fmax(1.0, P->cg), 1.5) / P->mu;
    if (P->cg <= 1) SM_TRY(sm_terminal(P->rho_s, P->rho_f, P->mu, G, d10, &R->slip_wt10));
  }
  const double datum[3] = {0, 0, ztop};
  int64_t substeps = P->fluid ? P->substeps : 1;

  /* immersion (full gravity from here on: the fluid carries the buoyancy) */
  if (P->fluid) {
    if (!P->loose) SM_TRY(granula_particles_set_gravity(ps, g3));
    const int64_t nc[3] = {nx, P->cells_y, nz};
    const double glo[3] = {0, 0, 0}, ghi[3] = {xmax, W, ztop}, zero[3] = {0, 0, 0};
    R->ncells[0] = nx, R->ncells[1] = P->cells_y, R->ncells[2] = nz;
    SM_TRY(granula_grid_create(ctx, nc, glo, ghi, &grid));
    SM_TRY(granula_grid_set_fluid(grid, P->rho_f, P->mu));
    SM_TRY(granula_grid_set_gravity(grid, g3));
    SM_TRY(granula_grid_set_bc(grid, 0, GRANULA_BC_SLIP, NULL));
    SM_TRY(granula_grid_set_bc(grid, 1, GRANULA_BC_SLIP, NULL));
    SM_TRY(granula_grid_set_bc(grid, 2, GRANULA_BC_PERIODIC, NULL));
    SM_TRY(granula_grid_set_bc(grid, 3, GRANULA_BC_PERIODIC, NULL));
    SM_TRY(granula_grid_set_bc(grid, 4, GRANULA_BC_NOSLIP, zero));
    SM_TRY(granula_grid_set_bc(grid, 5, GRANULA_BC_PRESSURE, zero));
    { /* start from the hydrostatic pressure, so that the first exchange already has the buoyancy */
      double *ph = malloc(sizeof(double) * (size_t)(nx * P->cells_y * nz));
      if (!ph) goto fail;
      for (int64_t k = 0, m = 0; k < nz; k++)
        for (int64_t c = 0; c < nx * P->cells_y; c++, m++) ph[m] = P->rho_f * G * (ztop - ((double)k + 0.5) * hz);
      int st = granula_grid_set(grid, GRANULA_G_PRESSURE, ph);
      free(ph);
      SM_TRY(st);
    }
    SM_TRY(granula_coupler_create(ctx, ps, grid, &cp));
    const int cper[3] = {0, 1, 0};
    SM_TRY(granula_coupler_set_periodic(cp, cper));
    SM_TRY(granula_coupler_set_fluid(cp, P->rho_f, P->mu));
    SM_TRY(granula_coupler_set_substeps(cp, P->substeps));
    SM_TRY(granula_coupler_set_porosity(cp, GRANULA_POROSITY_OVERLAP, P->smoothing * h, 0.05));
    if (P->drag) SM_TRY(granula_coupler_set_drag(cp, P->drag));
    if (!P->loose) { /* buoyancy unloads the contacts a little: let the column and the fluid settle */
      const double rest = P->rest_T > 0 ? P->rest_T : 0.3;
      int64_t nex = (int64_t)ceil(rest * tau / (P->dt * P->substeps));
      R->rest_T = rest;
      if (!P->rest_csv && !(P->rest_mu > 0 && P->rest_mu_T > 0)) SM_TRY(granula_coupler_step(cp, nex));
      else { /* the same exchanges in pieces, recording the state of the column at rest */
        const double dte = P->dt * P->substeps;
        const int64_t every = (int64_t)fmax(1.0, round(0.25 * tau / dte));
        const int64_t nmu = P->rest_mu > 0 && P->rest_mu_T > 0 ? (int64_t)ceil(P->rest_mu_T * tau / dte) : 0;
        const double rlo[3] = {0, 0, 0}, rhi[3] = {L0, W, hz}, qlo[3] = {0, 0, 0}, qhi[3] = {xmax, W, ztop};
        const double plo[3] = {0.1 * L0, 0, zb + 0.1 * H0}, phi[3] = {0.9 * L0, W, zb + 0.9 * H0};
        const double slo0[3] = {0, 0, zb}, shi0[3] = {L0, W, zb + 0.2 * H0};
        FILE *rf = P->rest_csv ? fopen(P->rest_csv, "w") : NULL;
        if (rf)
          fprintf(rf, "# %s, immersion rest of %.4g T (tau = %.6g s, p0 = %.6g Pa; viscosity %.3g Pa s for the first "
                      "%.4g T): T exch base_mean base_min base_max mass_min mass_max ke_J vrms_m_s n_interior "
                      "sigzz_base settle_m mu (excess and sigma'_zz over p0; base: bottom cell row under the column; "
                      "mass: cells of porosity <= 0.9; settle: fall of the free grains' centre of mass)\n",
                  P->name, rest, tau, R->p0, P->rest_mu, nmu ? P->rest_mu_T : 0.0);
        if (nmu) SM_TRY(granula_grid_set_fluid(grid, P->rho_f, P->rest_mu));
        double z_start = 0, ubuf[2] = {0, 0}, Tbuf[2] = {0, 0};
        int64_t done = 0, nextrec = 0;
        for (;;) {
          if (done == nextrec || done == nex) { /* record */
            double pb0[GRANULA_PORE_COUNT] = {0}, pm0[GRANULA_PORE_COUNT] = {0}, sg[9], ke0, nn, zc, ms;
            SM_TRY(granula_measure_excess_pressure(grid, datum, 0.0, rlo, rhi, 1.0, pb0));
            SM_TRY(granula_measure_excess_pressure(grid, datum, 0.0, qlo, qhi, 0.9, pm0));
            SM_TRY(granula_particles_measure(ps, GRANULA_M_KINETIC_TRANSLATIONAL, &ke0));
            SM_TRY(granula_measure_porosity(ps, plo, phi, &nn, NULL));
            SM_TRY(granula_measure_stress(ps, slo0, shi0, sg));
            SM_TRY(sm_zcm(ps, P->rho_s, &zc, &ms));
            if (done == 0) z_start = zc;
            R->rest_settle = z_start - zc;
            const double Tr = (double)done * dte / tau, ub = pb0[GRANULA_PORE_MEAN] / R->p0;
            if (Tr <= 0.5 * rest + 1e-9) ubuf[0] = ub, Tbuf[0] = Tr; /* the last record of the first half */
            ubuf[1] = ub, Tbuf[1] = Tr;
            if (rf)
              fprintf(rf, "%.6g %lld %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.3g\n", Tr, (long long)done, ub,
                      pb0[GRANULA_PORE_MIN] / R->p0, pb0[GRANULA_PORE_MAX] / R->p0, pm0[GRANULA_PORE_MIN] / R->p0,
                      pm0[GRANULA_PORE_MAX] / R->p0, ke0, sqrt(2 * ke0 / fmax(ms, 1e-300)), nn, sg[8] / R->p0,
                      z_start - zc, done < nmu ? P->rest_mu : P->mu);
            if (P->verbose && (done % (4 * every) == 0 || done == nex))
              fprintf(stderr, "  %s rest: T = %6.2f  base mean %+.4f  max %+.4f  mass [%+.4f, %+.4f]  E_k %.3g J  n %.4f  "
                              "sigma'_zz,base %.3f  settle %.3g m\n",
                      P->name, Tr, ub, pb0[GRANULA_PORE_MAX] / R->p0, pm0[GRANULA_PORE_MIN] / R->p0,
                      pm0[GRANULA_PORE_MAX] / R->p0, ke0, nn, sg[8] / R->p0, z_start - zc);
            nextrec = nextrec < every ? (nextrec ? 2 * nextrec : 1) : nextrec + every; /* 1, 2, 4, ..., then 0.25 T */
            if (nextrec > every && nextrec < 2 * every) nextrec = every;
          }
          if (done >= nex) break;
          int64_t to = nextrec < nex ? nextrec : nex;
          if (nmu && done < nmu && to > nmu) to = nmu;
          SM_TRY(granula_coupler_step(cp, to - done));
          done = to;
          if (nmu && done == nmu) SM_TRY(granula_grid_set_fluid(grid, P->rho_f, P->mu));
        }
        if (rf) fclose(rf);
        if (ubuf[0] > 0 && ubuf[1] > 0 && ubuf[1] < ubuf[0] && Tbuf[1] > Tbuf[0])
          R->rest_efold = (Tbuf[1] - Tbuf[0]) / log(ubuf[0] / ubuf[1]);
      }
    }
  }
  R->wall_prep = sm_now() - t_start;

  /* release */
  SM_TRY(granula_particles_set_material(ps, grain, GRANULA_MAT_DAMPING_NORMAL, 0.0));
  SM_TRY(granula_particles_set_material(ps, grain, GRANULA_MAT_DAMPING_TANGENTIAL, 0.0));
  SM_TRY(granula_particles_set_gravity(ps, g3));
  SM_TRY(granula_particles_wall_remove(ps, w_gate));
  double t0;
  SM_TRY(granula_particles_measure(ps, GRANULA_M_TIME, &t0));
  if (P->csv) {
    csv = fopen(P->csv, "w");
    if (csv)
      fprintf(csv, "# %s: t_s T runout height ke_J base_min base_max base_mean mass_min mass_max sigzz_base "
                   "ex_max ex_min mean_max mean_min int_min int_max overlap (excess pressures and sigma'_zz over p0 = %.6g Pa; "
                   "T = t sqrt(g/H0); ex_*: every exchange of the interval ending here, mean_*: the field averaged over "
                   "it, cells with grains; int_*: this instant, interior cells; overlap: largest / guard; wl_all: the "
                   "free grains' buoyant weight share the water carries, wl_col: that load over the footprint x < L0 "
                   "per area / p0, wl_base: the bottom-row mean excess under the column / p0, all three the means over "
                   "the interval ending here)\n",
              P->name, R->p0);
  }
  const int64_t chunk = (int64_t)fmax(1.0, round(P->T_sample * tau / (P->dt * (double)substeps)));
  double ke_peak = 0, T = 0, xf = L0;
  R->base_max = R->mass_max = -HUGE_VAL, R->base_min = R->mass_min = HUGE_VAL, R->sig_base_max = 0;
  R->ex_max = R->exi_max = R->inti_max = R->avg_max = R->avgi_max = -HUGE_VAL;
  R->ex_min = R->exi_min = R->inti_min = R->avg_min = R->avgi_min = HUGE_VAL;
  R->avgb_min = R->avgb2_min = HUGE_VAL;
  const double nint = P->n_interior > 0 ? P->n_interior : 0.6;
  double iv[4] = {0, 0, 0, 0}; /* the interval just run: every-exchange max / min, interval-mean max / min */
  const int64_t cy = P->cells_y > 0 ? P->cells_y : 1, ncell = nx * cy * nz;
  if (cp) {
    f_ex = malloc(sizeof(double) * (size_t)ncell), f_por = malloc(sizeof(double) * (size_t)ncell);
    f_acc = malloc(sizeof(double) * (size_t)ncell), f_nacc = malloc(sizeof(double) * (size_t)ncell);
    if (!f_ex || !f_por || !f_acc || !f_nacc) goto fail;
  }
  double wv[3] = {0, 0, 0}; /* the interval just run: water-load means wl_all, wl_col, wl_base */
  /* boxes of the water load: everything, and the column's footprint x < L0 (lost grains are out of the box) */
  const double wl_lo[3] = {-1e300, -1e300, -1e300}, wl_hi[3] = {1e300, 1e300, 1e300}, wl_hic[3] = {L0, 1e300, 1e300};
  R->wl_all = R->wl_col = R->wl_base = -HUGE_VAL, R->wl_all_min = HUGE_VAL;
  const double elo[3] = {0, 0, 0}, ehi[3] = {L0, W, hz}, alo[3] = {0, 0, 0}, ahi[3] = {xmax, W, ztop};
  const double slo[3] = {0, 0, zb}, shi[3] = {L0, W, zb + 0.2 * H0};
  enum { SM_NS = 8192 };
  static double ser_T[SM_NS], ser_u[SM_NS], ser_mx[SM_NS], ser_mn[SM_NS];
  int nser = 0;
  for (int sample = 0;; sample++) {
    double sig[9], pb[GRANULA_PORE_COUNT] = {0}, pm[GRANULA_PORE_COUNT] = {0}, pi[GRANULA_PORE_COUNT] = {0}, ke, t,
                   hf = 0, ov;
    SM_TRY(sm_overlap_ratio(ps, P->kn, &ov));
    if (sample == 0) R->ov_max0 = ov;
    R->ov_max = fmax(R->ov_max, ov);
    SM_TRY(granula_measure_stress(ps, slo, shi, sig));
    if (sample == 0) R->sig_base0 = sig[8] / R->p0;
    else if (sig[8] / R->p0 > R->sig_base_max) R->sig_base_max = sig[8] / R->p0;
    if (cp) {
      SM_TRY(granula_measure_excess_pressure(grid, datum, 0.0, elo, ehi, 1.0, pb));
      SM_TRY(granula_measure_excess_pressure(grid, datum, 0.0, alo, ahi, 0.9, pm));
      SM_TRY(granula_measure_excess_pressure(grid, datum, 0.0, alo, ahi, nint, pi));
      if (sample == 0) {
        R->ref0 = fmax(fabs(pm[GRANULA_PORE_MAX]), fabs(pm[GRANULA_PORE_MIN])) / R->p0;
        R->rel_base_mean = pb[GRANULA_PORE_MEAN] / R->p0, R->rel_base_max = pb[GRANULA_PORE_MAX] / R->p0;
        R->rel_mass_max = pm[GRANULA_PORE_MAX] / R->p0, R->rel_mass_min = pm[GRANULA_PORE_MIN] / R->p0;
      }
      if (sample > 0 && pi[GRANULA_PORE_CELLS] > 0) {
        R->inti_max = fmax(R->inti_max, pi[GRANULA_PORE_MAX] / R->p0);
        R->inti_min = fmin(R->inti_min, pi[GRANULA_PORE_MIN] / R->p0);
      }
      if (sample > 0) {
        R->base_max = fmax(R->base_max, pb[GRANULA_PORE_MAX] / R->p0);
        R->base_min = fmin(R->base_min, pb[GRANULA_PORE_MIN] / R->p0);
        R->mass_max = fmax(R->mass_max, pm[GRANULA_PORE_MAX] / R->p0);
        R->mass_min = fmin(R->mass_min, pm[GRANULA_PORE_MIN] / R->p0);
      }
    }
    SM_TRY(granula_particles_measure(ps, GRANULA_M_TIME, &t));
    SM_TRY(granula_particles_measure(ps, GRANULA_M_KINETIC_TRANSLATIONAL, &ke));
    SM_TRY(granula_measure_front(ps, 0, 0.01, &xf));
    SM_TRY(sm_height(ps, 0.0, xf + dhi, dhi, zb, &hf));
    T = (t - t0) / tau;
    ke_peak = fmax(ke_peak, ke);
    if (sample == 0) { /* the state at release (read only) */
      double zc, ms;
      const double plo[3] = {0.1 * L0, 0, zb + 0.1 * H0}, phi[3] = {0.9 * L0, W, zb + 0.9 * H0};
      SM_TRY(sm_zcm(ps, P->rho_s, &zc, &ms));
      SM_TRY(granula_measure_porosity(ps, plo, phi, &R->rel_n, NULL));
      R->rel_ke = ke, R->rel_vrms = sqrt(2 * ke / fmax(ms, 1e-300));
    }
    if (nser < SM_NS)
      ser_T[nser] = T, ser_mx[nser] = pm[GRANULA_PORE_MAX] / R->p0, ser_mn[nser] = pm[GRANULA_PORE_MIN] / R->p0,
      ser_u[nser++] = pb[GRANULA_PORE_MEAN] / R->p0;
    R->runout = (xf - L0) / L0, R->height = hf / L0, R->t_end = t - t0, R->T_end = T; /* so far (kept on failure) */
    if (cp && P->cg <= 1 && sample > 0) { /* the grains' slip against the fluid (read only) */
      double sp, sx, sf, vm;
      SM_TRY(sm_slip(ps, P, &sp, &sx, &sf, &vm));
      if (vm > R->vmax) R->vmax = vm, R->vmaxT = T;
      if (sp > R->slip_p99) R->slip_p99 = sp, R->slip_p99T = T;
      R->slip_max = fmax(R->slip_max, sx), R->slip_frac = fmax(R->slip_frac, sf);
    }
    if (csv)
      fprintf(csv, "%.6g %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.5g %.4g %.5g %.5g %.5g\n",
              t - t0, T, (xf - L0) / L0, hf / L0, ke, pb[GRANULA_PORE_MIN] / R->p0, pb[GRANULA_PORE_MAX] / R->p0,
              pb[GRANULA_PORE_MEAN] / R->p0, pm[GRANULA_PORE_MIN] / R->p0, pm[GRANULA_PORE_MAX] / R->p0, sig[8] / R->p0,
              iv[0], iv[1], iv[2], iv[3], pi[GRANULA_PORE_MIN] / R->p0, pi[GRANULA_PORE_MAX] / R->p0, ov, wv[0], wv[1],
              wv[2]);
    if (P->verbose && sample % 10 == 0)
      fprintf(stderr, "  %s: T = %6.2f  runout %5.2f  height %5.2f  KE/peak %.2e  base excess [%+.3f, %+.3f] p0  "
                      "mass [%+.3f, %+.3f] p0  sigma'_zz,base %.3f p0  wall %.0f s\n",
              P->name, T, (xf - L0) / L0, hf / L0, ke / (ke_peak > 0 ? ke_peak : 1), pb[0] / R->p0, pb[1] / R->p0,
              pm[0] / R->p0, pm[1] / R->p0, sig[8] / R->p0, sm_now() - t_start);
    if ((T >= P->T_min && ke < 1e-2 * ke_peak) || T >= P->T_max) {
      R->runout = (xf - L0) / L0, R->height = hf / L0, R->t_end = t - t0, R->T_end = T;
      break;
    }
    if (cp && sample > 0) {
      double cr;
      SM_TRY(granula_coupler_diagnostics(cp, GRANULA_CDIAG_COURANT, &cr));
      R->cour_max = fmax(R->cour_max, cr);
    }
    if (cp) {
      /* one exchange at a time: the excess field after every fluid step (its extremes) and its mean
       * over the sample interval (the field without the exchange-to-exchange scatter) */
      iv[0] = iv[2] = -HUGE_VAL, iv[1] = iv[3] = HUGE_VAL;
      memset(f_acc, 0, sizeof(double) * (size_t)ncell);
      memset(f_nacc, 0, sizeof(double) * (size_t)ncell);
      double wacc[3] = {0, 0, 0}; /* water load: all-grain share, footprint / p0, footprint weight share */
      for (int64_t e = 0; e < chunk; e++) {
        SM_TRY(granula_coupler_step(cp, 1));
        SM_TRY(granula_excess_pressure_field(grid, datum, 0.0, f_ex));
        SM_TRY(granula_grid_get(grid, GRANULA_G_POROSITY, f_por));
        R->nexch++;
        { /* the load the water carries (read only): all free grains, and those above the footprint */
          double la[GRANULA_LOAD_COUNT], lc[GRANULA_LOAD_COUNT];
          SM_TRY(granula_measure_fluid_load(ps, P->rho_f, wl_lo, wl_hi, la));
          SM_TRY(granula_measure_fluid_load(ps, P->rho_f, wl_lo, wl_hic, lc));
          wacc[0] += la[GRANULA_LOAD_SHARE], wacc[1] += lc[GRANULA_LOAD_FORCE] / (R->p0 * L0 * W);
          wacc[2] += la[GRANULA_LOAD_WEIGHT] > 0 ? lc[GRANULA_LOAD_WEIGHT] / la[GRANULA_LOAD_WEIGHT] : 0;
        }
        double mx = 0, mn = 0, tnow;
        int64_t imx, imn;
        for (int64_t c = 0; c < ncell; c++) f_acc[c] += f_ex[c], f_nacc[c] += f_por[c];
        sm_extremes(f_ex, f_por, ncell, 0.9, &mx, &mn, &imx, &imn);
        if (imx >= 0) iv[0] = fmax(iv[0], mx / R->p0), iv[1] = fmin(iv[1], mn / R->p0);
        if (imx >= 0 && mx / R->p0 > R->ex_max) {
          SM_TRY(granula_particles_measure(ps, GRANULA_M_TIME, &tnow));
          R->ex_max = mx / R->p0, R->at_max[0] = (tnow - t0) / tau, R->at_max[3] = f_por[imx];
          R->at_max[1] = ((double)(imx % nx) + 0.5) * h / L0, R->at_max[2] = ((double)(imx / (nx * cy)) + 0.5) * hz / H0;
        }
        if (imn >= 0 && mn / R->p0 < R->ex_min) {
          SM_TRY(granula_particles_measure(ps, GRANULA_M_TIME, &tnow));
          R->ex_min = mn / R->p0, R->at_min[0] = (tnow - t0) / tau, R->at_min[3] = f_por[imn];
          R->at_min[1] = ((double)(imn % nx) + 0.5) * h / L0, R->at_min[2] = ((double)(imn / (nx * cy)) + 0.5) * hz / H0;
        }
        sm_extremes(f_ex, f_por, ncell, nint, &mx, &mn, &imx, &imn);
        if (imx >= 0) R->exi_max = fmax(R->exi_max, mx / R->p0), R->exi_min = fmin(R->exi_min, mn / R->p0);
      }
      for (int64_t c = 0; c < ncell; c++) f_acc[c] /= (double)chunk, f_nacc[c] /= (double)chunk;
      wv[0] = wacc[0] / (double)chunk, wv[1] = wacc[1] / (double)chunk, wv[2] = 0;
      { /* the base-row mean excess under the column, of the interval-mean field */
        int64_t nb = 0;
        for (int64_t c = 0; c < nx * cy && c < ncell; c++)
          if (((double)(c % nx) + 0.5) * h < L0) wv[2] += f_acc[c], nb++;
        wv[2] = nb ? wv[2] / (double)nb / R->p0 : 0;
      }
      {
        const double Tm = T + P->T_sample; /* the interval ends at T + T_sample */
        if (wv[0] > R->wl_all) R->wl_all = wv[0], R->wl_allT = Tm;
        if (wv[0] < R->wl_all_min) R->wl_all_min = wv[0], R->wl_all_minT = Tm;
        if (wv[1] > R->wl_col) R->wl_col = wv[1], R->wl_colT = Tm, R->wl_colw = wacc[2] / (double)chunk;
        if (wv[2] > R->wl_base) R->wl_base = wv[2], R->wl_baseT = Tm;
        R->wl_diff = fmax(R->wl_diff, fabs(wv[1] - wv[2]));
      }
      double mx = 0, mn = 0;
      int64_t imx, imn;
      sm_extremes(f_acc, f_nacc, ncell, 0.9, &mx, &mn, &imx, &imn);
      if (imx >= 0) iv[2] = mx / R->p0, iv[3] = mn / R->p0;
      if (imx >= 0) R->avg_max = fmax(R->avg_max, mx / R->p0), R->avg_min = fmin(R->avg_min, mn / R->p0);
      for (int64_t c = 0; c < nx * cy * 2 && c < ncell; c++) { /* bottom rows (k = 0, 1), read only */
        if (!(f_nacc[c] <= 0.9)) continue;
        const double u = f_acc[c] / R->p0, Tm = T + P->T_sample; /* the interval ends at T + T_sample */
        if (c < nx * cy && ((double)(c % nx) + 0.5) * h < L0 && u < R->avgb_min) R->avgb_min = u, R->avgb_minT = Tm;
        if (u < R->avgb2_min) R->avgb2_min = u, R->avgb2_minT = Tm;
      }
      sm_extremes(f_acc, f_nacc, ncell, nint, &mx, &mn, &imx, &imn);
      if (imx >= 0) R->avgi_max = fmax(R->avgi_max, mx / R->p0), R->avgi_min = fmin(R->avgi_min, mn / R->p0);
    } else
      SM_TRY(granula_particles_step(ps, chunk));
  }
  if (cp) {
    SM_TRY(granula_coupler_diagnostics(cp, GRANULA_CDIAG_TIMING, R->timing));
    SM_TRY(granula_coupler_diagnostics(cp, GRANULA_CDIAG_RESPONSE_RATIO, &R->resp_ratio));
  }
  double lost;
  SM_TRY(granula_particles_measure(ps, GRANULA_M_LOST, &lost));
  if (lost > 0 && P->verbose) fprintf(stderr, "%s: %.0f grains left the box\n", P->name, lost);
  if (!cp) R->base_max = R->base_min = R->mass_max = R->mass_min = 0;
  if (!cp) R->ex_max = R->ex_min = R->exi_max = R->exi_min = R->inti_max = R->inti_min = 0;
  if (!cp) R->avg_max = R->avg_min = R->avgi_max = R->avgi_min = 0;
  if (R->avgb_min == HUGE_VAL) R->avgb_min = 0;
  if (R->avgb2_min == HUGE_VAL) R->avgb2_min = 0;
  if (R->wl_all == -HUGE_VAL) R->wl_all = R->wl_col = R->wl_base = R->wl_all_min = 0;
  /* running mean of the base-row mean over a window of 0.5 T (the sample-to-sample scatter is a
   * fluctuation of a few exchanges; the thesis shows snapshots of smooth fields) */
  for (int i = 1; i < nser; i++) {
    double sum = 0;
    int cnt = 0;
    for (int j = 1; j < nser; j++)
      if (fabs(ser_T[j] - ser_T[i]) <= 0.25 + 1e-9) sum += ser_u[j], cnt++;
    if (cnt && (i == 1 || sum / cnt > R->base_smooth_max)) R->base_smooth_max = sum / cnt;
    if (cnt && (i == 1 || sum / cnt < R->base_smooth_min)) R->base_smooth_min = sum / cnt;
  }
  { /* the snapshots T = 1, 2, ... (the nearest sample) and the share of instants above 0.04 p0 */
    int over = 0;
    R->snap_max = R->snap_min = 0;
    for (int i = 1; i < nser; i++) {
      if (fmax(fabs(ser_mx[i]), fabs(ser_mn[i])) > 0.04) over++;
      double k = round(ser_T[i]);
      if (k >= 1 && fabs(ser_T[i] - k) <= 0.5 * P->T_sample / 1.0 + 1e-9 &&
          (i + 1 >= nser || fabs(ser_T[i + 1] - k) > fabs(ser_T[i] - k)) && (fabs(ser_T[i - 1] - k) >= fabs(ser_T[i] - k)))
        R->snap_max = fmax(R->snap_max, ser_mx[i]), R->snap_min = fmin(R->snap_min, ser_mn[i]);
    }
    R->frac_over = nser > 1 ? (double)over / (nser - 1) : 0;
  }
  R->ok = 1;
  rc = 0;
fail:
  R->wall = sm_now() - t_start;
  R->cpu = (double)clock() / CLOCKS_PER_SEC;
  if (csv) fclose(csv);
  free(pos), free(rad), free(fix), free(mats), free(ids);
  free(f_ex), free(f_por), free(f_acc), free(f_nacc);
  granula_coupler_destroy(cp);
  granula_grid_destroy(grid);
  granula_psd_destroy(psd);
  granula_psd_destroy(psd_small);
  granula_psd_destroy(psd_floor);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  return rc;
}

/* Concatenate the two per-run data files a and b into <out>/<name>.csv as
 * two gnuplot blocks (separated by two blank lines); a missing input gives
 * an empty block. */
static inline void sm_join_blocks(const char *name, const char *a, const char *b) {
  char pc[512];
  FILE *out = fopen(vr_csv_path(pc, sizeof pc, name), "w");
  const char *src[2] = {a, b};
  for (int k = 0; k < 2 && out; k++) {
    FILE *in = fopen(src[k], "r");
    int ch;
    if (in) {
      while ((ch = fgetc(in)) != EOF) fputc(ch, out);
      fclose(in);
    }
    fputs("\n\n", out);
  }
  if (out) fclose(out);
}

#endif
