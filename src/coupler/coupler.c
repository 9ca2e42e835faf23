/* The coupler handle: one particle system and one fluid grid joined into
 * the unresolved DEM-CFD method (Zhao thesis Ch. 3.2, 3.5; docs/theory-coupling.md).
 * Written against the public particle and grid APIs only.
 *
 * One exchange (sequential mode), with W the porosity weights of the
 * particles at the start of the interval:
 *   1. forces on each particle p from the fluid at the start: drag
 *      coefficient c_p and drag velocity u_p = sum_c W_pc u_c (the DEM
 *      integrates F = c_p (u_p - v) exactly), and -V_p grad p (Eq. 3.9) as
 *      the external force;
 *   2. `substeps` DEM steps; the drag impulse each particle received is
 *      then exactly c_p (u_p dt - dx_p), dx_p its displacement, because c_p
 *      and u_p are constant over the interval;
 *   3. the fluid receives minus those impulses with the same weights W
 *      (ERRATA 3): f_c = sum_p W_pc c_p (dx_p/dt - u_p) / V_c, and
 *      beta_c = sum_p W_pc c_p / V_c as the grid's exchange coefficient;
 *      while a coupler uses the grid, the grid applies on each face the
 *      stabilisation beta_f (u_f^old - u_f^new), beta_f = (beta_W +
 *      beta_E)/2, explicit and implicit halves with the same weight, so it
 *      vanishes whenever u does not change and keeps strong drag stable on
 *      the fluid side (docs/theory-coupling.md section 9);
 *   4. porosity from the particles at the end of the interval, then one
 *      fluid step over the same interval dt.
 *
 * Concurrent mode (the parallel data exchange of Zhao thesis Ch. 3.5): at
 * exchange b the DEM thread only takes a snapshot S_b of the particle state
 * (ids, positions, velocities), applies the forces P_b that the fluid
 * thread computed during the previous interval, and posts job J_b to the
 * fluid thread (fluid_worker: one per coupler, kept between jobs) while it
 * runs DEM interval b.  J_b does all the
 * coupling work from the snapshots: the reaction of interval b-1 (steps 3,
 * with the weights of S_{b-1}), the weights and porosity of S_b, the fluid
 * step over interval b-1, and the forces P_{b+1} from the fluid at t_b
 * interpolated to S_b (step 1).  The fluid thus runs one interval behind
 * the DEM, and the forces of interval b+1 come from the fluid and the
 * particles at t_b: a lag of one exchange on both sides.  Across calls of
 * granula_coupler_step the pipeline continues: the last reaction is left
 * pending (saved in checkpoints) and the forces of the next interval stay
 * in the particle system's drag fields, from which the next call reads
 * them back, so N exchanges in one call equal N/2 in two, bit for bit. */
#include "coupler_internal.h"

#include <math.h>
#include <pthread.h>
#include <string.h>
#include <time.h>

#define PI 3.14159265358979323846

/* the particle engine's use count of borrowed systems (src/particles/particles.c): while > 0,
 * granula_particles_destroy refuses with GRANULA_E_STATE */
int granula__particles_use(granula_particles *ps, int delta);
int granula__grid_use(granula_grid *g, int delta);


/* struct granula_coupler: coupler_internal.h (shared with checkpoint.c) */

static double wall(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* ------------------------------------------------------------ helpers */

static int grow_d(granula_ctx *ctx, double **p, size_t n) {
  size_t bytes;
  if (granula__mul_size(n ? n : 1, sizeof(double), &bytes)) return -1;
  double *q = granula__realloc(ctx, *p, bytes);
  if (!q) return -1;
  *p = q;
  return 0;
}

static int ensure_particles(granula_coupler *c, int64_t np) {
  if ((size_t)np <= c->cap) return GRANULA_OK;
  size_t n = c->cap ? c->cap : 16;
  while (n < (size_t)np) n *= 2;
  double **one[] = {&c->rad, &c->mass, &c->matd, &c->vol, &c->alpha, &c->cp, &c->cp0, &c->cpn, &c->nloc};
  double **three[] = {&c->pos, &c->pos0, &c->vel, &c->up, &c->up0, &c->upn, &c->fext, &c->gpl};
  for (size_t i = 0; i < sizeof one / sizeof *one; i++)
    if (grow_d(c->ctx, one[i], n)) goto nomem;
  for (size_t i = 0; i < sizeof three / sizeof *three; i++)
    if (grow_d(c->ctx, three[i], 3 * n)) goto nomem;
  for (int k = 0; k < 2; k++) {
    int64_t **ip = k ? &c->ids0 : &c->ids;
    int64_t *q = granula__realloc(c->ctx, *ip, n * sizeof(int64_t));
    if (!q) goto nomem;
    *ip = q;
  }
  /* every array has at least n entries now (some may have grown before a failure: harmless) */
  c->cap = n;
  return GRANULA_OK;
nomem:
  return granula__error(c->ctx, GRANULA_E_NOMEM, "granula_coupler: out of memory for %lld particles", (long long)np);
}

static int get_mat_cg(granula_coupler *c, int64_t np) {
  int maxm = -1;
  for (int64_t p = 0; p < np; p++)
    if ((int)c->matd[p] > maxm) maxm = (int)c->matd[p];
  if (maxm + 1 > c->nmat_cap) {
    double *q = granula__realloc(c->ctx, c->mat_cg, (size_t)(maxm + 1) * sizeof(double));
    if (!q) return granula__error(c->ctx, GRANULA_E_NOMEM, "granula_coupler: out of memory for materials");
    c->mat_cg = q;
    c->nmat_cap = maxm + 1;
  }
  for (int m = 0; m <= maxm; m++) {
    double v = 1.0;
    if (granula_particles_get_material(c->ps, m, GRANULA_MAT_CG_FACTOR, &v) != GRANULA_OK || !(v >= 1.0)) v = 1.0;
    c->mat_cg[m] = v;
  }
  for (int64_t p = 0; p < np; p++) c->alpha[p] = c->mat_cg[(int)c->matd[p]];
  return GRANULA_OK;
}

/* the snapshot of the moving state: count, ids, positions, velocities */
static int read_state(granula_coupler *c) {
  int64_t np;
  int st = granula_particles_count(c->ps, &np);
  if (st) return st;
  if ((st = ensure_particles(c, np))) return st;
  c->np = np;
  if (np == 0) return GRANULA_OK;
  if ((st = granula_particles_get_ids(c->ps, 0, np, c->ids)) || (st = granula_particles_get(c->ps, GRANULA_P_POSITION, 0, np, c->pos)) ||
      (st = granula_particles_get(c->ps, GRANULA_P_VELOCITY, 0, np, c->vel)))
    return st;
  return GRANULA_OK;
}

/* what the DEM does not change within a call, aligned to the snapshot: radii, masses, materials */
static int read_static(granula_coupler *c) {
  int st;
  const int64_t np = c->np;
  c->rmax = 0.0;
  if (np == 0) return GRANULA_OK;
  if ((st = granula_particles_get(c->ps, GRANULA_P_RADIUS, 0, np, c->rad)) ||
      (st = granula_particles_get(c->ps, GRANULA_P_MASS, 0, np, c->mass)) ||
      (st = granula_particles_get(c->ps, GRANULA_P_MATERIAL, 0, np, c->matd)))
    return st;
  double rm = 0.0;
  for (int64_t p = 0; p < np; p++) {
    c->vol[p] = 4.0 / 3.0 * PI * c->rad[p] * c->rad[p] * c->rad[p];
    if (c->rad[p] > rm) rm = c->rad[p];
  }
  c->rmax = rm;
  return get_mat_cg(c, np);
}

/* the full particle state */
static int read_particles(granula_coupler *c) {
  int st = read_state(c);
  return st ? st : read_static(c);
}

/* after a DEM interval: the snapshot becomes the start state, a new snapshot is read (the static
 * fields again only when the DEM removed particles) */
static int next_snapshot(granula_coupler *c) {
  int64_t *ti = c->ids0;
  c->ids0 = c->ids, c->ids = ti;
  double *t = c->pos0;
  c->pos0 = c->pos, c->pos = t;
  t = c->cp0, c->cp0 = c->cpn, c->cpn = t;
  t = c->up0, c->up0 = c->upn, c->upn = t;
  c->np0 = c->np;
  int st = read_state(c);
  if (st) return st;
  return c->np != c->np0 ? read_static(c) : GRANULA_OK;
}

/* weights of the snapshot into w[cur], porosity into gn */
static int build_porosity(granula_coupler *c) {
  int st = granula__weights_build(c->ctx, &c->w[c->cur], &c->cg, c->method, c->smoothing, c->np, c->pos, c->rad);
  if (st) return granula__error(c->ctx, st, "granula_coupler: out of memory for the porosity weights");
  granula__deposit(&c->w[c->cur], &c->cg, c->vol, c->solid);
  granula__porosity_from_solid(c->ncells, c->solid, c->min_porosity, c->gn);
  double s = 0, v = 0, lo = 1, hi = 0;
  for (int64_t i = 0; i < c->ncells; i++) {
    s += c->solid[i];
    if (c->gn[i] < lo) lo = c->gn[i];
    if (c->gn[i] > hi) hi = c->gn[i];
  }
  for (int64_t p = 0; p < c->np; p++) v += c->vol[p];
  c->d_solid[0] = s * c->vcell;
  c->d_solid[1] = v;
  c->d_por[0] = lo;
  c->d_por[1] = hi;
  return GRANULA_OK;
}

/* fluid -> particles of the snapshot with the weights w[cur]: drag coefficient cp, drag velocity
 * up, -V grad p into fext (not yet given to the DEM) */
static int compute_forces(granula_coupler *c) {
  int st;
  if ((st = granula_grid_get(c->g, GRANULA_G_VELOCITY, c->gu)) || (st = granula_grid_get(c->g, GRANULA_G_PRESSURE, c->gp)))
    return st;
  if (c->np == 0) return GRANULA_OK;
  granula__gradient(&c->cg, c->gp, c->ggrad);
  const granula__weights *w = &c->w[c->cur];
  granula__gather(w, 3, c->gu, c->up);
  granula__gather(w, 3, c->ggrad, c->gpl);
  granula__gather(w, 1, c->gn, c->nloc);
  double mintau = INFINITY, st0 = INFINITY, st1 = 0, re0 = INFINITY, re1 = 0, vr = INFINITY;
  for (int64_t p = 0; p < c->np; p++) {
    const double a = c->alpha[p], dreal = 2.0 * c->rad[p] / a;
    double n = c->nloc[p];
    if (n > 1.0) n = 1.0;
    if (!(n > 0.0)) n = c->min_porosity > 0 ? c->min_porosity : 1e-3;
    const double wx = c->up[3 * p] - c->vel[3 * p], wy = c->up[3 * p + 1] - c->vel[3 * p + 1],
                 wz = c->up[3 * p + 2] - c->vel[3 * p + 2];
    const double wm = sqrt(wx * wx + wy * wy + wz * wz);
    /* coarse graining (Zhao thesis Eq. 7.18): a parcel of diameter D with factor alpha = D/d stands
     * for alpha^3 grains of diameter d, each feeling the drag of its own Re */
    const double cc = a * a * a * granula__drag_c(c->drag, c->cd, c->rho_f, c->mu, dreal, n, wm);
    c->cp[p] = cc;
    for (int d = 0; d < 3; d++) c->fext[3 * p + d] = -c->vol[p] * c->gpl[3 * p + d]; /* Eq. 3.9 */
    if (cc > 0.0) {
      const double tau = c->mass[p] / cc, stk = tau * wm / dreal;
      if (tau < mintau) mintau = tau;
      if (stk < st0) st0 = stk;
      if (stk > st1) st1 = stk;
    }
    const double re = c->rho_f * dreal * wm / c->mu;
    if (re < re0) re0 = re;
    if (re > re1) re1 = re;
    const double ratio = c->vcell / c->vol[p];
    if (ratio < vr) vr = ratio;
  }
  c->d_min_tau = mintau;
  c->d_st[0] = st0, c->d_st[1] = st1, c->d_re[0] = re0, c->d_re[1] = re1, c->d_vratio = vr;
  return GRANULA_OK;
}

/* give the DEM the forces computed from snapshot (fids, fnp) to the particles of the current
 * snapshot, matched by id (a particle removed since gets none; in a call the DEM only removes);
 * the applied drag coefficient and velocity are kept aligned to the snapshot in cpn, upn */
static int apply_forces(granula_coupler *c, const int64_t *fids, int64_t fnp) {
  int st;
  const int64_t np = c->np;
  if (np == 0) return GRANULA_OK;
  const double *fx = c->fext;
  if (fnp == np && (fids == c->ids || memcmp(fids, c->ids, (size_t)np * sizeof *fids) == 0)) {
    /* the computed forces become the applied ones by a swap (the old applied buffer is dead: the
     * next compute_forces overwrites cp, up entirely) */
    double *t = c->cpn;
    c->cpn = c->cp, c->cp = t;
    t = c->upn, c->upn = c->up, c->up = t;
  } else {
    /* gpl (interpolated grad p) is free here: the remapped external force goes there */
    int64_t i = 0;
    for (int64_t j = 0; j < np; j++) {
      while (i < fnp && fids[i] < c->ids[j]) i++;
      const int hit = i < fnp && fids[i] == c->ids[j];
      c->cpn[j] = hit ? c->cp[i] : 0.0;
      for (int d = 0; d < 3; d++) {
        c->upn[3 * j + d] = hit ? c->up[3 * i + d] : 0.0;
        c->gpl[3 * j + d] = hit ? c->fext[3 * i + d] : 0.0;
      }
    }
    fx = c->gpl;
  }
  if ((st = granula_particles_set(c->ps, GRANULA_P_DRAG_COEFF, 0, np, c->cpn)) ||
      (st = granula_particles_set(c->ps, GRANULA_P_DRAG_VELOCITY, 0, np, c->upn)) ||
      (st = granula_particles_set(c->ps, GRANULA_P_EXTERNAL_FORCE, 0, np, fx)))
    return st;
  return GRANULA_OK;
}

/* the reaction of the drag impulses of the interval just run: start state (ids0, pos0) with the
 * applied cp0, up0 and the weights w of the start positions, end state (ids, pos); into src / beta:
 *   src_c = sum_p W_pc c_p (dx_p/dt - u_p) / V_c = -sum_p W_pc I_p / (V_c dt),
 *   beta_c = sum_p W_pc c_p / V_c (the coefficient of the grid's stabilisation) */
static void reaction(granula_coupler *c, const granula__weights *w, double dt, double *src, double *beta) {
  memset(src, 0, (size_t)c->ncells * 3 * sizeof *src);
  memset(beta, 0, (size_t)c->ncells * sizeof *beta);
  const double iv = 1.0 / c->vcell;
  double imp[3] = {0, 0, 0};
  int64_t j = 0; /* rank at the end of the interval (ids ascending in both lists) */
  for (int64_t i = 0; i < c->np0; i++) {
    while (j < c->np && c->ids[j] < c->ids0[i]) j++;
    const double cc = c->cp0[i];
    if (cc == 0.0) continue;
    double vbar[3];
    if (j < c->np && c->ids[j] == c->ids0[i]) {
      for (int d = 0; d < 3; d++) {
        double dx = c->pos[3 * j + d] - c->pos0[3 * i + d];
        if (c->cg.periodic[d] && !(fabs(dx) < 0.25 * c->box[d])) { /* unwrap a crossing of a periodic face */
          const double L = c->box[d];                                  /* (below L/4 the shift is 0 exactly) */
          dx -= L * floor(dx / L + 0.5);
        }
        vbar[d] = dx / dt;
      }
    } else {
      continue; /* removed during the interval (left the box): its impulse left with it */
    }
    double rel[3];
    for (int d = 0; d < 3; d++) {
      rel[d] = vbar[d] - c->up0[3 * i + d];
      imp[d] += cc * rel[d] * dt;
    }
    for (int64_t q = w->off[i]; q < w->off[i + 1]; q++) {
      const double wc = w->w[q] * cc * iv;
      const int64_t cell = w->cell[q];
      for (int d = 0; d < 3; d++) src[3 * cell + d] += wc * rel[d];
      beta[cell] += wc;
    }
  }
  for (int d = 0; d < 3; d++) c->last_imp[d] = imp[d];
  /* src is the reaction alone: the implicit stabilisation beta_f (u_f^old - u_f^new) is applied
   * whole by the grid on its faces, the explicit half with the weights of the implicit one
   * (grid_exchange_lagged, src/grid/grid_internal.h), so the two cancel wherever the fluid
   * velocity does not change and the fluid receives exactly minus the impulses I_p */
}

static int fluid_step(granula_coupler *c, const double *src, const double *beta, double dt) {
  int st;
  if ((st = granula_grid_set(c->g, GRANULA_G_POROSITY, c->gn)) || (st = granula_grid_set(c->g, GRANULA_G_SOURCE, src)) ||
      (st = granula_grid_set(c->g, GRANULA_G_EXCHANGE, beta)) || (st = granula_grid_set_timestep(c->g, dt)) ||
      (st = granula_grid_step(c->g, 1)))
    return st;
  return GRANULA_OK;
}

/* job J_b of the concurrent pipeline (see the top of the file): reads the snapshots, writes only
 * the coupler's fluid-side buffers, the weights w[cur ^ 1] (reserved beforehand: no allocation
 * here), the computed forces and the diagnostics */
static int pipeline_job(granula_coupler *c, double dt, int react, int weighed) {
  int st;
  /* the weights of the previous snapshot: w[cur], or w[cur ^ 1] if the new ones are built */
  if (react) reaction(c, &c->w[weighed ? c->cur ^ 1 : c->cur], dt, c->fsrc, c->fbeta);
  if (!weighed) {
    c->cur ^= 1;
    if ((st = build_porosity(c))) return st;
  }
  if ((st = fluid_step(c, c->fsrc, c->fbeta, dt)) || (st = compute_forces(c))) return st;
  return GRANULA_OK;
}

/* The fluid thread of concurrent mode: runs the posted jobs one at a time, sleeping on fgo in
 * between, until granula_coupler_destroy sets fquit.  It touches only what pipeline_job touches. */
static void *fluid_worker(void *arg) {
  granula_coupler *c = arg;
  pthread_mutex_lock(&c->fmu);
  for (;;) {
    while (!c->fposted && !c->fquit) pthread_cond_wait(&c->fgo, &c->fmu);
    if (!c->fposted) break; /* quit, nothing posted */
    c->fposted = 0;
    pthread_mutex_unlock(&c->fmu);
    const int st = pipeline_job(c, c->job_dt, c->job_react, c->job_weighed);
    pthread_mutex_lock(&c->fmu);
    c->job_status = st;
    atomic_store_explicit(&c->fdone_flag, 1, memory_order_release);
    pthread_cond_signal(&c->fdone);
  }
  pthread_mutex_unlock(&c->fmu);
  return NULL;
}

/* the fluid thread, started once per coupler (a thread per exchange cost ~60 us of start and
 * join on this machine); 1 if it runs, 0 if it could not be started (the caller then runs the
 * jobs itself) */
static int fluid_thread_start(granula_coupler *c) {
  if (c->fth_state) return c->fth_state > 0;
  c->fth_state = -1;
  if (pthread_mutex_init(&c->fmu, NULL)) return 0;
  if (pthread_cond_init(&c->fgo, NULL)) {
    pthread_mutex_destroy(&c->fmu);
    return 0;
  }
  if (pthread_cond_init(&c->fdone, NULL)) {
    pthread_cond_destroy(&c->fgo);
    pthread_mutex_destroy(&c->fmu);
    return 0;
  }
  c->fposted = c->fquit = 0;
  atomic_init(&c->fdone_flag, 1);
  if (pthread_create(&c->fth, NULL, fluid_worker, c)) {
    pthread_cond_destroy(&c->fdone);
    pthread_cond_destroy(&c->fgo);
    pthread_mutex_destroy(&c->fmu);
    return 0;
  }
  c->fth_state = 1;
  return 1;
}

static void fluid_thread_stop(granula_coupler *c) {
  if (c->fth_state <= 0) return;
  pthread_mutex_lock(&c->fmu);
  c->fquit = 1;
  pthread_cond_signal(&c->fgo);
  pthread_mutex_unlock(&c->fmu);
  pthread_join(c->fth, NULL);
  pthread_cond_destroy(&c->fdone);
  pthread_cond_destroy(&c->fgo);
  pthread_mutex_destroy(&c->fmu);
  c->fth_state = 0;
}

static void fluid_post(granula_coupler *c, double dt, int react, int weighed) {
  pthread_mutex_lock(&c->fmu);
  c->job_dt = dt, c->job_react = react, c->job_weighed = weighed, c->job_status = GRANULA_OK;
  atomic_store_explicit(&c->fdone_flag, 0, memory_order_relaxed);
  c->fposted = 1;
  pthread_cond_signal(&c->fgo);
  pthread_mutex_unlock(&c->fmu);
}

/* waits for the posted job: a spin of up to 50 us (the job usually ends while the DEM runs; when
 * the fluid is the slower side, a sleep and wake-up would add their latency), then a sleep */
static int fluid_wait(granula_coupler *c) {
  double t0 = 0.0;
  for (unsigned i = 0; !atomic_load_explicit(&c->fdone_flag, memory_order_acquire); i++) {
    if ((i & 63) == 0) {
      const double t = wall();
      if (i == 0) t0 = t;
      else if (t - t0 > 50e-6) break;
    }
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  pthread_mutex_lock(&c->fmu);
  while (!atomic_load_explicit(&c->fdone_flag, memory_order_acquire)) pthread_cond_wait(&c->fdone, &c->fmu);
  const int st = c->job_status;
  pthread_mutex_unlock(&c->fmu);
  return st;
}

static int dem_interval(granula_coupler *c, double *dt) {
  double t0 = 0.0, t1 = 0.0;
  *dt = 0.0;
  int st;
  if ((st = granula_particles_measure(c->ps, GRANULA_M_TIME, &t0)) || (st = granula_particles_step(c->ps, c->substeps)) ||
      (st = granula_particles_measure(c->ps, GRANULA_M_TIME, &t1)))
    return st;
  *dt = t1 - t0;
  if (!(*dt > 0.0)) return granula__error(c->ctx, GRANULA_E_STATE, "granula_coupler_step: the DEM time did not advance");
  return GRANULA_OK;
}

/* ------------------------------------------------------------ configuration from the engines */

/* The fluid properties from the grid and the periodic axes from the particle box and the grid's
 * boundary conditions (an axis is periodic for the grid when both of its faces are periodic).
 * Returns `mismatch` (GRANULA_E_INVALID at create, GRANULA_E_STATE later), naming the axis, when
 * the two disagree. */
static int engine_config(granula_ctx *ctx, const granula_particles *ps, const granula_grid *g, const char *fn,
                         int mismatch, double *rho, double *mu, int periodic[3]) {
  int pp[3], st;
  if ((st = granula_grid_get_fluid(g, rho, mu)) || (st = granula_particles_get_box(ps, NULL, NULL, pp))) return st;
  for (int d = 0; d < 3; d++) {
    int t0 = 0, t1 = 0;
    if ((st = granula_grid_get_bc(g, 2 * d, &t0, NULL)) || (st = granula_grid_get_bc(g, 2 * d + 1, &t1, NULL))) return st;
    const int gp = t0 == GRANULA_BC_PERIODIC && t1 == GRANULA_BC_PERIODIC;
    if (gp != (pp[d] != 0))
      return granula__error(ctx, mismatch,
                            "%s: axis %c is %speriodic for the particles but %speriodic for the grid (set the particle "
                            "box and both grid faces of the axis alike)",
                            fn, "xyz"[d], pp[d] ? "" : "not ", gp ? "" : "not ");
    periodic[d] = gp;
  }
  return GRANULA_OK;
}

/* ------------------------------------------------------------ public */

int granula_coupler_create(granula_ctx *ctx, granula_particles *ps, granula_grid *g, granula_coupler **out) {
  if (out) *out = NULL;
  if (!ctx) return GRANULA_E_INVALID;
  if (!ps || !g || !out) return granula__error(ctx, GRANULA_E_INVALID, "granula_coupler_create: NULL argument");
  int64_t n[3];
  double lo[3], hi[3], h[3];
  double rho_f = 0, mu = 0;
  int per[3];
  int st = granula_grid_get_geometry(g, n, lo, hi, h);
  if (st) return st;
  if ((st = engine_config(ctx, ps, g, "granula_coupler_create", GRANULA_E_INVALID, &rho_f, &mu, per))) return st;
  granula_coupler *c = granula__calloc(ctx, 1, sizeof *c);
  if (!c) return granula__error(ctx, GRANULA_E_NOMEM, "granula_coupler_create: out of memory");
  c->ctx = ctx;
  c->ps = ps;
  c->g = g;
  c->drag = GRANULA_DRAG_DIFELICE_THESIS;
  c->cd = GRANULA_CD_BROWN_LAWLER;
  c->method = GRANULA_POROSITY_OVERLAP;
  c->mode = GRANULA_COUPLE_SEQUENTIAL;
  c->substeps = 100;
  c->min_porosity = 0.05;
  c->rho_f = rho_f;
  c->mu = mu;
  for (int d = 0; d < 3; d++) {
    c->cg.n[d] = n[d];
    c->cg.lo[d] = lo[d];
    c->cg.h[d] = h[d];
    c->cg.periodic[d] = per[d];
    c->box[d] = hi[d] - lo[d];
  }
  c->ncells = n[0] * n[1] * n[2];
  c->vcell = h[0] * h[1] * h[2];
  size_t nc = (size_t)c->ncells;
  double **f1[] = {&c->gp, &c->solid, &c->gn, &c->beta, &c->fbeta};
  double **f3[] = {&c->gu, &c->ggrad, &c->src, &c->fsrc};
  for (size_t i = 0; i < sizeof f1 / sizeof *f1; i++)
    if (grow_d(ctx, f1[i], nc)) goto nomem;
  for (size_t i = 0; i < sizeof f3 / sizeof *f3; i++)
    if (grow_d(ctx, f3[i], 3 * nc)) goto nomem;
  granula__ctx_retain(ctx);
  granula__particles_use(ps, +1);
  granula__grid_use(g, +1);
  *out = c;
  return GRANULA_OK;
nomem:
  c->ps = NULL; /* nothing to reset */
  granula_coupler_destroy(c);
  return granula__error(ctx, GRANULA_E_NOMEM, "granula_coupler_create: out of memory for %lld cells", (long long)nc);
}

static void free_all(granula_coupler *c) {
  granula_ctx *ctx = c->ctx;
  double *arr[] = {c->pos, c->pos0, c->vel, c->rad, c->mass, c->matd, c->vol, c->alpha, c->up, c->cp, c->cp0, c->up0, c->cpn, c->upn,
                   c->fext, c->nloc, c->gpl, c->gu, c->gp, c->ggrad, c->solid, c->gn, c->src, c->beta, c->fsrc,
                   c->fbeta, c->mat_cg};
  for (size_t i = 0; i < sizeof arr / sizeof *arr; i++) granula__free(ctx, arr[i]);
  granula__free(ctx, c->ids);
  granula__free(ctx, c->ids0);
  granula__weights_free(ctx, &c->w[0]);
  granula__weights_free(ctx, &c->w[1]);
  granula__free(ctx, c);
}

int granula_coupler_destroy(granula_coupler *c) {
  if (!c) return GRANULA_OK;
  int retained = c->ps != NULL;
  if (c->ps) {
    /* hand the particles back without fluid forces, also after a load or
     * a change of count (best effort: in fixed chunks, no allocation here) */
    int64_t np;
    static const double zero[3 * 256];
    if (granula_particles_count(c->ps, &np) == GRANULA_OK)
      for (int64_t f = 0; f < np; f += 256) {
        int64_t k = np - f < 256 ? np - f : 256;
        granula_particles_set(c->ps, GRANULA_P_DRAG_COEFF, f, k, zero);
        granula_particles_set(c->ps, GRANULA_P_DRAG_VELOCITY, f, k, zero);
        granula_particles_set(c->ps, GRANULA_P_EXTERNAL_FORCE, f, k, zero);
      }
  }
  fluid_thread_stop(c);
  granula_ctx *ctx = c->ctx;
  if (retained) {
    granula__particles_use(c->ps, -1);
    granula__grid_use(c->g, -1);
  }
  free_all(c);
  if (retained) granula__ctx_release(ctx);
  return GRANULA_OK;
}

int granula_coupler_set_drag(granula_coupler *c, int model) {
  if (!c) return GRANULA_E_INVALID;
  if (model < GRANULA_DRAG_NONE || model > GRANULA_DRAG_ERGUN_WENYU)
    return granula__error(c->ctx, GRANULA_E_INVALID, "granula_coupler_set_drag: unknown model %d", model);
  c->drag = model;
  c->ready = 0;
  return GRANULA_OK;
}

int granula_coupler_set_cd(granula_coupler *c, int law) {
  if (!c) return GRANULA_E_INVALID;
  if (law < GRANULA_CD_BROWN_LAWLER || law > GRANULA_CD_SCHILLER_NAUMANN)
    return granula__error(c->ctx, GRANULA_E_INVALID, "granula_coupler_set_cd: unknown law %d", law);
  c->cd = law;
  c->ready = 0;
  return GRANULA_OK;
}

int granula_coupler_set_porosity(granula_coupler *c, int method, double smoothing_length, double min_porosity) {
  if (!c) return GRANULA_E_INVALID;
  if (method != GRANULA_POROSITY_CENTROID && method != GRANULA_POROSITY_OVERLAP)
    return granula__error(c->ctx, GRANULA_E_INVALID, "granula_coupler_set_porosity: unknown method %d", method);
  if (!(smoothing_length >= 0.0) || !isfinite(smoothing_length))
    return granula__error(c->ctx, GRANULA_E_INVALID, "granula_coupler_set_porosity: smoothing length %g", smoothing_length);
  if (!(min_porosity >= 0.0 && min_porosity < 1.0))
    return granula__error(c->ctx, GRANULA_E_INVALID, "granula_coupler_set_porosity: min porosity %g not in [0, 1)",
                          min_porosity);
  c->method = method;
  c->smoothing = smoothing_length;
  c->min_porosity = min_porosity;
  c->ready = 0;
  return GRANULA_OK;
}

int granula_coupler_set_substeps(granula_coupler *c, int k) {
  if (!c) return GRANULA_E_INVALID;
  if (k < 1) return granula__error(c->ctx, GRANULA_E_INVALID, "granula_coupler_set_substeps: %d < 1", k);
  c->substeps = k;
  return GRANULA_OK;
}

int granula_coupler_set_mode(granula_coupler *c, int mode) {
  if (!c) return GRANULA_E_INVALID;
  if (mode != GRANULA_COUPLE_SEQUENTIAL && mode != GRANULA_COUPLE_CONCURRENT)
    return granula__error(c->ctx, GRANULA_E_INVALID, "granula_coupler_set_mode: unknown mode %d", mode);
  c->mode = mode;
  return GRANULA_OK;
}

/* Deprecated (kept for ABI stability): the coupler takes the fluid from the grid at create and at
 * every step.  The arguments are still validated; a value that differs from the grid's is ignored
 * with a warning. */
int granula_coupler_set_fluid(granula_coupler *c, double density, double viscosity) {
  if (!c) return GRANULA_E_INVALID;
  if (!(density > 0.0) || !isfinite(density) || !(viscosity > 0.0) || !isfinite(viscosity))
    return granula__error(c->ctx, GRANULA_E_INVALID, "granula_coupler_set_fluid: density %g, viscosity %g", density,
                          viscosity);
  double rho = 0, mu = 0;
  int st = granula_grid_get_fluid(c->g, &rho, &mu);
  if (st) return st;
  if (density != rho || viscosity != mu)
    granula__log(c->ctx, GRANULA_LOG_WARN,
                 "granula_coupler_set_fluid (deprecated): density %g, viscosity %g ignored; the coupler uses the "
                 "grid's %g, %g (set them with granula_grid_set_fluid)",
                 density, viscosity, rho, mu);
  return GRANULA_OK;
}

/* Deprecated (kept for ABI stability): the periodic axes come from the particle box and the grid's
 * boundary conditions.  A differing argument is ignored with a warning. */
int granula_coupler_set_periodic(granula_coupler *c, const int periodic[3]) {
  if (!c) return GRANULA_E_INVALID;
  if (!periodic) return granula__error(c->ctx, GRANULA_E_INVALID, "granula_coupler_set_periodic: NULL");
  int pp[3], st = granula_particles_get_box(c->ps, NULL, NULL, pp);
  if (st) return st;
  for (int d = 0; d < 3; d++)
    if ((periodic[d] != 0) != (pp[d] != 0)) {
      granula__log(c->ctx, GRANULA_LOG_WARN,
                   "granula_coupler_set_periodic (deprecated): axis %c ignored; the coupler uses the periodicity of "
                   "the particle box and the grid (%speriodic)",
                   "xyz"[d], pp[d] ? "" : "not ");
      break;
    }
  return GRANULA_OK;
}

/* everything from the current particle and grid state: weights, porosity (also the grid's: before
 * its first step this sets the initial porosity) and the forces given to the DEM */
static int full_update(granula_coupler *c) {
  int st;
  if ((st = read_particles(c)) || (st = build_porosity(c)) || (st = compute_forces(c)) || (st = apply_forces(c, c->ids, c->np)) ||
      (st = granula_grid_set(c->g, GRANULA_G_POROSITY, c->gn))) {
    c->ready = 0;
    return st;
  }
  c->ready = 1;
  return GRANULA_OK;
}

/* the host may have changed the fluid or the boundaries since create: follow the grid, and refuse
 * periodic axes that no longer agree */
static int follow_engines(granula_coupler *c) {
  int st, per[3];
  double rho_f = 0, mu = 0;
  if ((st = engine_config(c->ctx, c->ps, c->g, "granula_coupler_update", GRANULA_E_STATE, &rho_f, &mu, per)))
    return st;
  c->rho_f = rho_f, c->mu = mu;
  for (int d = 0; d < 3; d++) c->cg.periodic[d] = per[d];
  return GRANULA_OK;
}

int granula_coupler_update(granula_coupler *c) {
  if (!c) return GRANULA_E_INVALID;
  int st = follow_engines(c);
  return st ? st : full_update(c);
}

/* the concurrent pipeline continues from a previous call (or a checkpoint): the snapshot is read
 * again, and the forces of the coming interval are those in the particle system's drag fields */
static int resume_pipeline(granula_coupler *c) {
  int st = read_particles(c);
  if (!st && c->np > 0 &&
      ((st = granula_particles_get(c->ps, GRANULA_P_DRAG_COEFF, 0, c->np, c->cpn)) ||
       (st = granula_particles_get(c->ps, GRANULA_P_DRAG_VELOCITY, 0, c->np, c->upn))))
    return st;
  return st;
}

/* one sequential exchange from a ready state */
static int exchange_sequential(granula_coupler *c) {
  double dt = 0.0, t0 = wall();
  int st = dem_interval(c, &dt);
  double t1 = wall();
  c->t_dem += t1 - t0;
  if (st) return st;
  if ((st = next_snapshot(c))) return st;
  reaction(c, &c->w[c->cur], dt, c->src, c->beta);
  if (c->pending) { /* a reaction left by concurrent mode: given to the fluid now */
    for (int64_t i = 0; i < 3 * c->ncells; i++) c->src[i] += c->fsrc[i];
    for (int64_t i = 0; i < c->ncells; i++) c->beta[i] += c->fbeta[i];
    c->pending = 0;
  }
  c->cur ^= 1;
  if ((st = build_porosity(c))) return st;
  double t2 = wall();
  st = fluid_step(c, c->src, c->beta, dt);
  double t3 = wall();
  c->t_fluid += t3 - t2;
  if (st) return st;
  c->dt_f = dt;
  if ((st = compute_forces(c)) || (st = apply_forces(c, c->ids, c->np))) return st;
  c->t_couple += (t2 - t1) + (wall() - t3);
  return GRANULA_OK;
}

/* one pipelined (concurrent) exchange from the snapshot S_b with the forces P_b applied: job J_b on
 * the fluid thread while the DEM runs interval b.  react: J_b computes the reaction of interval
 * b-1 (pipelined too); else the fluid step takes fsrc/fbeta as they are (the pending reaction of a
 * previous call) or zero. */
static int exchange_pipelined(granula_coupler *c, int react) {
  double dt = 0.0;
  int st;
  if (!react && !c->pending) {
    memset(c->fsrc, 0, (size_t)c->ncells * 3 * sizeof *c->fsrc);
    memset(c->fbeta, 0, (size_t)c->ncells * sizeof *c->fbeta);
  }
  /* When the fluid thread was the slower one at the last exchange, the DEM thread builds the
   * weights and porosity of the snapshot itself before starting the job (the same function on
   * the same data: the results do not depend on which thread does it, only the balance). */
  const int weighed = c->fluid_bound;
  if (weighed) {
    c->cur ^= 1;
    if ((st = build_porosity(c))) return st;
  } else if (granula__weights_reserve(c->ctx, &c->w[c->cur ^ 1], &c->cg, c->method, c->smoothing, c->np, c->rmax)) {
    /* every allocation of the job is made here, on the calling thread */
    return granula__error(c->ctx, GRANULA_E_NOMEM, "granula_coupler_step: out of memory for the porosity weights");
  }
  double t0 = wall();
  const int threaded = fluid_thread_start(c);
  if (!threaded) granula__log(c->ctx, GRANULA_LOG_WARN, "granula_coupler_step: no fluid thread, running sequentially");
  else fluid_post(c, c->dt_f, react, weighed);
  int st_dem = dem_interval(c, &dt);
  double t1 = wall();
  c->t_dem += t1 - t0;
  int st_job = GRANULA_OK;
  if (threaded) st_job = fluid_wait(c);
  else if (st_dem == GRANULA_OK) st_job = pipeline_job(c, c->dt_f, react, weighed); /* reads only the snapshots: same result */
  double t2 = wall();
  c->t_fluid += t2 - t1; /* the part of the fluid thread's work not hidden behind the DEM */
  c->fluid_bound = t2 - t1 > 0.1 * (t1 - t0);
  c->pending = 0;
  if (st_dem) return st_dem;
  if (st_job) return st_job;
  c->dt_f = dt;
  /* the forces J_b computed (aligned to S_b, now the start snapshot) are those of interval b+1 */
  if ((st = next_snapshot(c)) || (st = apply_forces(c, c->ids0, c->np0))) return st;
  c->t_couple += wall() - t2;
  return GRANULA_OK;
}

int granula_coupler_step(granula_coupler *c, int64_t ncfd_steps) {
  if (!c) return GRANULA_E_INVALID;
  if (ncfd_steps < 0) return granula__error(c->ctx, GRANULA_E_INVALID, "granula_coupler_step: %lld steps", (long long)ncfd_steps);
  const int conc = c->mode == GRANULA_COUPLE_CONCURRENT;
  if (conc && granula__threads(c->ctx) > 1)
    return granula__error(c->ctx, GRANULA_E_STATE,
                          "granula_coupler_step: concurrent mode needs a one-thread context (%d threads): the DEM and "
                          "the fluid thread must not share a thread pool",
                          granula__threads(c->ctx));
  int st;
  /* refresh: the host may have changed particles, materials or grid fields since the last call; a
   * concurrent pipeline left by the previous call continues with the forces it gave the DEM */
  if ((st = follow_engines(c))) return st;
  if (conc && c->pending && c->ready && c->dt_f > 0.0) st = resume_pipeline(c);
  else st = full_update(c);
  if (st) {
    c->ready = 0;
    return st;
  }
  int react = 0; /* the interval just run was pipelined: its reaction is still to be computed */
  for (int64_t s = 0; s < ncfd_steps; s++) {
    if (conc && c->dt_f > 0.0) { /* the interval length is learnt from the DEM first */
      st = exchange_pipelined(c, react);
      react = 1;
    } else {
      st = exchange_sequential(c);
      react = 0;
    }
    if (st) {
      c->ready = 0;
      return st;
    }
    c->exchanges++;
    c->time += c->dt_f;
  }
  if (react) { /* the reaction of the last interval waits for the next fluid step (what J_{b+1} would do first) */
    reaction(c, &c->w[c->cur], c->dt_f, c->fsrc, c->fbeta);
    c->pending = 1;
  }
  double cour = 0;
  if (granula_grid_measure(c->g, GRANULA_GM_COURANT, &cour) == GRANULA_OK) c->d_courant = cour;
  return GRANULA_OK;
}

int granula_coupler_diagnostics(const granula_coupler *c, int quantity, double *out) {
  if (!c) return GRANULA_E_INVALID;
  if (!out) return granula__error(c->ctx, GRANULA_E_INVALID, "granula_coupler_diagnostics: out is NULL");
  if (!c->ready && quantity != GRANULA_CDIAG_EXCHANGES && quantity != GRANULA_CDIAG_TIME &&
      quantity != GRANULA_CDIAG_TIMING && quantity != GRANULA_CDIAG_PENDING_MOMENTUM)
    return granula__error(c->ctx, GRANULA_E_STATE,
                          "granula_coupler_diagnostics: nothing computed yet (call granula_coupler_update or _step)");
  switch (quantity) {
  case GRANULA_CDIAG_COURANT:
    return granula_grid_measure(c->g, GRANULA_GM_COURANT, out);
  case GRANULA_CDIAG_RESPONSE_RATIO:
    out[0] = c->dt_f > 0 && isfinite(c->d_min_tau) ? c->dt_f / c->d_min_tau : 0.0;
    return GRANULA_OK;
  case GRANULA_CDIAG_STOKES_RANGE:
    out[0] = isfinite(c->d_st[0]) ? c->d_st[0] : 0.0;
    out[1] = c->d_st[1];
    return GRANULA_OK;
  case GRANULA_CDIAG_VOLUME_RATIO:
    out[0] = isfinite(c->d_vratio) ? c->d_vratio : 0.0;
    return GRANULA_OK;
  case GRANULA_CDIAG_POROSITY_RANGE:
    out[0] = c->d_por[0], out[1] = c->d_por[1];
    return GRANULA_OK;
  case GRANULA_CDIAG_SOLID_VOLUME:
    out[0] = c->d_solid[0], out[1] = c->d_solid[1];
    return GRANULA_OK;
  case GRANULA_CDIAG_REYNOLDS_RANGE:
    out[0] = isfinite(c->d_re[0]) ? c->d_re[0] : 0.0;
    out[1] = c->d_re[1];
    return GRANULA_OK;
  case GRANULA_CDIAG_EXCHANGES:
    out[0] = (double)c->exchanges;
    return GRANULA_OK;
  case GRANULA_CDIAG_TIME:
    out[0] = c->time;
    return GRANULA_OK;
  case GRANULA_CDIAG_TIMING:
    out[0] = c->t_dem, out[1] = c->t_fluid, out[2] = c->t_couple;
    return GRANULA_OK;
  case GRANULA_CDIAG_PENDING_MOMENTUM:
    for (int d = 0; d < 3; d++) out[d] = c->pending ? c->last_imp[d] : 0.0;
    return GRANULA_OK;
  case GRANULA_CDIAG_MIN_RESPONSE_TIME:
    out[0] = isfinite(c->d_min_tau) ? c->d_min_tau : 0.0;
    return GRANULA_OK;
  default:
    return granula__error(c->ctx, GRANULA_E_INVALID, "granula_coupler_diagnostics: unknown quantity %d", quantity);
  }
}
