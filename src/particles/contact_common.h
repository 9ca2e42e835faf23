/* Pieces shared by the contact-law kernels (contact_linear.c,
 * contact_hertz_mindlin.c) and by their particle-particle and particle-wall
 * loops.  Everything is always inlined so that the ROLL / DAMP arguments of
 * the kernels stay compile-time constants: each of the four specialised
 * kernels per law still has no per-contact flag tests.  The floating-point
 * operations are written exactly as in the kernels they came from (same
 * order, no reassociation), so results are bitwise unchanged. */
#ifndef GRANULA_CONTACT_COMMON_H
#define GRANULA_CONTACT_COMMON_H

#include "particles_internal.h"
#include "rolling_jiang.h"
#include "contact_release.h"

#include <math.h>
#include <string.h>

#if defined(__GNUC__)
#define GR_INLINE static inline __attribute__((always_inline))
#else
#define GR_INLINE static inline
#endif

/* The restrict locals both kernels hoist out of their loops: positions,
 * velocities and spins of the step being computed (buffer nx_), the
 * predicted velocities for damping, pair and wall lists, the contact
 * histories (in: buffer c, out: buffer nx_), reactions and per-slot sums.
 * Rolling and damping histories are NULL in kernels without them. */
#define GR_CONTACT_LOCALS(ps, ROLL, DAMP)                                                      \
  const int c = (ps)->cur, nx_ = c ^ 1;                                                        \
  const double *restrict x = (ps)->x[nx_];                                                     \
  const double *restrict v = (ps)->v[nx_];                                                     \
  const double *restrict w = (ps)->w[nx_];                                                     \
  const double *restrict vp = (ps)->vp, *restrict wp = (ps)->wp;                               \
  const double *restrict minv = (ps)->inv_mass;                                                \
  const int *restrict mat = (ps)->matid;                                                       \
  const int32_t *restrict pj = (ps)->pj;                                                       \
  const int64_t *restrict pf = (ps)->pfirst;                                                   \
  const unsigned char *restrict tin = (ps)->touch[c];                                          \
  unsigned char *restrict tout = (ps)->touch[nx_];                                             \
  const double *restrict hsin = (ps)->hs[c];                                                   \
  double *restrict hsout = (ps)->hs[nx_];                                                      \
  const double *restrict hrin = (ROLL) ? (ps)->hr[c] : NULL;                                   \
  double *restrict hrout = (ROLL) ? (ps)->hr[nx_] : NULL;                                      \
  double *restrict re = (ps)->rreact;                                                          \
  unsigned char *restrict rfl = (ps)->rflag;                                                   \
  const int32_t *restrict rpos = (ps)->revpos;                                                 \
  const double *restrict hdin = (DAMP) ? (ps)->hd[c] : NULL;                                   \
  double *restrict hdout = (DAMP) ? (ps)->hd[nx_] : NULL;                                      \
  const double *restrict whdin = (ps)->whd[c];                                                 \
  double *restrict whdout = (ps)->whd[nx_];                                                    \
  double *restrict own = (ps)->own; /* 8 per slot: F, T, dissipation, wall work of the step */ \
  const int64_t *restrict wf = (ps)->wfirst;                                                   \
  const int32_t *restrict wj = (ps)->wj;                                                       \
  const unsigned char *restrict wtin = (ps)->wtouch[c];                                        \
  unsigned char *restrict wtout = (ps)->wtouch[nx_];                                           \
  const double *restrict whsin = (ps)->whs[c];                                                 \
  double *restrict whsout = (ps)->whs[nx_];                                                    \
  const double *restrict whrin = (ps)->whr[c];                                                 \
  double *restrict whrout = (ps)->whr[nx_];                                                    \
  double *restrict wre = (ps)->wreact[nx_];                                                    \
  const gr_wall *restrict walls = (ps)->wall;                                                  \
  const gr_pair *restrict pt = (ps)->pair;                                                     \
  const int nm = (ps)->nmat_table;                                                             \
  const double dt = (ps)->kdt

/* ---- short vectors for the batched contact laws ----
 * gr_vd holds GR_VW doubles (4 with AVX, 2 with SSE2, else a plain double).
 * Only element-wise IEEE operations (+ - * / sqrt) and bitwise selects are
 * used, and the build does not contract a*b+c into FMA (ISO C mode), so a
 * lane computes exactly what the scalar code computes: vectorising a law
 * does not change its results. */
#if !defined(GR_NO_SIMD) && defined(__GNUC__) && defined(__AVX__)
#include <immintrin.h>
#define GR_VW 4
typedef double gr_vd __attribute__((vector_size(32), __may_alias__));
typedef long long gr_vm __attribute__((vector_size(32), __may_alias__));
GR_INLINE gr_vd gr_vsqrt(gr_vd a) { return (gr_vd)_mm256_sqrt_pd((__m256d)a); }
#elif !defined(GR_NO_SIMD) && defined(__GNUC__) && defined(__SSE2__)
#include <emmintrin.h>
#define GR_VW 2
typedef double gr_vd __attribute__((vector_size(16), __may_alias__));
typedef long long gr_vm __attribute__((vector_size(16), __may_alias__));
GR_INLINE gr_vd gr_vsqrt(gr_vd a) { return (gr_vd)_mm_sqrt_pd((__m128d)a); }
#else
#define GR_VW 1
typedef double gr_vd;
typedef long long gr_vm;
GR_INLINE gr_vd gr_vsqrt(gr_vd a) { return sqrt(a); }
#endif
#if GR_VW > 1
/* m ? a : b per lane (m: all ones or all zeros per lane) */
GR_INLINE gr_vd gr_vsel(gr_vm m, gr_vd a, gr_vd b) { return (gr_vd)((m & (gr_vm)a) | (~m & (gr_vm)b)); }
#define GR_VLOAD(p) (*(const gr_vd *)(const void *)(p))
#define GR_VMLOAD(p) (*(const gr_vm *)(const void *)(p))
#define GR_VSTORE(p, a) (*(gr_vd *)(void *)(p) = (a))
#define GR_VMSTORE(p, a) (*(gr_vm *)(void *)(p) = (a))
#else
GR_INLINE gr_vd gr_vsel(gr_vm m, gr_vd a, gr_vd b) { return m ? a : b; }
#define GR_VLOAD(p) (*(p))
#define GR_VMLOAD(p) (*(p))
#define GR_VSTORE(p, a) (*(p) = (a))
#define GR_VMSTORE(p, a) (*(p) = (a))
#endif
#if GR_VW == 4
GR_INLINE gr_vd gr_vbcast(double a) { return (gr_vd){a, a, a, a}; }
#elif GR_VW == 2
GR_INLINE gr_vd gr_vbcast(double a) { return (gr_vd){a, a}; }
#else
GR_INLINE gr_vd gr_vbcast(double a) { return a; }
#endif
/* all ones for true (the vector comparison's convention) */
#define GR_VTRUE (-1LL)

/* The distance filter on a group of GR_FW consecutive pairs k0 .. of a
 * flat pair range (owners pown[k], partners pj[k]): offsets, radii and
 * squared distances per lane, and a bit per touching pair (r2 < (R_i +
 * R_j)^2, with r2 summed as dx^2 + dy^2 + dz^2 in this order, exactly as the
 * scalar filter).  With AVX the packed (x, y, z, R) records of the four
 * owners and four partners are loaded and transposed.  Lanes past cnt
 * repeat lane 0 and are masked off. */
#if GR_VW == 4
#define GR_FW 4
#else
#define GR_FW 1
#endif
typedef struct {
  double dx[GR_FW], dy[GR_FW], dz[GR_FW], ri[GR_FW], rj[GR_FW], r2[GR_FW];
} gr_filter_group;

#if GR_FW == 4
GR_INLINE void gr_transpose4(const double *a, const double *b, const double *c, const double *d, gr_vd *X, gr_vd *Y,
                             gr_vd *Z, gr_vd *R) {
  const __m256d A = _mm256_loadu_pd(a), Bq = _mm256_loadu_pd(b), C = _mm256_loadu_pd(c), D = _mm256_loadu_pd(d);
  const __m256d t0 = _mm256_unpacklo_pd(A, Bq), t1 = _mm256_unpackhi_pd(A, Bq);
  const __m256d t2 = _mm256_unpacklo_pd(C, D), t3 = _mm256_unpackhi_pd(C, D);
  *X = (gr_vd)_mm256_permute2f128_pd(t0, t2, 0x20);
  *Y = (gr_vd)_mm256_permute2f128_pd(t1, t3, 0x20);
  *Z = (gr_vd)_mm256_permute2f128_pd(t0, t2, 0x31);
  *R = (gr_vd)_mm256_permute2f128_pd(t1, t3, 0x31);
}
#endif

GR_INLINE unsigned gr_filter(gr_filter_group *restrict g, const double *restrict x, const int32_t *restrict pown,
                             const int32_t *restrict pj, int64_t k0, int cnt) {
#if GR_FW == 4
  const int64_t q1 = k0 + (cnt > 1), q2 = k0 + (cnt > 2 ? 2 : 0), q3 = k0 + (cnt > 3 ? 3 : 0);
  gr_vd Xi, Yi, Zi, Ri, Xj, Yj, Zj, Rj;
  gr_transpose4(x + 4 * (int64_t)pown[k0], x + 4 * (int64_t)pown[q1], x + 4 * (int64_t)pown[q2],
                x + 4 * (int64_t)pown[q3], &Xi, &Yi, &Zi, &Ri);
  gr_transpose4(x + 4 * (int64_t)pj[k0], x + 4 * (int64_t)pj[q1], x + 4 * (int64_t)pj[q2], x + 4 * (int64_t)pj[q3],
                &Xj, &Yj, &Zj, &Rj);
  const gr_vd dx = Xi - Xj, dy = Yi - Yj, dz = Zi - Zj;
  const gr_vd rsum = Ri + Rj;
  const gr_vd r2 = dx * dx + dy * dy + dz * dz;
  const unsigned m = (unsigned)_mm256_movemask_pd((__m256d)(r2 < rsum * rsum));
  memcpy(g->dx, &dx, sizeof dx);
  memcpy(g->dy, &dy, sizeof dy);
  memcpy(g->dz, &dz, sizeof dz);
  memcpy(g->ri, &Ri, sizeof Ri);
  memcpy(g->rj, &Rj, sizeof Rj);
  memcpy(g->r2, &r2, sizeof r2);
  return m & ((1u << cnt) - 1u);
#else
  (void)cnt;
  const int64_t i = pown[k0], j = pj[k0];
  const double dx = x[4 * i] - x[4 * j], dy = x[4 * i + 1] - x[4 * j + 1], dz = x[4 * i + 2] - x[4 * j + 2];
  const double ri = x[4 * i + 3], rj = x[4 * j + 3];
  const double rsum = ri + rj;
  const double r2 = dx * dx + dy * dy + dz * dz;
  g->dx[0] = dx;
  g->dy[0] = dy;
  g->dz[0] = dz;
  g->ri[0] = ri;
  g->rj[0] = rj;
  g->r2[0] = r2;
  return r2 < rsum * rsum;
#endif
}

#if defined(__GNUC__)
#define GR_CTZ(m) __builtin_ctz(m)
#else
GR_INLINE int GR_CTZ(unsigned m) {
  int l = 0;
  while (!(m & 1u)) m >>= 1, l++;
  return l;
}
#endif

/* bit l of the result = byte l of the 4 flag bytes (each 0 or 1) at p */
GR_INLINE unsigned gr_bytes_to_bits4(const unsigned char *p) {
  uint32_t t;
  memcpy(&t, p, 4);
  return ((t * 0x01020408u) >> 24) & 0xFu;
}

/* Tangential force of a contact (particle pair or wall), the same for both
 * laws:
 *   spring   F_s = F_s,old (rotated into the tangent plane) - ks v_t dt
 *   damping  F_t = F_s - ct v_t,p (DAMP only; v_t,p: predicted tangential
 *            velocity), with the damping work of the step, trapezoidal in
 *            time, D = -1/2 (F_d,old + F_d,new) . v_c dt, where
 *            F_d = -cnv n - ct v_t,p (cnv: normal damping force)
 *   Coulomb  |F_t| <= cap; when sliding F_t is scaled to the cap, the spring
 *            set to F_t + ct v_t,p and the slip energy counted.
 * touched: the contact existed in the previous step (histories hsi, hdi are
 * valid); hso, hdo receive the new histories.  ct, cnv and pvt are 0 when
 * !DAMP.  The tangential force is written to ft; *diss accumulates. */
GR_INLINE void gr_tangential(const int DAMP, int touched, const double *restrict hsi, double *restrict hso,
                             const double *restrict hdi, double *restrict hdo, double nx, double ny, double nz,
                             double vn, double vtx, double vty, double vtz, double pvtx, double pvty, double pvtz,
                             double ks, double ct, double cnv, double cap, double dt, double ft[3], double *diss) {
  /* Eq. 3.4: incremental tangential spring, history rotated into the tangent
   * plane */
  double sx = 0, sy = 0, sz = 0;
  if (touched) {
    sx = hsi[0];
    sy = hsi[1];
    sz = hsi[2];
    gr_rotate_history(&sx, &sy, &sz, nx, ny, nz);
  }
  const double s0x = sx, s0y = sy, s0z = sz;
  sx -= ks * vtx * dt;
  sy -= ks * vty * dt;
  sz -= ks * vtz * dt;
  double ftx = sx, fty = sy, ftz = sz;
  if (DAMP) {
    ftx -= ct * pvtx;
    fty -= ct * pvty;
    ftz -= ct * pvtz;
    /* damping work, trapezoidal in time (second order like the integrator):
     * D = -1/2 (F_d,old + F_d,new) . v_c dt */
    const double dfx = -cnv * nx - ct * pvtx, dfy = -cnv * ny - ct * pvty, dfz = -cnv * nz - ct * pvtz;
    double ox = 0, oy = 0, oz = 0;
    if (touched) {
      ox = hdi[0];
      oy = hdi[1];
      oz = hdi[2];
    }
    *diss -= 0.5 * dt * ((ox + dfx) * (vn * nx + vtx) + (oy + dfy) * (vn * ny + vty) + (oz + dfz) * (vn * nz + vtz));
    hdo[0] = dfx;
    hdo[1] = dfy;
    hdo[2] = dfz;
  }
  /* Coulomb cap */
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
    *diss += -0.5 * dt * ((s0x + sx) * vtx + (s0y + sy) * vty + (s0z + sz) * vtz) -
             ((sx * sx + sy * sy + sz * sz) - (s0x * s0x + s0y * s0y + s0z * s0z)) / (2.0 * ks);
  }
  hso[0] = sx;
  hso[1] = sy;
  hso[2] = sz;
  ft[0] = ftx;
  ft[1] = fty;
  ft[2] = ftz;
}

/* Rolling step of a contact (Jiang; rolling_jiang.h): the previous moment
 * (if touched) rotated into the tangent plane, updated with dw = w_i - w_j
 * (w_i against a wall), stiffness kr and cap mp; the new moment on i is
 * written to m and to the history hro; returns the dissipated energy. */
GR_INLINE double gr_rolling_step(int touched, const double *restrict hri, double *restrict hro, double nx, double ny,
                                 double nz, double dwx, double dwy, double dwz, double dt, double kr, double mp,
                                 double m[3]) {
  double mx = 0, my = 0, mz = 0;
  if (touched) {
    mx = hri[0];
    my = hri[1];
    mz = hri[2];
    gr_rotate_history(&mx, &my, &mz, nx, ny, nz);
  }
  const double d = gr_rolling_jiang(&mx, &my, &mz, dwx, dwy, dwz, nx, ny, nz, dt, kr, mp);
  hro[0] = mx;
  hro[1] = my;
  hro[2] = mz;
  m[0] = mx;
  m[1] = my;
  m[2] = mz;
  return d;
}

/* ---- the batched contact engine of both laws ----
 * GR_LAW_LINEAR (contact_linear.c) and GR_LAW_HERTZ
 * (contact_hertz_mindlin.c) share everything but the normal force, the
 * tangential stiffness, the damping coefficients and the rolling
 * stiffness. */
#define GR_LAW_LINEAR 0
#define GR_LAW_HERTZ 1
/* spring stiffnesses whose energy a contact that opens releases: the
 * linear law's constant ones; 0 for Hertz-Mindlin (they depend on the
 * overlap) */
#define GR_KS_RELEASE(LAW, p) ((LAW) == GR_LAW_LINEAR ? (p).ks : 0.0)
#define GR_KR_RELEASE(LAW, p, rsum) ((LAW) == GR_LAW_LINEAR ? (p).beta_ks * 0.25 * (rsum) * (rsum) : 0.0)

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
  /* pair parameters (!UNI): linear kn, ks, beta_ks, cn, ct; Hertz-Mindlin
   * E*, G*, beta, zeta_n, zeta_t; both mu, eta */
  double pn[GR_LB], pt[GR_LB], mu[GR_LB], pr[GR_LB], eta[GR_LB], pdn[GR_LB], pdt[GR_LB], msum[GR_LB];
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
} gr_batch;

/* The law on lanes [t, t + GR_VW) of a batch; the same operations in the
 * same order as the scalar law of gr_tangential / gr_rolling_step and
 * gr_walls.  LAW: GR_LAW_LINEAR or GR_LAW_HERTZ (normal force, tangential
 * stiffness, damping coefficients and rolling stiffness; the rest is
 * common). */
GR_INLINE void gr_pair_lanes(gr_batch *restrict B, int t, double dt, const gr_pair *restrict P, const int LAW,
                             const int ROLL, const int DAMP, const int UNI, const int EN) {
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
  /* normal elastic force and tangential stiffness */
  gr_vd fne, ks, Sn;
  if (LAW == GR_LAW_LINEAR) {
    fne = (UNI ? gr_vbcast(P->kn) : GR_VLOAD(B->pn + t)) * delta;
    ks = UNI ? gr_vbcast(P->ks) : GR_VLOAD(B->pt + t);
    Sn = ks; /* unused */
  } else {
    /* S_n = 2 E* sqrt(R* delta), S_t = 8 G* sqrt(R* delta), F_n = 2/3 S_n delta */
    const gr_vd srd = gr_vsqrt(ri * rj / rsum * delta);
    Sn = 2.0 * (UNI ? gr_vbcast(P->estar) : GR_VLOAD(B->pn + t)) * srd;
    ks = 8.0 * (UNI ? gr_vbcast(P->gstar) : GR_VLOAD(B->pt + t)) * srd;
    fne = (2.0 / 3.0) * Sn * delta;
  }
  const gr_vm th = GR_VMLOAD(B->th + t);
  const gr_vd zero = rsum * 0.0; /* +0 in every lane (radii are positive) */
  gr_vd fn = fne, ct = zero, cnv = zero, pvtx = zero, pvty = zero, pvtz = zero;
  if (DAMP) {
    /* linear: sqrt(m*); Hertz-Mindlin: 2 sqrt(5/6) sqrt(m*) */
    gr_vd sm = gr_vsqrt(1.0 / GR_VLOAD(B->msum + t));
    if (LAW == GR_LAW_HERTZ) sm = 1.8257418583505538 * sm;
    const gr_vd qx = GR_VLOAD(B->qx + t), qy = GR_VLOAD(B->qy + t), qz = GR_VLOAD(B->qz + t);
    const gr_vd bx = ri * GR_VLOAD(B->pix + t) + rj * GR_VLOAD(B->pjx + t);
    const gr_vd by = ri * GR_VLOAD(B->piy + t) + rj * GR_VLOAD(B->pjy + t);
    const gr_vd bz = ri * GR_VLOAD(B->piz + t) + rj * GR_VLOAD(B->pjz + t);
    const gr_vd pvn = qx * nx + qy * ny + qz * nz;
    pvtx = qx - (by * nz - bz * ny) - pvn * nx;
    pvty = qy - (bz * nx - bx * nz) - pvn * ny;
    pvtz = qz - (bx * ny - by * nx) - pvn * nz;
    if (LAW == GR_LAW_LINEAR) {
      const gr_vd cn = (UNI ? gr_vbcast(P->cn) : GR_VLOAD(B->pdn + t)) * sm;
      cnv = cn * pvn;
      fn -= cnv;
      ct = (UNI ? gr_vbcast(P->ct) : GR_VLOAD(B->pdt + t)) * sm;
    } else {
      const gr_vd cn = (UNI ? gr_vbcast(P->zn) : GR_VLOAD(B->pdn + t)) * sm * gr_vsqrt(Sn);
      cnv = cn * pvn;
      fn -= cnv;
      ct = (UNI ? gr_vbcast(P->zt) : GR_VLOAD(B->pdt + t)) * sm * gr_vsqrt(ks);
    }
  }
  /* tangential spring (gr_tangential) */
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
    gr_vd kr;
    if (LAW == GR_LAW_LINEAR)
      kr = (UNI ? gr_vbcast(P->beta_ks) : GR_VLOAD(B->pr + t)) * rbar * rbar;
    else
      kr = (UNI ? gr_vbcast(P->beta) : GR_VLOAD(B->pr + t)) * ks * rbar * rbar;
    const gr_vd mp = (UNI ? gr_vbcast(P->eta) : GR_VLOAD(B->eta + t)) * rbar * fne;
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
GR_INLINE void gr_batch_flush(gr_batch *restrict B, int nb, double dt, gr_worker *wk, double *restrict own,
                            double *restrict hsout, double *restrict hrout, double *restrict hdout,
                            double *restrict re, unsigned char *restrict rfl,
                            const int32_t *restrict rpos, const gr_pair *restrict P, const int LAW, const int ROLL,
                            const int DAMP, const int UNI, const int EN) {
  for (int t = 0; t < nb; t += GR_VW) gr_pair_lanes(B, t, dt, P, LAW, ROLL, DAMP, UNI, EN);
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
 * radius (R* = R_i, m* = m_i); added to the owner's sums after its pairs. */
GR_INLINE void gr_walls(granula_particles *ps, int64_t i, gr_worker *wk, const int LAW, const int ROLL, const int DAMP,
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
        /* Hertz-Mindlin: stiffnesses depend on the overlap, the springs' energy is not counted */
        diss += gr_release(nn, vr, arm, dw, dt, whsin + 3 * k, LAW == GR_LAW_LINEAR ? row[wl->mat].ks : 0.0,
                           ROLL ? whrin + 3 * k : NULL, LAW == GR_LAW_LINEAR ? row[wl->mat].beta_ks * ri * ri : 0.0,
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
    double fne, ks, Sn = 0;
    if (LAW == GR_LAW_LINEAR) {
      fne = p->kn * delta;
      ks = p->ks;
    } else {
      const double srd = sqrt(ri * delta);
      Sn = 2.0 * p->estar * srd;
      ks = 8.0 * p->gstar * srd;
      fne = (2.0 / 3.0) * Sn * delta;
    }
    double fn = fne, sm = 0, cnv = 0, pvn = 0, pvtx = 0, pvty = 0, pvtz = 0;
    if (DAMP) {
      if (LAW == GR_LAW_LINEAR)
        sm = mi > 0 ? sqrt(1.0 / mi) : 0.0;
      else
        sm = mi > 0 ? 1.8257418583505538 * sqrt(1.0 / mi) : 0.0;
      const double qx = vp[3 * i] - wl->v[0], qy = vp[3 * i + 1] - wl->v[1], qz = vp[3 * i + 2] - wl->v[2];
      const double bx = ri * wp[3 * i], by = ri * wp[3 * i + 1], bz = ri * wp[3 * i + 2];
      pvn = qx * nx + qy * ny + qz * nz;
      pvtx = qx - (by * nz - bz * ny) - pvn * nx;
      pvty = qy - (bz * nx - bx * nz) - pvn * ny;
      pvtz = qz - (bx * ny - by * nx) - pvn * nz;
      const double cn = LAW == GR_LAW_LINEAR ? p->cn * sm : p->zn * sm * sqrt(Sn);
      cnv = cn * pvn;
      fn -= cnv;
    }
    double ct = 0, ft[3];
    if (DAMP) ct = LAW == GR_LAW_LINEAR ? p->ct * sm : p->zt * sm * sqrt(ks);
    gr_tangential(DAMP, wtin[k], whsin + 3 * k, whsout + 3 * k, DAMP ? whdin + 3 * k : NULL,
                  DAMP ? whdout + 3 * k : NULL, nx, ny, nz, vn, vtx, vty, vtz, pvtx, pvty, pvtz, ks, ct, cnv,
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
                               LAW == GR_LAW_LINEAR ? p->beta_ks * ri * ri : p->beta * ks * ri * ri, p->eta * ri * fne,
                               mr);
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
GR_INLINE void gr_batch_append(gr_batch *restrict B, int nb, int64_t k, int64_t i, int64_t j, double dx, double dy,
                             double dz, double ri, double rj, const double *restrict v, const double *restrict w,
                             const double *restrict vp, const double *restrict wp, const double *restrict minv,
                             const unsigned char *restrict tin, const double *restrict hsin,
                             const double *restrict hrin, const double *restrict hdin, const gr_pair *restrict p,
                             const int LAW, const int ROLL, const int DAMP, const int UNI) {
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
    B->pn[nb] = LAW == GR_LAW_LINEAR ? p->kn : p->estar;
    B->pt[nb] = LAW == GR_LAW_LINEAR ? p->ks : p->gstar;
    B->mu[nb] = p->mu;
  }
  if (ROLL) {
    B->hrx[nb] = hrin[3 * k];
    B->hry[nb] = hrin[3 * k + 1];
    B->hrz[nb] = hrin[3 * k + 2];
    if (!UNI) {
      B->pr[nb] = LAW == GR_LAW_LINEAR ? p->beta_ks : p->beta;
      B->eta[nb] = p->eta;
    }
  }
  if (DAMP) {
    B->hdx[nb] = hdin[3 * k];
    B->hdy[nb] = hdin[3 * k + 1];
    B->hdz[nb] = hdin[3 * k + 2];
    if (!UNI) {
      B->pdn[nb] = LAW == GR_LAW_LINEAR ? p->cn : p->zn;
      B->pdt[nb] = LAW == GR_LAW_LINEAR ? p->ct : p->zt;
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

/* A pair that touched in the last step and no longer does (lane l of the
 * filter group g, pair k): its energy account closed (contact_release.h)
 * into the owner's dissipation. */
GR_INLINE void gr_open_pair(const gr_filter_group *restrict g, int l, int64_t k, const int32_t *restrict pown,
                            const int32_t *restrict pj, const double *restrict v, const double *restrict w,
                            const gr_pair *restrict pt, const int *restrict mat, int nm, const double *restrict hsin,
                            const double *restrict hrin, const double *restrict hdin, double dt, double *restrict own,
                            const int LAW, const int ROLL, const int DAMP) {
  const int64_t i = pown[k], j = pj[k];
  const double r2 = g->r2[l], rr = sqrt(r2), ri = g->ri[l], rj = g->rj[l], rsum = ri + rj;
  const double dx = g->dx[l], dy = g->dy[l], dz = g->dz[l];
  const double nn[3] = {dx / rr, dy / rr, dz / rr};
  const double vr[3] = {v[3 * i] - v[3 * j], v[3 * i + 1] - v[3 * j + 1], v[3 * i + 2] - v[3 * j + 2]};
  const double arm[3] = {ri * w[3 * i] + rj * w[3 * j], ri * w[3 * i + 1] + rj * w[3 * j + 1],
                         ri * w[3 * i + 2] + rj * w[3 * j + 2]};
  const double dw[3] = {w[3 * i] - w[3 * j], w[3 * i + 1] - w[3 * j + 1], w[3 * i + 2] - w[3 * j + 2]};
  const gr_pair *restrict row = pt + (int64_t)mat[i] * nm;
  own[8 * i + 6] += gr_release(nn, vr, arm, dw, dt, hsin + 3 * k, GR_KS_RELEASE(LAW, row[mat[j]]),
                               ROLL ? hrin + 3 * k : NULL, GR_KR_RELEASE(LAW, row[mat[j]], rsum),
                               DAMP ? hdin + 3 * k : NULL);
}

/* Owners are taken in blocks whose rows hold at most GR_LB pairs together
 * (a longer row is a block of its own and may be flushed in pieces).  The
 * pairs of a block are filtered flat, GR_FW at a time; the touching ones
 * go to the batch, an opening one closes its energy account into the
 * owner's dissipation (before the owner's contacts are added, as in the
 * scalar kernel); then the batch is flushed and the walls of the block's
 * owners are added. */
GR_INLINE void gr_pairs_range(granula_particles *ps, int64_t begin, int64_t end, gr_worker *wk, const int LAW,
                              const int ROLL, const int DAMP, const int UNI, const int EN) {
  GR_CONTACT_LOCALS(ps, ROLL, DAMP);
  (void)wj, (void)wtin, (void)wtout, (void)whsin, (void)whsout, (void)whrin, (void)whrout, (void)wre, (void)walls,
      (void)whdin, (void)whdout;
  const int32_t *restrict pown = ps->pown;
  /* the worker's batch, kept across calls: lanes past a batch's end compute on stale entries of
   * earlier batches (finite) or on its benign start (granula__batches_ensure) */
  gr_batch *restrict B = wk->batch;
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
      if (LAW == GR_LAW_HERTZ && k0 != kb && ((k0 - kb) & 63) == 0) {
        /* a row longer than 64 pairs: the Hertz-Mindlin dissipation sums
         * the openings and the contacts of each 64 pairs in turn */
        gr_batch_flush(B, nb, dt, wk, own, hsout, hrout, hdout, re, rfl, rpos, pt, LAW, ROLL, DAMP, UNI, EN);
        nb = 0;
      }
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
            const int64_t k = k0 + l;
            gr_open_pair(&g, l, k, pown, pj, v, w, pt, mat, nm, hsin, hrin, hdin, dt, own, LAW, ROLL, DAMP);
          }
        }
      } else {
        for (int l = 0; l < cnt; l++) {
          const int64_t k = k0 + l;
          const int t = (touch >> l) & 1u;
          if (EN && !t && tin[k])
            gr_open_pair(&g, l, k, pown, pj, v, w, pt, mat, nm, hsin, hrin, hdin, dt, own, LAW, ROLL, DAMP);
          tout[k] = (unsigned char)t;
        }
      }
      for (unsigned m = touch; m; m &= m - 1) {
        const int l = GR_FW == 4 ? GR_CTZ(m) : 0;
        if (nb == GR_LB) {
          gr_batch_flush(B, nb, dt, wk, own, hsout, hrout, hdout, re, rfl, rpos, pt, LAW, ROLL, DAMP, UNI, EN);
          nb = 0;
        }
        const int64_t k = k0 + l, i = pown[k], j = pj[k];
        gr_batch_append(B, nb, k, i, j, g.dx[l], g.dy[l], g.dz[l], g.ri[l], g.rj[l], v, w, vp, wp, minv, tin, hsin,
                        hrin, hdin, UNI ? pt : pt + (int64_t)mat[i] * nm + mat[j], LAW, ROLL, DAMP, UNI);
        nb++;
      }
    }
    gr_batch_flush(B, nb, dt, wk, own, hsout, hrout, hdout, re, rfl, rpos, pt, LAW, ROLL, DAMP, UNI, EN);
    if (wf[ib] != wf[ie]) /* some owner of the block has a wall in reach */
      for (int64_t s = ib; s < ie; s++)
        if (wf[s] != wf[s + 1]) gr_walls(ps, s, wk, LAW, ROLL, DAMP, EN);
    ib = ie;
  }
}

/* The kernel of a law: UNI (one material: the pair parameters are the
 * same for every pair) and EN (energy bookkeeping,
 * granula_particles_set_energy_tracking; without it the dissipation terms
 * -- slip, rolling cap, dampers, contacts that open -- are not evaluated
 * and own[8 i + 6] stays 0; forces, springs and damping histories are the
 * same in both variants) chosen per call.  The Hertz-Mindlin kernels
 * always count the energy. */
GR_INLINE void gr_contact_range(granula_particles *ps, int64_t begin, int64_t end, gr_worker *wk, const int LAW,
                                const int ROLL, const int DAMP) {
  const int uni = ps->nmat_table == 1, en = LAW == GR_LAW_HERTZ || !ps->energy_off;
  if (uni) {
    if (en)
      gr_pairs_range(ps, begin, end, wk, LAW, ROLL, DAMP, 1, 1);
    else
      gr_pairs_range(ps, begin, end, wk, LAW, ROLL, DAMP, 1, 0);
  } else {
    if (en)
      gr_pairs_range(ps, begin, end, wk, LAW, ROLL, DAMP, 0, 1);
    else
      gr_pairs_range(ps, begin, end, wk, LAW, ROLL, DAMP, 0, 0);
  }
}

/* The four kernels of a law (rolling x damping, chosen at commit) and
 * their selector SELECT(rolling, damping). */
#define GR_DEFINE_KERNELS(LAW, SELECT)                                                                    \
  static void k_plain(granula_particles *ps, int64_t b, int64_t e, gr_worker *w) {                      \
    gr_contact_range(ps, b, e, w, LAW, 0, 0);                                                             \
  }                                                                                                       \
  static void k_roll(granula_particles *ps, int64_t b, int64_t e, gr_worker *w) {                       \
    gr_contact_range(ps, b, e, w, LAW, 1, 0);                                                             \
  }                                                                                                       \
  static void k_damp(granula_particles *ps, int64_t b, int64_t e, gr_worker *w) {                       \
    gr_contact_range(ps, b, e, w, LAW, 0, 1);                                                             \
  }                                                                                                       \
  static void k_roll_damp(granula_particles *ps, int64_t b, int64_t e, gr_worker *w) {                  \
    gr_contact_range(ps, b, e, w, LAW, 1, 1);                                                             \
  }                                                                                                       \
  gr_pair_kernel SELECT(int rolling, int damping) {                                                       \
    if (rolling) return damping ? k_roll_damp : k_roll;                                                   \
    return damping ? k_damp : k_plain;                                                                    \
  }

#endif
