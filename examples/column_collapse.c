/* column_collapse.c -- a dry, plane-strain granular column collapse (what
 * `make demo` runs), after Zhao thesis Ch. 5 and Appendix C (SD2), compared
 * with the scaling of Lube et al. (2005) (thesis Eqs. 2.1-2.2).
 *
 *   1. a rough floor of fixed spheres (same size distribution) on z = 0;
 *   2. spheres inserted at random without overlap between a frictionless
 *      back wall (x = 0) and a gate (x = L0), y periodic (a slice a few
 *      grains thick: plane strain), settled under gravity (a little
 *      contact damping during this preparation only);
 *   3. grains above H0 = a L0 removed, a short re-settle;
 *   4. gate removed at t = 0; the column collapses with the thesis's
 *      contact law (undamped linear springs, tan 30 deg, beta = 1,
 *      eta = 0.1) until the kinetic energy has almost vanished;
 *   5. normalized runout (L_f - L0)/L0 and deposit height H_f/L0 printed
 *      next to Lube et al. (2005); the deposit written to a CSV file.
 *
 * Scaled gravity g = 981 m/s^2 as in Appendix C (ERRATA 8), dt = 1e-7 s
 * (ERRATA 9).  The runout front is the 99 % / 1 % mass split of the
 * thesis (Ch. 5.1).  Only the public API is used.
 *
 * Usage: column_collapse [a [L0_in_diameters [threads]]]
 *        defaults: a = 3.3, L0 = 10 D (rounded to whole 2.5 mm floor pitches), one thread.
 *        (About 1,400 grains are too few to share: on 2 cores the hand-off to a
 *        second thread costs more per step than it saves, measured 148 s on 2
 *        threads against 103 s on one, same result to the bit.  Pass 0 for all cores
 *        on bigger columns.)
 * Build: cc column_collapse.c $(pkg-config --cflags --libs granula) -lm
 */
#include <granula.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define CHECK(call)                                                             \
  do {                                                                          \
    int st_ = (call);                                                           \
    if (st_ != GRANULA_OK) {                                                    \
      char msg_[512];                                                           \
      granula_ctx_last_error(ctx, msg_, sizeof msg_);                           \
      fprintf(stderr, "%s: %s (%s)\n", #call, granula_status_name(st_), msg_); \
      exit(EXIT_FAILURE);                                                       \
    }                                                                           \
  } while (0)

static const double PI = 3.14159265358979323846;

/* ---- parameters (Zhao thesis Table 4-1, Appendix C) ---- */
static const double RHO = 2650.0, KN = 3.0e7, KS = 2.7e7;
static const double THETA_DEG = 30.0, BETA = 1.0, ETA = 0.1;
static const double G = 981.0, DT = 1.0e-7;
static const double DMEAN = 2.0e-3, DMIN = 1.6e-3, DMAX = 2.4e-3; /* uniform in diameter */
static const double FLOOR_PITCH = 2.5e-3;                          /* > DMAX: floor grains never touch */
static const int NY_FLOOR = 3;                                     /* slice width W = 3 x 2.5 mm */

/* splitmix64: deterministic from a seed on every machine */
static uint64_t rng_state = 20260607u;
static double uniform(void) {
  uint64_t z = (rng_state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return (double)(z >> 11) * 0x1.0p-53;
}

static double wall_clock(void) {
  struct timespec ts;
  timespec_get(&ts, TIME_UTC); /* C11 */
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void log_to_stderr(void *user, int level, const char *msg) {
  (void)user;
  fprintf(stderr, "granula[%d]: %s\n", level, msg);
}

/* The simulation and what we read back from it. */
typedef struct {
  granula_ctx *ctx;
  granula_particles *ps;
  int64_t nfloor;       /* fixed floor grains */
  int64_t n;            /* all particles */
  double *x, *r, *m;    /* positions (3n), radii, masses */
  double *fixed;        /* 1.0 for floor grains */
  double z_base;        /* top of the rough floor */
  double L0, W;
} sim;

static void read_back(sim *s) {
  granula_ctx *ctx = s->ctx;
  CHECK(granula_particles_count(s->ps, &s->n));
  s->x = realloc(s->x, sizeof(double) * 3 * (size_t)s->n);
  s->r = realloc(s->r, sizeof(double) * (size_t)s->n);
  s->m = realloc(s->m, sizeof(double) * (size_t)s->n);
  s->fixed = realloc(s->fixed, sizeof(double) * (size_t)s->n);
  if (!s->x || !s->r || !s->m || !s->fixed) {
    fprintf(stderr, "out of memory\n");
    exit(EXIT_FAILURE);
  }
  CHECK(granula_particles_get(s->ps, GRANULA_P_POSITION, 0, s->n, s->x));
  CHECK(granula_particles_get(s->ps, GRANULA_P_RADIUS, 0, s->n, s->r));
  CHECK(granula_particles_get(s->ps, GRANULA_P_MASS, 0, s->n, s->m));
  CHECK(granula_particles_get(s->ps, GRANULA_P_FIXED, 0, s->n, s->fixed));
  s->nfloor = 0;
  for (int64_t i = 0; i < s->n; i++) s->nfloor += s->fixed[i] != 0;
}

static double kinetic(const sim *s) {
  granula_ctx *ctx = s->ctx;
  double kt, kr;
  CHECK(granula_particles_measure(s->ps, GRANULA_M_KINETIC_TRANSLATIONAL, &kt));
  CHECK(granula_particles_measure(s->ps, GRANULA_M_KINETIC_ROTATIONAL, &kr));
  return kt + kr;
}

/* Surface height above the floor: the highest grain top in bins of width
 * DMEAN over [x0, x1); returns the maximum and (via mean) the bin mean. */
static double surface(const sim *s, double x0, double x1, double *mean) {
  int nb = (int)ceil((x1 - x0) / DMEAN);
  double *top = calloc((size_t)nb, sizeof(double));
  if (!top) exit(EXIT_FAILURE);
  for (int64_t i = 0; i < s->n; i++) {
    if (s->fixed[i] != 0) continue;
    double x = s->x[3 * i];
    if (x < x0 || x >= x1) continue;
    int b = (int)((x - x0) / DMEAN);
    if (b >= nb) b = nb - 1;
    double h = s->x[3 * i + 2] + s->r[i] - s->z_base;
    if (h > top[b]) top[b] = h;
  }
  double mx = 0, sum = 0;
  for (int b = 0; b < nb; b++) {
    sum += top[b];
    if (top[b] > mx) mx = top[b];
  }
  if (mean) *mean = sum / nb;
  free(top);
  return mx;
}

static int cmp_x(const void *a, const void *b) {
  const double *p = a, *q = b;
  return (p[0] > q[0]) - (p[0] < q[0]);
}

/* Runout: the x of the 99 % / 1 % mass split (Zhao thesis Ch. 5.1).
 * Grains that left the box (GRANULA_M_LOST) count as ahead of the front:
 * m0 is the column's mass before the gate opened. */
static double front(const sim *s, double m0) {
  int64_t n = s->n - s->nfloor;
  double *xm = malloc(sizeof(double) * 2 * (size_t)n), mtot = 0;
  if (!xm) exit(EXIT_FAILURE);
  int64_t k = 0;
  for (int64_t i = 0; i < s->n; i++) {
    if (s->fixed[i] != 0) continue;
    xm[2 * k] = s->x[3 * i];
    xm[2 * k + 1] = s->m[i];
    mtot += xm[2 * k + 1];
    k++;
  }
  qsort(xm, (size_t)n, 2 * sizeof(double), cmp_x);
  double acc = m0 > mtot ? m0 - mtot : 0.0, xf = xm[2 * (n - 1)];
  if (m0 < mtot) m0 = mtot;
  for (int64_t i = n - 1; i >= 0; i--) {
    acc += xm[2 * i + 1];
    if (acc >= 0.01 * m0) {
      xf = xm[2 * i];
      break;
    }
  }
  free(xm);
  return xf;
}

/* Random sequential insertion of n grains into [x0,x1] x [0,W) x [z0,z1]
 * without overlap (y periodic), through a uniform grid of cells. */
static int64_t insert_column(double x0, double x1, double W, double z0, double z1, int64_t n, double *pos,
                             double *rad) {
  const double h = DMAX;
  int nx = (int)ceil((x1 - x0) / h) + 1, ny = (int)floor(W / h), nz = (int)ceil((z1 - z0) / h) + 1;
  if (ny < 1) ny = 1;
  double hy = W / ny;
  int64_t ncell = (int64_t)nx * ny * nz, placed = 0;
  int64_t *head = malloc(sizeof(int64_t) * (size_t)ncell), *next = malloc(sizeof(int64_t) * (size_t)n);
  if (!head || !next) exit(EXIT_FAILURE);
  for (int64_t c = 0; c < ncell; c++) head[c] = -1;
  int64_t attempts = 0;
  while (placed < n && attempts < 200 * n) {
    attempts++;
    double r = 0.5 * (DMIN + (DMAX - DMIN) * uniform());
    double p[3] = {x0 + r + (x1 - x0 - 2 * r) * uniform(), W * uniform(), z0 + r + (z1 - z0 - 2 * r) * uniform()};
    int cx = (int)((p[0] - x0) / h), cy = (int)(p[1] / hy), cz = (int)((p[2] - z0) / h);
    if (cy >= ny) cy = ny - 1;
    int ok = 1;
    for (int dy = -1; dy <= 1 && ok; dy++) {
      if ((ny == 1 && dy != 0) || (ny == 2 && dy == 1)) continue; /* each periodic cell once */
      int iy = ((cy + dy) % ny + ny) % ny;
      for (int dx = -1; dx <= 1 && ok; dx++)
        for (int dz = -1; dz <= 1 && ok; dz++) {
          int ix = cx + dx, iz = cz + dz;
          if (ix < 0 || ix >= nx || iz < 0 || iz >= nz) continue;
          for (int64_t j = head[((int64_t)iz * ny + iy) * nx + ix]; j >= 0 && ok; j = next[j]) {
            double d0 = p[0] - pos[3 * j], d1 = p[1] - pos[3 * j + 1], d2 = p[2] - pos[3 * j + 2];
            d1 -= W * floor(d1 / W + 0.5);
            double rr = r + rad[j];
            if (d0 * d0 + d1 * d1 + d2 * d2 < rr * rr) ok = 0;
          }
        }
    }
    if (!ok) continue;
    memcpy(pos + 3 * placed, p, sizeof p);
    rad[placed] = r;
    int64_t c = ((int64_t)cz * ny + cy) * nx + cx;
    next[placed] = head[c];
    head[c] = placed;
    placed++;
  }
  free(head);
  free(next);
  return placed;
}

int main(int argc, char **argv) {
  double a_target = argc > 1 ? atof(argv[1]) : 3.3;
  double L0_d = argc > 2 ? atof(argv[2]) : 10.0;
  int threads = argc > 3 ? atoi(argv[3]) : 1;
  if (!(a_target > 0.2 && a_target < 20) || !(L0_d >= 4 && L0_d <= 100)) {
    fprintf(stderr, "usage: %s [a (0.2..20) [L0 in diameters (4..100) [threads]]]\n", argv[0]);
    return EXIT_FAILURE;
  }
  setvbuf(stdout, NULL, _IOLBF, 0); /* progress lines appear as they are printed */
  double t_start = wall_clock();
  sim S;
  memset(&S, 0, sizeof S);
  granula_ctx *ctx = NULL;
  if (granula_ctx_create(NULL, NULL, &ctx) != GRANULA_OK) return EXIT_FAILURE;
  S.ctx = ctx;
  CHECK(granula_ctx_set_log(ctx, GRANULA_LOG_WARN, log_to_stderr, NULL));
  CHECK(granula_ctx_set_threads(ctx, threads));
  int nthreads;
  CHECK(granula_ctx_get_threads(ctx, &nthreads));

  /* L0 a whole number of floor pitches, so that no floor grain straddles the gate */
  const double L0 = FLOOR_PITCH * fmax(2.0, round(L0_d * DMEAN / FLOOR_PITCH));
  const double H0 = a_target * L0, W = NY_FLOOR * FLOOR_PITCH;
  const double xmax = L0 * (3.0 + 3.0 * pow(a_target, 2.0 / 3.0)) + 10 * DMEAN; /* ~1.6x Lube's runout */
  S.L0 = L0;
  S.W = W;
  CHECK(granula_particles_create(ctx, &S.ps));
  granula_particles *ps = S.ps;
  {
    const double lo[3] = {-0.005, 0.0, -0.005}, hi[3] = {xmax, W, 3.0 * H0 + 0.05};
    const int per[3] = {0, 1, 0};
    CHECK(granula_particles_set_box(ps, lo, hi, per));
  }
  const double g[3] = {0, 0, -G};
  CHECK(granula_particles_set_gravity(ps, g));
  CHECK(granula_particles_set_timestep(ps, DT));

  /* grains: the thesis's law; walls: frictionless (Zhao thesis Ch. 5.1) */
  int grain, smooth;
  CHECK(granula_particles_add_material(ps, &grain));
  CHECK(granula_particles_add_material(ps, &smooth));
  const int mats[2] = {grain, smooth};
  for (int k = 0; k < 2; k++) {
    int mm = mats[k];
    CHECK(granula_particles_set_material(ps, mm, GRANULA_MAT_DENSITY, RHO));
    CHECK(granula_particles_set_material(ps, mm, GRANULA_MAT_KN, KN));
    CHECK(granula_particles_set_material(ps, mm, GRANULA_MAT_KS, KS));
    CHECK(granula_particles_set_material(ps, mm, GRANULA_MAT_FRICTION, k == 0 ? tan(THETA_DEG * PI / 180) : 0.0));
    CHECK(granula_particles_set_material(ps, mm, GRANULA_MAT_ROLLING_BETA, k == 0 ? BETA : 0.0));
    CHECK(granula_particles_set_material(ps, mm, GRANULA_MAT_ROLLING_ETA, k == 0 ? ETA : 0.0));
  }
  int w_floor, w_back, w_gate;
  {
    const double o[3] = {0, 0, 0}, nz[3] = {0, 0, 1}, nx[3] = {1, 0, 0};
    const double pg[3] = {L0, 0, 0}, mx[3] = {-1, 0, 0};
    CHECK(granula_particles_add_wall(ps, o, nz, smooth, &w_floor)); /* under the rough floor */
    CHECK(granula_particles_add_wall(ps, o, nx, smooth, &w_back));
    CHECK(granula_particles_add_wall(ps, pg, mx, smooth, &w_gate));
  }

  /* 1. rough floor: one layer of fixed grains on a 2.5 mm grid.  Walls
   * are infinite planes, so the grains in front of the gate (x > L0) are
   * added only when the gate is removed (step 4); their radii are drawn
   * now, so the floor is the same whatever the column does. */
  int nfx = (int)(xmax / FLOOR_PITCH), nfx_in = (int)llround(L0 / FLOOR_PITCH);
  int64_t nf = (int64_t)nfx * NY_FLOOR;
  double *fpos = malloc(sizeof(double) * 3 * (size_t)nf), *frad = malloc(sizeof(double) * (size_t)nf);
  int *fmat = malloc(sizeof(int) * (size_t)nf);
  int64_t *fids = malloc(sizeof(int64_t) * (size_t)nf);
  if (!fpos || !frad || !fmat || !fids) return EXIT_FAILURE;
  double rsum = 0;
  int64_t nf_in = 0, nf_out = 0;
  for (int pass = 0; pass < 2; pass++) /* grains under the column first, then the rest */
    for (int64_t i = 0; i < nf; i++) {
      int ix = (int)(i % nfx), iy = (int)(i / nfx);
      if ((ix < nfx_in) != (pass == 0)) continue;
      int64_t k = pass == 0 ? nf_in++ : nfx_in * NY_FLOOR + nf_out++;
      frad[k] = 0.5 * (DMIN + (DMAX - DMIN) * uniform());
      fpos[3 * k] = FLOOR_PITCH * (0.5 + ix);
      fpos[3 * k + 1] = FLOOR_PITCH * (0.5 + iy);
      fpos[3 * k + 2] = frad[k];
      fmat[k] = grain;
      rsum += frad[k];
    }
  CHECK(granula_particles_add(ps, (size_t)nf_in, fpos, NULL, frad, fmat, fids));
  CHECK(granula_particles_set_fixed(ps, (size_t)nf_in, fids, 1));
  S.nfloor = nf_in;
  S.z_base = 2.0 * rsum / (double)nf; /* mean top of the floor grains */
  double *pos, *rad;
  int *mat;

  /* 2. the column: enough grains for a = a_target at solid fraction 0.62
   * (the excess is trimmed after settling), inserted loosely over a
   * height that gives solid fraction ~0.3 */
  double vmean = PI / 6.0 * (pow(DMAX, 4) - pow(DMIN, 4)) / (4.0 * (DMAX - DMIN)); /* <D^3> pi/6 */
  int64_t nc = (int64_t)(0.62 * L0 * H0 * W / vmean);
  double zlo = S.z_base + 0.1e-3, zhi = zlo + H0 * 0.62 / 0.30;
  pos = malloc(sizeof(double) * 3 * (size_t)nc);
  rad = malloc(sizeof(double) * (size_t)nc);
  mat = malloc(sizeof(int) * (size_t)nc);
  if (!pos || !rad || !mat) return EXIT_FAILURE;
  int64_t placed = insert_column(0.0, L0, W, zlo, zhi, nc, pos, rad);
  for (int64_t i = 0; i < placed; i++) mat[i] = grain;
  CHECK(granula_particles_add(ps, (size_t)placed, pos, NULL, rad, mat, NULL));
  free(pos);
  free(rad);
  free(mat);
  printf("column collapse: a = %.2f, L0 = %.1f mm (%.0f D), slice W = %.1f mm (y periodic), g = %.0f m/s^2, "
         "dt = %.0e s, %d thread%s\n",
         a_target, 1e3 * L0, L0_d, 1e3 * W, G, DT, nthreads, nthreads == 1 ? "" : "s");
  printf("  %lld floor grains (fixed; those beyond the gate are added when it opens), %lld column grains, D uniform in [%.1f, %.1f] mm\n", (long long)nf,
         (long long)placed, 1e3 * DMIN, 1e3 * DMAX);

  /* settling: a little normal damping speeds the preparation; it is set
   * back to zero (the thesis's value) before the gate opens */
  CHECK(granula_particles_set_material(ps, grain, GRANULA_MAT_DAMPING_NORMAL, 0.3));
  double mcol = 0;
  read_back(&S);
  for (int64_t i = 0; i < S.n; i++) mcol += S.fixed[i] != 0 ? 0.0 : S.m[i];
  const double e_ref = mcol * G * H0; /* energy scale */
  double t_settle = 0;
  const int64_t chunk = 2000; /* 0.2 ms */
  for (int pass = 0; pass < 2; pass++) {
    double tmax = pass == 0 ? 0.04 : 0.005, tmin = pass == 0 ? 0.005 : 0.002, t0;
    CHECK(granula_particles_measure(ps, GRANULA_M_TIME, &t0));
    for (;;) {
      CHECK(granula_particles_step(ps, chunk));
      double t, ke = kinetic(&S);
      CHECK(granula_particles_measure(ps, GRANULA_M_TIME, &t));
      int done = (t - t0 > tmin && ke < 1e-5 * e_ref) || t - t0 > tmax;
      if (done || fmod(t - t0 + 1e-9, 0.005) < chunk * DT) {
        printf("  settling%s: t = %5.1f ms  E_kin/(M g H0) = %.2e  wall %5.1f s\n", pass ? " (after trim)" : "",
               1e3 * (t - t0), ke / e_ref, wall_clock() - t_start);
      }
      if (done) break;
    }
    read_back(&S);
    if (pass == 0) {
      /* 3. trim the column to H0 */
      int64_t nrem = 0;
      int64_t *rem = malloc(sizeof(int64_t) * (size_t)S.n), *all = malloc(sizeof(int64_t) * (size_t)S.n);
      if (!rem || !all) return EXIT_FAILURE;
      CHECK(granula_particles_get_ids(ps, 0, S.n, all));
      for (int64_t i = 0; i < S.n; i++)
        if (S.fixed[i] == 0 && S.x[3 * i + 2] + S.r[i] - S.z_base > H0) rem[nrem++] = all[i];
      if (nrem) CHECK(granula_particles_remove(ps, (size_t)nrem, rem));
      free(rem);
      free(all);
    }
  }
  CHECK(granula_particles_measure(ps, GRANULA_M_TIME, &t_settle));
  read_back(&S);
  double h0_mean, h0_max = surface(&S, 0.0, L0, &h0_mean);
  double a = h0_mean / L0;
  mcol = 0;
  for (int64_t i = 0; i < S.n; i++) mcol += S.fixed[i] != 0 ? 0.0 : S.m[i];
  double vs = 0;
  for (int64_t i = 0; i < S.n; i++) vs += S.fixed[i] != 0 ? 0.0 : S.m[i] / RHO;
  printf("  settled in %.1f ms (simulated): %lld grains, H0 = %.1f mm (max %.1f), a = H0/L0 = %.2f, "
         "porosity %.3f\n",
         1e3 * t_settle, (long long)(S.n - S.nfloor), 1e3 * h0_mean, 1e3 * h0_max, a, 1.0 - vs / (L0 * h0_mean * W));

  /* 4. open the gate: the thesis's undamped law from here on */
  CHECK(granula_particles_set_material(ps, grain, GRANULA_MAT_DAMPING_NORMAL, 0.0));
  CHECK(granula_particles_wall_remove(ps, w_gate));
  /* the rest of the rough floor, in front of the former gate */
  CHECK(granula_particles_add(ps, (size_t)nf_out, fpos + 3 * nf_in, NULL, frad + nf_in, fmat + nf_in, fids));
  CHECK(granula_particles_set_fixed(ps, (size_t)nf_out, fids, 1));
  free(fpos);
  free(frad);
  free(fmat);
  free(fids);
  double tg, ep0, ed0;
  CHECK(granula_particles_measure(ps, GRANULA_M_TIME, &tg));
  CHECK(granula_particles_measure(ps, GRANULA_M_POTENTIAL, &ep0));
  CHECK(granula_particles_measure(ps, GRANULA_M_DISSIPATED, &ed0));
  double tau = sqrt(h0_mean / G); /* free-fall time scale, [T] = t / tau */
  double ke_peak = 0, kr_max = 0, t_end = tg;
  double next_report = 0;
  for (;;) {
    CHECK(granula_particles_step(ps, chunk));
    double t, kt, kr;
    CHECK(granula_particles_measure(ps, GRANULA_M_TIME, &t));
    CHECK(granula_particles_measure(ps, GRANULA_M_KINETIC_TRANSLATIONAL, &kt));
    CHECK(granula_particles_measure(ps, GRANULA_M_KINETIC_ROTATIONAL, &kr));
    double ke = kt + kr, T = (t - tg) / tau;
    if (ke > ke_peak) ke_peak = ke;
    if (kr > kr_max) kr_max = kr;
    int done = (T > 4.0 && ke < 1e-2 * ke_peak) || T > 8.0;
    if (T >= next_report || done) {
      read_back(&S);
      double xf = front(&S, mcol);
      printf("  [T] = %5.2f  t = %6.2f ms  E_kin/E_kin,peak = %.2e  (L-L0)/L0 = %5.2f  wall %5.1f s\n", T,
             1e3 * (t - tg), ke / (ke_peak > 0 ? ke_peak : 1), (xf - L0) / L0, wall_clock() - t_start);
      fflush(stdout);
      next_report += 0.5;
    }
    if (done) {
      t_end = t;
      break;
    }
  }

  /* 5. the deposit */
  read_back(&S);
  double lf = front(&S, mcol), hf = surface(&S, 0.0, lf + DMEAN, NULL);
  double ep1, ed1, lost;
  CHECK(granula_particles_measure(ps, GRANULA_M_POTENTIAL, &ep1));
  CHECK(granula_particles_measure(ps, GRANULA_M_DISSIPATED, &ed1));
  CHECK(granula_particles_measure(ps, GRANULA_M_LOST, &lost));
  double run = (lf - L0) / L0, hgt = hf / L0;
  /* Lube et al. (2005), Zhao thesis Eqs. 2.1-2.2; 1.8 < a <= 2.8 is a
   * transition band (ERRATA 11) where both branches are shown */
  double lube_run_lo = 1.2 * a, lube_run_hi = 1.9 * pow(a, 2.0 / 3.0);
  double lube_h = a <= 1.15 ? a : pow(a, 0.4);
  printf("\nfinal deposit after [T] = %.2f (t = %.1f ms), %.0f grains lost from the box\n", (t_end - tg) / tau,
         1e3 * (t_end - tg), lost);
  printf("                          granula    Lube et al. (2005)\n");
  if (a <= 1.8)
    printf("  (L_f - L0)/L0           %6.2f     %6.2f   (1.2 a)\n", run, lube_run_lo);
  else if (a > 2.8)
    printf("  (L_f - L0)/L0           %6.2f     %6.2f   (1.9 a^(2/3))\n", run, lube_run_hi);
  else
    printf("  (L_f - L0)/L0           %6.2f     %6.2f .. %.2f (transition band: 1.2 a .. 1.9 a^(2/3))\n", run,
           lube_run_lo, lube_run_hi);
  printf("  H_f/L0                  %6.2f     %6.2f   (%s)\n", hgt, lube_h, a <= 1.15 ? "a" : "a^(2/5)");
  printf("  a = H0/L0 = %.2f, L_f = %.1f mm (99 %%/1 %% mass front), H_f = %.1f mm\n", a, 1e3 * lf, 1e3 * hf);
  printf("  energy: potential released %.3e J, dissipated %.3e J; peak E_kin %.2f %% and peak rotational E_kin "
         "%.2f %% of the released energy\n",
         ep0 - ep1, ed1 - ed0, 100 * ke_peak / (ep0 - ep1), 100 * kr_max / (ep0 - ep1));

  const char *csv = "column_collapse_deposit.csv";
  FILE *f = fopen(csv, "w");
  if (f) {
    fprintf(f, "# column collapse deposit, a = %.3f, L0 = %.4f m, W = %.4f m; floor grains omitted\n", a, L0, W);
    fprintf(f, "x,z,r\n");
    for (int64_t i = 0; i < S.n; i++)
      if (S.fixed[i] == 0) fprintf(f, "%.6e,%.6e,%.6e\n", S.x[3 * i], S.x[3 * i + 2], S.r[i]);
    fclose(f);
    printf("  deposit (x, z, r of %lld grains) written to %s\n", (long long)(S.n - S.nfloor), csv);
  } else {
    fprintf(stderr, "could not write %s\n", csv);
  }
  printf("  wall time %.1f s (CPU time of this process %.1f s, all threads)\n", wall_clock() - t_start,
         (double)clock() / CLOCKS_PER_SEC);

  free(S.x);
  free(S.r);
  free(S.m);
  free(S.fixed);
  CHECK(granula_particles_destroy(ps));
  granula_ctx_destroy(ctx);
  return EXIT_SUCCESS;
}
