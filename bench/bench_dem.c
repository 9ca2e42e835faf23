/* DEM engine cost: nanoseconds per particle-step and bytes per particle on
 * the shared column20k scenes (../shared/bench), 1 and 2 threads, rolling
 * resistance on and off, flowing and packed states.
 *
 *   build/bench/bench_dem [BENCH_DIR]
 * BENCH_DIR defaults to $GRANULA_BENCH_DIR, else ../shared/bench (relative
 * to the repository root, where make runs).  GRANULA_BENCH_STEPS overrides
 * the 10,000 steps (e.g. 500 for a quick look); GRANULA_BENCH_REPEAT runs
 * each case several times and reports the best (the machine is shared).
 * GRANULA_BENCH_ENERGY=0 runs every case with the energy bookkeeping off
 * (granula_particles_set_energy_tracking; default on, the library's
 * default); the last line always gives the flowing column, rolling on, one
 * thread, with it off.  The flowing column is also run with the
 * Hertz-Mindlin law (rows "flow-hm"; E = 5e11 Pa, nu = 0.3, the same
 * friction and rolling parameters: a cost comparison of the two kernels on
 * one state, not a physical scene).  GRANULA_BENCH_ONLY selects cases by
 * substring of their tags: flow-roll-1, flow-noroll-2, packed-roll-1,
 * flow-hm-roll-2, ... */
#include "granula.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU time of all threads of the process (a proxy of the unloaded cost on
 * one thread when the machine is shared). */
static double cpu(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct {
  size_t n;
  double *pos, *vel, *omega, *rad;
} scene;

static int load(const char *path, scene *s) {
  FILE *f = fopen(path, "r");
  if (!f) return -1;
  size_t cap = 1024;
  s->n = 0;
  s->pos = malloc(cap * 3 * sizeof(double));
  s->vel = malloc(cap * 3 * sizeof(double));
  s->omega = malloc(cap * 3 * sizeof(double));
  s->rad = malloc(cap * sizeof(double));
  char line[1024];
  while (fgets(line, sizeof line, f)) {
    if (line[0] == '#' || line[0] == '\n') continue;
    double a[10];
    if (sscanf(line, "%lf %lf %lf %lf %lf %lf %lf %lf %lf %lf", &a[0], &a[1], &a[2], &a[3], &a[4], &a[5], &a[6], &a[7], &a[8],
               &a[9]) != 10)
      continue;
    if (s->n == cap) {
      cap *= 2;
      s->pos = realloc(s->pos, cap * 3 * sizeof(double));
      s->vel = realloc(s->vel, cap * 3 * sizeof(double));
      s->omega = realloc(s->omega, cap * 3 * sizeof(double));
      s->rad = realloc(s->rad, cap * sizeof(double));
    }
    memcpy(s->pos + 3 * s->n, a, 3 * sizeof(double));
    memcpy(s->vel + 3 * s->n, a + 3, 3 * sizeof(double));
    memcpy(s->omega + 3 * s->n, a + 6, 3 * sizeof(double));
    s->rad[s->n] = a[9];
    s->n++;
  }
  fclose(f);
  return s->n > 0 ? 0 : -1;
}

#define CHECK(call)                                                              \
  do {                                                                           \
    int st_ = (call);                                                            \
    if (st_) {                                                                   \
      char m_[512];                                                              \
      granula_ctx_last_error(ctx, m_, sizeof m_);                                \
      fprintf(stderr, "%s: %s (%s)\n", #call, granula_status_name(st_), m_);     \
      exit(1);                                                                   \
    }                                                                            \
  } while (0)

/* The timed steps, a separate function so that callgrind can count only
 * them: valgrind --tool=callgrind --toggle-collect=bench_steps (with an
 * AVX2 build: valgrind does not decode AVX-512). */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
int bench_steps(granula_particles *ps, long steps);
int bench_steps(granula_particles *ps, long steps) { return granula_particles_step(ps, steps); }

typedef struct {
  double ns, cpu_ns, bytes, split[3], pairs, contacts, rebuilds;
} result;

/* The column20k scene as the file header describes it: walls at x = 0, x =
 * x_right, z = 0 (floor), z = 0.12 (lid); y periodic over [0, 0.04]; the
 * thesis's linear law, K_n = 3e7, K_s = 2.7e7, tan 30 deg, beta = 1,
 * eta = 0.1 (or 0: rolling off), no damping; g = -981 m/s^2 along z;
 * dt = 1e-7 s. */
static result run(const scene *s, double x_right, int threads, int rolling, long steps, double skin, int energy,
                  int hertz) {
  granula_ctx *ctx;
  granula_ctx_create(NULL, NULL, &ctx);
  CHECK(granula_ctx_set_threads(ctx, threads));
  granula_particles *ps;
  CHECK(granula_particles_create(ctx, &ps));
  int m;
  CHECK(granula_particles_add_material(ps, &m));
  CHECK(granula_particles_set_material(ps, m, GRANULA_MAT_DENSITY, 2650));
  CHECK(granula_particles_set_material(ps, m, GRANULA_MAT_KN, 3e7));
  CHECK(granula_particles_set_material(ps, m, GRANULA_MAT_KS, 2.7e7));
  CHECK(granula_particles_set_material(ps, m, GRANULA_MAT_FRICTION, tan(30.0 * 3.14159265358979323846 / 180.0)));
  CHECK(granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_BETA, 1.0));
  CHECK(granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_ETA, rolling ? 0.1 : 0.0));
  if (hertz) {
    CHECK(granula_particles_set_material(ps, m, GRANULA_MAT_YOUNG, 5e11));
    CHECK(granula_particles_set_material(ps, m, GRANULA_MAT_POISSON, 0.3));
    CHECK(granula_particles_set_contact_law(ps, GRANULA_CONTACT_HERTZ_MINDLIN));
  }
  double lo[3] = {0, 0, 0}, hi[3] = {0.12, 0.04, 0.21};
  int per[3] = {0, 1, 0};
  CHECK(granula_particles_set_box(ps, lo, hi, per));
  double g[3] = {0, 0, -981};
  CHECK(granula_particles_set_gravity(ps, g));
  CHECK(granula_particles_set_timestep(ps, 1e-7));
  if (skin > 0) CHECK(granula_particles_set_skin(ps, skin));
  CHECK(granula_particles_set_energy_tracking(ps, energy));
  int w;
  double p0[3] = {0, 0, 0}, nx[3] = {1, 0, 0}, p1[3] = {x_right, 0, 0}, mx[3] = {-1, 0, 0};
  double pz[3] = {0, 0, 0.12}, nz[3] = {0, 0, 1}, mz[3] = {0, 0, -1};
  CHECK(granula_particles_add_wall(ps, p0, nx, m, &w));
  CHECK(granula_particles_add_wall(ps, p1, mx, m, &w));
  CHECK(granula_particles_add_wall(ps, p0, nz, m, &w));
  CHECK(granula_particles_add_wall(ps, pz, mz, m, &w));
  int *mats = malloc(s->n * sizeof(int));
  for (size_t i = 0; i < s->n; i++) mats[i] = m;
  CHECK(granula_particles_add(ps, s->n, s->pos, s->vel, s->rad, mats, NULL));
  CHECK(granula_particles_set(ps, GRANULA_P_OMEGA, 0, (int64_t)s->n, s->omega));
  free(mats);
  CHECK(granula_particles_step(ps, 1)); /* setup outside the timing */
  double t0 = now(), c0 = cpu();
  CHECK(bench_steps(ps, steps));
  double t1 = now(), c1 = cpu();
  result r;
  int64_t n;
  granula_particles_count(ps, &n);
  int64_t mem;
  granula_ctx_memory(ctx, &mem, NULL);
  r.ns = (t1 - t0) * 1e9 / ((double)n * (double)steps);
  r.cpu_ns = (c1 - c0) * 1e9 / ((double)n * (double)steps);
  r.bytes = (double)mem / (double)n;
  granula_particles_measure(ps, GRANULA_M_TIMING, r.split);
  granula_particles_measure(ps, GRANULA_M_NEIGHBOR_PAIRS, &r.pairs);
  granula_particles_measure(ps, GRANULA_M_CONTACTS, &r.contacts);
  granula_particles_measure(ps, GRANULA_M_REBUILDS, &r.rebuilds);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  return r;
}

int main(int argc, char **argv) {
  const char *dir = argc > 1 ? argv[1] : getenv("GRANULA_BENCH_DIR");
  if (!dir) dir = "../shared/bench";
  long steps = getenv("GRANULA_BENCH_STEPS") ? atol(getenv("GRANULA_BENCH_STEPS")) : 10000;
  int repeat = getenv("GRANULA_BENCH_REPEAT") ? atoi(getenv("GRANULA_BENCH_REPEAT")) : 1;
  double skin = getenv("GRANULA_BENCH_SKIN") ? atof(getenv("GRANULA_BENCH_SKIN")) : 0.0;
  const char *only = getenv("GRANULA_BENCH_ONLY"); /* e.g. "flow" or "flow-roll-1" */
  const int energy = getenv("GRANULA_BENCH_ENERGY") ? atoi(getenv("GRANULA_BENCH_ENERGY")) != 0 : 1;
  if (steps < 1 || repeat < 1) return 1;
  const char *files[2] = {"column20k_flow.txt", "column20k_packed.txt"};
  const double xr[2] = {0.12, 0.04};
  printf("granula %s DEM bench: %ld steps per case, best of %d; ns per particle-step; energy tracking %s\n",
         granula_version_string(), steps, repeat, energy ? "on" : "off");
  if (skin > 0)
    printf("neighbour skin %g m (GRANULA_BENCH_SKIN); rebld = list builds so far, the first one at setup included\n", skin);
  else
    printf("neighbour skin: the default, 0.05 x the largest diameter (0.1 mm here); rebld = list builds so far, the first "
           "one at setup included\n");
  printf("%-8s %-8s %3s %9s %9s %9s %8s | split %%: %5s %5s %5s | %6s %6s %5s\n", "state", "rolling", "thr", "ns/p-step",
         "cpu-ns", "B/particle", "speedup", "neigh", "contact", "integ", "pairs/p", "cont/p", "rebld");
  for (int f = 0; f < 3; f++) {
    const int fi = f == 2 ? 0 : f, hertz = f == 2; /* case 2: the flowing column, Hertz-Mindlin */
    const char *state = f == 0 ? "flow" : f == 1 ? "packed" : "flow-hm";
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, files[fi]);
    scene s;
    if (load(path, &s)) {
      fprintf(stderr, "bench_dem: cannot read %s (pass the directory as argv[1] or GRANULA_BENCH_DIR)\n", path);
      return 1;
    }
    for (int roll = 1; roll >= 0; roll--) {
      double ns1 = 0;
      for (int thr = 1; thr <= 2; thr++) {
        char tag[64];
        snprintf(tag, sizeof tag, "%s-%s-%d", state, roll ? "roll" : "noroll", thr);
        if (only && !strstr(tag, only)) continue;
        result best = {0};
        for (int k = 0; k < repeat; k++) {
          result r = run(&s, xr[fi], thr, roll, steps, skin, energy, hertz);
          if (k == 0 || r.ns < best.ns) best = r;
        }
        if (thr == 1) ns1 = best.ns;
        double tot = best.split[0] + best.split[1] + best.split[2];
        printf("%-8s %-8s %3d %9.1f %9.1f %9.0f %8s | split %%: %5.1f %5.1f %5.1f | %6.2f %6.2f %5.0f\n",
               state, roll ? "on" : "off", thr, best.ns, best.cpu_ns, best.bytes,
               thr == 2 && ns1 > 0 ? (snprintf(tag, sizeof tag, "%.2f", ns1 / best.ns), tag) : "-", 100 * best.split[0] / tot,
               100 * best.split[1] / tot, 100 * best.split[2] / tot, best.pairs / (double)s.n, best.contacts / (double)s.n,
               best.rebuilds);
        fflush(stdout);
      }
    }
    if (f == 0 && energy && (!only || strstr(only, "noenergy"))) {
      result best = {0};
      for (int k = 0; k < repeat; k++) {
        result r = run(&s, xr[f], 1, 1, steps, skin, 0, 0);
        if (k == 0 || r.ns < best.ns) best = r;
      }
      printf("(flow, rolling on, 1 thread, energy tracking off: %.1f ns, cpu %.1f ns per particle-step)\n", best.ns,
             best.cpu_ns);
    }
    free(s.pos);
    free(s.vel);
    free(s.omega);
    free(s.rad);
  }
  printf("peers (flow, rolling, 1 core): LIGGGHTS 3.8 98 ns (68 on 2), LAMMPS 110 (63); packed: 159, 208\n");
  return 0;
}
