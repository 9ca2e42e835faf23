/* Flow through a fixed porous bed (Zhao thesis Ch. 6.1), sample A: D = 2 mm, n = 0.64 in a
 * ~0.05 m cube of 10^3 cells, fixed spheres on a simple cubic lattice of spacing a = 2.266 mm
 * (thesis: 10746 random spheres), lateral periodic, pressure inlet on top, outlet at the bottom.
 *  1. Darcy permeability k = V / i at Re ~ 1e-3 for both Di Felice variants and Ergun/Wen-Yu,
 *     against Eq. 6.11 (0.475 m/s), the thesis's simulated 0.48 and Kozeny-Carman (0.529), on
 *     a lattice of 20^3 spheres commensurate with the cells (uniform porosity);
 *  2. the same bed with 22^3 spheres (10648, as the thesis's count), incommensurate with the
 *     cells: the overlap porosity then varies from cell to cell and the flow channels through
 *     the looser columns; with and without smoothing over one cell;
 *  3. hydraulic gradient against the superficial velocity up to Re ~ 1000 against Ergun
 *     (Eq. 6.3) and Trussell & Chang (Eq. 6.4, a = 128.5, b = 1.5, the thesis's Fig. 6-5).
 * Re = rho_f D V / mu with V the superficial velocity.  Sample B (polydisperse, n = 0.47) needs
 * a random dense packing and is not run here.  Exit 1 if the thesis-variant k is off Eq. 6.11
 * by more than 2%. */
#include "granula.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define PI 3.14159265358979323846
#define CHECK(ctx, call)                                                                 \
  do {                                                                                   \
    int st_ = (call);                                                                    \
    if (st_) {                                                                           \
      char m_[512];                                                                      \
      granula_ctx_last_error(ctx, m_, sizeof m_);                                        \
      fprintf(stderr, "%s failed: %s (%s)\n", #call, granula_status_name(st_), m_);      \
      exit(1);                                                                           \
    }                                                                                    \
  } while (0)

static const double RHO = 1000, MU = 1e-3, G = 9.81, D = 2e-3;
enum { MMAX = 22 };

/* run to steady state under hydraulic gradient i; returns superficial velocity V (m/s), mean n */
static double run(int M, double smoothing, int drag, double i_grad, double *nmean, double *nrange) {
  const double a = D * cbrt(PI / (6 * 0.36)), L = M * a;
  const int64_t n[3] = {10, 10, 10};
  const double lo[3] = {0, 0, 0}, hi[3] = {L, L, L};
  const int per[3] = {1, 1, 0};
  granula_ctx *ctx;
  granula_particles *ps;
  granula_grid *g;
  granula_coupler *c;
  int mat;
  CHECK(NULL, granula_ctx_create(NULL, NULL, &ctx));
  CHECK(ctx, granula_particles_create(ctx, &ps));
  CHECK(ctx, granula_particles_add_material(ps, &mat));
  CHECK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, 2650));
  CHECK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 1e-3));
  CHECK(ctx, granula_particles_set_timestep(ps, 1e-4));
  CHECK(ctx, granula_particles_set_box(ps, lo, hi, per));
  static double pos[3 * MMAX * MMAX * MMAX], rad[MMAX * MMAX * MMAX];
  static int mats[MMAX * MMAX * MMAX];
  static int64_t ids[MMAX * MMAX * MMAX];
  int np = 0;
  for (int k = 0; k < M; k++)
    for (int j = 0; j < M; j++)
      for (int i = 0; i < M; i++) {
        pos[3 * np] = (i + 0.5) * a, pos[3 * np + 1] = (j + 0.5) * a, pos[3 * np + 2] = (k + 0.5) * a;
        rad[np] = D / 2, mats[np] = mat, np++;
      }
  CHECK(ctx, granula_particles_add(ps, (size_t)np, pos, NULL, rad, mats, ids));
  CHECK(ctx, granula_particles_set_fixed(ps, (size_t)np, ids, 1));
  CHECK(ctx, granula_grid_create(ctx, n, lo, hi, &g));
  for (int f = 0; f < 4; f++) CHECK(ctx, granula_grid_set_bc(g, f, GRANULA_BC_PERIODIC, NULL));
  const double pin[3] = {RHO * G * L * i_grad, 0, 0}, pout[3] = {0, 0, 0};
  CHECK(ctx, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, pin));
  CHECK(ctx, granula_grid_set_bc(g, 4, GRANULA_BC_PRESSURE, pout));
  CHECK(ctx, granula_coupler_create(ctx, ps, g, &c));
  CHECK(ctx, granula_coupler_set_periodic(c, per));
  CHECK(ctx, granula_coupler_set_drag(c, drag));
  CHECK(ctx, granula_coupler_set_porosity(c, GRANULA_POROSITY_OVERLAP, smoothing, 0.05));
  CHECK(ctx, granula_coupler_set_substeps(c, 5)); /* fluid step 5e-4 s */
  double flux = 0, prev = 1e300;
  for (int it = 0; it < 60; it++) { /* up to 3 s; stop when the flux is steady to 1e-6 */
    CHECK(ctx, granula_coupler_step(c, 100));
    CHECK(ctx, granula_grid_boundary_flux(g, 4, &flux));
    if (fabs(flux - prev) <= 1e-6 * fabs(flux)) break;
    prev = flux;
  }
  double por[2];
  CHECK(ctx, granula_coupler_diagnostics(c, GRANULA_CDIAG_SOLID_VOLUME, por));
  *nmean = 1 - por[0] / (L * L * L);
  CHECK(ctx, granula_coupler_diagnostics(c, GRANULA_CDIAG_POROSITY_RANGE, nrange));
  granula_coupler_destroy(c);
  granula_grid_destroy(g);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  return fabs(flux) / (RHO * L * L);
}

int main(void) {
  int bad = 0;
  double n, nr[2];
  const int models[3] = {GRANULA_DRAG_DIFELICE_THESIS, GRANULA_DRAG_DIFELICE, GRANULA_DRAG_ERGUN_WENYU};
  const char *names[3] = {"Di Felice (thesis)", "Di Felice (1994)", "Ergun / Wen-Yu"};
  const double i0 = 1e-6, a = D * cbrt(PI / (6 * 0.36));
  double ks[3];
  printf("sample A fixed bed, 20^3 spheres (commensurate lattice), 10^3 cells, Re ~ 1e-3\n");
  for (int m = 0; m < 3; m++) ks[m] = run(20, 0, models[m], i0, &n, nr) / i0;
  double ka = D * D * pow(n, 5.7) * RHO * G / (18 * MU * (1 - n)), kc = D * D * n * n * n * RHO * G / (150 * MU * (1 - n) * (1 - n));
  printf("  porosity %.4f (cells %.4f .. %.4f); Darcy permeability (m/s):\n", n, nr[0], nr[1]);
  printf("    %-20s %.4f   Eq. 6.11 %.4f (%+.2f%%), thesis simulated 0.48 (%+.2f%%)\n", names[0], ks[0], ka,
         100 * (ks[0] / ka - 1), 100 * (ks[0] / 0.48 - 1));
  printf("    %-20s %.4f   n^-2 x Eq. 6.11 = %.4f (%+.2f%%)\n", names[1], ks[1], ka / (n * n), 100 * (ks[1] * n * n / ka - 1));
  printf("    %-20s %.4f   Kozeny-Carman %.4f (%+.2f%%)\n", names[2], ks[2], kc, 100 * (ks[2] / kc - 1));
  if (fabs(ks[0] / ka - 1) > 0.02) bad = 1;
  fflush(stdout);

  printf("sample A with 22^3 = 10648 spheres (incommensurate with the 10^3 cells), thesis Di Felice:\n");
  const double hcell = 22 * a / 10;
  for (int sm = 0; sm < 2; sm++) {
    double k = run(22, sm ? hcell : 0.0, models[0], i0, &n, nr) / i0;
    double kan = D * D * pow(n, 5.7) * RHO * G / (18 * MU * (1 - n));
    printf("    smoothing %-5s  cells n = %.4f .. %.4f   k = %.4f   (Eq. 6.11 at the mean n: %.4f, %+.1f%%)\n",
           sm ? "1 cell" : "none", nr[0], nr[1], k, kan, 100 * (k / kan - 1));
    fflush(stdout);
  }

  printf("hydraulic gradient vs superficial velocity (Fig. 6-5), commensurate bed:\n");
  printf("    %-20s %8s %9s %10s %10s %10s\n", "model", "Re", "V (m/s)", "i (sim)", "Ergun", "Trussell");
  const double igr[] = {0.01, 0.1, 0.5, 2.0, 8.0, 25.0};
  for (int m = 0; m < 3; m += 2)
    for (size_t k = 0; k < sizeof igr / sizeof *igr; k++) {
      double V = run(20, 0, models[m], igr[k], &n, nr), re = RHO * D * V / MU;
      double pre = (1 - n) / (RHO * G * D * n * n * n);
      double ergun = pre * (150 * (1 - n) * MU * V / D + 1.75 * RHO * V * V);
      double trussell = pre * (128.5 * (1 - n) * MU * V / D + 1.5 * RHO * V * V);
      printf("    %-20s %8.1f %9.5f %10.4f %10.4f %10.4f\n", names[m], re, V, igr[k], ergun, trussell);
      fflush(stdout);
    }
  printf("%s\n", bad ? "FAIL: thesis-variant permeability off Eq. 6.11 by more than 2%" : "PASS");
  return bad;
}
