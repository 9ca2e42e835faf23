/* batch_sedimentation: a suspension of sand grains settling in a water column onto a floor
 * (Zhao thesis Ch. 6.2.2): the excess pore pressure at the base jumps to the buoyant weight of
 * the suspended grains, (1 - n)(rho_s - rho_f) g H_s, and falls linearly as they settle out.
 *
 *   batch_sedimentation [H = 0.1 m] [t_end = 0.6 s] [csv = sedimentation.csv]
 *
 * The thesis's prism is 0.025 x 0.025 x 1 m with 6000 grains, D uniform in [1.8, 3.8] mm,
 * laterally periodic, 5 mm cells, the contacts of Table 6-3, a DEM step of 1e-7 s and 100 DEM
 * steps per fluid step.  This program keeps all of that but the height (default 0.1 m: 600
 * grains, ~1.5 min of CPU) and doubles the DEM step to 2e-7 s (as the validation run does:
 * tests/validate/coupler_sed_timestep.c shows that this changes no result).  The normalised peak (1 - n)(rho_s - rho_f)/rho_f H_s/H
 * does not depend on H; the phases last ~H / v_h (v_h the hindered settling velocity).  At
 * small H the acceleration of the grains (~0.05 s) is a larger part of the history, which keeps
 * the peak a little below the analytic value (docs/validation.md, "Batch sedimentation").
 * Writes t, the excess at the centre of the bottom cell row / (rho_f g H) (relative to the top
 * row, averaged over each 0.01 s), and the analytic value, to the CSV file.
 *
 * Build (as `make check` does): cc batch_sedimentation.c $(pkg-config --cflags --libs granula) -lm */
#include <granula.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define CHECK(call)                                                                   \
  do {                                                                                \
    int st_ = (call);                                                                 \
    if (st_ != GRANULA_OK) {                                                          \
      char msg_[512];                                                                 \
      granula_ctx_last_error(ctx, msg_, sizeof msg_);                                 \
      fprintf(stderr, "%s: %s (%s)\n", #call, granula_status_name(st_), msg_);        \
      return EXIT_FAILURE;                                                            \
    }                                                                                 \
  } while (0)

#define PI 3.14159265358979323846

int main(int argc, char **argv) {
  const double H = argc > 1 ? atof(argv[1]) : 0.1, t_end = argc > 2 ? atof(argv[2]) : 0.6;
  const char *csv = argc > 3 ? argv[3] : "sedimentation.csv";
  if (!(H >= 0.02 && H <= 1.0) || !(t_end > 0)) {
    fprintf(stderr, "usage: batch_sedimentation [H in 0.02..1 m] [t_end > 0 s] [csv]\n");
    return EXIT_FAILURE;
  }
  const double W = 0.025, rho_f = 1000, rho_s = 2650, g = 9.81, dt = 2e-7;
  const int interval = 100;
  const size_t n_target = (size_t)lround(6000 * H); /* the thesis's 6000 grains per metre */
  granula_ctx *ctx = NULL;
  granula_particles *ps = NULL;
  granula_grid *grid = NULL;
  granula_coupler *cpl = NULL;
  granula_psd *psd = NULL;
  if (granula_ctx_create(NULL, NULL, &ctx) != GRANULA_OK) return EXIT_FAILURE;

  /* the suspension: random non-overlapping grains in the lower 98% of the prism */
  double *pos = malloc(3 * n_target * sizeof *pos), *rad = malloc(n_target * sizeof *rad);
  int *mats = malloc(n_target * sizeof *mats);
  if (!pos || !rad || !mats) return EXIT_FAILURE;
  const double lo[3] = {0, 0, 0}, hi[3] = {W, W, H}, fill[3] = {W, W, 0.98 * H};
  const int periodic[3] = {1, 1, 0};
  size_t n = 0;
  double porosity = 0;
  CHECK(granula_psd_create_uniform(ctx, 1.8e-3, 3.8e-3, 2024, &psd));
  CHECK(granula_pack_random(psd, 7, lo, fill, periodic, n_target, 1000, 0.0, pos, rad, &n, &porosity));

  /* the grains: Table 6-3 contacts, theta = 30 deg, rolling resistance beta = 1, eta = 0.1 */
  int mat, wall;
  const double gv[3] = {0, 0, -g};
  CHECK(granula_particles_create(ctx, &ps));
  CHECK(granula_particles_add_material(ps, &mat));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, rho_s));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 3e7));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_KS, 2.7e7));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_FRICTION, tan(30 * PI / 180)));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_ROLLING_BETA, 1.0));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_ROLLING_ETA, 0.1));
  CHECK(granula_particles_set_timestep(ps, dt));
  CHECK(granula_particles_set_gravity(ps, gv));
  CHECK(granula_particles_set_box(ps, lo, hi, periodic));
  const double floor_pt[3] = {0, 0, 0}, up[3] = {0, 0, 1};
  CHECK(granula_particles_add_wall(ps, floor_pt, up, mat, &wall));
  for (size_t i = 0; i < n; i++) mats[i] = mat;
  CHECK(granula_particles_add(ps, n, pos, NULL, rad, mats, NULL));

  /* the water: 5 mm cells, periodic sides, closed floor, open top at p = 0 */
  const int64_t cells[3] = {5, 5, lround(H / 0.005)};
  CHECK(granula_grid_create(ctx, cells, lo, hi, &grid));
  CHECK(granula_grid_set_fluid(grid, rho_f, 1e-3));
  CHECK(granula_grid_set_gravity(grid, gv));
  for (int f = 0; f < 4; f++) CHECK(granula_grid_set_bc(grid, f, GRANULA_BC_PERIODIC, NULL));
  const double open_top[3] = {0, 0, 0};
  CHECK(granula_grid_set_bc(grid, 5, GRANULA_BC_PRESSURE, open_top));
  CHECK(granula_coupler_create(ctx, ps, grid, &cpl));
  CHECK(granula_coupler_set_substeps(cpl, interval)); /* fluid step 2e-5 s */

  /* the analytic base excess: the buoyant weight of the suspension over the base, per rho_f g H */
  double vs = 0;
  for (size_t i = 0; i < n; i++) vs += 4.0 / 3.0 * PI * rad[i] * rad[i] * rad[i];
  const double n0 = 1 - vs / (W * W * 0.98 * H), e0 = (1 - n0) * (rho_s - rho_f) / rho_f * 0.98;
  printf("%zu grains, initial porosity %.3f, prism %.3f m; analytic base excess %.4f rho_f g H\n", n, n0, H, e0);

  FILE *out = fopen(csv, "w");
  if (!out) {
    fprintf(stderr, "cannot write %s\n", csv);
    return EXIT_FAILURE;
  }
  fprintf(out, "t_s,base_excess_over_rho_g_H,analytic\n");
  /* The base excess is read relative to the top cell row (clear water after the first ~10 ms):
   * the pressure level of an incompressible solver carries a uniform offset, of either sign,
   * whenever the porosity changes next to the floor or the open top, and a difference cancels
   * it.  Each output is the mean over the 50 fluid steps of its 0.01 s. */
  const double hz = H / (double)cells[2];
  const double datum[3] = {0, 0, H}, base_lo[3] = {0, 0, 0}, base_hi[3] = {W, W, hz};
  const double top_lo[3] = {0, 0, H - hz}, top_hi[3] = {W, W, H};
  const double dt_out = 0.01, dt_f = interval * dt;
  const int per_out = (int)lround(dt_out / dt_f);
  double peak = 0;
  for (double t = 0; t < t_end - 1e-9; t += dt_out) {
    double e = 0;
    for (int k = 0; k < per_out; k++) {
      double pb[GRANULA_PORE_COUNT], pt[GRANULA_PORE_COUNT];
      CHECK(granula_coupler_step(cpl, 1));
      CHECK(granula_measure_excess_pressure(grid, datum, 0.0, base_lo, base_hi, 1.0, pb));
      CHECK(granula_measure_excess_pressure(grid, datum, 0.0, top_lo, top_hi, 1.0, pt));
      e += (pb[GRANULA_PORE_MEAN] - pt[GRANULA_PORE_MEAN]) / (rho_f * g * H) / per_out;
    }
    peak = e > peak ? e : peak;
    fprintf(out, "%.3f,%.6f,%.6f\n", t + dt_out, e, e0);
    const int bar = (int)(40 * (t + dt_out) / t_end);
    printf("\r[%-40.*s] t = %.2f s, base excess %.4f", bar, "########################################", t + dt_out, e);
    fflush(stdout);
  }
  fclose(out);
  double diss = 0, e_pot = 0;
  CHECK(granula_particles_measure(ps, GRANULA_M_DISSIPATED, &diss));
  CHECK(granula_particles_measure(ps, GRANULA_M_POTENTIAL, &e_pot));
  printf("\npeak base excess %.4f rho_f g H against the analytic %.4f (%+.1f%%); the history is in %s\n", peak, e0,
         100 * (peak / e0 - 1), csv);
  printf("contact dissipation so far %.3e J, potential energy %.3e J\n", diss, e_pot);

  granula_coupler_destroy(cpl);
  granula_grid_destroy(grid);
  granula_particles_destroy(ps);
  granula_psd_destroy(psd);
  granula_ctx_destroy(ctx);
  free(pos), free(rad), free(mats);
  return EXIT_SUCCESS;
}
