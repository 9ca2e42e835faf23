/* Commit (plan) and the time loop: velocity Verlet for translation and
 * rotation of spheres, exact integration of the linear drag, the
 * neighbour-list trigger and the instability checks.
 *
 * One step, from the committed buffer c to the other buffer n = c^1:
 *   drift:   v_n = v_c + (dt/2) F_c/m   (drag: exact exponential relaxation)
 *            w_n = w_c + (dt/2) T_c/I,  x_n = x_c + dt v_n
 *            (if a particle moved half the skin since the last build, the
 *             list is rebuilt at x_c and the drift redone)
 *   forces:  contact kernel on (x_n, v_n, w_n), histories c -> n
 *   kick:    F_n = own + gathered reactions + m g + F_ext,
 *            v_n += (dt/2) F_n/m, w_n += (dt/2) T_n/I
 *   check:   runaway overlap (delta > R_min/2), non-finite state
 *   commit:  c = n (on failure nothing is swapped: the state stays at the
 *            last good step). */
#include "particles_internal.h"

#include <math.h>
#include <stdatomic.h>
#include <string.h>

void granula__partition(granula_particles *ps);

/* ------------------------------------------------------------------ commit */

static double critical_step(const granula_particles *ps) {
  double best = INFINITY;
  int nm = ps->nmat_table;
  for (int64_t s = 0; s < ps->nlocal; s++) {
    if (ps->fixed[s]) continue;
    int a = ps->matid[s];
    if (ps->law == GRANULA_CONTACT_LINEAR) {
      double kmax = 0;
      for (int b = 0; b < nm; b++) kmax = fmax(kmax, ps->pair[a * nm + b].kn);
      if (kmax > 0) best = fmin(best, sqrt(ps->mass[s] / kmax));
    } else {
      /* Rayleigh time (e.g. Thornton 2015): pi R sqrt(rho/G) / (0.1631 nu + 0.8766) */
      const double *m = ps->mat[a].v;
      double E = m[GRANULA_MAT_YOUNG], nu = m[GRANULA_MAT_POISSON];
      double G = E / (2 * (1 + nu));
      double r = ps->x[ps->cur][4 * s + 3];
      best = fmin(best, GR_PI * r * sqrt(m[GRANULA_MAT_DENSITY] / G) / (0.1631 * nu + 0.8766));
    }
  }
  return best;
}

int granula__ps_commit(granula_particles *ps, const char *fn) {
  if (ps->nmat == 0 && ps->nlocal > 0)
    return granula__error(ps->ctx, GRANULA_E_STATE, "%s: no material defined", fn);
  int st = granula__extract_history(ps, fn);
  if (st) return st;
  st = granula__pair_tables(ps, fn);
  if (st) return st;
  int nm = ps->nmat_table;
  int roll = 0, damp = 0;
  for (int k = 0; k < nm * nm; k++) {
    const gr_pair *p = &ps->pair[k];
    double kr = ps->law == GRANULA_CONTACT_LINEAR ? p->beta_ks : p->beta;
    if (kr > 0 && p->eta > 0) roll = 1;
    if (p->zn > 0 || p->zt > 0) damp = 1;
  }
  if (damp && granula__ps_ensure_pred(ps))
    return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for the damping kernels' predicted velocities", fn);
  ps->use_rolling = roll;
  ps->use_damping = damp;
  ps->kernel = ps->law == GRANULA_CONTACT_LINEAR ? granula__linear_kernel(roll, damp) : granula__hertz_kernel(roll, damp);
  for (int64_t s = 0; s < ps->nlocal; s++) granula__ps_set_mass(ps, s);
  double rmax = 0;
  for (int64_t s = 0; s < ps->nlocal; s++) rmax = fmax(rmax, ps->x[ps->cur][4 * s + 3]);
  ps->rmax = rmax;
  ps->skin = ps->skin_user > 0 ? ps->skin_user : 0.05 * 2.0 * rmax;
  ps->cutoff_max = 2.0 * rmax + ps->skin;
  ps->dt_crit = critical_step(ps);
  st = granula__periodic_check(ps, fn);
  if (st) return st;
  ps->committed = 1;
  return GRANULA_OK;
}

/* ------------------------------------------------------------------ passes */

typedef struct {
  granula_particles *ps;
  int fluid;
  int mode; /* gather: 0 = forces only into buffer cur, 1 = kick into cur^1, 2 = kick and drift the next
               step into the spare buffer */
  int wext; /* the external work is tracked and changes (energy tracking on): 0 no, 1 fluid forces,
              2 moving walls (and fluid forces if any) */
  int ghosts; /* drift, gather mode 2: the pass also forwards the periodic images of its slots */
} pass_arg;

#if defined(__GNUC__)
#define GR_INLINE static inline __attribute__((always_inline))
#define GR_CTZ64(m) __builtin_ctzll(m)
#else
#define GR_INLINE static inline
static int GR_CTZ64(uint64_t m) {
  int l = 0;
  while (!(m & 1u)) m >>= 1, l++;
  return l;
}
#endif

/* The work of drag and F_ext in a half kick from v0 to v1 (FLUID = 2): the
 * impulse J = m dv - (dt/2)(F - F_ext) taken apart,
 *   J = A (u - v0) + K,  A = m om,  K = (m kf - dt/2) F + (dt/2) F_ext
 * (no cancellation between m dv and the contact and gravity impulse), times
 * v_mid; fixed particles: A = 0 and v = 0, so nothing.  The fused kick
 * computes A and K once for both of its half kicks.
 *
 * The work is summed over a block of GR_WBLOCK slots lane by lane: per slot
 * and half kick the terms
 *   t_d = (A (u_d - v0_d) + K_d)(v0_d + v1_d),  d = x, y, z,
 * go to three per-block accumulators, the block's work is
 * (1/2)((acc_x + acc_y) + acc_z) at its end: one vector operation per step
 * of the formula instead of three, no reduction per slot, u - v0 shared
 * with the velocity update (v4_relax: the drag half kick lane by lane, with
 * the work tracked).  The fourth lane repeats the third and is not summed.
 * (GCC/Clang vector extensions; otherwise the same per-lane operations in a
 * loop: the same values.) */
#if defined(__GNUC__)
typedef double gr_v4 __attribute__((vector_size(4 * sizeof(double))));
GR_INLINE gr_v4 v4(double a, double b, double c) { return (gr_v4){a, b, c, c}; }
GR_INLINE gr_v4 v4_zero(void) { return (gr_v4){0.0, 0.0, 0.0, 0.0}; }
/* K = B F + h F_ext */
GR_INLINE gr_v4 v4_kfac(double B, gr_v4 F, double h, gr_v4 fe) { return B * F + h * fe; }
GR_INLINE double v4_block(gr_v4 acc) { return 0.5 * ((acc[0] + acc[1]) + acc[2]); }
GR_INLINE double v4_get(gr_v4 v, int d) { return v[d]; }
/* C = om u + kf F, the part of a drag half kick that does not depend on v (the same for both
 * half kicks of a fused kick), lane by lane */
GR_INLINE gr_v4 v4_dragc(gr_v4 u, double om, double kf, gr_v4 F) { return om * u + kf * F; }
/* the drag half kick v1 = e v0 + C lane by lane (the scalar expression of drag_kick, the same
 * rounding: no contraction in ISO C mode) and a = u - v0 */
GR_INLINE gr_v4 v4_relax(gr_v4 v0, gr_v4 u, double e, gr_v4 C, gr_v4 *a) {
  *a = u - v0;
  return e * v0 + C;
}
/* acc + (A a + K)(v0 + v1), a = u - v0 */
GR_INLINE gr_v4 v4_work_a(gr_v4 acc, gr_v4 a, gr_v4 v0, gr_v4 v1, double A, gr_v4 K) {
  return acc + (A * a + K) * (v0 + v1);
}
#else
typedef struct {
  double l[4];
} gr_v4;
GR_INLINE gr_v4 v4(double a, double b, double c) {
  gr_v4 r = {{a, b, c, c}};
  return r;
}
GR_INLINE gr_v4 v4_zero(void) { return v4(0.0, 0.0, 0.0); }
GR_INLINE gr_v4 v4_kfac(double B, gr_v4 F, double h, gr_v4 fe) {
  gr_v4 r;
  for (int d = 0; d < 4; d++) r.l[d] = B * F.l[d] + h * fe.l[d];
  return r;
}
GR_INLINE double v4_block(gr_v4 acc) { return 0.5 * ((acc.l[0] + acc.l[1]) + acc.l[2]); }
GR_INLINE double v4_get(gr_v4 v, int d) { return v.l[d]; }
GR_INLINE gr_v4 v4_dragc(gr_v4 u, double om, double kf, gr_v4 F) {
  gr_v4 r;
  for (int d = 0; d < 4; d++) r.l[d] = om * u.l[d] + kf * F.l[d];
  return r;
}
GR_INLINE gr_v4 v4_relax(gr_v4 v0, gr_v4 u, double e, gr_v4 C, gr_v4 *a) {
  gr_v4 r;
  for (int d = 0; d < 4; d++) {
    a->l[d] = u.l[d] - v0.l[d];
    r.l[d] = e * v0.l[d] + C.l[d];
  }
  return r;
}
GR_INLINE gr_v4 v4_work_a(gr_v4 acc, gr_v4 a, gr_v4 v0, gr_v4 v1, double A, gr_v4 K) {
  for (int d = 0; d < 4; d++) acc.l[d] = acc.l[d] + (A * a.l[d] + K.l[d]) * (v0.l[d] + v1.l[d]);
  return acc;
}
#endif

/* One drag half kick with its work: v1 = v4_relax(v0, ...), and the work terms of J = A (u - v0)
 * + K times v0 + v1 added to acc (the drift's half kick and both of the fused kick's) */
GR_INLINE gr_v4 v4_drag_half(gr_v4 v0, gr_v4 u, double e, gr_v4 C, double A, gr_v4 K, gr_v4 *acc) {
  gr_v4 a;
  const gr_v4 v1 = v4_relax(v0, u, e, C, &a);
  *acc = v4_work_a(*acc, a, v0, v1, A, K);
  return v1;
}

/* The exact drag relaxation toward u with coefficient c in a half kick of
 * dt/2 with force F (incl. gravity and F_ext):
 *   v <- u + e^-x (v - u) + kf F = e v + C,  C = om u + kf F,
 *   om = 1 - e^-x,  e = 1 - om,  kf = (dt/2) phi(x) / m,
 *   x = c dt / (2m),  phi(x) = (1 - e^-x)/x  (om, kf cached per slot).
 * C does not depend on v: a fused kick (two half kicks with the same F)
 * computes it once, and each half kick is then one multiply and one add per
 * component on the path from v, as the plain kick v + (h/m) F (c = 0 gives
 * e = 1, C = (h/m) F: the plain kick's values).  drag_c / drag_kick without
 * the work (energy tracking off; with it, v4_dragc / v4_relax do the same
 * lane by lane). */
GR_INLINE void drag_c(double *restrict C, const double *restrict u, const double *restrict F, double om, double kf) {
  for (int d = 0; d < 3; d++) C[d] = om * u[d] + kf * F[d];
}
GR_INLINE void drag_kick(double *restrict vv, double e, const double *restrict C) {
  for (int d = 0; d < 3; d++) vv[d] = e * vv[d] + C[d];
}

/* Half kick of velocity by dt/2 with force F (incl. gravity and F_ext),
 * FLUID = 2: plus the drag relaxation (drag_kick).  FLUID = 1 and WORK:
 * returns the work of F_ext in this half kick; without it only the velocity,
 * by the same expressions: the trajectories do not depend on WORK. */
GR_INLINE double half_kick(double *restrict vv, const double *restrict F, double h, double im, const int FLUID,
                           const int WORK, const double *restrict fext, const double *restrict dk,
                           const double *restrict u) {
  if (FLUID == 2) {
    double C[3];
    drag_c(C, u, F, dk[0], dk[1]);
    drag_kick(vv, 1.0 - dk[0], C);
    return 0.0;
  }
  if (FLUID == 0 || !WORK) {
    vv[0] += h * im * F[0];
    vv[1] += h * im * F[1];
    vv[2] += h * im * F[2];
    return 0.0;
  }
  const double v0[3] = {vv[0], vv[1], vv[2]};
  double work = 0.0;
  for (int d = 0; d < 3; d++) {
    vv[d] = v0[d] + h * im * F[d];
    work += h * fext[d] * (0.5 * (v0[d] + vv[d]));
  }
  return work;
}

/* The drag factors om, kf of every slot for the current dt, and the scene's
 * fluid mode (0 when no particle has drag or an external force: the plain
 * kick).  Runs once after the host changes c, F_ext, masses or dt. */
static void drag_update(granula_particles *ps) {
  const double h = 0.5 * ps->dt;
  int anyc = 0, anyf = 0;
  for (int64_t s = 0; s < ps->nlocal; s++) {
    const double im = ps->inv_mass[s], xx = ps->dragc[s] * h * im;
    const double om = -expm1(-xx);
    const double phi = xx > 1e-300 ? om / xx : 1.0;
    ps->dragk[2 * s] = om;
    ps->dragk[2 * s + 1] = h * im * phi;
    anyc |= om != 0.0;
    anyf |= ps->fext[3 * s] != 0.0 || ps->fext[3 * s + 1] != 0.0 || ps->fext[3 * s + 2] != 0.0;
  }
  ps->fluid_mode = anyc ? 2 : anyf ? 1 : 0;
  ps->drag_valid = 1;
  ps->drag_dt = ps->dt;
}

/* x_out = x_in + dt v for slot s (the radius in the 4th lane rides along), and the largest
 * squared displacement since the last list build and the first NaN position so far */
GR_INLINE void drift_slot(double *restrict xo, const double *restrict xi, const double *v, double dt,
                          const double *restrict xb, int64_t s, double *md, int64_t *bx) {
  const double x0 = xi[4 * s] + dt * v[0], x1 = xi[4 * s + 1] + dt * v[1], x2 = xi[4 * s + 2] + dt * v[2];
  xo[4 * s] = x0;
  xo[4 * s + 1] = x1;
  xo[4 * s + 2] = x2;
  xo[4 * s + 3] = xi[4 * s + 3];
  const double d0 = x0 - xb[3 * s], d1 = x1 - xb[3 * s + 1], d2 = x2 - xb[3 * s + 2];
  const double d2s = d0 * d0 + d1 * d1 + d2 * d2;
  *md = d2s > *md ? d2s : *md;
  /* a NaN position, checked here where it is in registers (an infinite
   * one makes d2s infinite: the skin check stops the step) */
  if (d2s != d2s && *bx < 0) *bx = s;
}

static void drift_sel(pass_arg *a, int64_t b, int64_t e, gr_worker *wk);

GR_INLINE void drift_range(granula_particles *ps, int64_t b, int64_t e, gr_worker *wk, const int FLUID, const int WORK,
                           const int PRED) {
  const int c = ps->cur, n = c ^ 1;
  const double *restrict xc = ps->x[c], *restrict vc = ps->v[c], *restrict wc = ps->w[c];
  const double *restrict fc = ps->f[c], *restrict tc = ps->t[c];
  double *restrict xn = ps->x[n], *restrict vn = ps->v[n], *restrict wn = ps->w[n];
  const double *restrict im = ps->inv_mass, *restrict ii = ps->inv_inertia, *restrict xb = ps->xbuild;
  const double *restrict mass = ps->mass;
  const double *restrict fext = ps->fext, *restrict dk = ps->dragk, *restrict du = ps->dragu;
  double *restrict wpd = ps->wpart + ps->wpsel;
  const double dt = ps->dt, h = 0.5 * dt;
  double md = wk->maxdisp2;
  int64_t bx = wk->bad_x;
  /* b is a multiple of GR_WBLOCK: block by block, the work summed over the block's slots (one
   * block of [b, e) if the work is not tracked) */
  for (int64_t b0 = b; b0 < e;) {
   const int64_t e0 = FLUID && WORK && (b0 / GR_WBLOCK + 1) * GR_WBLOCK < e ? (b0 / GR_WBLOCK + 1) * GR_WBLOCK : e;
   double wsum = 0.0;
   gr_v4 wacc = v4_zero();
   for (int64_t s = b0; s < e0; s++) {
    double vv[3] = {vc[3 * s], vc[3 * s + 1], vc[3 * s + 2]};
    if (FLUID == 2 && WORK) {
      /* as the fused kick computes it */
      const gr_v4 Fv = v4(fc[3 * s], fc[3 * s + 1], fc[3 * s + 2]);
      const double m = mass[s];
      const gr_v4 K = v4_kfac(m * dk[2 * s + 1] - h, Fv, h, v4(fext[3 * s], fext[3 * s + 1], fext[3 * s + 2]));
      const gr_v4 uv = v4(du[3 * s], du[3 * s + 1], du[3 * s + 2]);
      const gr_v4 v1 = v4_drag_half(v4(vv[0], vv[1], vv[2]), uv, 1.0 - dk[2 * s],
                                    v4_dragc(uv, dk[2 * s], dk[2 * s + 1], Fv), m * dk[2 * s], K, &wacc);
      vv[0] = v4_get(v1, 0), vv[1] = v4_get(v1, 1), vv[2] = v4_get(v1, 2);
    } else {
      const double work = half_kick(vv, fc + 3 * s, h, im[s], FLUID, WORK, FLUID ? fext + 3 * s : NULL,
                                    FLUID == 2 ? dk + 2 * s : NULL, FLUID == 2 ? du + 3 * s : NULL);
      if (FLUID && WORK) wsum += work;
    }
    vn[3 * s] = vv[0];
    vn[3 * s + 1] = vv[1];
    vn[3 * s + 2] = vv[2];
    const double iis = h * ii[s];
    wn[3 * s] = wc[3 * s] + iis * tc[3 * s];
    wn[3 * s + 1] = wc[3 * s + 1] + iis * tc[3 * s + 1];
    wn[3 * s + 2] = wc[3 * s + 2] + iis * tc[3 * s + 2];
    if (PRED) {
      /* velocities extrapolated to the force time t + dt (second-order damping) */
      for (int d = 0; d < 3; d++) {
        ps->vp[3 * s + d] = vv[d] + h * im[s] * fc[3 * s + d];
        ps->wp[3 * s + d] = wn[3 * s + d] + iis * tc[3 * s + d];
      }
    }
    drift_slot(xn, xc, vv, dt, xb, s, &md, &bx);
   }
   if (FLUID && WORK) wpd[3 * (b0 / GR_WBLOCK)] = FLUID == 2 ? v4_block(wacc) : wsum;
   b0 = e0;
  }
  wk->maxdisp2 = md;
  wk->bad_x = bx;
}

static void drift_fn(void *arg, int64_t b, int64_t e, int worker) {
  pass_arg *a = arg;
  gr_worker *wk = &a->ps->workers[worker];
  drift_sel(a, b, e, wk);
  if (a->ghosts) {
    const int n = a->ps->cur ^ 1;
    granula__ghost_forward_range(a->ps, a->ps->x[n], a->ps->v[n], a->ps->w[n], b, e);
  }
}

/* the variant of the drift: fluid mode x work tracked (a->wext) x damping */
#define GR_DRIFT_FLUID(P)                                                                                           \
  do {                                                                                                               \
    if (a->fluid == 2) {                                                                                             \
      if (a->wext)                                                                                                   \
        drift_range(a->ps, b, e, wk, 2, 1, P);                                                                       \
      else                                                                                                           \
        drift_range(a->ps, b, e, wk, 2, 0, P);                                                                       \
    } else if (a->fluid == 1) {                                                                                      \
      if (a->wext)                                                                                                   \
        drift_range(a->ps, b, e, wk, 1, 1, P);                                                                       \
      else                                                                                                           \
        drift_range(a->ps, b, e, wk, 1, 0, P);                                                                       \
    } else {                                                                                                         \
      drift_range(a->ps, b, e, wk, 0, 0, P);                                                                         \
    }                                                                                                                \
  } while (0)

static void drift_sel(pass_arg *a, int64_t b, int64_t e, gr_worker *wk) {
  if (a->ps->use_damping)
    GR_DRIFT_FLUID(1);
  else
    GR_DRIFT_FLUID(0);
}

/* Add the reaction (force, torque) of reverse-list entry q to ft and clear its flag. */
GR_INLINE void take_reaction(unsigned char *restrict rfl, const double *restrict re, int64_t q, double *restrict ft) {
  rfl[q] = 0;
  const double *restrict r = re + 6 * q;
  for (int d = 0; d < 6; d++) ft[d] += r[d];
}

/* Total force and torque of each owned particle: own pairs (in registers in
 * the kernel) + reactions gathered over the reverse list in ascending pair
 * order + gravity + external force; then the closing half kick. */
GR_INLINE void gather_range(granula_particles *ps, int64_t b, int64_t e, gr_worker *wk, const int FLUID, const int KICK,
                            const int wext, const int DRIFT, const int PRED) {
  const int c = ps->cur, n = c ^ 1;
  const int o = KICK ? n : c; /* buffer holding this evaluation */
  unsigned char *restrict rfl = ps->rflag;
  const double *restrict re = ps->rreact;
  const int64_t *restrict rf = ps->rfirst;
  const double *restrict own = ps->own;
  const double *restrict mass = ps->mass, *restrict im = ps->inv_mass, *restrict ii = ps->inv_inertia;
  double *restrict F = ps->f[o], *restrict T = ps->t[o];
  double *restrict vn = ps->v[n], *restrict wn = ps->w[n];
  const double gx = ps->g[0], gy = ps->g[1], gz = ps->g[2];
  const double h = 0.5 * ps->dt;
  const double *restrict dissc = ps->diss[c];
  double *restrict dissn = ps->diss[n];
  double *restrict wpk = ps->wpart + 2, *restrict wpds = ps->wpart + (ps->wpsel ^ 1);
  const double *restrict fext = ps->fext, *restrict dk = ps->dragk, *restrict du = ps->dragu;
  /* DRIFT: the next step's drift (drift_range with F, T of this step) into
   * the spare buffer */
  const double *restrict xn = ps->x[n], *restrict xb = ps->xbuild;
  double *restrict xs = ps->xs, *restrict vs = ps->vs, *restrict ws = ps->ws;
  double *restrict vp = ps->vp, *restrict wp = ps->wp;
  const double dt = ps->dt;
  double md = wk->nmaxdisp2;
  int64_t bx = wk->nbad_x;
  const int SHARE = KICK && FLUID == 2 && wext;
  /* b is a multiple of GR_WBLOCK: block by block, the work summed over the block's slots (wsum:
   * this step's closing half kicks and walls, wsum2: the next step's drift; one block of [b, e)
   * if the work is not tracked) */
  for (int64_t b0 = b; b0 < e;) {
   const int64_t e0 = KICK && wext && (b0 / GR_WBLOCK + 1) * GR_WBLOCK < e ? (b0 / GR_WBLOCK + 1) * GR_WBLOCK : e;
   double wsum = 0.0, wsum2 = 0.0;
   gr_v4 wacc = v4_zero(), wacc2 = v4_zero(); /* SHARE: the drag work per lane */
   for (int64_t s = b0; s < e0; s++) {
#if defined(__GNUC__)
    /* the reactions of a particle a few ahead: a sparse sequential stream */
    if (s + 8 < e) {
      __builtin_prefetch(re + 6 * rf[s + 8]);
      __builtin_prefetch(re + 6 * rf[s + 8] + 8);
    }
#endif
    const double *restrict o8 = own + 8 * s;
    double ft[6] = {o8[0], o8[1], o8[2], o8[3], o8[4], o8[5]};
    const int64_t q0 = rf[s], len = rf[s + 1] - q0;
    if (len <= 8) {
      /* the flags of a short row in one word (the flag array has 16 bytes
       * of slack past the last pair), set bytes taken in ascending order */
      uint64_t fm;
      memcpy(&fm, rfl + q0, 8);
      if (len < 8) fm &= ((uint64_t)1 << (8 * len)) - 1;
      while (fm) {
        const int64_t q = q0 + (GR_CTZ64(fm) >> 3);
        fm &= fm - 1;
        take_reaction(rfl, re, q, ft);
      }
    } else {
      for (int64_t q = q0; q < q0 + len; q++)
        if (rfl[q]) take_reaction(rfl, re, q, ft);
    }
    double fx = ft[0], fy = ft[1], fz = ft[2];
    const double tx = ft[3], ty = ft[4], tz = ft[5];
    const double m = mass[s];
    fx += m * gx;
    fy += m * gy;
    fz += m * gz;
    /* the fluid fields of the slot in registers for both half kicks */
    double fe[3] = {0.0, 0.0, 0.0}, dl[2] = {0.0, 0.0}, ul[3] = {0.0, 0.0, 0.0};
    if (FLUID) {
      fe[0] = fext[3 * s], fe[1] = fext[3 * s + 1], fe[2] = fext[3 * s + 2];
      fx += fe[0];
      fy += fe[1];
      fz += fe[2];
    }
    if (FLUID == 2) {
      dl[0] = dk[2 * s], dl[1] = dk[2 * s + 1];
      ul[0] = du[3 * s], ul[1] = du[3 * s + 1], ul[2] = du[3 * s + 2];
    }
    const double Fl[3] = {fx, fy, fz};
    F[3 * s] = fx;
    F[3 * s + 1] = fy;
    F[3 * s + 2] = fz;
    T[3 * s] = tx;
    T[3 * s + 1] = ty;
    T[3 * s + 2] = tz;
    if (!KICK) continue;
    double vv[3] = {vn[3 * s], vn[3 * s + 1], vn[3 * s + 2]};
    /* SHARE: the drag work of both half kicks from factors computed once,
     * per lane (the same expressions as in drift_range: the same values) */
    double Ak = 0.0;
    gr_v4 Kk = v4_zero();
    if (SHARE) {
      Ak = m * dl[0];
      Kk = v4_kfac(m * dl[1] - h, v4(fx, fy, fz), h, v4(fe[0], fe[1], fe[2]));
    }
    double work = 0.0;
    gr_v4 v1k = v4_zero(), uv = v4_zero(), Ck = v4_zero();
    /* FLUID = 2: the drag kick's C = om u + kf F of both half kicks, computed once */
    double Cd[3] = {0.0, 0.0, 0.0};
    const double ed = 1.0 - dl[0];
    if (SHARE) {
      /* the drag half kick lane by lane (the same values as drag_kick) */
      uv = v4(ul[0], ul[1], ul[2]);
      Ck = v4_dragc(uv, dl[0], dl[1], v4(fx, fy, fz));
      v1k = v4_drag_half(v4(vv[0], vv[1], vv[2]), uv, ed, Ck, Ak, Kk, &wacc);
      vv[0] = v4_get(v1k, 0), vv[1] = v4_get(v1k, 1), vv[2] = v4_get(v1k, 2);
    } else if (FLUID == 2) {
      drag_c(Cd, ul, Fl, dl[0], dl[1]);
      drag_kick(vv, ed, Cd);
    } else {
      work = half_kick(vv, Fl, h, im[s], FLUID, wext, fe, dl, ul);
    }
    vn[3 * s] = vv[0];
    vn[3 * s + 1] = vv[1];
    vn[3 * s + 2] = vv[2];
    const double iis = h * ii[s];
    const double w0 = wn[3 * s] + iis * tx, w1 = wn[3 * s + 1] + iis * ty, w2 = wn[3 * s + 2] + iis * tz;
    wn[3 * s] = w0;
    wn[3 * s + 1] = w1;
    wn[3 * s + 2] = w2;
    dissn[s] = dissc[s] + o8[6];
    if (FLUID == 1 && wext) wsum += work;
    if (wext == 2) wsum += o8[7]; /* moving walls */
    /* non-finite state: the sum is NaN if any term is NaN or infinite */
    const double chk = vv[0] + vv[1] + vv[2] + w0 + w1 + w2;
    if (chk - chk != 0 && wk->bad_slot < 0) {
      wk->bad_slot = s;
      wk->bad_kind = 2;
      wk->bad_other = -1;
      wk->bad_value = chk;
    }
    if (!DRIFT) continue;
    /* the next drift, as drift_range computes it from the committed state */
    double v2[3] = {vv[0], vv[1], vv[2]};
    if (SHARE) {
      const gr_v4 v2k = v4_drag_half(v1k, uv, ed, Ck, Ak, Kk, &wacc2);
      v2[0] = v4_get(v2k, 0), v2[1] = v4_get(v2k, 1), v2[2] = v4_get(v2k, 2);
    } else if (FLUID == 2) {
      drag_kick(v2, ed, Cd);
    } else {
      const double work2 = half_kick(v2, Fl, h, im[s], FLUID, wext, fe, dl, ul);
      if (FLUID && wext) wsum2 += work2;
    }
    vs[3 * s] = v2[0];
    vs[3 * s + 1] = v2[1];
    vs[3 * s + 2] = v2[2];
    const double u0 = w0 + iis * tx, u1 = w1 + iis * ty, u2 = w2 + iis * tz;
    ws[3 * s] = u0;
    ws[3 * s + 1] = u1;
    ws[3 * s + 2] = u2;
    if (PRED) {
      const double *restrict Fs = F + 3 * s;
      for (int d = 0; d < 3; d++) vp[3 * s + d] = v2[d] + h * im[s] * Fs[d];
      wp[3 * s] = u0 + iis * tx;
      wp[3 * s + 1] = u1 + iis * ty;
      wp[3 * s + 2] = u2 + iis * tz;
    }
    drift_slot(xs, xn, v2, dt, xb, s, &md, &bx);
   }
   if (KICK && wext) wpk[3 * (b0 / GR_WBLOCK)] = SHARE ? wsum + v4_block(wacc) : wsum;
   if (DRIFT && FLUID && wext) wpds[3 * (b0 / GR_WBLOCK)] = SHARE ? v4_block(wacc2) : wsum2;
   b0 = e0;
  }
  if (DRIFT) {
    wk->nmaxdisp2 = md;
    wk->nbad_x = bx;
  }
  /* the first NaN position of the range (drift), if before the first bad
   * velocity: the same offender as one check of x, v and w per slot */
  if (KICK && wk->bad_x >= 0 && (wk->bad_slot < 0 || (wk->bad_kind == 2 && wk->bad_x < wk->bad_slot))) {
    wk->bad_slot = wk->bad_x;
    wk->bad_kind = 2;
    wk->bad_other = -1;
    wk->bad_value = NAN;
  }
}

/* The kick variants, each in a function of its own (one inlined gather_range per function: the
 * compiler allocates registers per variant, not over all of them at once).  WX: the work flag
 * as a constant, or the argument wext (plain kicks: moving walls only). */
#if defined(__GNUC__)
#define GR_NOINLINE __attribute__((noinline))
#else
#define GR_NOINLINE
#endif
#define GR_GATHER_DEF(NAME, FL, KI, WX, DR, PR)                                                      \
  static GR_NOINLINE void NAME(granula_particles *ps, int64_t b, int64_t e, gr_worker *wk, int wext) { \
    (void)wext;                                                                                        \
    gather_range(ps, b, e, wk, FL, KI, WX, DR, PR);                                                    \
  }
GR_GATHER_DEF(g_mode0_fluid, 1, 0, 1, 0, 0)
GR_GATHER_DEF(g_mode0_plain, 0, 0, 1, 0, 0)
GR_GATHER_DEF(g_2w2_00, 2, 1, 2, 0, 0)
GR_GATHER_DEF(g_2w1_00, 2, 1, 1, 0, 0)
GR_GATHER_DEF(g_2w0_00, 2, 1, 0, 0, 0)
GR_GATHER_DEF(g_1w_00, 1, 1, wext, 0, 0)
GR_GATHER_DEF(g_1w0_00, 1, 1, 0, 0, 0)
GR_GATHER_DEF(g_0w_00, 0, 1, wext, 0, 0)
GR_GATHER_DEF(g_2w2_11, 2, 1, 2, 1, 1)
GR_GATHER_DEF(g_2w1_11, 2, 1, 1, 1, 1)
GR_GATHER_DEF(g_2w0_11, 2, 1, 0, 1, 1)
GR_GATHER_DEF(g_1w_11, 1, 1, wext, 1, 1)
GR_GATHER_DEF(g_1w0_11, 1, 1, 0, 1, 1)
GR_GATHER_DEF(g_0w_11, 0, 1, wext, 1, 1)
GR_GATHER_DEF(g_2w2_10, 2, 1, 2, 1, 0)
GR_GATHER_DEF(g_2w1_10, 2, 1, 1, 1, 0)
GR_GATHER_DEF(g_2w0_10, 2, 1, 0, 1, 0)
GR_GATHER_DEF(g_1w_10, 1, 1, wext, 1, 0)
GR_GATHER_DEF(g_1w0_10, 1, 1, 0, 1, 0)
GR_GATHER_DEF(g_0w_10, 0, 1, wext, 1, 0)

/* the kick with a fluid force (fluid mode x work tracked), drift DP = 00 (none), 11 (with the
 * predicted velocities), 10 */
#define GR_GATHER_FLUID(DP)                                                                          \
  do {                                                                                               \
    if (a->fluid == 2) {                                                                             \
      if (a->wext == 2)                                                                              \
        g_2w2_##DP(ps, b, e, wk, a->wext);                                                           \
      else if (a->wext)                                                                              \
        g_2w1_##DP(ps, b, e, wk, a->wext);                                                           \
      else                                                                                           \
        g_2w0_##DP(ps, b, e, wk, 0);                                                                 \
    } else {                                                                                         \
      if (a->wext)                                                                                   \
        g_1w_##DP(ps, b, e, wk, a->wext);                                                            \
      else                                                                                           \
        g_1w0_##DP(ps, b, e, wk, 0);                                                                 \
    }                                                                                                \
  } while (0)

static void gather_fn(void *arg, int64_t b, int64_t e, int worker) {
  pass_arg *a = arg;
  granula_particles *ps = a->ps;
  gr_worker *wk = &ps->workers[worker];
  if (a->mode == 0) {
    if (a->fluid)
      g_mode0_fluid(ps, b, e, wk, 1); /* F_ext enters F; the drag does not */
    else
      g_mode0_plain(ps, b, e, wk, 1);
  } else if (a->mode == 1) {
    if (a->fluid)
      GR_GATHER_FLUID(00);
    else
      g_0w_00(ps, b, e, wk, a->wext);
  } else {
    const int pred = ps->use_damping;
    if (a->fluid) {
      if (pred)
        GR_GATHER_FLUID(11);
      else
        GR_GATHER_FLUID(10);
    } else {
      if (pred)
        g_0w_11(ps, b, e, wk, a->wext);
      else
        g_0w_10(ps, b, e, wk, a->wext);
    }
    if (a->ghosts) granula__ghost_forward_range(ps, ps->xs, ps->vs, ps->ws, b, e);
  }
}

static void force_fn(void *arg, int64_t b, int64_t e, int worker) {
  pass_arg *a = arg;
  granula_particles *ps = a->ps;
  for (int64_t t = b; t < e; t++) ps->kernel(ps, ps->task_first[t], ps->task_first[t + 1], &ps->workers[worker]);
}

static void reset_worker(gr_worker *w) {
  w->maxdisp2 = 0;
  w->bad_slot = -1;
  w->bad_kind = 0;
  w->bad_x = -1;
  w->nmaxdisp2 = 0;
  w->nbad_x = -1;
}

static void reset_workers(granula_particles *ps) {
  for (int i = 0; i < GR_MAXWORKERS; i++) reset_worker(&ps->workers[i]);
}

/* After a step whose kick drifted the next one: that drift's checks become
 * the next step's. */
static void advance_worker(gr_worker *w) {
  w->maxdisp2 = w->nmaxdisp2;
  w->bad_x = w->nbad_x;
  w->bad_slot = -1;
  w->bad_kind = 0;
  w->nmaxdisp2 = 0;
  w->nbad_x = -1;
}

static double max_ndisp(granula_particles *ps) {
  double m = 0;
  for (int i = 0; i < GR_MAXWORKERS; i++) m = fmax(m, ps->workers[i].nmaxdisp2);
  return sqrt(m);
}

/* Commit of a step whose kick drifted the next one into the spare buffer:
 * the spare becomes the buffer the next step writes (its forces and
 * histories are computed there) and the old committed buffer the spare. */
static void swap_spare(granula_particles *ps, int b) {
  double *q;
  q = ps->x[b], ps->x[b] = ps->xs, ps->xs = q;
  q = ps->v[b], ps->v[b] = ps->vs, ps->vs = q;
  q = ps->w[b], ps->w[b] = ps->ws, ps->ws = q;
  ps->wpsel ^= 1; /* the next drift's work partials become the drift's */
}

/* Commit of the external work of a step whose passes tracked it (pass_arg wext): the block
 * partials of the drift (fluid forces only) and of the kick, in block order. */
static void wext_fold(granula_particles *ps, int fluid) {
  const int64_t nb = (ps->nlocal + GR_WBLOCK - 1) / GR_WBLOCK;
  const double *restrict p = ps->wpart;
  const int d = ps->wpsel;
  double acc = 0.0;
  for (int64_t k = 0; k < nb; k++) {
    if (fluid) acc += p[3 * k + d];
    acc += p[3 * k + 2];
  }
  ps->wext_removed += acc;
}

/* The first offender (smallest slot) over all workers; -1 if none. */
static int find_bad(granula_particles *ps) {
  int best = -1;
  for (int i = 0; i < GR_MAXWORKERS; i++)
    if (ps->workers[i].bad_slot >= 0 && (best < 0 || ps->workers[i].bad_slot < ps->workers[best].bad_slot)) best = i;
  return best;
}

static double max_disp(granula_particles *ps) {
  double m = 0;
  for (int i = 0; i < GR_MAXWORKERS; i++) m = fmax(m, ps->workers[i].maxdisp2);
  return sqrt(m);
}

static double wall_disp(granula_particles *ps) {
  double m = 0;
  for (int w = 0; w < ps->nwall; w++) {
    const gr_wall *wl = &ps->wall[w];
    if (!wl->active) continue;
    double d2 = 0;
    for (int d = 0; d < 3; d++) d2 += (wl->pcur[d] - wl->p_build[d]) * (wl->pcur[d] - wl->p_build[d]);
    m = fmax(m, sqrt(d2));
  }
  return m;
}

/* Forces of the committed state without advancing (after a change of the
 * scene): the kernels run with dt = 0, so histories are only rotated. */
static void setup_forces(granula_particles *ps, int forces) {
  int c = ps->cur, n = c ^ 1;
  memcpy(ps->x[n], ps->x[c], (size_t)ps->nlocal * 4 * sizeof(double));
  memcpy(ps->v[n], ps->v[c], (size_t)ps->nlocal * 3 * sizeof(double));
  memcpy(ps->w[n], ps->w[c], (size_t)ps->nlocal * 3 * sizeof(double));
  if (ps->use_damping) {
    memcpy(ps->vp, ps->v[c], (size_t)ps->nlocal * 3 * sizeof(double));
    memcpy(ps->wp, ps->w[c], (size_t)ps->nlocal * 3 * sizeof(double));
  }
  granula__ghost_forward(ps, n);
  for (int w = 0; w < ps->nwall; w++) granula__wall_point(ps, &ps->wall[w], ps->time, ps->wall[w].pcur);
  ps->kdt = 0.0;
  pass_arg a = {ps, ps->fluid_mode, 0, 1, 0};
  reset_workers(ps);
  granula__parallel_for(ps->ctx, ps->ntasks, 1, force_fn, &a);
  ps->contacts_valid = 1;
  ps->rbuf = n;
  if (!forces) {
    ps->rflag_dirty = 1;
    return;
  }
  granula__parallel_for(ps->ctx, ps->nlocal, 256, gather_fn, &a);
  ps->forces_valid = 1;
}

static int unstable_message(granula_particles *ps, const char *fn, int bad);

/* Whether the steps about to run change the external work (fluid forces or
 * a moving wall, and the energy tracking on; pass_arg wext).  If not, the
 * passes skip it; without moving walls the kick skips the walls' work (zero). */
static int wext_changes(const granula_particles *ps) {
  if (ps->energy_off) return 0;
  for (int w = 0; w < ps->nwall; w++)
    if (ps->wall[w].active && (ps->wall[w].v[0] != 0 || ps->wall[w].v[1] != 0 || ps->wall[w].v[2] != 0)) return 2;
  return ps->fluid_mode != 0;
}

static int nthreads_capped(granula_ctx *ctx) {
  int t = granula__threads(ctx);
  return t < GR_MAXWORKERS ? t : GR_MAXWORKERS;
}

/* Make the committed state fully evaluated: pair tables, neighbour list,
 * forces.  Changes no physical quantity (used by const accessors too). */
int granula__prepare(granula_particles *ps, const char *fn, int check, int contacts);
int granula__prepare(granula_particles *ps, const char *fn, int check, int contacts) {
  if (!ps->committed) {
    int st = granula__ps_commit(ps, fn);
    if (st) return st;
  }
  if (!ps->list_valid) {
    int st = granula__neighbor_rebuild(ps, fn);
    if (st) return st;
  }
  if (ps->ntasks != nthreads_capped(ps->ctx)) granula__partition(ps);
  if (!ps->has_fluid) ps->fluid_mode = 0;
  else if (!ps->drag_valid || ps->drag_dt != ps->dt) drag_update(ps);
  if (granula__batches_ensure(ps, nthreads_capped(ps->ctx), fn)) return GRANULA_E_NOMEM;
  if (!ps->forces_valid || (contacts && !ps->contacts_valid)) {
    double t0 = granula__now();
    setup_forces(ps, !ps->forces_valid);
    ps->t_force += granula__now() - t0;
    int bad = find_bad(ps);
    if (bad >= 0 && check) {
      ps->forces_valid = 0; /* recomputed when the scene is repaired */
      return unstable_message(ps, fn, bad);
    }
  }
  return GRANULA_OK;
}

static void wall_forces(granula_particles *ps, int b) {
  for (int w = 0; w < ps->nwall; w++) ps->wall[w].force[b][0] = ps->wall[w].force[b][1] = ps->wall[w].force[b][2] = 0;
  const unsigned char *t = ps->wtouch[b];
  for (int64_t k = 0; k < ps->nwpairs; k++) {
    if (!t[k]) continue;
    double *f = ps->wall[ps->wj[k]].force[b];
    f[0] += ps->wreact[b][3 * k];
    f[1] += ps->wreact[b][3 * k + 1];
    f[2] += ps->wreact[b][3 * k + 2];
  }
}

static int unstable_message(granula_particles *ps, const char *fn, int bad) {
  granula_ctx *ctx = ps->ctx;
  const gr_worker *wk = &ps->workers[bad];
  long long idi = (long long)ps->id[wk->bad_slot];
  if (wk->bad_kind == 1) {
    if (wk->bad_other >= 0)
      return granula__error(ctx, GRANULA_E_UNSTABLE,
                            "%s: runaway overlap %g m (more than half the smaller radius) between particles id %lld and "
                            "id %lld at step %lld (t = %g s); state kept at step %lld",
                            fn, wk->bad_value, idi, (long long)ps->id[wk->bad_other], (long long)ps->step + 1,
                            ps->time + ps->dt, (long long)ps->step);
    return granula__error(ctx, GRANULA_E_UNSTABLE,
                          "%s: particle id %lld overlaps wall %lld by %g m (more than half its radius, or it passed "
                          "through) at step %lld (t = %g s); state kept at step %lld",
                          fn, idi, (long long)(-1 - wk->bad_other), wk->bad_value, (long long)ps->step + 1,
                          ps->time + ps->dt, (long long)ps->step);
  }
  return granula__error(ctx, GRANULA_E_UNSTABLE,
                        "%s: non-finite velocity or position of particle id %lld at step %lld (t = %g s); state kept at "
                        "step %lld",
                        fn, idi, (long long)ps->step + 1, ps->time + ps->dt, (long long)ps->step);
}

/* ------------------------------------------------------------------ multi-threaded steps */

/* With more than one thread, a run of steps executes inside one parallel
 * region: every worker computes and kicks its own share and the workers
 * meet at spinning barriers (a few hundred ns) instead of handing each pass
 * to the pool (tens of microseconds per hand-off).  The kick of a step
 * also drifts the next step (into the spare buffer; the committed state
 * stays intact until the step validated) and forwards the periodic images
 * of its own slots, so a step is: kernel | kick + next drift | commit, three
 * barriers.  Worker 0 does the short serial part (checks, commit).  The
 * region is left when the list must be rebuilt, a step fails or the steps
 * are done.  Each particle's arithmetic is the same as in the one-thread
 * loop. */
typedef struct {
  granula_particles *ps;
  int T;
  int64_t nsteps, done;
  int stop;  /* 0 go, 1 rebuild needed, 2 bad step, 3 done, 4 moved > skin/2 right after a build */
  int bad;
  int fresh; /* the list was built just before this region */
  int pre;   /* the buffer the next step writes is already drifted (by the last kick) */
  granula__barrier bar;
  pass_arg a;
  struct {
    double t[2]; /* this worker's kernel and kick times in the last step (s) */
    char pad[48];
  } ktime[GR_MAXWORKERS];
} region;

/* Balance of the kernel (q = 0) and kick (q = 1) passes: the cost model
 * of granula__partition counts instructions, but a range's time also
 * depends on its memory traffic and branch misses (the dilute upper half
 * of the flowing column runs ~25% slower per model unit than the dense
 * lower half), and the kick's on where the kernel's reactions were
 * written.  After each step the boundaries move halfway (at most 1/32 of
 * the slots) to where the measured times, spread linearly over the slots
 * of each range, would be equal.  Only the speed depends on the split: every slot's arithmetic is
 * the same. */
static int64_t wblock_round(int64_t s) { return (s + GR_WBLOCK / 2) / GR_WBLOCK * GR_WBLOCK; }

static void rebalance(region *r, int64_t *tf, int q) {
  const int T = r->T;
  double total = 0;
  for (int t = 0; t < T; t++) {
    if (!(r->ktime[t].t[q] > 0)) return; /* a clock hiccup: keep the split */
    total += r->ktime[t].t[q];
  }
  int64_t nb[GR_MAXWORKERS + 1];
  const int64_t lim = (tf[T] - tf[0]) / 32 + 1;
  nb[0] = tf[0];
  nb[T] = tf[T];
  int t = 0;
  double acc = 0; /* predicted time of the ranges before t */
  for (int k = 1; k < T; k++) {
    const double goal = total * k / T;
    while (t < T - 1 && acc + r->ktime[t].t[q] < goal) acc += r->ktime[t].t[q], t++;
    const int64_t len = tf[t + 1] - tf[t];
    const double frac = (goal - acc) / r->ktime[t].t[q];
    int64_t target = tf[t] + (int64_t)(frac * (double)len);
    /* halfway, and at most 1/32 of the slots per step: one step whose
     * thread was descheduled (a shared machine) moves the split a little */
    int64_t move = (target - tf[k]) / 2;
    if (move > lim) move = lim;
    if (move < -lim) move = -lim;
    nb[k] = tf[k] + move;
  }
  for (int k = 1; k < T; k++) {
    if (q == 1) nb[k] = wblock_round(nb[k]); /* the kick's ranges start at block boundaries */
    if (nb[k] < nb[k - 1]) nb[k] = nb[k - 1];
    if (nb[k] > nb[T]) nb[k] = nb[T];
  }
  for (int k = 1; k < T; k++) tf[k] = nb[k];
}

/* The kick's (and drift's) range boundaries at multiples of GR_WBLOCK (the nearest; the work's
 * block partials are summed by one worker each); the last range ends at nlocal. */
static void align_gather(granula_particles *ps, int T) {
  const int64_t n = ps->gather_first[T];
  for (int k = 1; k < T; k++) {
    int64_t v = wblock_round(ps->gather_first[k]);
    if (v < ps->gather_first[k - 1]) v = ps->gather_first[k - 1];
    ps->gather_first[k] = v < n ? v : n;
  }
}

static void region_barrier(region *r, int *local) { granula__barrier_wait(&r->bar, local); }

static void region_fn(void *arg, int64_t b, int64_t e, int worker) {
  (void)b;
  (void)e;
  region *r = arg;
  granula_particles *ps = r->ps;
  const int t = worker;
  int local = 0;
  gr_worker *wk = &ps->workers[t];
  double t0 = 0, t1 = 0;
  for (;;) {
    const int64_t sb = ps->gather_first[t], se = ps->gather_first[t + 1];
    if (t == 0) t0 = granula__now();
    if (!r->pre) {
      /* the drift (and this worker's images) into buffer cur^1 */
      reset_worker(wk);
      if (t == 0)
        for (int w = 0; w < ps->nwall; w++) granula__wall_point(ps, &ps->wall[w], ps->time + ps->dt, ps->wall[w].pcur);
      r->a.mode = 1;
      drift_fn(&r->a, sb, se, t);
      region_barrier(r, &local);
      if (max_disp(ps) + wall_disp(ps) > 0.5 * ps->skin) {
        /* every worker reads the same values: the same decision */
        if (t == 0) r->stop = r->fresh ? 4 : 1;
        return;
      }
    }
    const double tk = granula__now();
    ps->kernel(ps, ps->task_first[t], ps->task_first[t + 1], wk);
    r->ktime[t].t[0] = granula__now() - tk;
    const int fuse = r->done + 1 < r->nsteps;
    region_barrier(r, &local);
    if (t == 0) {
      t1 = granula__now();
      ps->t_force += t1 - t0;
      /* wall points of the next step (the kernel is done with pcur): the
       * same time value as after the commit, (time + dt) + dt */
      if (fuse)
        for (int w = 0; w < ps->nwall; w++)
          granula__wall_point(ps, &ps->wall[w], (ps->time + ps->dt) + ps->dt, ps->wall[w].pcur);
    }
    r->a.mode = fuse ? 2 : 1;
    const double tg = granula__now();
    gather_fn(&r->a, sb, se, t);
    r->ktime[t].t[1] = granula__now() - tg;
    region_barrier(r, &local);
    if (t == 0) {
      int bad = find_bad(ps);
      if (bad >= 0) {
        r->stop = 2;
        r->bad = bad;
        ps->contacts_valid = 0;
      } else {
        const int cb = ps->cur, nb = cb ^ 1;
        if (r->a.wext) wext_fold(ps, r->a.fluid);
        wall_forces(ps, nb);
        ps->cur = nb;
        ps->rbuf = nb;
        ps->contacts_valid = 1;
        ps->ffluid_stale = 1;
        ps->time += ps->dt;
        ps->step++;
        r->done++;
        r->fresh = 0;
        r->pre = 0;
        if (r->done == r->nsteps) {
          r->stop = 3;
        } else if (fuse) {
          swap_spare(ps, cb);
          /* the next drift's trigger; if it fires, the next step redoes
           * the drift on its own and stops for the rebuild */
          r->pre = !(max_ndisp(ps) + wall_disp(ps) > 0.5 * ps->skin);
        }
      }
      rebalance(r, ps->task_first, 0);
      rebalance(r, ps->gather_first, 1);
      ps->t_integ += granula__now() - t1;
    }
    region_barrier(r, &local);
    if (r->stop) return;
    if (r->pre) advance_worker(wk);
  }
}

static int integrate_threads(granula_particles *ps, int64_t nsteps, const char *fn) {
  granula_ctx *ctx = ps->ctx;
  int64_t done = 0;
  int fresh = 0;
  while (done < nsteps) {
    int st = granula__prepare(ps, fn, 1, 0);
    if (st) return st;
    int T = nthreads_capped(ctx);
    if (ps->ntasks != T) granula__partition(ps);
    align_gather(ps, T);
    region r;
    memset(&r, 0, sizeof r);
    r.ps = ps;
    r.T = T;
    r.nsteps = nsteps - done;
    r.fresh = fresh;
    r.a = (pass_arg){ps, ps->fluid_mode, 1, wext_changes(ps), 1};
    atomic_init(&r.bar.arrived, 0);
    atomic_init(&r.bar.sense, 0);
    r.bar.count = T;
    reset_workers(ps);
    ps->kdt = ps->dt;
    if (ps->rflag_dirty) {
      memset(ps->rflag, 0, (size_t)ps->npairs + 1);
      ps->rflag_dirty = 0;
    }
    granula__parallel_for(ctx, T, 1, region_fn, &r);
    done += r.done;
    if (r.stop == 2) return unstable_message(ps, fn, r.bad);
    if (r.stop == 4)
      return granula__error(ctx, GRANULA_E_UNSTABLE,
                            "%s: a particle or wall moves more than half the neighbour skin (%g m) in one step, or its state is not finite, at step %lld "
                            "(t = %g s); state kept at step %lld",
                            fn, 0.5 * ps->skin, (long long)ps->step + 1, ps->time, (long long)ps->step);
    fresh = 0;
    if (r.stop == 1) {
      st = granula__neighbor_rebuild(ps, fn);
      if (st) return st;
      fresh = 1;
    }
  }
  return GRANULA_OK;
}

/* A pass of the one-region-per-step loop: on the pool, or on the calling
 * thread when the scene is too small to pay for the hand-offs (the results
 * do not depend on it). */
static void pass(granula_ctx *ctx, int serial, int64_t n, int64_t grain, granula__range_fn fn, void *arg) {
  if (serial)
    fn(arg, 0, n, 0);
  else
    granula__parallel_for(ctx, n, grain, fn, arg);
}

static void probe_fn(void *arg, int64_t b, int64_t e, int worker) {
  (void)worker;
  if (e - b == 1) atomic_fetch_add((atomic_int *)arg, 1);
}

int granula__integrate(granula_particles *ps, int64_t nsteps) {
  static const char *fn = "granula_particles_step";
  granula_ctx *ctx = ps->ctx;
  int T = nthreads_capped(ctx);
  /* small scenes: the plain loop on the calling thread is cheaper */
  const int serial = T == 1 || ps->nlocal < 1024 * (int64_t)T;
  if (!serial) {
    /* the region needs exactly one chunk per worker (the pool may have
     * started fewer threads than asked for) */
    atomic_int chunks;
    atomic_init(&chunks, 0);
    granula__parallel_for(ctx, T, 1, probe_fn, &chunks);
    T = nthreads_capped(ctx);
    if (atomic_load(&chunks) == T && T > 1) return integrate_threads(ps, nsteps, fn);
  }
  /* on the calling thread, the kick of a step also drifts the next one
   * (pre: the buffer the next step writes is drifted, its images forwarded
   * and its trigger checked); on the pool the passes stay apart */
  int pre = 0;
  for (int64_t step = 0; step < nsteps; step++) {
    if (!ps->committed || !ps->list_valid || !ps->forces_valid) pre = 0;
    int st = granula__prepare(ps, fn, 1, 0);
    if (st) return st;
    const int c = ps->cur, n = c ^ 1;
    pass_arg a = {ps, ps->fluid_mode, 1, wext_changes(ps), serial};
    double t0 = granula__now();
    if (!pre) {
      for (int w = 0; w < ps->nwall; w++) granula__wall_point(ps, &ps->wall[w], ps->time + ps->dt, ps->wall[w].pcur);
      reset_workers(ps);
      pass(ctx, serial, ps->nlocal, 256, drift_fn, &a);
      if (max_disp(ps) + wall_disp(ps) > 0.5 * ps->skin) {
        ps->t_integ += granula__now() - t0;
        st = granula__neighbor_rebuild(ps, fn);
        if (st) return st;
        if (ps->ntasks != nthreads_capped(ctx)) granula__partition(ps);
        t0 = granula__now();
        for (int w = 0; w < ps->nwall; w++) granula__wall_point(ps, &ps->wall[w], ps->time + ps->dt, ps->wall[w].pcur);
        reset_workers(ps);
        pass(ctx, serial, ps->nlocal, 256, drift_fn, &a);
        if (max_disp(ps) + wall_disp(ps) > 0.5 * ps->skin)
          return granula__error(ctx, GRANULA_E_UNSTABLE,
                                "%s: a particle or wall moves more than half the neighbour skin (%g m) in one step, or its state is not finite, at step %lld "
                                "(t = %g s); state kept at step %lld",
                                fn, 0.5 * ps->skin, (long long)ps->step + 1, ps->time, (long long)ps->step);
      }
      if (!serial) granula__ghost_forward(ps, n);
    }
    double t1 = granula__now();
    ps->t_integ += t1 - t0;
    ps->kdt = ps->dt;
    if (ps->rflag_dirty) {
      memset(ps->rflag, 0, (size_t)ps->npairs + 1);
      ps->rflag_dirty = 0;
    }
    pass(ctx, serial, ps->ntasks, 1, force_fn, &a);
    double t2 = granula__now();
    ps->t_force += t2 - t1;
    const int fuse = serial && step + 1 < nsteps;
    a.mode = fuse ? 2 : 1;
    pass(ctx, serial, ps->nlocal, 256, gather_fn, &a);
    int bad = find_bad(ps);
    if (bad >= 0) {
      ps->t_integ += granula__now() - t2;
      ps->contacts_valid = 0; /* the reactions are those of the rejected step */
      return unstable_message(ps, fn, bad);
    }
    if (a.wext) wext_fold(ps, a.fluid);
    wall_forces(ps, n);
    ps->cur = n;
    ps->rbuf = n;
    ps->contacts_valid = 1;
    ps->ffluid_stale = 1;
    ps->time += ps->dt;
    ps->step++;
    pre = 0;
    if (fuse) {
      swap_spare(ps, c);
      for (int w = 0; w < ps->nwall; w++) granula__wall_point(ps, &ps->wall[w], ps->time + ps->dt, ps->wall[w].pcur);
      /* the next drift's trigger; if it fires, the next step redoes the
       * drift on its own and rebuilds */
      if (!(max_ndisp(ps) + wall_disp(ps) > 0.5 * ps->skin)) {
        pre = 1;
        for (int i = 0; i < GR_MAXWORKERS; i++) advance_worker(&ps->workers[i]);
      }
    }
    ps->t_integ += granula__now() - t2;
  }
  return GRANULA_OK;
}

/* ------------------------------------------------------------------ public */

int granula_particles_step(granula_particles *ps, int64_t nsteps) {
  static const char *fn = "granula_particles_step";
  if (!ps) return GRANULA_E_INVALID;
  if (nsteps < 0) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: nsteps = %lld must be >= 0", fn, (long long)nsteps);
  if (!(ps->dt > 0)) return granula__error(ps->ctx, GRANULA_E_STATE, "%s: the time step is not set", fn);
  if (!ps->committed) {
    int st = granula__ps_commit(ps, fn);
    if (st) return st;
  }
  if (ps->dt > ps->dt_crit)
    return granula__error(ps->ctx, GRANULA_E_UNSTABLE,
                          "%s: dt = %g s exceeds the critical step %g s (%s); refused", fn, ps->dt, ps->dt_crit,
                          ps->law == GRANULA_CONTACT_LINEAR ? "min over particles of sqrt(m / K_n)" : "Rayleigh time");
  if (nsteps == 0) return GRANULA_OK;
  if (ps->nlocal == 0) {
    ps->time += ps->dt * (double)nsteps;
    ps->step += nsteps;
    return GRANULA_OK;
  }
  return granula__integrate(ps, nsteps);
}

int granula_particles_critical_timestep(const granula_particles *ps, double *dt) {
  static const char *fn = "granula_particles_critical_timestep";
  if (!ps) return GRANULA_E_INVALID;
  if (!dt) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: dt is NULL", fn);
  if (ps->committed) {
    *dt = ps->dt_crit;
    return GRANULA_OK;
  }
  /* not committed: evaluate on a temporary pair table */
  granula_particles *mut = (granula_particles *)ps;
  int st = granula__pair_tables(mut, fn);
  if (st) return st;
  for (int64_t s = 0; s < mut->nlocal; s++) granula__ps_set_mass(mut, s);
  *dt = critical_step(ps);
  return GRANULA_OK;
}
