/* collapse_air_drag.c -- does still air change a dry granular column
 * collapse?  The thesis's "semi-coupling" (Zhao thesis Ch. 5.4.10,
 * Eqs. 5.20-5.21): the same column is collapsed twice, in vacuum and in
 * still air, and the normalized runouts and deposit heights are compared.
 * The thesis finds the air's effect negligible for a < 7 and slight above.
 *
 *   1. one column, prepared as in collapse_series.c (rough floor, dense
 *      column between a back wall and a gate, trimmed to H0 = a L0, the
 *      thesis's contact law: theta = 30 deg, beta = 1, eta = 0.1, undamped);
 *   2. the gate is removed and the state at the release kept in memory
 *      (granula_particles_save), so both runs start bit for bit the same;
 *   3. run A: no air.  Run B: the checkpoint reloaded, then every grain
 *      feels the air (below), refreshed every 0.05 [T], [T] = t / sqrt(H0/g);
 *   4. each run ends when the 99%/1% front (Ch. 5.1) has not moved for
 *      0.5 [T] past [T] = 2.5 (at most 8); the deposit height is the
 *      highest contact point (Ch. 5.3.1).
 *
 * The air (Eq. 5.20 with ERRATA 4): drag F_d = -1/2 C_d rho_f (pi d^2/4) |v| v
 * with C_d(Re) of Brown and Lawler (2003) (Eq. 5.21), Re = rho_f d |v| / mu,
 * rho_f = 1.204 kg/m^3 and mu = 1.81e-5 Pa s (air at 20 C; the thesis's
 * 1.702 Pa s is a misprint), plus the buoyancy rho_f g V_p, upward.  The
 * drag is handed to the engine as a linear drag toward u = 0 with
 * c = C_d rho_f pi d^2 |v| / 8 (GRANULA_P_DRAG_COEFF, integrated exactly, so
 * stable for any c), the buoyancy as GRANULA_P_EXTERNAL_FORCE.
 *
 * A collapse of a few thousand grains is chaotic: any small force can move
 * the final front by about as much as a different random packing does (in
 * the validation, tests/validate/collapse_drag.c and docs/experiments.md,
 * two packings at a = 3.3 end 7% apart).  So the program also prints the
 * energy the air took out, -W_ext / E0 with E0 = M g H0 / 2 (Ch. 5.4.2), a
 * smooth measure, next to the energy the contacts dissipate.
 *
 * Usage: collapse_air_drag [a [L0_in_D10 [out.csv]]]
 *        defaults: a = 3.3, L0 = 12 D10 (2130 grains; 50-60 CPU s for the
 *        preparation and both runs), no CSV.  The CSV has [T] and the
 *        runout (L - L0)/L0 without and with air every 0.05 [T]; a run that
 *        has stopped keeps its final value.
 * Build: cc collapse_air_drag.c $(pkg-config --cflags --libs granula) -lm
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
static const double D10 = 2e-3, RHO = 2650, G = 981; /* Appendix C: 100 g (ERRATA 8) */
static const double PSD_D[5] = {1.8e-3, 2.0e-3, 2.4e-3, 3.0e-3, 3.6e-3}, PSD_P[5] = {0, 10, 50, 85, 100};
static const double RHO_AIR = 1.204, MU_AIR = 1.81e-5; /* ERRATA 4 */
static const double DT_SAMPLE = 0.05;                  /* [T] between samples and drag refreshes */
enum { NMAX = 160 };                                   /* samples: [T] <= 8 */

static double wall_clock(void) {
  struct timespec ts;
  timespec_get(&ts, TIME_UTC); /* C11 */
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void *xmalloc(size_t n) {
  void *p = malloc(n ? n : 1);
  if (!p) {
    fprintf(stderr, "out of memory\n");
    exit(EXIT_FAILURE);
  }
  return p;
}

/* Brown and Lawler (2003), Zhao thesis Eq. 5.21 (Re = 0: no motion, no drag) */
static double cd_brown_lawler(double re) {
  if (re <= 0) return 0;
  return 24 / re * (1 + 0.150 * pow(re, 0.681)) + 0.407 / (1 + 8710 / re);
}

/* An in-memory checkpoint: the stream granula_particles_save writes. */
typedef struct {
  unsigned char *data;
  size_t n, cap, pos;
} membuf;

static int mem_write(void *user, const void *data, size_t n) {
  membuf *b = user;
  if (b->n + n > b->cap) {
    size_t cap = 2 * (b->n + n);
    unsigned char *p = realloc(b->data, cap);
    if (!p) return -1;
    b->data = p, b->cap = cap;
  }
  memcpy(b->data + b->n, data, n);
  b->n += n;
  return 0;
}

static size_t mem_read(void *user, void *buf, size_t n) {
  membuf *b = user;
  if (n > b->n - b->pos) n = b->n - b->pos;
  memcpy(buf, b->data + b->pos, n);
  b->pos += n;
  return n;
}

/* The prepared column. */
typedef struct {
  double L0, H0, xmax, zb; /* width, nominal height, box end, mean top of the floor grains */
  double a_meas, M, E0;    /* measured aspect ratio, mass of the free grains, M g H0 / 2 */
  double tau, dt;          /* sqrt(H0/g), time step */
  int64_t grains;
} column;

/* Steps 1-2: build the column in ps and open the gate. */
static void prepare(granula_ctx *ctx, granula_particles *ps, double a, double L0, column *c) {
  const double W = 12.5e-3, H0 = a * L0, xmax = L0 * (3 + 4 * pow(a, 2.0 / 3.0));
  /* as collapse_series.c: [eps] = rho g H0 (1-n) / (K_n/D) ten times the thesis's SD1, K_n grows with L0 */
  const double kn = 3e7 * (L0 / 0.05) / 10, dt = 0.164 * sqrt(RHO * PI / 6 * pow(D10, 3) / kn); /* ERRATA 9 */
  const double lo[3] = {-0.005, 0, -0.005}, hi[3] = {xmax, W, 2.6 * H0 + 0.03}, g[3] = {0, 0, -G};
  const int per[3] = {0, 1, 0};
  CHECK(granula_particles_set_box(ps, lo, hi, per));
  CHECK(granula_particles_set_gravity(ps, g));
  CHECK(granula_particles_set_timestep(ps, dt));
  int sand, smooth;
  CHECK(granula_particles_add_material(ps, &sand));
  CHECK(granula_particles_add_material(ps, &smooth));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_DENSITY, RHO));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_KN, kn));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_KS, 0.9 * kn));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_ROLLING_BETA, 1.0));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_FRICTION, 0.0)); /* dense deposition first */
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.3));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_TANGENTIAL, 0.3));
  CHECK(granula_particles_set_material(ps, smooth, GRANULA_MAT_KN, kn));
  CHECK(granula_particles_set_material(ps, smooth, GRANULA_MAT_FRICTION, 0.0));
  granula_psd *psd;
  CHECK(granula_psd_create_table(ctx, 5, PSD_D, PSD_P, GRANULA_PSD_BY_MASS, 1, &psd));
  /* rough floor in two pieces (no grain straddles the gate); floor, back wall and gate */
  const double f1lo[2] = {0, 0}, f1hi[2] = {L0, W}, f2lo[2] = {L0, 0}, f2hi[2] = {xmax - 0.002, W};
  const int fper[2] = {0, 1};
  CHECK(granula_scene_add_floor(ps, psd, f1lo, f1hi, fper, 0.0, sand, NULL, NULL));
  CHECK(granula_scene_add_floor(ps, psd, f2lo, f2hi, fper, 0.0, sand, NULL, NULL));
  const double o[3] = {0, 0, 0}, up[3] = {0, 0, 1}, xn[3] = {1, 0, 0}, gp[3] = {L0, 0, 0}, gn[3] = {-1, 0, 0};
  int wf, wb, gate;
  CHECK(granula_particles_add_wall(ps, o, up, smooth, &wf));
  CHECK(granula_particles_add_wall(ps, o, xn, smooth, &wb));
  CHECK(granula_particles_add_wall(ps, gp, gn, smooth, &gate));
  /* a loose column (solid fraction 0.3) above the floor grains (dmax = 3.6 mm) */
  double vm;
  CHECK(granula_psd_mean_volume(psd, &vm));
  size_t n = (size_t)(1.04 * 0.63 * L0 * H0 * W / vm), placed;
  double *x = xmalloc(3 * n * sizeof *x), *r = xmalloc(n * sizeof *r);
  int *mat = xmalloc(n * sizeof *mat);
  const double clo[3] = {0, 0, 3.7e-3}, chi[3] = {L0, W, 3.7e-3 + H0 * 1.04 * 0.63 / 0.3};
  CHECK(granula_pack_random(psd, 2, clo, chi, per, n, 300, 0.0, x, r, &placed, NULL));
  for (size_t i = 0; i < placed; i++) mat[i] = sand;
  CHECK(granula_particles_add(ps, placed, x, NULL, r, mat, NULL));
  free(x), free(r), free(mat);
  const double tau = sqrt(H0 / G), Mload = RHO * vm * (double)placed;
  const int64_t chunk = (int64_t)(DT_SAMPLE * tau / dt) + 1;
  CHECK(granula_scene_deposit(ps, 1e-5 * Mload * G * H0, 12 * tau, chunk, NULL, NULL, NULL, NULL));
  /* trim: remove the free grains whose top is above zb + H0 */
  int64_t np, nrem = 0;
  CHECK(granula_particles_count(ps, &np));
  double *px = xmalloc(3 * (size_t)np * sizeof *px), *pr = xmalloc((size_t)np * sizeof *pr);
  double *fx = xmalloc((size_t)np * sizeof *fx), *pm = xmalloc((size_t)np * sizeof *pm);
  int64_t *ids = xmalloc((size_t)np * sizeof *ids);
  CHECK(granula_particles_get(ps, GRANULA_P_POSITION, 0, np, px));
  CHECK(granula_particles_get(ps, GRANULA_P_RADIUS, 0, np, pr));
  CHECK(granula_particles_get(ps, GRANULA_P_MASS, 0, np, pm));
  CHECK(granula_particles_get(ps, GRANULA_P_FIXED, 0, np, fx));
  CHECK(granula_particles_get_ids(ps, 0, np, ids));
  double zb = 0, nfl = 0, htop = 0, M = 0;
  int64_t grains = 0;
  for (int64_t i = 0; i < np; i++)
    if (fx[i] != 0) zb += 2 * pr[i], nfl++;
  zb /= nfl;
  for (int64_t i = 0; i < np; i++) {
    if (fx[i] != 0) continue;
    if (px[3 * i + 2] + pr[i] > zb + H0) ids[nrem++] = ids[i];
    else htop = fmax(htop, px[3 * i + 2] + pr[i] - zb), M += pm[i], grains++;
  }
  CHECK(granula_particles_remove(ps, (size_t)nrem, ids));
  free(px), free(pr), free(fx), free(pm), free(ids);
  /* the thesis's contact law, a short re-settle, then no damping (Appendix C) */
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_FRICTION, tan(30 * PI / 180)));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_ROLLING_ETA, 0.1));
  CHECK(granula_scene_deposit(ps, 1e-6 * M * G * H0, 4 * tau, chunk, NULL, NULL, NULL, NULL));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.0));
  CHECK(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_TANGENTIAL, 0.0));
  CHECK(granula_particles_wall_remove(ps, gate));
  granula_psd_destroy(psd);
  *c = (column){L0, H0, xmax, zb, fmin(htop, H0) / L0, M, 0.5 * M * G * H0, tau, dt, grains};
}

/* Still air on every free grain (Eqs. 5.20-5.21, ERRATA 4): the drag
 * coefficient c = 1/2 C_d rho_f (pi d^2/4) |v| from the current velocities
 * and, at the release (first = 1), the buoyancy rho_f g V_p upward. */
static void air_update(granula_ctx *ctx, granula_particles *ps, int first) {
  int64_t n;
  CHECK(granula_particles_count(ps, &n));
  double *v = xmalloc(3 * (size_t)n * sizeof *v), *r = xmalloc((size_t)n * sizeof *r);
  double *fx = xmalloc((size_t)n * sizeof *fx), *c = xmalloc((size_t)n * sizeof *c);
  CHECK(granula_particles_get(ps, GRANULA_P_VELOCITY, 0, n, v));
  CHECK(granula_particles_get(ps, GRANULA_P_RADIUS, 0, n, r));
  CHECK(granula_particles_get(ps, GRANULA_P_FIXED, 0, n, fx));
  for (int64_t i = 0; i < n; i++) {
    const double sp = sqrt(v[3 * i] * v[3 * i] + v[3 * i + 1] * v[3 * i + 1] + v[3 * i + 2] * v[3 * i + 2]);
    const double d = 2 * r[i], re = RHO_AIR * d * sp / MU_AIR;
    c[i] = fx[i] != 0 ? 0 : 0.5 * cd_brown_lawler(re) * RHO_AIR * PI * d * d / 4 * sp;
  }
  CHECK(granula_particles_set(ps, GRANULA_P_DRAG_COEFF, 0, n, c)); /* toward u = 0 (the default) */
  if (first) {
    for (int64_t i = 0; i < n; i++) /* reuse v as the force array */
      v[3 * i] = v[3 * i + 1] = 0, v[3 * i + 2] = fx[i] != 0 ? 0 : RHO_AIR * G * 4.0 / 3.0 * PI * pow(r[i], 3);
    CHECK(granula_particles_set(ps, GRANULA_P_EXTERNAL_FORCE, 0, n, v));
  }
  free(v), free(r), free(fx), free(c);
}

typedef struct {
  double front[NMAX + 1]; /* (L - L0)/L0 at [T] = 0, 0.05, ... */
  int ns;                 /* samples taken */
  double runout, height;  /* final (L_f - L0)/L0, H_f/L0 */
  double air_work;        /* -W_ext / E0: energy taken out by the air */
  double diss;            /* E_diss / E0 in the contacts (friction, rolling) */
  double cpu;             /* CPU seconds of the run */
} run_result;

/* Steps 3-4: one collapse from the released state in ps. */
static void run(granula_ctx *ctx, granula_particles *ps, const column *c, int air, run_result *res) {
  const clock_t c0 = clock();
  const int64_t chunk = (int64_t)(DT_SAMPLE * c->tau / c->dt) + 1;
  double w0, w1, d0, d1, xf;
  if (air) air_update(ctx, ps, 1);
  CHECK(granula_particles_measure(ps, GRANULA_M_EXTERNAL_WORK, &w0));
  CHECK(granula_particles_measure(ps, GRANULA_M_DISSIPATED, &d0));
  CHECK(granula_measure_front(ps, 0, 0.01, &xf));
  res->front[0] = (xf - c->L0) / c->L0;
  int k = 0;
  while (k < NMAX) {
    CHECK(granula_particles_step(ps, chunk));
    if (air) air_update(ctx, ps, 0);
    CHECK(granula_measure_front(ps, 0, 0.01, &xf));
    res->front[++k] = (xf - c->L0) / c->L0;
    /* stopped: past [T] = 2.5, the front still (0.25 D10) over the last 0.5 [T] */
    if (k > 50 && fabs(res->front[k] - res->front[k - 10]) * c->L0 < 0.25 * D10) break;
  }
  res->ns = k + 1;
  res->runout = res->front[k];
  enum { NB = 200 };
  double prof[NB];
  res->height = 0;
  CHECK(granula_measure_profile(ps, 0, 2, 0.0, c->xmax, NB, prof));
  for (int b = 0; b < NB; b++)
    if (!isnan(prof[b])) res->height = fmax(res->height, (prof[b] - c->zb) / c->L0);
  CHECK(granula_particles_measure(ps, GRANULA_M_EXTERNAL_WORK, &w1));
  CHECK(granula_particles_measure(ps, GRANULA_M_DISSIPATED, &d1));
  res->air_work = -(w1 - w0) / c->E0, res->diss = (d1 - d0) / c->E0;
  res->cpu = (double)(clock() - c0) / CLOCKS_PER_SEC;
}

int main(int argc, char **argv) {
  const double a = argc > 1 ? atof(argv[1]) : 3.3, L0d = argc > 2 ? atof(argv[2]) : 12.0;
  if (!(a > 0.2 && a < 20) || !(L0d >= 4 && L0d <= 40)) {
    fprintf(stderr, "usage: %s [a (0.2..20) [L0_in_D10 (4..40) [out.csv]]]\n", argv[0]);
    return EXIT_FAILURE;
  }
  FILE *csv = argc > 3 ? fopen(argv[3], "w") : NULL;
  if (argc > 3 && !csv) {
    perror(argv[3]);
    return EXIT_FAILURE;
  }
  granula_ctx *ctx;
  if (granula_ctx_create(NULL, NULL, &ctx)) return EXIT_FAILURE;
  granula_particles *ps;
  CHECK(granula_particles_create(ctx, &ps));
  column c;
  const double w0 = wall_clock();
  const clock_t c0 = clock();
  prepare(ctx, ps, a, L0d * D10, &c);
  const double cpu_prep = (double)(clock() - c0) / CLOCKS_PER_SEC;
  printf("column: a = %.2f (measured), L0 = %g D10, %lld grains, prepared in %.0f CPU s\n", c.a_meas, L0d,
         (long long)c.grains, cpu_prep);
  membuf ck = {0};
  CHECK(granula_particles_save(ps, mem_write, &ck));

  static run_result R[2];
  run(ctx, ps, &c, 0, &R[0]);
  CHECK(granula_particles_load(ps, mem_read, &ck)); /* back to the release, bit for bit */
  run(ctx, ps, &c, 1, &R[1]);
  free(ck.data);
  const double wall = wall_clock() - w0, cpu = (double)(clock() - c0) / CLOCKS_PER_SEC;

  printf("                   (L_f-L0)/L0   H_f/L0   [T] end   CPU s\n");
  for (int k = 0; k < 2; k++)
    printf("  %-14s  %10.3f  %7.3f  %8.2f  %6.0f\n", k ? "still air" : "no air", R[k].runout, R[k].height,
           DT_SAMPLE * (R[k].ns - 1), R[k].cpu);
  printf("air minus no air: runout %+.1f%%, height %+.1f%%\n", 100 * (R[1].runout - R[0].runout) / R[0].runout,
         100 * (R[1].height - R[0].height) / R[0].height);
  printf("energy taken out by the air (drag + buoyancy): %.2f%% of E0; by the contacts %.0f%% (no air), %.0f%% (air)\n",
         100 * R[1].air_work, 100 * R[0].diss, 100 * R[1].diss);
  printf("thesis (Ch. 5.4.10): %s\n", c.a_meas < 7 ? "no visible change of the runout for a < 7"
                                                      : "a slight change of the runout for a > 7");
  printf("(for scale: two random packings at a = 3.3 end 7%% apart, docs/experiments.md)\n");
  printf("total: %.0f s wall, %.0f s CPU\n", wall, cpu);

  if (csv) {
    fprintf(csv, "T,runout_no_air,runout_air\n");
    const int ns = R[0].ns > R[1].ns ? R[0].ns : R[1].ns;
    for (int s = 0; s < ns; s++) /* a stopped run keeps its final value */
      fprintf(csv, "%.2f,%.4f,%.4f\n", DT_SAMPLE * s, R[0].front[s < R[0].ns ? s : R[0].ns - 1],
              R[1].front[s < R[1].ns ? s : R[1].ns - 1]);
    if (fclose(csv)) {
      perror(argv[3]);
      return EXIT_FAILURE;
    }
  }
  CHECK(granula_particles_destroy(ps));
  granula_ctx_destroy(ctx);
  return EXIT_SUCCESS;
}
