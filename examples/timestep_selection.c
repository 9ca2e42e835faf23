/* Time-step selection (Zhao thesis Ch. 4.2, Fig. 4-2): 1250 undamped,
 * frictionless spheres (D = 2 mm, K_n = 3e7 N/m, no gravity) with random
 * velocities in [-1, 1] m/s bounce in a box of six walls.  Nothing
 * dissipates, so the kinetic + elastic energy must stay constant; the drift
 * grows with the time step.  Writes timestep_selection.csv:
 *   dt, t, kinetic energy, total energy, relative drift.
 * Usage: timestep_selection [t_end_seconds]   (default 0.01) */
#include <granula.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define CHECK(call)                                                    \
  do {                                                                 \
    int st_ = (call);                                                  \
    if (st_) {                                                         \
      char m_[512];                                                    \
      granula_ctx_last_error(ctx, m_, sizeof m_);                      \
      fprintf(stderr, "%s: %s\n", #call, m_);                          \
      return st_;                                                      \
    }                                                                  \
  } while (0)

/* one run; returns 0, or the status of a refused / unstable step */
static int run(granula_ctx *ctx, double dt, double t_end, FILE *csv, double *drift) {
  granula_particles *ps;
  CHECK(granula_particles_create(ctx, &ps));
  int mat;
  CHECK(granula_particles_add_material(ps, &mat));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 3e7));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_FRICTION, 0.0));
  /* the box (the thesis gives no size): 20 x 20 x 50 mm, porosity 0.74 */
  const double lo[3] = {0, 0, 0}, hi[3] = {0.02, 0.02, 0.05};
  for (int w = 0; w < 6; w++) {
    double p[3] = {0.01, 0.01, 0.025}, n[3] = {0, 0, 0};
    p[w / 2] = (w & 1) ? hi[w / 2] : 0;
    n[w / 2] = (w & 1) ? -1 : 1;
    int id;
    CHECK(granula_particles_add_wall(ps, p, n, mat, &id));
  }
  granula_psd *psd;
  CHECK(granula_psd_create_uniform(ctx, 2e-3, 2e-3, 1, &psd));
  enum { N = 1250 };
  static double x[3 * N], r[N], v[3 * N];
  static int m[N];
  size_t placed;
  CHECK(granula_pack_random(psd, 2, lo, hi, NULL, N, 1000, 0.0, x, r, &placed, NULL));
  granula_psd_destroy(psd);
  /* velocities from the same kind of seeded stream: a splitmix64 here, to
   * keep the example self-contained */
  uint64_t s = 12345;
  for (size_t i = 0; i < 3 * placed; i++) {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    v[i] = 2.0 * ((double)(z >> 11) * 0x1.0p-53) - 1.0;
  }
  for (size_t i = 0; i < placed; i++) m[i] = mat;
  CHECK(granula_particles_add(ps, placed, x, v, r, m, NULL));
  CHECK(granula_particles_set_timestep(ps, dt));
  double e0 = 0;
  int64_t nout = 50, per = (int64_t)llround(t_end / dt / (double)nout);
  int st = 0;
  for (int64_t k = 0; k <= nout; k++) {
    double t, ek, el;
    granula_particles_measure(ps, GRANULA_M_TIME, &t);
    granula_particles_measure(ps, GRANULA_M_KINETIC_TRANSLATIONAL, &ek);
    granula_particles_measure(ps, GRANULA_M_ELASTIC, &el);
    if (k == 0) e0 = ek + el;
    *drift = (ek + el - e0) / e0;
    fprintf(csv, "%g,%.6e,%.9e,%.9e,%.3e\n", dt, t, ek, ek + el, *drift);
    if (k == nout) break;
    st = granula_particles_step(ps, per);
    if (st) break;
  }
  granula_particles_destroy(ps);
  return st;
}

int main(int argc, char **argv) {
  double t_end = argc > 1 ? atof(argv[1]) : 0.01;
  granula_ctx *ctx;
  if (granula_ctx_create(NULL, NULL, &ctx)) return 1;
  FILE *csv = fopen("timestep_selection.csv", "w");
  if (!csv) return 1;
  fprintf(csv, "dt,t,kinetic,total,drift\n");
  const double dts[4] = {1e-7, 2e-7, 5e-7, 1e-6};
  printf("%-8s %-14s %s\n", "dt (s)", "drift @ t_end", "(thesis Fig. 4-2: 1e-7 s conserves energy)");
  for (int k = 0; k < 4; k++) {
    double drift = 0;
    int st = run(ctx, dts[k], t_end, csv, &drift);
    if (st) printf("%-8g refused or unstable: %s\n", dts[k], granula_status_name(st));
    else printf("%-8g %.3e\n", dts[k], drift);
  }
  fclose(csv);
  granula_ctx_destroy(ctx);
  printf("wrote timestep_selection.csv\n");
  return 0;
}
