/* submerged_slide.c -- a large coarse-grained slide under water (Zhao thesis
 * Ch. 7.6, Appendix C LS1 loose / LS2 dense): the loose column rides on its
 * pore water and runs out far, the dense one sucks water in and slumps.
 *
 *   1. a rough floor of fixed parcels, a frictionless back wall (x = 0) and
 *      a gate (x = L0); y periodic (a plane-strain slice 3 parcels wide);
 *   2. parcels D uniform in [1.8, 3.8] m, each one standing for alpha^3
 *      grains of D/alpha (GRANULA_MAT_CG_FACTOR = alpha = 100: their drag at
 *      their own Reynolds number, Eq. 7.18) in a column H0 = 3 L0:
 *      loose (n = 0.49): inserted at 0.8 of their radii and inflated to full
 *        size between the walls, a lid and the floor without gravity, so
 *        that hardly any contact carries load (the thesis's generated prism);
 *      dense (n ~ 0.35): that prism made 1.45 H0 tall, deposited under the
 *        buoyant weight with zero friction (as the dense triaxial samples,
 *        Ch. 4.3.1.1), trimmed to H0, friction restored;
 *   3. water in a grid with an open top, slip end walls and a no-slip floor,
 *      hydrostatic at the start, coupled to the parcels (Ch. 7.1); the dense
 *      column first rests 10 T in the water, so that the excess pressure of
 *      its consolidation drains and it is released at rest as the thesis's
 *      (Fig. 7-38; docs/submerged.md "At rest at release");
 *   4. gate removed (loose: gravity switched on at the same moment); every
 *      0.25 T, T = t (g/H0)^(1/2), the runout (L_f - L0)/L0 (front at the
 *      99 %/1 % mass split, Ch. 5.1), the deposit height H_f/L0 (contact
 *      points, Ch. 5.3.1) and the excess pore pressure u_e = p - p_hydrostatic
 *      in the bottom row of cells under the initial column, over
 *      p0 = (1 - n)(rho_s - rho_f) g H0 (Ch. 7.5.4, 7.6.2.4), go to a CSV file.
 *
 * Parameters: those validated by tests/validate/submerged_ls.c (set-up in
 * tests/validate/submerged_common.h, rows in docs/validation.md), copied
 * here.  As there, against Appendix C: K_n four times the thesis's (at
 * 3e7 N/m the static overlaps at the base of the 150 m column reach the
 * particle engine's guard of half a radius), a DEM step of 1e-3 s instead
 * of 1e-5 s (lambda = 0.12 of the contact time, Eq. 4.1; the thesis's step
 * was set by its explicit drag, granula integrates the drag exactly) and a
 * fluid step of 2 DEM steps (thesis: 1e-3 s = 100 DEM steps), slice 11.4 m
 * instead of 30 m.  g = 9.81, mu = 0.1 Pa s, rho_s = 2650, rho_f = 1000.
 *
 * Size: L0 = 50 m is the validated column (~3400 / 4600 parcels, 2-3 / ~11
 * CPU minutes).  The default L0 = 25 m keeps the parcels, so it keeps
 * the groups of Ch. 7.3 (Eq. 7.1): a = 3, [rho] = 2.65, n, theta, beta,
 * eta and Re (Eq. 7.4: set by the real grains d = D10/alpha, g and mu); with
 * K_n scaled as L0 also [eps] = p0 D10/K_n (Eq. 7.5), so the overlaps stay
 * the same share of a radius, and with dt as (50 m/L0)^(1/2) lambda too.
 * Only [S] = H0/D10 falls, 83 -> 42: the thesis's mobility grows with [S]
 * (Fig. 7-8), so expect shorter runouts, and drainage is a little faster
 * (consolidation time H0^2/c_v in T, Eqs. 7.10-7.14, scales as L0^(1/2)).
 * The cost per T scales as L0^3 (parcels x steps).  One thread.
 *
 * Usage: submerged_slide [loose|dense [L0_in_m (15..100, default 25) [csv]]]
 *        csv default: submerged_slide_loose.csv / submerged_slide_dense.csv
 * Build: cc submerged_slide.c $(pkg-config --cflags --libs granula) -lm
 */
#include <granula.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define CHECK(call)                                                                       \
  do {                                                                                    \
    int st_ = (call);                                                                     \
    if (st_ != GRANULA_OK) {                                                              \
      char m_[512];                                                                       \
      granula_ctx_last_error(ctx, m_, sizeof m_);                                         \
      fprintf(stderr, "%s: %s (%s)\n", #call, granula_status_name(st_), m_);              \
      exit(EXIT_FAILURE);                                                                 \
    }                                                                                     \
  } while (0)

/* ---- parameters of tests/validate/submerged_ls.c (ls_params) and submerged_common.h ---- */
static const double DMIN = 1.8, DMAX = 3.8;               /* parcel diameters (uniform), m */
static const double RHO_S = 2650, RHO_F = 1000, MU = 0.1, CG = 100, G = 9.81;
static const double KN_50 = 1.2e8, DT_50 = 1e-3;          /* K_n (K_s = 0.9 K_n) and DEM step at L0 = 50 m */
static const double TAN_PHI = 0.57735026918962576, BETA = 1, ETA = 0.1; /* tan 30 deg; rolling (Eqs. 3.5-3.6) */
static const int SUBSTEPS = 2;                             /* DEM steps per fluid step */
static const double ASPECT = 3, N_LOOSE = 0.49, DEPTH = 1.4, XMAX = 14; /* H0/L0; water depth / H0; box / L0 */
static const double REST_T = 10, T_MIN = 8, T_MAX = 30, T_SAMPLE = 0.25; /* in T = t (g/H0)^(1/2) */
static const int64_t SEED = 7;

static void *xmalloc(size_t bytes) {
  void *p = malloc(bytes ? bytes : 1);
  if (!p) {
    fprintf(stderr, "out of memory\n");
    exit(EXIT_FAILURE);
  }
  return p;
}

/* friction and rolling resistance of the grains on (1) or off (0) */
static void set_friction(granula_ctx *ctx, granula_particles *ps, int grain, int on) {
  CHECK(granula_particles_set_material(ps, grain, GRANULA_MAT_FRICTION, on ? TAN_PHI : 0.0));
  CHECK(granula_particles_set_material(ps, grain, GRANULA_MAT_ROLLING_BETA, on ? BETA : 0.0));
  CHECK(granula_particles_set_material(ps, grain, GRANULA_MAT_ROLLING_ETA, on ? ETA : 0.0));
}

/* Radii of the free grains times f (f > 0), or, with f = 0, the free grains whose top is above
 * z_cut removed (the trim to H0). */
static void edit_free(granula_ctx *ctx, granula_particles *ps, double f, double z_cut) {
  int64_t n, nrem = 0;
  CHECK(granula_particles_count(ps, &n));
  double *x = xmalloc(3 * (size_t)n * sizeof *x), *r = xmalloc((size_t)n * sizeof *r);
  double *fix = xmalloc((size_t)n * sizeof *fix);
  int64_t *ids = xmalloc((size_t)n * sizeof *ids);
  CHECK(granula_particles_get(ps, GRANULA_P_POSITION, 0, n, x));
  CHECK(granula_particles_get(ps, GRANULA_P_RADIUS, 0, n, r));
  CHECK(granula_particles_get(ps, GRANULA_P_FIXED, 0, n, fix));
  CHECK(granula_particles_get_ids(ps, 0, n, ids));
  for (int64_t i = 0; i < n; i++) {
    if (fix[i] != 0) continue; /* the floor */
    if (f > 0) r[i] *= f;
    else if (x[3 * i + 2] + r[i] > z_cut) ids[nrem++] = ids[i];
  }
  if (f > 0) CHECK(granula_particles_set(ps, GRANULA_P_RADIUS, 0, n, r));
  else CHECK(granula_particles_remove(ps, (size_t)nrem, ids));
  free(x), free(r), free(fix), free(ids);
}

/* deposit height above zb: the highest particle-particle contact point over [0, x1) (Ch. 5.3.1) */
static double deposit_height(granula_ctx *ctx, granula_particles *ps, double x1, double zb) {
  enum { NB = 512 };
  double hb[NB], hmax = 0;
  size_t nb = (size_t)ceil(x1 / DMAX);
  nb = nb < 1 ? 1 : nb > NB ? NB : nb;
  CHECK(granula_measure_profile(ps, 0, 2, 0.0, x1, nb, hb));
  for (size_t b = 0; b < nb; b++)
    if (hb[b] == hb[b] && hb[b] - zb > hmax) hmax = hb[b] - zb; /* NaN: no contact in the bin */
  return hmax;
}

int main(int argc, char **argv) {
  const char *mode = argc > 1 ? argv[1] : "loose";
  const int loose = !strcmp(mode, "loose");
  const double L0 = argc > 2 ? atof(argv[2]) : 25.0;
  char csv_default[64];
  snprintf(csv_default, sizeof csv_default, "submerged_slide_%s.csv", loose ? "loose" : "dense");
  const char *csv = argc > 3 ? argv[3] : csv_default;
  if ((!loose && strcmp(mode, "dense")) || !(L0 >= 15 && L0 <= 100)) {
    fprintf(stderr, "usage: %s [loose|dense [L0 in m (15..100) [csv]]]\n", argv[0]);
    return EXIT_FAILURE;
  }
  const char *name = loose ? "LS1 loose" : "LS2 dense";
  const double s = L0 / 50, KN = KN_50 * s, DT = DT_50 / sqrt(s), DT_PREP = 2 * DT; /* see the header */
  const double H0 = ASPECT * L0, tau = sqrt(H0 / G), W = 3 * DMAX, h = W; /* cubic cells h = W */
  const int64_t nx = (int64_t)ceil(XMAX * L0 / h), nz = (int64_t)ceil(DEPTH * H0 / h);
  const double xmax = (double)nx * h, ztop = (double)nz * h;
  const clock_t cpu0 = clock();
  setvbuf(stdout, NULL, _IOLBF, 0); /* progress lines appear as they come, also through a pipe */
  granula_ctx *ctx;
  if (granula_ctx_create(NULL, NULL, &ctx)) return EXIT_FAILURE;
  CHECK(granula_ctx_set_threads(ctx, 1));

  /* 1. box, contact law (Table 4-1 with the K_n above), walls, rough floor */
  granula_particles *ps;
  CHECK(granula_particles_create(ctx, &ps));
  const double blo[3] = {-0.2 * L0, 0, -0.2 * L0}, bhi[3] = {xmax, W, fmax(ztop, 2.4 * H0) + 2 * DMAX};
  const int per[3] = {0, 1, 0};
  const double g0[3] = {0, 0, 0}, g3[3] = {0, 0, -G};
  CHECK(granula_particles_set_box(ps, blo, bhi, per));
  CHECK(granula_particles_set_timestep(ps, DT_PREP));
  int grain, smooth, wall, gate, lid;
  CHECK(granula_particles_add_material(ps, &grain));
  CHECK(granula_particles_add_material(ps, &smooth)); /* the walls: frictionless */
  const int mats[2] = {grain, smooth};
  for (int k = 0; k < 2; k++) {
    CHECK(granula_particles_set_material(ps, mats[k], GRANULA_MAT_DENSITY, RHO_S));
    CHECK(granula_particles_set_material(ps, mats[k], GRANULA_MAT_KN, KN));
    CHECK(granula_particles_set_material(ps, mats[k], GRANULA_MAT_KS, 0.9 * KN));
    set_friction(ctx, ps, mats[k], k == 0);
  }
  CHECK(granula_particles_set_material(ps, grain, GRANULA_MAT_CG_FACTOR, CG));
  const double o[3] = {0, 0, 0}, ez[3] = {0, 0, 1}, ex[3] = {1, 0, 0}, pg[3] = {L0, 0, 0}, mx[3] = {-1, 0, 0};
  CHECK(granula_particles_add_wall(ps, o, ez, smooth, &wall));
  CHECK(granula_particles_add_wall(ps, o, ex, smooth, &wall));
  CHECK(granula_particles_add_wall(ps, pg, mx, smooth, &gate));
  /* floor parcels from the top 15 % of the range (no small parcel wedges into it), in two pieces so
   * that none straddles the gate; all of it exists before the water does */
  granula_psd *psd, *psd_small, *psd_floor;
  CHECK(granula_psd_create_uniform(ctx, DMIN, DMAX, SEED, &psd));
  CHECK(granula_psd_create_uniform(ctx, 0.8 * DMIN, 0.8 * DMAX, SEED, &psd_small));
  CHECK(granula_psd_create_uniform(ctx, 0.85 * DMAX, DMAX, SEED + 2, &psd_floor));
  const double f0[2] = {0, 0}, f1[2] = {L0, W}, f2[2] = {L0, 0}, f3[2] = {xmax, W};
  const int fper[2] = {0, 1};
  int64_t nfl, nf2;
  CHECK(granula_scene_add_floor(ps, psd_floor, f0, f1, fper, 0.0, grain, NULL, &nfl));
  CHECK(granula_scene_add_floor(ps, psd_floor, f2, f3, fper, 0.0, grain, NULL, &nf2));
  nfl += nf2;
  double *r = xmalloc((size_t)nfl * sizeof *r), zb = 0;
  CHECK(granula_particles_get(ps, GRANULA_P_RADIUS, 0, nfl, r));
  for (int64_t i = 0; i < nfl; i++) zb += 2 * r[i] / (double)nfl; /* mean top of the floor */
  free(r);

  /* 2. the loose prism (Ch. 7.6 (i)): random insertion at 0.8 of the radii, then 20 inflation steps
   * without gravity, a little contact damping during this preparation only */
  if (!loose) set_friction(ctx, ps, grain, 0); /* dense: deposited frictionless */
  CHECK(granula_particles_set_material(ps, grain, GRANULA_MAT_DAMPING_NORMAL, 0.3));
  CHECK(granula_particles_set_material(ps, grain, GRANULA_MAT_DAMPING_TANGENTIAL, 0.3));
  const double Hp = loose ? H0 : 1.45 * H0; /* dense: 1.45 H0 of loose prism compacts to ~H0 */
  double vmean;
  CHECK(granula_psd_mean_volume(psd, &vmean));
  const size_t N = (size_t)((1 - N_LOOSE) * L0 * Hp * W / vmean);
  double *pos = xmalloc(3 * N * sizeof *pos), *rad = xmalloc(N * sizeof *rad);
  int *mat = xmalloc(N * sizeof *mat);
  size_t placed;
  const double clo[3] = {0, 0, zb}, chi[3] = {L0, W, zb + Hp}, pl[3] = {0, 0, zb + Hp}, mz[3] = {0, 0, -1};
  CHECK(granula_pack_random(psd_small, SEED + 1, clo, chi, per, N, 2000, 0.0, pos, rad, &placed, NULL));
  for (size_t i = 0; i < placed; i++) mat[i] = grain;
  CHECK(granula_particles_add(ps, placed, pos, NULL, rad, mat, NULL));
  CHECK(granula_particles_add_wall(ps, pl, mz, smooth, &lid));
  CHECK(granula_particles_set_gravity(ps, g0));
  const int64_t relax = (int64_t)ceil(3.0 * sqrt(RHO_S * vmean / KN) / DT_PREP); /* ~3 contact times */
  for (int k = 1; k <= 25; k++) {
    if (k <= 20) edit_free(ctx, ps, (0.8 + 0.01 * k) / (0.8 + 0.01 * (k - 1)), 0); /* 0.8 -> 1 */
    CHECK(granula_particles_step(ps, 10 * relax));
  }
  int64_t np;
  CHECK(granula_particles_count(ps, &np));
  double *zero = xmalloc(3 * (size_t)np * sizeof *zero);
  memset(zero, 0, 3 * (size_t)np * sizeof *zero);
  CHECK(granula_particles_set(ps, GRANULA_P_VELOCITY, 0, np, zero)); /* at rest, lid off */
  CHECK(granula_particles_set(ps, GRANULA_P_OMEGA, 0, np, zero));
  CHECK(granula_particles_wall_remove(ps, lid));
  const int64_t check = (int64_t)fmax(1.0, round(0.05 * tau / DT_PREP));
  if (!loose) {
    /* dense (Ch. 7.6 (ii)): the prism settles under its buoyant weight, ramped up as (k/8)^2 over
     * 12 tau (a free fall onto the base would overlap these soft contacts beyond the guard) */
    const double gb = -G * (RHO_S - RHO_F) / RHO_S, M = RHO_S * (1 - N_LOOSE) * L0 * Hp * W;
    for (int k = 1; k <= 8; k++) {
      const double gk[3] = {0, 0, gb * k * k / 64.0};
      CHECK(granula_particles_set_gravity(ps, gk));
      CHECK(granula_particles_step(ps, (int64_t)ceil(1.5 * tau / DT_PREP)));
    }
    CHECK(granula_scene_deposit(ps, 1e-5 * M * G * H0, 8 * tau, check, NULL, NULL, NULL, NULL));
    edit_free(ctx, ps, 0, zb + H0); /* trim to H0, re-settle, friction back, settle again */
    CHECK(granula_scene_deposit(ps, 1e-5 * M * G * H0, 2 * tau, check, NULL, NULL, NULL, NULL));
    set_friction(ctx, ps, grain, 1);
    CHECK(granula_scene_deposit(ps, 1e-5 * M * G * H0, 1 * tau, check, NULL, NULL, NULL, NULL));
    CHECK(granula_particles_set_gravity(ps, g3)); /* full weight: the water carries the buoyancy */
  }
  CHECK(granula_particles_set_timestep(ps, DT));
  double n0;
  const double ilo[3] = {0.1 * L0, 0, zb + 0.1 * H0}, ihi[3] = {0.9 * L0, W, zb + 0.9 * H0};
  CHECK(granula_measure_porosity(ps, ilo, ihi, &n0, NULL));
  CHECK(granula_particles_count(ps, &np));
  const double p0 = (1 - n0) * (RHO_S - RHO_F) * G * H0; /* Ch. 7.5.4 */
  printf("%s: L0 = %.1f m, H0 = %.0f m, %lld parcels, porosity %.3f, p0 = %.4g Pa, [S] = %.0f, "
         "[eps] = %.3f (Eq. 7.5), K_n = %.3g N/m, dt = %.3g s, tau = %.3g s\n",
         name, L0, H0, (long long)(np - nfl), n0, p0, H0 / DMIN, p0 * DMIN / KN, KN, DT, tau);

  /* 3. water: grid (open top, slip ends, no-slip floor, y periodic), hydrostatic start, coupler */
  granula_grid *grid;
  const int64_t nc[3] = {nx, 1, nz};
  const double glo[3] = {0, 0, 0}, ghi[3] = {xmax, W, ztop};
  CHECK(granula_grid_create(ctx, nc, glo, ghi, &grid));
  CHECK(granula_grid_set_fluid(grid, RHO_F, MU));
  CHECK(granula_grid_set_gravity(grid, g3));
  CHECK(granula_grid_set_bc(grid, 0, GRANULA_BC_SLIP, NULL));
  CHECK(granula_grid_set_bc(grid, 1, GRANULA_BC_SLIP, NULL));
  CHECK(granula_grid_set_bc(grid, 2, GRANULA_BC_PERIODIC, NULL));
  CHECK(granula_grid_set_bc(grid, 3, GRANULA_BC_PERIODIC, NULL));
  CHECK(granula_grid_set_bc(grid, 4, GRANULA_BC_NOSLIP, g0));
  CHECK(granula_grid_set_bc(grid, 5, GRANULA_BC_PRESSURE, g0));
  double *p = xmalloc((size_t)(nx * nz) * sizeof *p);
  for (int64_t c = 0; c < nx * nz; c++) p[c] = RHO_F * G * (ztop - ((double)(c / nx) + 0.5) * h);
  CHECK(granula_grid_set(grid, GRANULA_G_PRESSURE, p));
  granula_coupler *cp;
  CHECK(granula_coupler_create(ctx, ps, grid, &cp));
  CHECK(granula_coupler_set_periodic(cp, per));
  CHECK(granula_coupler_set_fluid(cp, RHO_F, MU));
  CHECK(granula_coupler_set_substeps(cp, SUBSTEPS));
  CHECK(granula_coupler_set_porosity(cp, GRANULA_POROSITY_OVERLAP, 0.5 * h, 0.05)); /* parcels ~ cells */
  const double datum[3] = {0, 0, ztop}, elo[3] = {0, 0, 0}, ehi[3] = {L0, W, h}; /* base row under the column */
  const int64_t per_T = (int64_t)llround(tau / (DT * SUBSTEPS)); /* exchanges per T */
  double u[GRANULA_PORE_COUNT];
  if (!loose) /* the immersed column consolidates; its excess drains (e-folding ~2-3 T) */
    for (int k = 1; k <= (int)REST_T; k++) {
      CHECK(granula_coupler_step(cp, per_T));
      CHECK(granula_measure_excess_pressure(grid, datum, 0.0, elo, ehi, 1.0, u));
      if (k == 1 || k % 3 == 0 || k == (int)REST_T)
        printf("  rest T = %4.1f: base-row u_e/p0 mean %+.4f, max %+.4f\n", (double)k,
               u[GRANULA_PORE_MEAN] / p0, u[GRANULA_PORE_MAX] / p0);
    }

  /* 4. release: undamped contacts, gravity (loose), gate removed; sample every 0.25 T */
  CHECK(granula_particles_set_material(ps, grain, GRANULA_MAT_DAMPING_NORMAL, 0.0));
  CHECK(granula_particles_set_material(ps, grain, GRANULA_MAT_DAMPING_TANGENTIAL, 0.0));
  CHECK(granula_particles_set_gravity(ps, g3));
  CHECK(granula_particles_wall_remove(ps, gate));
  FILE *out = fopen(csv, "w");
  if (!out) {
    perror(csv);
    return EXIT_FAILURE;
  }
  fprintf(out, "t_s,T,runout,height,ue_base_mean,ue_base_min,ue_base_max,ke_J\n");
  printf("    T  (L_f-L0)/L0  H_f/L0   base-row u_e/p0: mean     min      max   E_k/peak\n");
  const int64_t chunk = (int64_t)llround(T_SAMPLE * (double)per_T);
  double t0, T = 0, runout = 0, height = 0, ke_peak = 0, umax = -HUGE_VAL, umin = HUGE_VAL;
  CHECK(granula_particles_measure(ps, GRANULA_M_TIME, &t0));
  for (int sample = 0;; sample++) {
    double t, ke, xf;
    CHECK(granula_particles_measure(ps, GRANULA_M_TIME, &t));
    CHECK(granula_particles_measure(ps, GRANULA_M_KINETIC_TRANSLATIONAL, &ke));
    CHECK(granula_measure_front(ps, 0, 0.01, &xf));
    CHECK(granula_measure_excess_pressure(grid, datum, 0.0, elo, ehi, 1.0, u));
    T = (t - t0) / tau, runout = (xf - L0) / L0, height = deposit_height(ctx, ps, xf + DMAX, zb) / L0;
    ke_peak = fmax(ke_peak, ke);
    if (sample > 0) /* the extremes after release, at the samples (as the validation's rows) */
      umax = fmax(umax, u[GRANULA_PORE_MAX] / p0), umin = fmin(umin, u[GRANULA_PORE_MIN] / p0);
    fprintf(out, "%.6g,%.4f,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g\n", t - t0, T, runout, height, u[GRANULA_PORE_MEAN] / p0,
            u[GRANULA_PORE_MIN] / p0, u[GRANULA_PORE_MAX] / p0, ke);
    const int done = (T >= T_MIN && ke < 1e-2 * ke_peak) || T >= T_MAX - 1e-9; /* at rest, or time's up */
    if (sample % 4 == 0 || done)
      printf("  %5.2f  %8.3f   %6.3f   %20.4f %+8.4f %+8.4f   %.2e\n", T, runout, height, u[GRANULA_PORE_MEAN] / p0,
             u[GRANULA_PORE_MIN] / p0, u[GRANULA_PORE_MAX] / p0, ke / (ke_peak > 0 ? ke_peak : 1));
    if (done) break;
    CHECK(granula_coupler_step(cp, chunk));
  }
  fclose(out);

  /* 5. the result beside the thesis's statements (Ch. 7.6.2-7.6.3, Figs. 7-27, 7-31, 7-37) */
  printf("%s: stopped at T = %.2f; runout (L_f-L0)/L0 = %.2f, deposit height H_f/L0 = %.2f,\n"
         "  base-row u_e/p0 extremes after release: max %+.3f, min %+.3f  (CPU %.0f s; series in %s)\n",
         name, T, runout, height, umax, umin, (double)(clock() - cpu0) / CLOCKS_PER_SEC, csv);
  if (loose)
    printf("  thesis LS1: positive excess up to about +0.35 p0, a long runout; here %s\n",
           umax > 0 && umax > -umin ? "positive excess dominates, as there" : "NOT positive-dominated");
  else
    printf("  thesis LS2: negative excess (suction) down to about -0.60 p0, a slump; here %s\n",
           umin < 0 && -umin > umax ? "suction dominates, as there" : "NOT suction-dominated");
  free(pos), free(rad), free(mat), free(zero), free(p);
  CHECK(granula_coupler_destroy(cp));
  CHECK(granula_grid_destroy(grid));
  CHECK(granula_psd_destroy(psd));
  CHECK(granula_psd_destroy(psd_small));
  CHECK(granula_psd_destroy(psd_floor));
  CHECK(granula_particles_destroy(ps));
  int st = granula_ctx_destroy(ctx);
  if (st != GRANULA_OK) fprintf(stderr, "granula_ctx_destroy: %s\n", granula_status_name(st));
  return st == GRANULA_OK ? EXIT_SUCCESS : EXIT_FAILURE;
}
