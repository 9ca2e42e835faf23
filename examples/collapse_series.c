/* collapse_series.c -- normalized runout and deposit height of dry granular
 * column collapses against the aspect ratio a = H0/L0 (Zhao thesis Ch. 5.3.2,
 * Fig. 5-10), next to Lube et al. (2005) (thesis Eqs. 2.1-2.2).
 *
 * For each a: a rough floor of fixed grains, a column of grains deposited
 * between a smooth back wall and a gate (frictionless and damped, to the
 * thesis's dense porosity of about 0.37), trimmed to H0, given the thesis's
 * contact law (theta = 30 deg, beta = 1, eta = 0.1, no damping); then the
 * gate is removed and the flow run until it stops.  Runout: the 99%/1% mass
 * front (Ch. 5.1); height: the highest contact point (Ch. 5.3.1).
 *
 * Usage: collapse_series [out.csv|- [L0_in_D10 [a ...]]]
 *        defaults: CSV to stdout, L0 = 8 D10, a = 1 2 3.3
 *        (about 1 to 3 CPU minutes per column at L0 = 8 D10).
 * The validated, larger version is tests/validate/collapse_validate.c.
 * Build: cc collapse_series.c $(pkg-config --cflags --libs granula) -lm
 */
#include <granula.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TRY(call)                                                              \
  do {                                                                         \
    int st_ = (call);                                                          \
    if (st_) {                                                                 \
      char m_[512];                                                            \
      granula_ctx_last_error(ctx, m_, sizeof m_);                              \
      fprintf(stderr, "%s: %s\n", #call, m_);                                  \
      exit(EXIT_FAILURE);                                                      \
    }                                                                          \
  } while (0)

static const double PI = 3.14159265358979323846;
static const double D10 = 2e-3, RHO = 2650, G = 981; /* Appendix C: 100 g (ERRATA 8) */
static const double PSD_D[5] = {1.8e-3, 2.0e-3, 2.4e-3, 3.0e-3, 3.6e-3}, PSD_P[5] = {0, 10, 50, 85, 100};

/* one collapse; writes (L_f - L0)/L0, H_f/L0, the measured a and the grain count */
static void collapse(granula_ctx *ctx, double a, double L0, double *run, double *hgt, double *a_meas, double *ngr) {
  const double W = 12.5e-3, H0 = a * L0, xmax = L0 * (3 + 4 * pow(a, 2.0 / 3.0));
  /* [eps] = rho g H0 (1-n) / (K_n/D) of the thesis's SD1 times 10 (its T3 range): K_n grows with L0 */
  const double kn = 3e7 * (L0 / 0.05) / 10, dt = 0.164 * sqrt(RHO * PI / 6 * pow(D10, 3) / kn);
  granula_particles *ps;
  TRY(granula_particles_create(ctx, &ps));
  const double lo[3] = {-0.005, 0, -0.005}, hi[3] = {xmax, W, 2.6 * H0 + 0.03}, g[3] = {0, 0, -G};
  const int per[3] = {0, 1, 0};
  TRY(granula_particles_set_box(ps, lo, hi, per));
  TRY(granula_particles_set_gravity(ps, g));
  TRY(granula_particles_set_timestep(ps, dt));
  int sand, smooth;
  TRY(granula_particles_add_material(ps, &sand));
  TRY(granula_particles_add_material(ps, &smooth));
  TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_KN, kn));
  TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_KS, 0.9 * kn));
  TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_ROLLING_BETA, 1.0));
  TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_FRICTION, 0.0)); /* deposition first */
  TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.3));
  TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_TANGENTIAL, 0.3));
  TRY(granula_particles_set_material(ps, smooth, GRANULA_MAT_KN, kn));
  TRY(granula_particles_set_material(ps, smooth, GRANULA_MAT_FRICTION, 0.0));
  granula_psd *psd;
  TRY(granula_psd_create_table(ctx, 5, PSD_D, PSD_P, GRANULA_PSD_BY_MASS, 1, &psd));
  /* rough floor in two pieces (no grain straddles the gate), walls */
  const double f1lo[2] = {0, 0}, f1hi[2] = {L0, W}, f2lo[2] = {L0, 0}, f2hi[2] = {xmax - 0.002, W};
  const int fper[2] = {0, 1};
  TRY(granula_scene_add_floor(ps, psd, f1lo, f1hi, fper, 0.0, sand, NULL, NULL));
  TRY(granula_scene_add_floor(ps, psd, f2lo, f2hi, fper, 0.0, sand, NULL, NULL));
  const double o[3] = {0, 0, 0}, up[3] = {0, 0, 1}, xn[3] = {1, 0, 0}, gp[3] = {L0, 0, 0}, gn[3] = {-1, 0, 0};
  int wf, wb, gate;
  TRY(granula_particles_add_wall(ps, o, up, smooth, &wf));
  TRY(granula_particles_add_wall(ps, o, xn, smooth, &wb));
  TRY(granula_particles_add_wall(ps, gp, gn, smooth, &gate));
  const double ztop = 3.7e-3; /* above the highest floor grain (dmax = 3.6 mm) */
  /* loose column (solid fraction 0.3), enough grains for H0 at porosity 0.37 */
  double vm;
  TRY(granula_psd_mean_volume(psd, &vm));
  size_t n = (size_t)(1.04 * 0.63 * L0 * H0 * W / vm), placed;
  double *x = malloc(3 * n * sizeof *x), *r = malloc(n * sizeof *r);
  int *mat = malloc(n * sizeof *mat);
  if (!x || !r || !mat) exit(EXIT_FAILURE);
  const double clo[3] = {0, 0, ztop}, chi[3] = {L0, W, ztop + H0 * 1.04 * 0.63 / 0.3};
  TRY(granula_pack_random(psd, 2, clo, chi, per, n, 300, 0.0, x, r, &placed, NULL));
  for (size_t i = 0; i < placed; i++) mat[i] = sand;
  TRY(granula_particles_add(ps, placed, x, NULL, r, mat, NULL));
  const double tau = sqrt(H0 / G), M = RHO * vm * (double)placed;
  const int64_t chunk = (int64_t)(0.05 * tau / dt) + 1;
  TRY(granula_scene_deposit(ps, 1e-5 * M * G * H0, 12 * tau, chunk, NULL, NULL, NULL, NULL));
  /* trim to H0 (free grains whose top is above zb + H0) */
  int64_t np;
  TRY(granula_particles_count(ps, &np));
  double *px = realloc(x, 3 * (size_t)np * sizeof *px), *pr = realloc(r, (size_t)np * sizeof *pr);
  double *fx = malloc((size_t)np * sizeof *fx);
  int64_t *ids = malloc((size_t)np * sizeof *ids), nrem = 0;
  if (!px || !pr || !fx || !ids) exit(EXIT_FAILURE);
  TRY(granula_particles_get(ps, GRANULA_P_POSITION, 0, np, px));
  TRY(granula_particles_get(ps, GRANULA_P_RADIUS, 0, np, pr));
  TRY(granula_particles_get(ps, GRANULA_P_FIXED, 0, np, fx));
  TRY(granula_particles_get_ids(ps, 0, np, ids));
  double htop = 0, zb = 0, nfl = 0; /* zb: the mean top of the floor grains */
  int64_t ngrain = 0;
  for (int64_t i = 0; i < np; i++)
    if (fx[i] != 0) zb += 2 * pr[i], nfl++;
  zb /= nfl;
  for (int64_t i = 0; i < np; i++) {
    if (fx[i] != 0) continue;
    if (px[3 * i + 2] + pr[i] > zb + H0) ids[nrem++] = ids[i];
    else htop = fmax(htop, px[3 * i + 2] + pr[i] - zb), ngrain++;
  }
  TRY(granula_particles_remove(ps, (size_t)nrem, ids));
  /* the thesis's contact law, a short re-settle, then undamped */
  TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_FRICTION, tan(30 * PI / 180)));
  TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_ROLLING_ETA, 0.1));
  TRY(granula_scene_deposit(ps, 1e-6 * M * G * H0, 4 * tau, chunk, NULL, NULL, NULL, NULL));
  TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_NORMAL, 0.0));
  TRY(granula_particles_set_material(ps, sand, GRANULA_MAT_DAMPING_TANGENTIAL, 0.0));
  /* open the gate; run until the front has not moved for 0.5 [T] past [T] = 2.5 (at most 8) */
  TRY(granula_particles_wall_remove(ps, gate));
  double front[11] = {0}, xf = 0;
  for (int k = 0; k < 160; k++) {
    TRY(granula_particles_step(ps, chunk));
    TRY(granula_measure_front(ps, 0, 0.01, &xf));
    memmove(front, front + 1, 10 * sizeof *front);
    front[10] = xf;
    if (k > 50 && fabs(front[10] - front[0]) < 0.25 * D10) break;
  }
  enum { NB = 200 };
  double prof[NB], hf = 0;
  TRY(granula_measure_profile(ps, 0, 2, 0.0, xmax, NB, prof));
  for (int b = 0; b < NB; b++)
    if (!isnan(prof[b])) hf = fmax(hf, prof[b] - zb);
  *run = (xf - L0) / L0, *hgt = hf / L0, *a_meas = fmin(htop, H0) / L0, *ngr = (double)ngrain;
  free(px), free(pr), free(fx), free(ids), free(mat);
  granula_psd_destroy(psd);
  TRY(granula_particles_destroy(ps));
}

int main(int argc, char **argv) {
  FILE *out = argc > 1 && strcmp(argv[1], "-") != 0 ? fopen(argv[1], "w") : stdout;
  double L0 = (argc > 2 ? atof(argv[2]) : 8.0) * D10;
  static const double def[3] = {1.0, 2.0, 3.3};
  int na = argc > 3 ? argc - 3 : 3;
  if (!out || !(L0 >= 4 * D10)) {
    fprintf(stderr, "usage: %s [out.csv|- [L0_in_D10 (>= 4) [a ...]]]\n", argv[0]);
    return EXIT_FAILURE;
  }
  granula_ctx *ctx;
  if (granula_ctx_create(NULL, NULL, &ctx)) return EXIT_FAILURE;
  fprintf(out, "a,runout,height,lube_runout,lube_height,grains\n");
  for (int k = 0; k < na; k++) {
    double a = argc > 3 ? atof(argv[3 + k]) : def[k], run, hgt, am, ng;
    if (!(a > 0.2 && a < 20)) continue;
    collapse(ctx, a, L0, &run, &hgt, &am, &ng);
    /* Lube et al. (2005): 1.2 a (a <= 1.8), 1.9 a^(2/3) (a > 2.8; between: a transition band, ERRATA 11) */
    double lr = am <= 1.8 ? 1.2 * am : am > 2.8 ? 1.9 * pow(am, 2.0 / 3.0) : NAN;
    double lh = am <= 1.15 ? am : pow(am, 0.4);
    if (isnan(lr)) fprintf(out, "%.3f,%.3f,%.3f,,%.3f,%.0f\n", am, run, hgt, lh, ng); /* band: no value */
    else fprintf(out, "%.3f,%.3f,%.3f,%.3f,%.3f,%.0f\n", am, run, hgt, lr, lh, ng);
    fflush(out);
  }
  if (out != stdout) fclose(out);
  granula_ctx_destroy(ctx);
  return EXIT_SUCCESS;
}
