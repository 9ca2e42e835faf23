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

/* Prefetch the histories of the pairs of particle i + 4 (a few ahead). */
GR_INLINE void gr_prefetch_row(const int ROLL, int64_t i, int64_t end, const int64_t *restrict pf,
                               const double *restrict hsin, const unsigned char *restrict tin,
                               const double *restrict hrin) {
#if defined(__GNUC__)
  if (i + 4 < end) {
    const int64_t kk = pf[i + 4];
    __builtin_prefetch(hsin + 3 * kk);
    __builtin_prefetch(tin + kk);
    if (ROLL) __builtin_prefetch(hrin + 3 * kk);
  }
#else
  (void)ROLL, (void)i, (void)end, (void)pf, (void)hsin, (void)tin, (void)hrin;
#endif
}

/* The lean distance filter over one block [k0, k1) (k1 - k0 <= 64) of the
 * pair row of particle i (centre xi, yi, zi, radius ri): the offsets from k0
 * of the touching pairs go to kt (their number is returned); a pair that
 * stops touching gets tout = 0 and, if it touched before, its energy account
 * closed (contact_release.h) into *diss.  SPRINGS: the law's spring
 * stiffnesses are constant, so the spring energies released are counted
 * (linear law: K_s, K_r = beta K_s rbar^2 from the pair table); 0 skips them
 * (Hertz-Mindlin, whose stiffnesses depend on the overlap). */
GR_INLINE int gr_filter_block(const int ROLL, const int DAMP, const int SPRINGS, int64_t i, int64_t k0, int64_t k1,
                              double xi, double yi, double zi, double ri, const double *restrict x,
                              const double *restrict v, const double *restrict w, const int32_t *restrict pj,
                              const int *restrict mat, const gr_pair *restrict row, const unsigned char *restrict tin,
                              unsigned char *restrict tout, const double *restrict hsin, const double *restrict hrin,
                              const double *restrict hdin, double dt, int32_t kt[64], double *diss) {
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
      *diss += gr_release(nn, vr, arm, dw, dt, hsin + 3 * k, SPRINGS ? row[mat[j]].ks : 0.0, ROLL ? hrin + 3 * k : NULL,
                          SPRINGS ? row[mat[j]].beta_ks * 0.25 * rsum * rsum : 0.0, DAMP ? hdin + 3 * k : NULL);
    }
    tout[k] = 0;
  }
  return nt;
}

#endif
