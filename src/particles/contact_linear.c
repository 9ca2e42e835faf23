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

/* The kernels: the batched engine of contact_common.h with the linear law. */
GR_DEFINE_KERNELS(GR_LAW_LINEAR, granula__linear_kernel)

/* (here because the batch's layout is contact_common.h's; both laws use it) */
int granula__batches_ensure(granula_particles *ps, int n, const char *fn) {
  for (int i = 0; i < n && i < GR_MAXWORKERS; i++) {
    if (ps->workers[i].batch) continue;
    gr_batch *B = granula__malloc_aligned(ps->ctx, sizeof *B);
    if (!B) return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for the contact batch (%zu bytes)", fn, sizeof *B);
    /* lanes past a batch's end compute on stale entries of earlier batches (finite) or on this
     * benign start: unit distance, unit mass sum */
    memset(B, 0, sizeof *B);
    for (int t = 0; t < GR_LB; t++) B->dx[t] = B->ri[t] = B->rj[t] = B->msum[t] = 1.0;
    ps->workers[i].batch = B;
  }
  return GRANULA_OK;
}

void granula__batches_free(granula_particles *ps) {
  for (int i = 0; i < GR_MAXWORKERS; i++) {
    granula__free_aligned(ps->ctx, ps->workers[i].batch);
    ps->workers[i].batch = NULL;
  }
}

int granula_particles_set_energy_tracking(granula_particles *ps, int on) {
  if (!ps) return GRANULA_E_INVALID;
  if (on != 0 && on != 1)
    return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_set_energy_tracking: on = %d must be 0 or 1",
                          on);
  ps->energy_off = !on;
  return GRANULA_OK;
}
