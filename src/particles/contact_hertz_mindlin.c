/* The Hertz-Mindlin contact law (no-slip Mindlin tangential stiffness) in
 * the form of Di Renzo & Di Maio (2004), with the viscous damping of Tsuji
 * et al. (1992), as four kernels chosen at commit (rolling x damping).
 *
 *   R* = R_i R_j / (R_i + R_j) (R_i against a wall), m* = m_i m_j/(m_i + m_j)
 *   S_n = 2 E* sqrt(R* delta),  S_t = 8 G* sqrt(R* delta)
 *   F_n = 4/3 E* sqrt(R*) delta^(3/2) n - gamma_n v_n n,
 *         gamma_n = 2 sqrt(5/6) zeta_n sqrt(S_n m*)
 *   F_s = F_s (projected on the current tangent plane) - S_t v_t dt,
 *   F_t = F_s - gamma_t v_t, gamma_t = 2 sqrt(5/6) zeta_t sqrt(S_t m*),
 *   |F_t| <= mu |F_n,elastic|  (Coulomb)
 * zeta is GRANULA_MAT_DAMPING_*: with zeta = -ln e / sqrt(ln^2 e + pi^2)
 * this is the LIGGGHTS/Tsuji form for restitution e.  Rolling resistance
 * (Jiang) uses K_r = beta S_t rbar^2.  Elastic energy: 2/5 F_n delta
 * (normal), |F_s|^2 / (2 S_t) (tangential; S_t changes with delta, so the
 * tangential energy balance closes only to first order). */
#include "particles_internal.h"
#include "rolling_jiang.h"
#include "contact_release.h"

#include <math.h>

#if defined(__GNUC__)
#define GR_INLINE static inline __attribute__((always_inline))
#else
#define GR_INLINE static inline
#endif

GR_INLINE void hertz_range(granula_particles *ps, int64_t begin, int64_t end, gr_worker *wk, const int ROLL,
                           const int DAMP) {
  const int c = ps->cur, nx_ = c ^ 1;
  const double *restrict x = ps->x[nx_];
  const double *restrict v = ps->v[nx_];
  const double *restrict w = ps->w[nx_];
  const double *restrict vp = ps->vp, *restrict wp = ps->wp;
  const double *restrict minv = ps->inv_mass;
  const int *restrict mat = ps->matid;
  const int32_t *restrict pj = ps->pj;
  const int64_t *restrict pf = ps->pfirst;
  const unsigned char *restrict tin = ps->touch[c];
  unsigned char *restrict tout = ps->touch[nx_];
  const double *restrict hsin = ps->hs[c];
  double *restrict hsout = ps->hs[nx_];
  const double *restrict hrin = ROLL ? ps->hr[c] : NULL;
  double *restrict hrout = ROLL ? ps->hr[nx_] : NULL;
  double *restrict re = ps->rreact;
  unsigned char *restrict rfl = ps->rflag;
  const int32_t *restrict rpos = ps->revpos;
  const double *restrict hdin = DAMP ? ps->hd[c] : NULL;
  double *restrict hdout = DAMP ? ps->hd[nx_] : NULL;
  const double *restrict whdin = ps->whd[c];
  double *restrict whdout = ps->whd[nx_];
  double *restrict own = ps->own; /* 8 per slot: F, T, dissipation, wall work of the step */
  const int64_t *restrict wf = ps->wfirst;
  const int32_t *restrict wj = ps->wj;
  const unsigned char *restrict wtin = ps->wtouch[c];
  unsigned char *restrict wtout = ps->wtouch[nx_];
  const double *restrict whsin = ps->whs[c];
  double *restrict whsout = ps->whs[nx_];
  const double *restrict whrin = ps->whr[c];
  double *restrict whrout = ps->whr[nx_];
  double *restrict wre = ps->wreact[nx_];
  const gr_wall *restrict walls = ps->wall;
  const gr_pair *restrict pt = ps->pair;
  const int nm = ps->nmat_table;
  const double dt = ps->kdt;

  for (int64_t i = begin; i < end; i++) {
    const double xi = x[4 * i], yi = x[4 * i + 1], zi = x[4 * i + 2], ri = x[4 * i + 3];
    const double vix = v[3 * i], viy = v[3 * i + 1], viz = v[3 * i + 2];
    const double wix = w[3 * i], wiy = w[3 * i + 1], wiz = w[3 * i + 2];
    const double mi = minv[i];
    const gr_pair *restrict row = pt + (int64_t)mat[i] * nm;
    double fx = 0, fy = 0, fz = 0, tx = 0, ty = 0, tz = 0, diss = 0, wwork = 0;

#if defined(__GNUC__)
    /* histories of the pairs of a particle a few ahead */
    if (i + 4 < end) {
      const int64_t kk = pf[i + 4];
      __builtin_prefetch(hsin + 3 * kk);
      __builtin_prefetch(tin + kk);
      if (ROLL) __builtin_prefetch(hrin + 3 * kk);
    }
#endif
    /* two loops per block of the row: a lean distance filter, then the
     * contact law on the touching pairs only (fewer live registers) */
    for (int64_t k0 = pf[i]; k0 < pf[i + 1]; k0 += 64) {
      const int64_t k1 = k0 + 64 < pf[i + 1] ? k0 + 64 : pf[i + 1];
      int32_t kt[64];
      int nt = 0;
      for (int64_t k = k0; k < k1; k++) {
        const int64_t j = pj[k];
        const double dx = xi - x[4 * j], dy = yi - x[4 * j + 1], dz = zi - x[4 * j + 2];
        const double rj = x[4 * j + 3];
        const double rsum = ri + rj;
        const double r2 = dx * dx + dy * dy + dz * dz;
        if (r2 < rsum * rsum) {
          kt[nt++] = (int32_t)(k - k0);
          continue;
        }
        if (tin[k]) {
          /* the contact opens: close its energy account */
          const double rr = sqrt(r2);
          const double nn[3] = {dx / rr, dy / rr, dz / rr};
          const double vr[3] = {v[3 * i] - v[3 * j], v[3 * i + 1] - v[3 * j + 1], v[3 * i + 2] - v[3 * j + 2]};
          const double arm[3] = {ri * w[3 * i] + rj * w[3 * j], ri * w[3 * i + 1] + rj * w[3 * j + 1],
                                 ri * w[3 * i + 2] + rj * w[3 * j + 2]};
          const double dw[3] = {w[3 * i] - w[3 * j], w[3 * i + 1] - w[3 * j + 1], w[3 * i + 2] - w[3 * j + 2]};
          diss += gr_release(nn, vr, arm, dw, dt, hsin + 3 * k, 0.0, ROLL ? hrin + 3 * k : NULL, 0.0,
                             DAMP ? hdin + 3 * k : NULL);
        }
        tout[k] = 0;
      }
      for (int t = 0; t < nt; t++) {
        const int64_t k = k0 + kt[t];
        const int64_t j = pj[k];
        const double dx = xi - x[4 * j], dy = yi - x[4 * j + 1], dz = zi - x[4 * j + 2];
        const double rj = x[4 * j + 3];
        const double rsum = ri + rj;
        const double r2 = dx * dx + dy * dy + dz * dz;
        const gr_pair *restrict p = row + mat[j];
        const double r = sqrt(r2);
        const double rinv = 1.0 / r;
        const double nx = dx * rinv, ny = dy * rinv, nz = dz * rinv;
        const double delta = rsum - r;
        if (delta > 0.5 * (ri < rj ? ri : rj) && wk->bad_slot < 0) {
          wk->bad_slot = i;
          wk->bad_other = j;
          wk->bad_kind = 1;
          wk->bad_value = delta;
        }
        /* relative velocity at the contact point */
        const double vrx = vix - v[3 * j], vry = viy - v[3 * j + 1], vrz = viz - v[3 * j + 2];
        const double wjx = w[3 * j], wjy = w[3 * j + 1], wjz = w[3 * j + 2];
        const double ax = ri * wix + rj * wjx, ay = ri * wiy + rj * wjy, az = ri * wiz + rj * wjz;
        const double vn = vrx * nx + vry * ny + vrz * nz;
        const double vtx = vrx - (ay * nz - az * ny) - vn * nx;
        const double vty = vry - (az * nx - ax * nz) - vn * ny;
        const double vtz = vrz - (ax * ny - ay * nx) - vn * nz;
        /* Eq. 3.3: linear normal spring (+ viscous damping) */
        const double srd = sqrt(ri * rj / rsum * delta);
        const double Sn = 2.0 * p->estar * srd, St = 8.0 * p->gstar * srd;
        const double fne = (2.0 / 3.0) * Sn * delta;
        double fn = fne, sm = 0, cnv = 0, pvn = 0, pvtx = 0, pvty = 0, pvtz = 0;
        if (DAMP) {
          sm = 1.8257418583505538 * sqrt(1.0 / (mi + minv[j])); /* 2 sqrt(5/6) sqrt(m*) */
          /* damping acts on the relative velocity predicted at t + dt */
          const double qx = vp[3 * i] - vp[3 * j], qy = vp[3 * i + 1] - vp[3 * j + 1],
                       qz = vp[3 * i + 2] - vp[3 * j + 2];
          const double bx = ri * wp[3 * i] + rj * wp[3 * j], by = ri * wp[3 * i + 1] + rj * wp[3 * j + 1],
                       bz = ri * wp[3 * i + 2] + rj * wp[3 * j + 2];
          pvn = qx * nx + qy * ny + qz * nz;
          pvtx = qx - (by * nz - bz * ny) - pvn * nx;
          pvty = qy - (bz * nx - bx * nz) - pvn * ny;
          pvtz = qz - (bx * ny - by * nx) - pvn * nz;
          const double cn = p->zn * sm * sqrt(Sn);
          cnv = cn * pvn;
          fn -= cnv;
        }
        /* Eq. 3.4: incremental tangential spring, history rotated into the tangent plane */
        double sx = 0, sy = 0, sz = 0;
        if (tin[k]) {
          sx = hsin[3 * k];
          sy = hsin[3 * k + 1];
          sz = hsin[3 * k + 2];
          gr_rotate_history(&sx, &sy, &sz, nx, ny, nz);
        }
        const double ks = St;
        const double s0x = sx, s0y = sy, s0z = sz;
        sx -= ks * vtx * dt;
        sy -= ks * vty * dt;
        sz -= ks * vtz * dt;
        double ftx = sx, fty = sy, ftz = sz, ct = 0;
        if (DAMP) {
          ct = p->zt * sm * sqrt(St);
          ftx -= ct * pvtx;
          fty -= ct * pvty;
          ftz -= ct * pvtz;
          /* damping work, trapezoidal in time (second order like the integrator):
           * D = -1/2 (F_d,old + F_d,new) . v_c dt */
          const double dfx = -cnv * nx - ct * pvtx, dfy = -cnv * ny - ct * pvty, dfz = -cnv * nz - ct * pvtz;
          double ox = 0, oy = 0, oz = 0;
          if (tin[k]) {
            ox = hdin[3 * k];
            oy = hdin[3 * k + 1];
            oz = hdin[3 * k + 2];
          }
          diss -=
              0.5 * dt * ((ox + dfx) * (vn * nx + vtx) + (oy + dfy) * (vn * ny + vty) + (oz + dfz) * (vn * nz + vtz));
          hdout[3 * k] = dfx;
          hdout[3 * k + 1] = dfy;
          hdout[3 * k + 2] = dfz;
        }
        /* Coulomb cap */
        const double cap = p->mu * fne;
        const double ft2 = ftx * ftx + fty * fty + ftz * ftz;
        if (ft2 > cap * cap) {
          /* sliding: energy of the slip = -(work of the mean spring force on the
           * tangential displacement u = v_t dt) - (change of spring energy);
           * zero to round-off while sticking, mu |F_n| |slip| when sliding */
          const double sc = cap / sqrt(ft2);
          ftx *= sc;
          fty *= sc;
          ftz *= sc;
          sx = ftx + ct * pvtx;
          sy = fty + ct * pvty;
          sz = ftz + ct * pvtz;
          diss += -0.5 * dt * ((s0x + sx) * vtx + (s0y + sy) * vty + (s0z + sz) * vtz) -
                  ((sx * sx + sy * sy + sz * sz) - (s0x * s0x + s0y * s0y + s0z * s0z)) / (2.0 * ks);
        }
        hsout[3 * k] = sx;
        hsout[3 * k + 1] = sy;
        hsout[3 * k + 2] = sz;
        tout[k] = 1;
        /* n x F_t */
        const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
        const double Fx = fn * nx + ftx, Fy = fn * ny + fty, Fz = fn * nz + ftz;
        double tix = -ri * cx, tiy = -ri * cy, tiz = -ri * cz;
        double tjx = -rj * cx, tjy = -rj * cy, tjz = -rj * cz;
        if (ROLL) {
          double mx = 0, my = 0, mz = 0;
          if (tin[k]) {
            mx = hrin[3 * k];
            my = hrin[3 * k + 1];
            mz = hrin[3 * k + 2];
            gr_rotate_history(&mx, &my, &mz, nx, ny, nz);
          }
          const double rbar = 0.5 * rsum;
          diss += gr_rolling_jiang(&mx, &my, &mz, wix - wjx, wiy - wjy, wiz - wjz, nx, ny, nz, dt,
                                   p->beta * St * rbar * rbar, p->eta * rbar * fne);
          hrout[3 * k] = mx;
          hrout[3 * k + 1] = my;
          hrout[3 * k + 2] = mz;
          tix += mx;
          tiy += my;
          tiz += mz;
          tjx -= mx;
          tjy -= my;
          tjz -= mz;
        }
        fx += Fx;
        fy += Fy;
        fz += Fz;
        tx += tix;
        ty += tiy;
        tz += tiz;
        const int64_t q = rpos[k];
        rfl[q] = 1;
        double *restrict o = re + 6 * q;
        o[0] = -Fx;
        o[1] = -Fy;
        o[2] = -Fz;
        o[3] = tjx;
        o[4] = tjy;
        o[5] = tjz;
      }
    }

    /* walls: same laws, partner of infinite mass and radius */
    for (int64_t k = wf[i]; k < wf[i + 1]; k++) {
      const gr_wall *restrict wl = walls + wj[k];
      const double nx = wl->n[0], ny = wl->n[1], nz = wl->n[2];
      const double d = (xi - wl->pcur[0]) * nx + (yi - wl->pcur[1]) * ny + (zi - wl->pcur[2]) * nz;
      if (d >= ri) {
        if (wtin[k]) {
          const double nn[3] = {nx, ny, nz};
          const double vr[3] = {vix - wl->v[0], viy - wl->v[1], viz - wl->v[2]};
          const double arm[3] = {ri * wix, ri * wiy, ri * wiz};
          const double dw[3] = {wix, wiy, wiz};
          diss += gr_release(nn, vr, arm, dw, dt, whsin + 3 * k, 0.0, ROLL ? whrin + 3 * k : NULL, 0.0,
                             DAMP ? whdin + 3 * k : NULL);
        }
        wtout[k] = 0;
        continue;
      }
      const gr_pair *restrict p = row + wl->mat;
      const double delta = ri - d;
      if (delta > 0.5 * ri && wk->bad_slot < 0) {
        wk->bad_slot = i;
        wk->bad_other = -1 - (int64_t)wj[k];
        wk->bad_kind = 1;
        wk->bad_value = delta;
      }
      const double vrx = vix - wl->v[0], vry = viy - wl->v[1], vrz = viz - wl->v[2];
      const double ax = ri * wix, ay = ri * wiy, az = ri * wiz;
      const double vn = vrx * nx + vry * ny + vrz * nz;
      const double vtx = vrx - (ay * nz - az * ny) - vn * nx;
      const double vty = vry - (az * nx - ax * nz) - vn * ny;
      const double vtz = vrz - (ax * ny - ay * nx) - vn * nz;
      const double srd = sqrt(ri * delta);
      const double Sn = 2.0 * p->estar * srd, St = 8.0 * p->gstar * srd;
      const double fne = (2.0 / 3.0) * Sn * delta;
      double fn = fne, sm = 0, cnv = 0, pvn = 0, pvtx = 0, pvty = 0, pvtz = 0;
      if (DAMP) {
        sm = mi > 0 ? 1.8257418583505538 * sqrt(1.0 / mi) : 0.0;
        const double qx = vp[3 * i] - wl->v[0], qy = vp[3 * i + 1] - wl->v[1], qz = vp[3 * i + 2] - wl->v[2];
        const double bx = ri * wp[3 * i], by = ri * wp[3 * i + 1], bz = ri * wp[3 * i + 2];
        pvn = qx * nx + qy * ny + qz * nz;
        pvtx = qx - (by * nz - bz * ny) - pvn * nx;
        pvty = qy - (bz * nx - bx * nz) - pvn * ny;
        pvtz = qz - (bx * ny - by * nx) - pvn * nz;
        const double cn = p->zn * sm * sqrt(Sn);
        cnv = cn * pvn;
        fn -= cnv;
      }
      double sx = 0, sy = 0, sz = 0;
      if (wtin[k]) {
        sx = whsin[3 * k];
        sy = whsin[3 * k + 1];
        sz = whsin[3 * k + 2];
        gr_rotate_history(&sx, &sy, &sz, nx, ny, nz);
      }
      const double ks = St;
      const double s0x = sx, s0y = sy, s0z = sz;
      sx -= ks * vtx * dt;
      sy -= ks * vty * dt;
      sz -= ks * vtz * dt;
      double ftx = sx, fty = sy, ftz = sz, ct = 0;
      if (DAMP) {
        ct = p->zt * sm * sqrt(St);
        ftx -= ct * pvtx;
        fty -= ct * pvty;
        ftz -= ct * pvtz;
        /* damping work, trapezoidal in time (second order like the integrator):
         * D = -1/2 (F_d,old + F_d,new) . v_c dt */
        const double dfx = -cnv * nx - ct * pvtx, dfy = -cnv * ny - ct * pvty, dfz = -cnv * nz - ct * pvtz;
        double ox = 0, oy = 0, oz = 0;
        if (wtin[k]) {
          ox = whdin[3 * k];
          oy = whdin[3 * k + 1];
          oz = whdin[3 * k + 2];
        }
        diss -= 0.5 * dt * ((ox + dfx) * (vn * nx + vtx) + (oy + dfy) * (vn * ny + vty) + (oz + dfz) * (vn * nz + vtz));
        whdout[3 * k] = dfx;
        whdout[3 * k + 1] = dfy;
        whdout[3 * k + 2] = dfz;
      }
      const double cap = p->mu * fne;
      const double ft2 = ftx * ftx + fty * fty + ftz * ftz;
      if (ft2 > cap * cap) {
        /* sliding: energy of the slip = -(work of the mean spring force on the
         * tangential displacement u = v_t dt) - (change of spring energy);
         * zero to round-off while sticking, mu |F_n| |slip| when sliding */
        const double sc = cap / sqrt(ft2);
        ftx *= sc;
        fty *= sc;
        ftz *= sc;
        sx = ftx + ct * pvtx;
        sy = fty + ct * pvty;
        sz = ftz + ct * pvtz;
        diss += -0.5 * dt * ((s0x + sx) * vtx + (s0y + sy) * vty + (s0z + sz) * vtz) -
                ((sx * sx + sy * sy + sz * sz) - (s0x * s0x + s0y * s0y + s0z * s0z)) / (2.0 * ks);
      }
      whsout[3 * k] = sx;
      whsout[3 * k + 1] = sy;
      whsout[3 * k + 2] = sz;
      wtout[k] = 1;
      const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
      const double Fx = fn * nx + ftx, Fy = fn * ny + fty, Fz = fn * nz + ftz;
      tx -= ri * cx;
      ty -= ri * cy;
      tz -= ri * cz;
      if (ROLL) {
        double mx = 0, my = 0, mz = 0;
        if (wtin[k]) {
          mx = whrin[3 * k];
          my = whrin[3 * k + 1];
          mz = whrin[3 * k + 2];
          gr_rotate_history(&mx, &my, &mz, nx, ny, nz);
        }
        diss +=
            gr_rolling_jiang(&mx, &my, &mz, wix, wiy, wiz, nx, ny, nz, dt, p->beta * St * ri * ri, p->eta * ri * fne);
        whrout[3 * k] = mx;
        whrout[3 * k + 1] = my;
        whrout[3 * k + 2] = mz;
        tx += mx;
        ty += my;
        tz += mz;
      }
      fx += Fx;
      fy += Fy;
      fz += Fz;
      wwork += (Fx * wl->v[0] + Fy * wl->v[1] + Fz * wl->v[2]) * dt;
      wre[3 * k] = -Fx;
      wre[3 * k + 1] = -Fy;
      wre[3 * k + 2] = -Fz;
    }
    double *restrict o8 = own + 8 * i;
    o8[0] = fx;
    o8[1] = fy;
    o8[2] = fz;
    o8[3] = tx;
    o8[4] = ty;
    o8[5] = tz;
    o8[6] = diss;
    o8[7] = wwork;
  }
}

static void k_plain(granula_particles *ps, int64_t b, int64_t e, gr_worker *w) { hertz_range(ps, b, e, w, 0, 0); }
static void k_roll(granula_particles *ps, int64_t b, int64_t e, gr_worker *w) { hertz_range(ps, b, e, w, 1, 0); }
static void k_damp(granula_particles *ps, int64_t b, int64_t e, gr_worker *w) { hertz_range(ps, b, e, w, 0, 1); }
static void k_roll_damp(granula_particles *ps, int64_t b, int64_t e, gr_worker *w) { hertz_range(ps, b, e, w, 1, 1); }

gr_pair_kernel granula__hertz_kernel(int rolling, int damping) {
  if (rolling) return damping ? k_roll_damp : k_roll;
  return damping ? k_damp : k_plain;
}
