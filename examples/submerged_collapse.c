/* submerged_collapse.c -- a granular column collapsing under water (Zhao
 * thesis Ch. 7.4-7.5, Appendix C SS1/SS2), with the excess pore pressure
 * at its base.
 *
 *   1. a rough floor of fixed grains; a dense column of the thesis's sand
 *      (D10 = 2 mm) deposited between a back wall and a gate, trimmed to
 *      H0 = a L0; y periodic (a plane-strain slice);
 *   2. water (0.01 Pa s at the thesis's g = 981 m/s^2: Re = 85, Eq. 7.4)
 *      in a grid with an open top, slip side walls and a no-slip floor,
 *      coupled to the grains (drag, buoyancy, porosity);
 *   3. gate removed; the runout (L - L0)/L0, the deposit height and the
 *      excess pore pressure u_e = p - p_hydrostatic in the bottom row of
 *      cells under the column, over p0 = (1 - n)(rho_s - rho_f) g H0, are
 *      printed as the column spreads, and optionally written as CSV (one
 *      row per printed line: T, runout, height, mean and max u_e/p0).
 *
 * Usage: submerged_collapse [a [L0_in_m [out.csv]]]
 *        (defaults 2.0, 0.0216: ~800 grains; no CSV)
 * Build: cc submerged_collapse.c $(pkg-config --cflags --libs granula) -lm
 */
#include <granula.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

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

int main(int argc, char **argv) {
  const double a = argc > 1 ? atof(argv[1]) : 2.0, L0 = argc > 2 ? atof(argv[2]) : 0.0216;
  if (!(a > 0.3 && a < 10) || !(L0 > 0.005 && L0 < 0.2)) {
    fprintf(stderr, "usage: %s [a (0.3..10) [L0 in m (0.005..0.2) [out.csv]]]\n", argv[0]);
    return EXIT_FAILURE;
  }
  FILE *csv = argc > 3 ? fopen(argv[3], "w") : NULL;
  if (argc > 3 && !csv) {
    perror(argv[3]);
    return EXIT_FAILURE;
  }
  if (csv) fprintf(csv, "T,runout,height,ue_mean_p0,ue_max_p0\n");
  const double PI = 3.14159265358979323846, G = 981, RHO_S = 2650, RHO_F = 1000, MU = 0.01, DT = 1e-7;
  const double H0 = a * L0, W = 3 * 3.6e-3, h = W; /* slice of 3 largest grains; cubic cells h = W */
  const double xmax = h * ceil(6 * L0 / h), ztop = h * ceil(1.3 * H0 / h), tau = sqrt(H0 / G);
  granula_ctx *ctx;
  if (granula_ctx_create(NULL, NULL, &ctx)) return EXIT_FAILURE;

  /* grains: the thesis's contact law (Table 4-1) */
  granula_particles *ps;
  CHECK(granula_particles_create(ctx, &ps));
  const double blo[3] = {-0.01, 0, -0.01}, bhi[3] = {xmax, W, 2.2 * H0}, g3[3] = {0, 0, -G};
  const int per[3] = {0, 1, 0};
  CHECK(granula_particles_set_box(ps, blo, bhi, per));
  CHECK(granula_particles_set_gravity(ps, g3));
  CHECK(granula_particles_set_timestep(ps, 2.5e-7)); /* the damped preparation */
  int sand, smooth, wall;
  CHECK(granula_particles_add_material(ps, &sand));
  CHECK(granula_particles_add_material(ps, &smooth));
  const int mats[2] = {sand, smooth};
  for (int k = 0; k < 2; k++) {
    CHECK(granula_particles_set_material(ps, mats[k], GRANULA_MAT_DENSITY, RHO_S));
    CHECK(granula_particles_set_material(ps, mats[k], GRANULA_MAT_KN, 3e7));
    CHECK(granula_particles_set_material(ps, mats[k], GRANULA_MAT_KS, 2.7e7));
    CHECK(granula_particles_set_material(ps, mats[k], GRANULA_MAT_FRICTION, k ? 0.0 : tan(30 * PI / 180)));
    CHECK(granula_particles_set_material(ps, mats[k], GRANULA_MAT_ROLLING_BETA, k ? 0.0 : 1.0));
    CHECK(granula_particles_set_material(ps, mats[k], GRANULA_MAT_ROLLING_ETA, k ? 0.0 : 0.1));
  }
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.3));
  const double o[3] = {0, 0, 0}, ez[3] = {0, 0, 1}, ex[3] = {1, 0, 0}, pg[3] = {L0, 0, 0}, mx[3] = {-1, 0, 0};
  int gate;
  CHECK(granula_particles_add_wall(ps, o, ez, smooth, &wall));
  CHECK(granula_particles_add_wall(ps, o, ex, smooth, &wall));
  CHECK(granula_particles_add_wall(ps, pg, mx, smooth, &gate));

  /* 1. floor (large grains, two pieces so none straddles the gate) and the column */
  granula_psd *sandpsd, *floorpsd;
  const double D[5] = {1.8e-3, 2.0e-3, 2.4e-3, 3.0e-3, 3.6e-3}, P[5] = {0, 10, 50, 85, 100}; /* Fig. 4-1 */
  CHECK(granula_psd_create_table(ctx, 5, D, P, GRANULA_PSD_BY_MASS, 1, &sandpsd));
  CHECK(granula_psd_create_uniform(ctx, 3.1e-3, 3.6e-3, 2, &floorpsd));
  const double f0[2] = {0, 0}, f1[2] = {L0, W}, f2lo[2] = {L0, 0}, f2[2] = {xmax, W};
  const int fper[2] = {0, 1};
  CHECK(granula_scene_add_floor(ps, floorpsd, f0, f1, fper, 0, sand, NULL, NULL));
  CHECK(granula_scene_add_floor(ps, floorpsd, f2lo, f2, fper, 0, sand, NULL, NULL));
  const double zb = 3.35e-3; /* mean top of the floor grains */
  double vmean;
  CHECK(granula_psd_mean_volume(sandpsd, &vmean));
  size_t n = (size_t)(0.62 * L0 * H0 * W / vmean), placed;
  double *pos = malloc(3 * n * sizeof *pos), *rad = malloc(n * sizeof *rad);
  int *mat = malloc(n * sizeof *mat);
  if (!pos || !rad || !mat) return EXIT_FAILURE;
  const double clo[3] = {0, 0, zb}, chi[3] = {L0, W, zb + 2 * H0};
  CHECK(granula_pack_random(sandpsd, 3, clo, chi, per, n, 200, 0, pos, rad, &placed, NULL));
  for (size_t i = 0; i < placed; i++) mat[i] = sand;
  CHECK(granula_particles_add(ps, placed, pos, NULL, rad, mat, NULL));
  const double M = RHO_S * vmean * (double)placed;
  CHECK(granula_scene_deposit(ps, 1e-5 * M * G * H0, 6 * tau, 1000, NULL, NULL, NULL, NULL));
  /* trim to H0 */
  int64_t np, nrem = 0;
  CHECK(granula_particles_count(ps, &np));
  double *x = realloc(pos, 3 * (size_t)np * sizeof *x), *r = realloc(rad, (size_t)np * sizeof *r);
  double *fixed = malloc((size_t)np * sizeof *fixed);
  int64_t *ids = malloc((size_t)np * sizeof *ids);
  if (!x || !r || !fixed || !ids) return EXIT_FAILURE;
  CHECK(granula_particles_get(ps, GRANULA_P_POSITION, 0, np, x));
  CHECK(granula_particles_get(ps, GRANULA_P_RADIUS, 0, np, r));
  CHECK(granula_particles_get(ps, GRANULA_P_FIXED, 0, np, fixed));
  CHECK(granula_particles_get_ids(ps, 0, np, ids));
  for (int64_t i = 0; i < np; i++)
    if (!fixed[i] && x[3 * i + 2] + r[i] - zb > H0) ids[nrem++] = ids[i];
  CHECK(granula_particles_remove(ps, (size_t)nrem, ids));
  CHECK(granula_scene_deposit(ps, 1e-5 * M * G * H0, 1.5 * tau, 1000, NULL, NULL, NULL, NULL));
  CHECK(granula_particles_set_timestep(ps, DT));
  double n0;
  const double ilo[3] = {0.1 * L0, 0, zb + 0.1 * H0}, ihi[3] = {0.9 * L0, W, zb + 0.9 * H0};
  CHECK(granula_measure_porosity(ps, ilo, ihi, &n0, NULL));
  const double p0 = (1 - n0) * (RHO_S - RHO_F) * G * H0; /* Zhao thesis Ch. 7.5.4 */
  printf("column: a = %.2f, L0 = %.1f mm, %zu grains, porosity %.3f, p0 = %.0f Pa\n", a, 1e3 * L0,
         placed - (size_t)nrem, n0, p0);

  /* 2. water: grid, hydrostatic start, coupler */
  granula_grid *grid;
  const int64_t nc[3] = {(int64_t)llround(xmax / h), 1, (int64_t)llround(ztop / h)};
  const double glo[3] = {0, 0, 0}, ghi[3] = {xmax, W, ztop}, zero[3] = {0, 0, 0};
  CHECK(granula_grid_create(ctx, nc, glo, ghi, &grid));
  CHECK(granula_grid_set_fluid(grid, RHO_F, MU));
  CHECK(granula_grid_set_gravity(grid, g3));
  CHECK(granula_grid_set_bc(grid, 0, GRANULA_BC_SLIP, NULL));
  CHECK(granula_grid_set_bc(grid, 1, GRANULA_BC_SLIP, NULL));
  CHECK(granula_grid_set_bc(grid, 2, GRANULA_BC_PERIODIC, NULL));
  CHECK(granula_grid_set_bc(grid, 3, GRANULA_BC_PERIODIC, NULL));
  CHECK(granula_grid_set_bc(grid, 4, GRANULA_BC_NOSLIP, zero));
  CHECK(granula_grid_set_bc(grid, 5, GRANULA_BC_PRESSURE, zero));
  double *p = malloc((size_t)(nc[0] * nc[2]) * sizeof *p);
  if (!p) return EXIT_FAILURE;
  for (int64_t c = 0; c < nc[0] * nc[2]; c++) p[c] = RHO_F * G * (ztop - (double)(c / nc[0] + 0.5) * h);
  CHECK(granula_grid_set(grid, GRANULA_G_PRESSURE, p));
  granula_coupler *cp;
  CHECK(granula_coupler_create(ctx, ps, grid, &cp));
  CHECK(granula_coupler_set_periodic(cp, per));
  CHECK(granula_coupler_set_fluid(cp, RHO_F, MU));
  CHECK(granula_coupler_set_substeps(cp, 100)); /* fluid step 1e-5 s, as the thesis */
  CHECK(granula_coupler_set_porosity(cp, GRANULA_POROSITY_OVERLAP, 0.5 * h, 0.05));
  CHECK(granula_coupler_step(cp, (int64_t)ceil(0.3 * tau / (100 * DT)))); /* buoyancy settles in */

  /* 3. release */
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.0));
  CHECK(granula_particles_wall_remove(ps, gate));
  const double datum[3] = {0, 0, ztop}, plo[3] = {0, 0, 0}, phi[3] = {L0, W, h};
  printf("    T   (L-L0)/L0   H/L0   u_e/p0 base: mean     max\n");
  for (int s = 0; s <= 40; s++) {
    double xf, prof[64], hf = 0, u[GRANULA_PORE_COUNT];
    CHECK(granula_measure_front(ps, 0, 0.01, &xf));
    CHECK(granula_measure_profile(ps, 0, 2, 0, xf + 3.6e-3, 64, prof));
    for (int b = 0; b < 64; b++)
      if (prof[b] == prof[b] && prof[b] - zb > hf) hf = prof[b] - zb;
    CHECK(granula_measure_excess_pressure(grid, datum, 0.0, plo, phi, 1.0, u));
    if (s % 4 == 0) {
      printf("  %4.1f   %8.3f   %5.2f   %14.4f %8.4f\n", 0.2 * s, (xf - L0) / L0, hf / L0,
             u[GRANULA_PORE_MEAN] / p0, u[GRANULA_PORE_MAX] / p0);
      if (csv)
        fprintf(csv, "%.1f,%.4f,%.4f,%.5f,%.5f\n", 0.2 * s, (xf - L0) / L0, hf / L0, u[GRANULA_PORE_MEAN] / p0,
                u[GRANULA_PORE_MAX] / p0);
    }
    CHECK(granula_coupler_step(cp, (int64_t)llround(0.2 * tau / (100 * DT)))); /* [T] += 0.2 */
  }
  if (csv && fclose(csv)) {
    perror(argv[3]);
    return EXIT_FAILURE;
  }
  free(x), free(r), free(mat), free(fixed), free(ids), free(p);
  CHECK(granula_coupler_destroy(cp));
  CHECK(granula_grid_destroy(grid));
  granula_psd_destroy(sandpsd), granula_psd_destroy(floorpsd);
  CHECK(granula_particles_destroy(ps));
  granula_ctx_destroy(ctx);
  return EXIT_SUCCESS;
}
