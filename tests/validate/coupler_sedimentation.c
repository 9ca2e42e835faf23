/* Batch sedimentation, the first phase (Zhao thesis Ch. 6.2.2): 6000 spheres D uniform in
 * [1.8, 3.8] mm, 2650 kg/m^3, in a 0.025 x 0.025 x 1 m water column (lateral periodic, open
 * top), 5 x 5 x 200 cells, Table 6-3 contact parameters.  Once the grains settle at their
 * hindered velocity the fluid carries the whole buoyant weight of the suspension, so the excess
 * pore pressure at the base approaches (1 - n)(rho_s - rho_f) g H (the thesis: peak 0.18
 * rho_f g H for n = 0.89).  Prints the history; exit 1 if the mean over the plateau
 * (t >= 0.06 s, when the mean settling velocity is within ~5% of its hindered value) is off the
 * analytic value by more than 10% (grains have begun to clear the top and reach the floor, and
 * the base-cell pressure fluctuates by ~+-7% with the arrival of grains on the floor).  The later phases (linear dissipation, deposit, segregation) need
 * ~5 s of simulated time (1e8 DEM steps) and are not run here.
 * Usage: coupler_sedimentation [t_end = 0.1 s] [dt_dem = 2e-7] [interval = 50] */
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

enum { N = 6000 };

static double urand(unsigned long long *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) * (1.0 / 9007199254740992.0);
}

int main(int argc, char **argv) {
  const double t_end = argc > 1 ? atof(argv[1]) : 0.1, dt = argc > 2 ? atof(argv[2]) : 2e-7;
  const int interval = argc > 3 ? atoi(argv[3]) : 50;
  const double W = 0.025, H = 1.0, RHO = 1000, RS = 2650, G = 9.81;
  static double pos[3 * N], rad[N];
  static int mats[N];
  unsigned long long s = 2024;
  double vs = 0;
  for (int n = 0; n < N;) { /* random sequential addition */
    double r = 0.5e-3 * (1.8 + 2.0 * urand(&s)), x = W * urand(&s), y = W * urand(&s),
           z = r + (0.98 * H - 2 * r) * urand(&s);
    int ok = 1;
    for (int q = n - 1; q >= 0 && ok; q--) {
      double dz = z - pos[3 * q + 2];
      if (fabs(dz) > 4e-3) continue;
      double dx = x - pos[3 * q], dy = y - pos[3 * q + 1];
      dx -= W * floor(dx / W + 0.5), dy -= W * floor(dy / W + 0.5);
      if (dx * dx + dy * dy + dz * dz < (r + rad[q]) * (r + rad[q])) ok = 0;
    }
    if (!ok) continue;
    pos[3 * n] = x, pos[3 * n + 1] = y, pos[3 * n + 2] = z, rad[n] = r, vs += 4.0 / 3.0 * PI * r * r * r, n++;
  }
  const double hs = 0.98 * H, nsusp = 1 - vs / (W * W * hs);
  const double analytic = (1 - nsusp) * (RS - RHO) * hs / (RHO * H); /* excess / (rho_f g H) */

  granula_ctx *ctx;
  granula_particles *ps;
  granula_grid *g;
  granula_coupler *c;
  int mat, wall;
  const double lo[3] = {0, 0, 0}, hi[3] = {W, W, H}, g3[3] = {0, 0, -G}, top[3] = {0, 0, 0};
  const int per[3] = {1, 1, 0};
  CHECK(NULL, granula_ctx_create(NULL, NULL, &ctx));
  CHECK(ctx, granula_particles_create(ctx, &ps));
  CHECK(ctx, granula_particles_add_material(ps, &mat));
  CHECK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, RS));
  CHECK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 3e7));
  CHECK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_KS, 2.7e7));
  CHECK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_FRICTION, tan(30 * PI / 180)));
  CHECK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_ROLLING_BETA, 1.0));
  CHECK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_ROLLING_ETA, 0.1));
  CHECK(ctx, granula_particles_set_timestep(ps, dt));
  CHECK(ctx, granula_particles_set_gravity(ps, g3));
  CHECK(ctx, granula_particles_set_box(ps, lo, hi, per));
  const double wp[3] = {0, 0, 0}, wn[3] = {0, 0, 1};
  CHECK(ctx, granula_particles_add_wall(ps, wp, wn, mat, &wall));
  for (int i = 0; i < N; i++) mats[i] = mat;
  CHECK(ctx, granula_particles_add(ps, N, pos, NULL, rad, mats, NULL));
  const int64_t nc[3] = {5, 5, 200};
  CHECK(ctx, granula_grid_create(ctx, nc, lo, hi, &g));
  CHECK(ctx, granula_grid_set_fluid(g, RHO, 1e-3));
  CHECK(ctx, granula_grid_set_gravity(g, g3));
  for (int f = 0; f < 4; f++) CHECK(ctx, granula_grid_set_bc(g, f, GRANULA_BC_PERIODIC, NULL));
  CHECK(ctx, granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, top));
  CHECK(ctx, granula_coupler_create(ctx, ps, g, &c));
  CHECK(ctx, granula_coupler_set_periodic(c, per));
  CHECK(ctx, granula_coupler_set_substeps(c, interval));
  printf("batch sedimentation: %d spheres, suspension porosity %.4f, analytic excess %.4f rho_f g H\n", N, nsusp,
         analytic);
  printf("   t (s)   base excess / (rho_f g H)   mean v_z (m/s)   fluid Courant   wall s\n");
  static double p[5 * 5 * 200], v[3 * N];
  const double dtf = dt * interval, hz = H / 200;
  const int per_print = (int)lround(0.005 / dtf);
  double plateau = 0, t = 0, wall_s = 0, psum = 0;
  int pn = 0;
  for (int k = 0; t < t_end - 1e-12; k++) {
    CHECK(ctx, granula_coupler_step(c, per_print));
    t += per_print * dtf;
    CHECK(ctx, granula_grid_get(g, GRANULA_G_PRESSURE, p));
    double pb = 0;
    for (int i = 0; i < 25; i++) pb += p[i] / 25;
    double excess = (pb - RHO * G * (H - 0.5 * hz)) / (RHO * G * H);
    CHECK(ctx, granula_particles_get(ps, GRANULA_P_VELOCITY, 0, N, v));
    double vz = 0;
    for (int i = 0; i < N; i++) vz += v[3 * i + 2] / N;
    double cour, tm[3];
    CHECK(ctx, granula_coupler_diagnostics(c, GRANULA_CDIAG_COURANT, &cour));
    CHECK(ctx, granula_coupler_diagnostics(c, GRANULA_CDIAG_TIMING, tm));
    wall_s = tm[0] + tm[1] + tm[2];
    printf("  %6.3f   %24.4f   %14.4f   %13.3g   %6.1f\n", t, excess, vz, cour, wall_s);
    fflush(stdout);
    plateau = fmax(plateau, excess);
    if (t >= 0.06 - 1e-9) psum += excess, pn++;
  }
  double mean = pn ? psum / pn : 0.0;
  int bad = !pn || fabs(mean / analytic - 1) > 0.10;
  printf("%s: base excess over t >= 0.06 s: mean %.4f, peak %.4f rho_f g H vs analytic %.4f (mean %+.1f%%); "
         "thesis 0.18 at n = 0.89\n",
         bad ? "FAIL" : "PASS", mean, plateau, analytic, 100 * (mean / analytic - 1));
  granula_coupler_destroy(c);
  granula_grid_destroy(g);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  return bad;
}
