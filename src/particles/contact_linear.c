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
#include <string.h>

/* Touching pairs are collected in batches of GR_LB (structure of arrays)
 * and the law runs over a batch with short vectors (GR_VW lanes), then the
 * results are scattered: histories, the reaction in the pair slot, and the
 * sums on the owner (own[], added in the pair order of its row, as the
 * scalar loop did).  Lanes past the end of a batch compute on stale but
 * finite inputs and are discarded. */
#define GR_LB 64
typedef struct {
  /* inputs */
  double dx[GR_LB], dy[GR_LB], dz[GR_LB], ri[GR_LB], rj[GR_LB];
  double vrx[GR_LB], vry[GR_LB], vrz[GR_LB];
  double wix[GR_LB], wiy[GR_LB], wiz[GR_LB], wjx[GR_LB], wjy[GR_LB], wjz[GR_LB];
  long long th[GR_LB]; /* touched in the previous step: all ones, else 0 */
  double hsx[GR_LB], hsy[GR_LB], hsz[GR_LB], hrx[GR_LB], hry[GR_LB], hrz[GR_LB];
  double hdx[GR_LB], hdy[GR_LB], hdz[GR_LB];
  double kn[GR_LB], ks[GR_LB], mu[GR_LB], bks[GR_LB], eta[GR_LB], cn[GR_LB], ct[GR_LB], msum[GR_LB];
  double qx[GR_LB], qy[GR_LB], qz[GR_LB], pix[GR_LB], piy[GR_LB], piz[GR_LB], pjx[GR_LB], pjy[GR_LB], pjz[GR_LB];
  /* outputs */
  double Fx[GR_LB], Fy[GR_LB], Fz[GR_LB], tix[GR_LB], tiy[GR_LB], tiz[GR_LB], tjx[GR_LB], tjy[GR_LB], tjz[GR_LB];
  double sox[GR_LB], soy[GR_LB], soz[GR_LB], mox[GR_LB], moy[GR_LB], moz[GR_LB], dox[GR_LB], doy[GR_LB],
      doz[GR_LB];
  double ddamp[GR_LB], dslip[GR_LB], droll[GR_LB], delta[GR_LB];
  long long bad[GR_LB];
  /* where each entry goes */
  int64_t k[GR_LB];
  int32_t i[GR_LB], j[GR_LB];
} lin_batch;

/* The law on lanes [t, t + GR_VW) of a batch; the same operations in the
 * same order as the scalar law of gr_tangential / gr_rolling_step. */
GR_INLINE void linear_lanes(lin_batch *restrict B, int t, double dt, const gr_pair *restrict P, const int ROLL,
                             const int DAMP, const int UNI, const int EN) {
  const gr_vd dx = GR_VLOAD(B->dx + t), dy = GR_VLOAD(B->dy + t), dz = GR_VLOAD(B->dz + t);
  const gr_vd ri = GR_VLOAD(B->ri + t), rj = GR_VLOAD(B->rj + t);
  const gr_vd rsum = ri + rj;
  const gr_vd r2 = dx * dx + dy * dy + dz * dz;
  const gr_vd r = gr_vsqrt(r2);
  const gr_vd rinv = 1.0 / r;
  const gr_vd nx = dx * rinv, ny = dy * rinv, nz = dz * rinv;
  const gr_vd delta = rsum - r;
  GR_VSTORE(B->delta + t, delta);
  GR_VMSTORE(B->bad + t, delta > 0.5 * gr_vsel(ri < rj, ri, rj));
  const gr_vd vrx = GR_VLOAD(B->vrx + t), vry = GR_VLOAD(B->vry + t), vrz = GR_VLOAD(B->vrz + t);
  const gr_vd wix = GR_VLOAD(B->wix + t), wiy = GR_VLOAD(B->wiy + t), wiz = GR_VLOAD(B->wiz + t);
  const gr_vd wjx = GR_VLOAD(B->wjx + t), wjy = GR_VLOAD(B->wjy + t), wjz = GR_VLOAD(B->wjz + t);
  const gr_vd ax = ri * wix + rj * wjx, ay = ri * wiy + rj * wjy, az = ri * wiz + rj * wjz;
  const gr_vd vn = vrx * nx + vry * ny + vrz * nz;
  const gr_vd vtx = vrx - (ay * nz - az * ny) - vn * nx;
  const gr_vd vty = vry - (az * nx - ax * nz) - vn * ny;
  const gr_vd vtz = vrz - (ax * ny - ay * nx) - vn * nz;
  const gr_vd fne = (UNI ? gr_vbcast(P->kn) : GR_VLOAD(B->kn + t)) * delta;
  const gr_vm th = GR_VMLOAD(B->th + t);
  const gr_vd zero = rsum * 0.0; /* +0 in every lane (radii are positive) */
  gr_vd fn = fne, ct = zero, cnv = zero, pvtx = zero, pvty = zero, pvtz = zero;
  if (DAMP) {
    const gr_vd sm = gr_vsqrt(1.0 / GR_VLOAD(B->msum + t));
    const gr_vd qx = GR_VLOAD(B->qx + t), qy = GR_VLOAD(B->qy + t), qz = GR_VLOAD(B->qz + t);
    const gr_vd bx = ri * GR_VLOAD(B->pix + t) + rj * GR_VLOAD(B->pjx + t);
    const gr_vd by = ri * GR_VLOAD(B->piy + t) + rj * GR_VLOAD(B->pjy + t);
    const gr_vd bz = ri * GR_VLOAD(B->piz + t) + rj * GR_VLOAD(B->pjz + t);
    const gr_vd pvn = qx * nx + qy * ny + qz * nz;
    pvtx = qx - (by * nz - bz * ny) - pvn * nx;
    pvty = qy - (bz * nx - bx * nz) - pvn * ny;
    pvtz = qz - (bx * ny - by * nx) - pvn * nz;
    const gr_vd cn = (UNI ? gr_vbcast(P->cn) : GR_VLOAD(B->cn + t)) * sm;
    cnv = cn * pvn;
    fn -= cnv;
    ct = (UNI ? gr_vbcast(P->ct) : GR_VLOAD(B->ct + t)) * sm;
  }
  /* tangential spring (gr_tangential) */
  const gr_vd ks = UNI ? gr_vbcast(P->ks) : GR_VLOAD(B->ks + t);
  gr_vd sx = gr_vsel(th, GR_VLOAD(B->hsx + t), zero), sy = gr_vsel(th, GR_VLOAD(B->hsy + t), zero),
        sz = gr_vsel(th, GR_VLOAD(B->hsz + t), zero);
  {
    const gr_vd hn = sx * nx + sy * ny + sz * nz; /* exactly +0 components stay +0 */
    sx -= hn * nx;
    sy -= hn * ny;
    sz -= hn * nz;
  }
  const gr_vd s0x = sx, s0y = sy, s0z = sz;
  sx -= ks * vtx * dt;
  sy -= ks * vty * dt;
  sz -= ks * vtz * dt;
  gr_vd ftx = sx, fty = sy, ftz = sz;
  if (DAMP) {
    ftx -= ct * pvtx;
    fty -= ct * pvty;
    ftz -= ct * pvtz;
    const gr_vd dfx = -cnv * nx - ct * pvtx, dfy = -cnv * ny - ct * pvty, dfz = -cnv * nz - ct * pvtz;
    const gr_vd ox = gr_vsel(th, GR_VLOAD(B->hdx + t), zero), oy = gr_vsel(th, GR_VLOAD(B->hdy + t), zero),
                oz = gr_vsel(th, GR_VLOAD(B->hdz + t), zero);
    if (EN)
      GR_VSTORE(B->ddamp + t,
                0.5 * dt * ((ox + dfx) * (vn * nx + vtx) + (oy + dfy) * (vn * ny + vty) + (oz + dfz) * (vn * nz + vtz)));
    GR_VSTORE(B->dox + t, dfx);
    GR_VSTORE(B->doy + t, dfy);
    GR_VSTORE(B->doz + t, dfz);
  }
  {
    const gr_vd cap = (UNI ? gr_vbcast(P->mu) : GR_VLOAD(B->mu + t)) * fne;
    const gr_vd ft2 = ftx * ftx + fty * fty + ftz * ftz;
    const gr_vm slide = ft2 > cap * cap;
    /* divisors of the lanes that do not slide are replaced by 1: the
     * selected lanes are unchanged and no lane divides by zero (no FP
     * exception flag that the scalar law would not raise) */
    const gr_vd one = zero + 1.0;
    const gr_vd sc = cap / gr_vsqrt(gr_vsel(slide, ft2, one));
    const gr_vd gx = ftx * sc, gy = fty * sc, gz = ftz * sc;
    const gr_vd ux = gx + ct * pvtx, uy = gy + ct * pvty, uz = gz + ct * pvtz;
    const gr_vd d = -0.5 * dt * ((s0x + ux) * vtx + (s0y + uy) * vty + (s0z + uz) * vtz) -
                    ((ux * ux + uy * uy + uz * uz) - (s0x * s0x + s0y * s0y + s0z * s0z)) / gr_vsel(slide, 2.0 * ks, one);
    if (EN) GR_VSTORE(B->dslip + t, gr_vsel(slide, d, zero));
    ftx = gr_vsel(slide, gx, ftx);
    fty = gr_vsel(slide, gy, fty);
    ftz = gr_vsel(slide, gz, ftz);
    GR_VSTORE(B->sox + t, gr_vsel(slide, ux, sx));
    GR_VSTORE(B->soy + t, gr_vsel(slide, uy, sy));
    GR_VSTORE(B->soz + t, gr_vsel(slide, uz, sz));
  }
  const gr_vd cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
  GR_VSTORE(B->Fx + t, fn * nx + ftx);
  GR_VSTORE(B->Fy + t, fn * ny + fty);
  GR_VSTORE(B->Fz + t, fn * nz + ftz);
  gr_vd tix = -ri * cx, tiy = -ri * cy, tiz = -ri * cz;
  gr_vd tjx = -rj * cx, tjy = -rj * cy, tjz = -rj * cz;
  if (ROLL) {
    /* rolling (gr_rolling_step, gr_rolling_jiang) */
    const gr_vd rbar = 0.5 * rsum;
    const gr_vd kr = (UNI ? gr_vbcast(P->beta_ks) : GR_VLOAD(B->bks + t)) * rbar * rbar, mp = (UNI ? gr_vbcast(P->eta) : GR_VLOAD(B->eta + t)) * rbar * fne;
    gr_vd mx = gr_vsel(th, GR_VLOAD(B->hrx + t), zero), my = gr_vsel(th, GR_VLOAD(B->hry + t), zero),
          mz = gr_vsel(th, GR_VLOAD(B->hrz + t), zero);
    {
      const gr_vd hn = mx * nx + my * ny + mz * nz;
      mx -= hn * nx;
      my -= hn * ny;
      mz -= hn * nz;
    }
    const gr_vd dwx = wix - wjx, dwy = wiy - wjy, dwz = wiz - wjz;
    const gr_vd dn = dwx * nx + dwy * ny + dwz * nz;
    const gr_vd qx = (dwx - dn * nx) * dt, qy = (dwy - dn * ny) * dt, qz = (dwz - dn * nz) * dt;
    gr_vd X = mx - kr * qx, Y = my - kr * qy, Z = mz - kr * qz;
    const gr_vd m2 = X * X + Y * Y + Z * Z;
    const gr_vm cap = m2 > mp * mp;
    const gr_vd one = zero + 1.0;
    const gr_vd sc = mp / gr_vsqrt(gr_vsel(cap, m2, one));
    const gr_vd cxr = X * sc, cyr = Y * sc, czr = Z * sc;
    const gr_vd d = -0.5 * ((mx + cxr) * qx + (my + cyr) * qy + (mz + czr) * qz) -
                    ((cxr * cxr + cyr * cyr + czr * czr) - (mx * mx + my * my + mz * mz)) / gr_vsel(cap, 2.0 * kr, one);
    if (EN) GR_VSTORE(B->droll + t, gr_vsel(cap, d, zero));
    X = gr_vsel(cap, cxr, X);
    Y = gr_vsel(cap, cyr, Y);
    Z = gr_vsel(cap, czr, Z);
    GR_VSTORE(B->mox + t, X);
    GR_VSTORE(B->moy + t, Y);
    GR_VSTORE(B->moz + t, Z);
    tix += X;
    tiy += Y;
    tiz += Z;
    tjx -= X;
    tjy -= Y;
    tjz -= Z;
  }
  GR_VSTORE(B->tix + t, tix);
  GR_VSTORE(B->tiy + t, tiy);
  GR_VSTORE(B->tiz + t, tiz);
  GR_VSTORE(B->tjx + t, tjx);
  GR_VSTORE(B->tjy + t, tjy);
  GR_VSTORE(B->tjz + t, tjz);
}

/* Run the law on a batch of nb entries and scatter the results. */
GR_INLINE void linear_flush(lin_batch *restrict B, int nb, double dt, gr_worker *wk, double *restrict own,
                            double *restrict hsout, double *restrict hrout, double *restrict hdout,
                            double *restrict re, unsigned char *restrict rfl,
                            const int32_t *restrict rpos, const gr_pair *restrict P, const int ROLL, const int DAMP,
                            const int UNI, const int EN) {
  for (int t = 0; t < nb; t += GR_VW) linear_lanes(B, t, dt, P, ROLL, DAMP, UNI, EN);
  for (int t = 0; t < nb; t++) {
    const int64_t i = B->i[t], k = B->k[t];
    if (B->bad[t] && wk->bad_slot < 0) {
      wk->bad_slot = i;
      wk->bad_other = B->j[t];
      wk->bad_kind = 1;
      wk->bad_value = B->delta[t];
    }
    double *restrict o8 = own + 8 * i;
    const double Fx = B->Fx[t], Fy = B->Fy[t], Fz = B->Fz[t];
    o8[0] += Fx;
    o8[1] += Fy;
    o8[2] += Fz;
    o8[3] += B->tix[t];
    o8[4] += B->tiy[t];
    o8[5] += B->tiz[t];
    if (EN) {
      double d = o8[6];
      if (DAMP) d -= B->ddamp[t];
      d += B->dslip[t];
      if (ROLL) d += B->droll[t];
      o8[6] = d;
    }
    hsout[3 * k] = B->sox[t];
    hsout[3 * k + 1] = B->soy[t];
    hsout[3 * k + 2] = B->soz[t];
    if (ROLL) {
      hrout[3 * k] = B->mox[t];
      hrout[3 * k + 1] = B->moy[t];
      hrout[3 * k + 2] = B->moz[t];
    }
    if (DAMP) {
      hdout[3 * k] = B->dox[t];
      hdout[3 * k + 1] = B->doy[t];
      hdout[3 * k + 2] = B->doz[t];
    }
    const int64_t q = rpos[k];
    rfl[q] = 1;
    double *restrict o = re + 6 * q;
    o[0] = -Fx;
    o[1] = -Fy;
    o[2] = -Fz;
    o[3] = B->tjx[t];
    o[4] = B->tjy[t];
    o[5] = B->tjz[t];
  }
}

/* Walls of owner i (scalar): same laws, partner of infinite mass and
 * radius; added to the owner's sums after its pairs. */
GR_INLINE void linear_walls(granula_particles *ps, int64_t i, gr_worker *wk, const int ROLL, const int DAMP,
                            const int EN) {
  GR_CONTACT_LOCALS(ps, ROLL, DAMP);
  (void)pj, (void)pf, (void)tin, (void)tout, (void)hsin, (void)hsout, (void)hrin, (void)hrout, (void)re, (void)rfl,
      (void)rpos, (void)hdin, (void)hdout;
  const double xi = x[4 * i], yi = x[4 * i + 1], zi = x[4 * i + 2], ri = x[4 * i + 3];
  const double vix = v[3 * i], viy = v[3 * i + 1], viz = v[3 * i + 2];
  const double wix = w[3 * i], wiy = w[3 * i + 1], wiz = w[3 * i + 2];
  const double mi = minv[i];
  const gr_pair *restrict row = pt + (int64_t)mat[i] * nm;
  double *restrict o8 = own + 8 * i;
  double fx = o8[0], fy = o8[1], fz = o8[2], tx = o8[3], ty = o8[4], tz = o8[5], diss = o8[6], wwork = 0;
  double nodiss = 0; /* !EN: the dissipation of the walls goes here and is dropped */
  double *restrict dacc = EN ? &diss : &nodiss;
  for (int64_t k = wf[i]; k < wf[i + 1]; k++) {
    const gr_wall *restrict wl = walls + wj[k];
    const double nx = wl->n[0], ny = wl->n[1], nz = wl->n[2];
    const double d = (xi - wl->pcur[0]) * nx + (yi - wl->pcur[1]) * ny + (zi - wl->pcur[2]) * nz;
    if (d >= ri) {
      if (EN && wtin[k]) {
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
                  p->mu * fne, dt, ft, dacc);
    const double ftx = ft[0], fty = ft[1], ftz = ft[2];
    wtout[k] = 1;
    const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
    const double Fx = fn * nx + ftx, Fy = fn * ny + fty, Fz = fn * nz + ftz;
    tx -= ri * cx;
    ty -= ri * cy;
    tz -= ri * cz;
    if (ROLL) {
      double mr[3];
      *dacc += gr_rolling_step(wtin[k], whrin + 3 * k, whrout + 3 * k, nx, ny, nz, wix, wiy, wiz, dt,
                               p->beta_ks * ri * ri, p->eta * ri * fne, mr);
      tx += mr[0];
      ty += mr[1];
      tz += mr[2];
    }
    fx += Fx;
    fy += Fy;
    fz += Fz;
    wwork += (Fx * wl->v[0] + Fy * wl->v[1] + Fz * wl->v[2]) * dt;
    wre[3 * k] = -Fx;
    wre[3 * k + 1] = -Fy;
    wre[3 * k + 2] = -Fz;
  }
  o8[0] = fx;
  o8[1] = fy;
  o8[2] = fz;
  o8[3] = tx;
  o8[4] = ty;
  o8[5] = tz;
  o8[6] = diss;
  o8[7] = wwork;
  (void)nodiss;
}

/* Append touching pair k (owner i, partner j, geometry from the filter) to
 * the batch. */
GR_INLINE void linear_append(lin_batch *restrict B, int nb, int64_t k, int64_t i, int64_t j, double dx, double dy,
                             double dz, double ri, double rj, const double *restrict v, const double *restrict w,
                             const double *restrict vp, const double *restrict wp, const double *restrict minv,
                             const unsigned char *restrict tin, const double *restrict hsin,
                             const double *restrict hrin, const double *restrict hdin, const gr_pair *restrict p,
                             const int ROLL, const int DAMP, const int UNI) {
  B->dx[nb] = dx;
  B->dy[nb] = dy;
  B->dz[nb] = dz;
  B->ri[nb] = ri;
  B->rj[nb] = rj;
  B->vrx[nb] = v[3 * i] - v[3 * j];
  B->vry[nb] = v[3 * i + 1] - v[3 * j + 1];
  B->vrz[nb] = v[3 * i + 2] - v[3 * j + 2];
  B->wix[nb] = w[3 * i];
  B->wiy[nb] = w[3 * i + 1];
  B->wiz[nb] = w[3 * i + 2];
  B->wjx[nb] = w[3 * j];
  B->wjy[nb] = w[3 * j + 1];
  B->wjz[nb] = w[3 * j + 2];
  B->th[nb] = -(long long)(tin[k] != 0); /* GR_VTRUE or 0 */
  B->hsx[nb] = hsin[3 * k];
  B->hsy[nb] = hsin[3 * k + 1];
  B->hsz[nb] = hsin[3 * k + 2];
  if (!UNI) {
    B->kn[nb] = p->kn;
    B->ks[nb] = p->ks;
    B->mu[nb] = p->mu;
  }
  if (ROLL) {
    B->hrx[nb] = hrin[3 * k];
    B->hry[nb] = hrin[3 * k + 1];
    B->hrz[nb] = hrin[3 * k + 2];
    if (!UNI) {
      B->bks[nb] = p->beta_ks;
      B->eta[nb] = p->eta;
    }
  }
  if (DAMP) {
    B->hdx[nb] = hdin[3 * k];
    B->hdy[nb] = hdin[3 * k + 1];
    B->hdz[nb] = hdin[3 * k + 2];
    if (!UNI) {
      B->cn[nb] = p->cn;
      B->ct[nb] = p->ct;
    }
    B->msum[nb] = minv[i] + minv[j];
    B->qx[nb] = vp[3 * i] - vp[3 * j];
    B->qy[nb] = vp[3 * i + 1] - vp[3 * j + 1];
    B->qz[nb] = vp[3 * i + 2] - vp[3 * j + 2];
    B->pix[nb] = wp[3 * i];
    B->piy[nb] = wp[3 * i + 1];
    B->piz[nb] = wp[3 * i + 2];
    B->pjx[nb] = wp[3 * j];
    B->pjy[nb] = wp[3 * j + 1];
    B->pjz[nb] = wp[3 * j + 2];
  }
  B->k[nb] = k;
  B->i[nb] = (int32_t)i;
  B->j[nb] = (int32_t)j;
}

/* Owners are taken in blocks whose rows hold at most GR_LB pairs together
 * (a longer row is a block of its own and may be flushed in pieces).  The
 * pairs of a block are filtered flat, GR_FW at a time; the touching ones
 * go to the batch, an opening one closes its energy account into the
 * owner's dissipation (before the owner's contacts are added, as in the
 * scalar kernel); then the batch is flushed and the walls of the block's
 * owners are added. */
GR_INLINE void linear_range_u(granula_particles *ps, int64_t begin, int64_t end, gr_worker *wk, const int ROLL,
                              const int DAMP, const int UNI, const int EN) {
  GR_CONTACT_LOCALS(ps, ROLL, DAMP);
  (void)wj, (void)wtin, (void)wtout, (void)whsin, (void)whsout, (void)whrin, (void)whrout, (void)wre, (void)walls,
      (void)whdin, (void)whdout;
  const int32_t *restrict pown = ps->pown;
  _Alignas(64) lin_batch B;
  /* lanes past a batch's end compute on stale entries of earlier batches
   * (finite) or on this benign start: unit distance, unit mass sum */
  memset(&B, 0, sizeof B);
  for (int t = 0; t < GR_LB; t++) B.dx[t] = B.ri[t] = B.rj[t] = B.msum[t] = 1.0;
  int64_t ib = begin;
  while (ib < end) {
    int64_t ie = ib + 1;
    while (ie < end && pf[ie + 1] - pf[ib] <= GR_LB) ie++;
    for (int64_t s = ib; s < ie; s++) {
      double *restrict o8 = own + 8 * s;
      o8[0] = o8[1] = o8[2] = o8[3] = o8[4] = o8[5] = o8[6] = o8[7] = 0;
    }
    int nb = 0;
    const int64_t kb = pf[ib], ke = pf[ie];
#if defined(__GNUC__)
    if (ie < end) {
      const int64_t kk = pf[ie];
      __builtin_prefetch(hsin + 3 * kk);
      __builtin_prefetch(hsin + 3 * kk + 8);
      __builtin_prefetch(tin + kk);
      if (ROLL) {
        __builtin_prefetch(hrin + 3 * kk);
        __builtin_prefetch(hrin + 3 * kk + 8);
      }
    }
#endif
    for (int64_t k0 = kb; k0 < ke; k0 += GR_FW) {
      const int cnt = ke - k0 < GR_FW ? (int)(ke - k0) : GR_FW;
      gr_filter_group g;
      const unsigned touch = gr_filter(&g, x, pown, pj, k0, cnt);
      if (cnt == 4) {
        const unsigned opened = gr_bytes_to_bits4(tin + k0) & ~touch;
        static const uint32_t bytes[16] = {0x00000000u, 0x00000001u, 0x00000100u, 0x00000101u,
                                           0x00010000u, 0x00010001u, 0x00010100u, 0x00010101u,
                                           0x01000000u, 0x01000001u, 0x01000100u, 0x01000101u,
                                           0x01010000u, 0x01010001u, 0x01010100u, 0x01010101u};
        memcpy(tout + k0, &bytes[touch & 0xFu], 4);
        if (GR_FW == 4 && EN && opened) {
          for (unsigned m = opened; m; m &= m - 1) {
            const int l = GR_CTZ(m);
            const int64_t k = k0 + l, i = pown[k], j = pj[k];
            const double r2 = g.r2[l], rr = sqrt(r2), ri = g.ri[l], rj = g.rj[l], rsum = ri + rj;
            const double dx = g.dx[l], dy = g.dy[l], dz = g.dz[l];
            const double nn[3] = {dx / rr, dy / rr, dz / rr};
            const double vr[3] = {v[3 * i] - v[3 * j], v[3 * i + 1] - v[3 * j + 1], v[3 * i + 2] - v[3 * j + 2]};
            const double arm[3] = {ri * w[3 * i] + rj * w[3 * j], ri * w[3 * i + 1] + rj * w[3 * j + 1],
                                   ri * w[3 * i + 2] + rj * w[3 * j + 2]};
            const double dw[3] = {w[3 * i] - w[3 * j], w[3 * i + 1] - w[3 * j + 1], w[3 * i + 2] - w[3 * j + 2]};
            const gr_pair *restrict row = pt + (int64_t)mat[i] * nm;
            own[8 * i + 6] += gr_release(nn, vr, arm, dw, dt, hsin + 3 * k, row[mat[j]].ks, ROLL ? hrin + 3 * k : NULL,
                                         row[mat[j]].beta_ks * 0.25 * rsum * rsum, DAMP ? hdin + 3 * k : NULL);
          }
        }
      } else {
        for (int l = 0; l < cnt; l++) {
          const int64_t k = k0 + l;
          const int t = (touch >> l) & 1u;
          if (EN && !t && tin[k]) {
            const int64_t i = pown[k], j = pj[k];
            const double r2 = g.r2[l], rr = sqrt(r2), ri = g.ri[l], rj = g.rj[l], rsum = ri + rj;
            const double dx = g.dx[l], dy = g.dy[l], dz = g.dz[l];
            const double nn[3] = {dx / rr, dy / rr, dz / rr};
            const double vr[3] = {v[3 * i] - v[3 * j], v[3 * i + 1] - v[3 * j + 1], v[3 * i + 2] - v[3 * j + 2]};
            const double arm[3] = {ri * w[3 * i] + rj * w[3 * j], ri * w[3 * i + 1] + rj * w[3 * j + 1],
                                   ri * w[3 * i + 2] + rj * w[3 * j + 2]};
            const double dw[3] = {w[3 * i] - w[3 * j], w[3 * i + 1] - w[3 * j + 1], w[3 * i + 2] - w[3 * j + 2]};
            const gr_pair *restrict row = pt + (int64_t)mat[i] * nm;
            own[8 * i + 6] += gr_release(nn, vr, arm, dw, dt, hsin + 3 * k, row[mat[j]].ks, ROLL ? hrin + 3 * k : NULL,
                                         row[mat[j]].beta_ks * 0.25 * rsum * rsum, DAMP ? hdin + 3 * k : NULL);
          }
          tout[k] = (unsigned char)t;
        }
      }
      for (unsigned m = touch; m; m &= m - 1) {
        const int l = GR_FW == 4 ? GR_CTZ(m) : 0;
        if (nb == GR_LB) {
          linear_flush(&B, nb, dt, wk, own, hsout, hrout, hdout, re, rfl, rpos, pt, ROLL, DAMP, UNI, EN);
          nb = 0;
        }
        const int64_t k = k0 + l, i = pown[k], j = pj[k];
        linear_append(&B, nb, k, i, j, g.dx[l], g.dy[l], g.dz[l], g.ri[l], g.rj[l], v, w, vp, wp, minv, tin, hsin,
                      hrin, hdin, UNI ? pt : pt + (int64_t)mat[i] * nm + mat[j], ROLL, DAMP, UNI);
        nb++;
      }
    }
    linear_flush(&B, nb, dt, wk, own, hsout, hrout, hdout, re, rfl, rpos, pt, ROLL, DAMP, UNI, EN);
    if (wf[ib] != wf[ie]) /* some owner of the block has a wall in reach */
      for (int64_t s = ib; s < ie; s++)
        if (wf[s] != wf[s + 1]) linear_walls(ps, s, wk, ROLL, DAMP, EN);
    ib = ie;
  }
}

/* UNI: one material, the pair parameters are the same for every pair.
 * EN: energy bookkeeping (granula_particles_set_energy_tracking); without
 * it the dissipation terms (slip, rolling cap, dampers, contacts that
 * open) are not evaluated and own[8 i + 6] stays 0.  Forces, springs and
 * damping histories are computed identically in both variants. */
GR_INLINE void linear_range(granula_particles *ps, int64_t begin, int64_t end, gr_worker *wk, const int ROLL,
                            const int DAMP) {
  const int uni = ps->nmat_table == 1, en = !ps->energy_off;
  if (uni) {
    if (en)
      linear_range_u(ps, begin, end, wk, ROLL, DAMP, 1, 1);
    else
      linear_range_u(ps, begin, end, wk, ROLL, DAMP, 1, 0);
  } else {
    if (en)
      linear_range_u(ps, begin, end, wk, ROLL, DAMP, 0, 1);
    else
      linear_range_u(ps, begin, end, wk, ROLL, DAMP, 0, 0);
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

int granula_particles_set_energy_tracking(granula_particles *ps, int on) {
  if (!ps) return GRANULA_E_INVALID;
  if (on != 0 && on != 1)
    return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_set_energy_tracking: on = %d must be 0 or 1",
                          on);
  ps->energy_off = !on;
  return GRANULA_OK;
}
