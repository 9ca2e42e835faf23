/* The linear contact law of the Zhao thesis (Eqs. 3.3-3.4), optionally with
 * viscous damping and Jiang rolling resistance, as four specialised kernels
 * chosen at commit (rolling on/off x damping on/off): no per-contact flag
 * tests.
 *
 *   n      = (x_i - x_j)/|x_i - x_j|,   delta = R_i + R_j - |x_i - x_j|
 *   F_n    = K_n delta n                                     (Eq. 3.3)
 *            - c_n v_n n,   c_n = 2 zeta_n sqrt(m_eff K_n)   (viscous damping;
 *              e = exp(-pi zeta / sqrt(1 - zeta^2)))
 *   v_c    = v_i - v_j - (R_i w_i + R_j w_j) x n,  v_t = v_c - (v_c.n) n
 *   F_s    = F_s (projected on the current tangent plane) - K_s v_t dt
 *                                                            (Eq. 3.4)
 *   F_t    = F_s - c_t v_t,  c_t = 2 zeta_t sqrt(m_eff K_s),
 *   |F_t| <= mu K_n delta (Coulomb; when sliding F_t is scaled to the cap and
 *            the spring set to F_t + c_t v_t)
 *   torques: T_i = -R_i n x F_t + M_r,  T_j = -R_j n x F_t - M_r.
 * Forces on i are summed in registers; the reaction on j is stored in the
 * pair slot and gathered later in a fixed order. */
#include "particles_internal.h"
#include "contact_common.h"

#include <math.h>

GR_INLINE void linear_range(granula_particles *ps, int64_t begin, int64_t end, gr_worker *wk, const int ROLL,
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
      const int nt = gr_filter_block(ROLL, DAMP, 1, i, k0, k1, xi, yi, zi, ri, x, v, w, pj, mat, row, tin, tout, hsin,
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
        const double fne = p->kn * delta;
        double fn = fne, sm = 0, cnv = 0, pvn = 0, pvtx = 0, pvty = 0, pvtz = 0;
        if (DAMP) {
          sm = sqrt(1.0 / (mi + minv[j]));
          /* damping acts on the relative velocity predicted at t + dt */
          const double qx = vp[3 * i] - vp[3 * j], qy = vp[3 * i + 1] - vp[3 * j + 1],
                       qz = vp[3 * i + 2] - vp[3 * j + 2];
          const double bx = ri * wp[3 * i] + rj * wp[3 * j], by = ri * wp[3 * i + 1] + rj * wp[3 * j + 1],
                       bz = ri * wp[3 * i + 2] + rj * wp[3 * j + 2];
          pvn = qx * nx + qy * ny + qz * nz;
          pvtx = qx - (by * nz - bz * ny) - pvn * nx;
          pvty = qy - (bz * nx - bx * nz) - pvn * ny;
          pvtz = qz - (bx * ny - by * nx) - pvn * nz;
          const double cn = p->cn * sm;
          cnv = cn * pvn;
          fn -= cnv;
        }
        double ct = 0, ft[3];
        if (DAMP) ct = p->ct * sm;
        gr_tangential(DAMP, tin[k], hsin + 3 * k, hsout + 3 * k, DAMP ? hdin + 3 * k : NULL,
                      DAMP ? hdout + 3 * k : NULL, nx, ny, nz, vn, vtx, vty, vtz, pvtx, pvty, pvtz, p->ks, ct, cnv,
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
                                  p->beta_ks * rbar * rbar, p->eta * rbar * fne, mr);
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
          diss += gr_release(nn, vr, arm, dw, dt, whsin + 3 * k, row[wl->mat].ks, ROLL ? whrin + 3 * k : NULL,
                             row[wl->mat].beta_ks * ri * ri, DAMP ? whdin + 3 * k : NULL);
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
      const double fne = p->kn * delta;
      double fn = fne, sm = 0, cnv = 0, pvn = 0, pvtx = 0, pvty = 0, pvtz = 0;
      if (DAMP) {
        sm = mi > 0 ? sqrt(1.0 / mi) : 0.0;
        const double qx = vp[3 * i] - wl->v[0], qy = vp[3 * i + 1] - wl->v[1], qz = vp[3 * i + 2] - wl->v[2];
        const double bx = ri * wp[3 * i], by = ri * wp[3 * i + 1], bz = ri * wp[3 * i + 2];
        pvn = qx * nx + qy * ny + qz * nz;
        pvtx = qx - (by * nz - bz * ny) - pvn * nx;
        pvty = qy - (bz * nx - bx * nz) - pvn * ny;
        pvtz = qz - (bx * ny - by * nx) - pvn * nz;
        const double cn = p->cn * sm;
        cnv = cn * pvn;
        fn -= cnv;
      }
      double ct = 0, ft[3];
      if (DAMP) ct = p->ct * sm;
      gr_tangential(DAMP, wtin[k], whsin + 3 * k, whsout + 3 * k, DAMP ? whdin + 3 * k : NULL,
                    DAMP ? whdout + 3 * k : NULL, nx, ny, nz, vn, vtx, vty, vtz, pvtx, pvty, pvtz, p->ks, ct, cnv,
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
                                p->beta_ks * ri * ri, p->eta * ri * fne, mr);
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

static void k_plain(granula_particles *ps, int64_t b, int64_t e, gr_worker *w) { linear_range(ps, b, e, w, 0, 0); }
static void k_roll(granula_particles *ps, int64_t b, int64_t e, gr_worker *w) { linear_range(ps, b, e, w, 1, 0); }
static void k_damp(granula_particles *ps, int64_t b, int64_t e, gr_worker *w) { linear_range(ps, b, e, w, 0, 1); }
static void k_roll_damp(granula_particles *ps, int64_t b, int64_t e, gr_worker *w) { linear_range(ps, b, e, w, 1, 1); }

gr_pair_kernel granula__linear_kernel(int rolling, int damping) {
  if (rolling) return damping ? k_roll_damp : k_roll;
  return damping ? k_damp : k_plain;
}
