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
#include "contact_common.h"

#include <math.h>

GR_INLINE void hertz_range(granula_particles *ps, int64_t begin, int64_t end, gr_worker *wk, const int ROLL,
                           const int DAMP) {
  GR_CONTACT_LOCALS(ps, ROLL, DAMP);

  for (int64_t i = begin; i < end; i++) {
    const double xi = x[4 * i], yi = x[4 * i + 1], zi = x[4 * i + 2], ri = x[4 * i + 3];
    const double vix = v[3 * i], viy = v[3 * i + 1], viz = v[3 * i + 2];
    const double wix = w[3 * i], wiy = w[3 * i + 1], wiz = w[3 * i + 2];
    const double mi = minv[i];
    const gr_pair *restrict row = pt + (int64_t)mat[i] * nm;
    double fx = 0, fy = 0, fz = 0, tx = 0, ty = 0, tz = 0, diss = 0, wwork = 0;

    gr_prefetch_row(ROLL, i, end, pf, hsin, tin, hrin);
    /* two loops per block of the row: a lean distance filter, then the
     * contact law on the touching pairs only (fewer live registers) */
    for (int64_t k0 = pf[i]; k0 < pf[i + 1]; k0 += 64) {
      const int64_t k1 = k0 + 64 < pf[i + 1] ? k0 + 64 : pf[i + 1];
      int32_t kt[64];
      const int nt = gr_filter_block(ROLL, DAMP, 0, i, k0, k1, xi, yi, zi, ri, x, v, w, pj, mat, row, tin, tout, hsin,
                                     hrin, hdin, dt, kt, &diss);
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
        double ct = 0, ft[3];
        if (DAMP) ct = p->zt * sm * sqrt(St);
        gr_tangential(DAMP, tin[k], hsin + 3 * k, hsout + 3 * k, DAMP ? hdin + 3 * k : NULL,
                      DAMP ? hdout + 3 * k : NULL, nx, ny, nz, vn, vtx, vty, vtz, pvtx, pvty, pvtz, St, ct, cnv,
                      p->mu * fne, dt, ft, &diss);
        const double ftx = ft[0], fty = ft[1], ftz = ft[2];
        tout[k] = 1;
        /* n x F_t */
        const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
        const double Fx = fn * nx + ftx, Fy = fn * ny + fty, Fz = fn * nz + ftz;
        double tix = -ri * cx, tiy = -ri * cy, tiz = -ri * cz;
        double tjx = -rj * cx, tjy = -rj * cy, tjz = -rj * cz;
        if (ROLL) {
          const double rbar = 0.5 * rsum;
          double mr[3];
          diss += gr_rolling_step(tin[k], hrin + 3 * k, hrout + 3 * k, nx, ny, nz, wix - wjx, wiy - wjy, wiz - wjz, dt,
                                  p->beta * St * rbar * rbar, p->eta * rbar * fne, mr);
          const double mx = mr[0], my = mr[1], mz = mr[2];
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
      double ct = 0, ft[3];
      if (DAMP) ct = p->zt * sm * sqrt(St);
      gr_tangential(DAMP, wtin[k], whsin + 3 * k, whsout + 3 * k, DAMP ? whdin + 3 * k : NULL,
                    DAMP ? whdout + 3 * k : NULL, nx, ny, nz, vn, vtx, vty, vtz, pvtx, pvty, pvtz, St, ct, cnv,
                    p->mu * fne, dt, ft, &diss);
      const double ftx = ft[0], fty = ft[1], ftz = ft[2];
      wtout[k] = 1;
      const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
      const double Fx = fn * nx + ftx, Fy = fn * ny + fty, Fz = fn * nz + ftz;
      tx -= ri * cx;
      ty -= ri * cy;
      tz -= ri * cz;
      if (ROLL) {
        double mr[3];
        diss += gr_rolling_step(wtin[k], whrin + 3 * k, whrout + 3 * k, nx, ny, nz, wix, wiy, wiz, dt,
                                p->beta * St * ri * ri, p->eta * ri * fne, mr);
        const double mx = mr[0], my = mr[1], mz = mr[2];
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
