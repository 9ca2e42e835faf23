/* porous_bed: water driven through a fixed bed of spheres (Zhao thesis Ch. 6.1, sample A:
 * D = 2 mm, porosity 0.64, a 0.05 m cube of 5 mm cells; here 20 spheres and 10 cells per edge):
 * Darcy's law k = V / i read off the steady outlet flux, against the permeability that the drag
 * model gives in the Stokes limit and against Kozeny-Carman.
 *
 *   porous_bed [gradient i = 1e-6] [drag: 0 thesis Di Felice, 1 Di Felice 1994, 2 Ergun/Wen-Yu]
 *
 * The spheres sit on a simple cubic lattice of spacing a = D (pi / (6 (1 - n)))^(1/3), so every
 * cell holds the same solid volume, and are fixed (they neither move nor touch).  With the
 * linear drag F = c (u - v) of a sphere, c = 3 pi mu D n^-chi (Stokes drag times the Di Felice
 * porosity function n^-chi, chi = 3.7: the thesis drag of Eq. 3.13 as ERRATA 1 reads it; the
 * published Di Felice (1994) form is n^2 weaker, chi = 1.7 here), the fluid balance
 * n dp/dz = sum c u / V_cell with u = V / n gives (thesis Eq. 6.11)
 *   k = n^(chi + 2) rho_f g D^2 / (18 mu (1 - n))            (0.476 m/s for sample A)
 * and Ergun's (1952) viscous term k = n^3 rho_f g D^2 / (150 mu (1 - n)^2) (Kozeny-Carman,
 * thesis Eq. 6.2 with 150: 0.529 m/s).  The thesis measured 0.48 m/s.  At i = 1e-6 the grain
 * Reynolds number is ~1e-3: the Stokes limit.  Exits with failure if k is more than 1% from the
 * drag model's Stokes limit at a gradient up to 1e-4 (`make check` runs it with each model).
 *
 * Build (as `make check` does): cc porous_bed.c $(pkg-config --cflags --libs granula) -lm */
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
#define M 20 /* spheres per edge: L = M a = 0.0453 m (thesis 0.05 m), two per cell per axis */

static double pos[3 * M * M * M], rad[M * M * M];
static int mats[M * M * M];
static int64_t ids[M * M * M];

int main(int argc, char **argv) {
  const double i_grad = argc > 1 ? atof(argv[1]) : 1e-6;
  const int drag = argc > 2 ? atoi(argv[2]) : 0;
  const int models[3] = {GRANULA_DRAG_DIFELICE_THESIS, GRANULA_DRAG_DIFELICE, GRANULA_DRAG_ERGUN_WENYU};
  if (!(i_grad > 0) || drag < 0 || drag > 2) {
    fprintf(stderr, "usage: porous_bed [gradient > 0] [drag 0|1|2]\n");
    return EXIT_FAILURE;
  }
  const double D = 2e-3, n_target = 0.64, rho = 1000, mu = 1e-3, g = 9.81;
  const double a = D * cbrt(PI / (6 * (1 - n_target))), L = M * a;
  granula_ctx *ctx = NULL;
  granula_particles *ps = NULL;
  granula_grid *grid = NULL;
  granula_coupler *cpl = NULL;
  if (granula_ctx_create(NULL, NULL, &ctx) != GRANULA_OK) return EXIT_FAILURE;

  /* the bed: fixed spheres; laterally periodic */
  const double lo[3] = {0, 0, 0}, hi[3] = {L, L, L};
  const int periodic[3] = {1, 1, 0};
  int mat;
  CHECK(granula_particles_create(ctx, &ps));
  CHECK(granula_particles_add_material(ps, &mat));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, 2650));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 1e3));
  CHECK(granula_particles_set_box(ps, lo, hi, periodic));
  CHECK(granula_particles_set_timestep(ps, 5e-3));
  int p = 0;
  for (int k = 0; k < M; k++)
    for (int j = 0; j < M; j++)
      for (int i = 0; i < M; i++, p++) {
        pos[3 * p] = (i + 0.5) * a, pos[3 * p + 1] = (j + 0.5) * a, pos[3 * p + 2] = (k + 0.5) * a;
        rad[p] = D / 2, mats[p] = mat;
      }
  CHECK(granula_particles_add(ps, (size_t)p, pos, NULL, rad, mats, ids));
  CHECK(granula_particles_set_fixed(ps, (size_t)p, ids, 1));
  const double n = 1 - p * PI / 6 * D * D * D / (L * L * L);

  /* the fluid: 10^3 cells of 4.5 mm, each holding 8 whole spheres (a uniform porosity); head rho g L i on the top face, 0 at the bottom (no gravity
   * in the fluid: the head alone drives the flow) */
  const int64_t cells[3] = {10, 10, 10};
  CHECK(granula_grid_create(ctx, cells, lo, hi, &grid));
  CHECK(granula_grid_set_fluid(grid, rho, mu));
  for (int f = 0; f < 4; f++) CHECK(granula_grid_set_bc(grid, f, GRANULA_BC_PERIODIC, NULL));
  const double inlet[3] = {rho * g * L * i_grad, 0, 0}, outlet[3] = {0, 0, 0};
  CHECK(granula_grid_set_bc(grid, 5, GRANULA_BC_PRESSURE, inlet));
  CHECK(granula_grid_set_bc(grid, 4, GRANULA_BC_PRESSURE, outlet));

  /* one DEM step per fluid step: the grains are fixed, only the fluid evolves */
  CHECK(granula_coupler_create(ctx, ps, grid, &cpl));
  CHECK(granula_coupler_set_drag(cpl, models[drag]));
  CHECK(granula_coupler_set_porosity(cpl, GRANULA_POROSITY_OVERLAP, 0, 0.05));
  CHECK(granula_coupler_set_substeps(cpl, 1));

  printf("sample A: %d spheres of D = 2 mm, porosity %.4f, cube %.4f m, gradient %.3g\n", p, n, L, i_grad);
  printf("   t (s)   V (m/s)        k = V/i (m/s)\n");
  double flux = 0, prev = 1e300, t = 0;
  while (t < 20.0) {
    CHECK(granula_coupler_step(cpl, 50)); /* 0.25 s */
    t += 50 * 5e-3;
    CHECK(granula_grid_boundary_flux(grid, 4, &flux)); /* kg/s through the outlet */
    const double V = fabs(flux) / (rho * L * L);
    printf("  %6.2f   %.6e   %.5f\n", t, V, V / i_grad);
    if (fabs(flux - prev) <= 1e-6 * fabs(flux)) break; /* steady */
    prev = flux;
  }
  const double V = fabs(flux) / (rho * L * L), k = V / i_grad;
  const double chi = drag == 1 ? 1.7 : 3.7;
  const double k_model = drag == 2 ? n * n * n * rho * g * D * D / (150 * mu * (1 - n) * (1 - n))
                                   : pow(n, chi + 2) * rho * g * D * D / (18 * mu * (1 - n));
  const double k_kc = n * n * n * rho * g * D * D / (150 * mu * (1 - n) * (1 - n));
  printf("permeability k = %.4f m/s (grain Reynolds number %.1e)\n", k, rho * D * V / mu);
  printf("  the drag model's Stokes limit  %.4f m/s (%+.2f%%)\n", k_model, 100 * (k / k_model - 1));
  printf("  Kozeny-Carman (Ergun viscous)  %.4f m/s\n", k_kc);
  printf("  the thesis (sample A)          0.48 m/s\n");

  /* 1%: at i = 1e-6 the measured k sits 0.0-0.2% below the Stokes limit (C_d's finite-Re term,
   * ~1e-3, and the steady criterion); a wrong drag sum, porosity or exchange is off by far more */
  const int ok = fabs(k / k_model - 1) < 0.01 || i_grad > 1e-4;
  granula_coupler_destroy(cpl);
  granula_grid_destroy(grid);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  if (!ok) fprintf(stderr, "porous_bed: k is more than 1%% from the drag model's Stokes limit\n");
  return ok ? EXIT_SUCCESS : EXIT_FAILURE;
}
