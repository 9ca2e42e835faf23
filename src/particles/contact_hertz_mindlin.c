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

/* The kernels: the batched engine of contact_common.h with the
 * Hertz-Mindlin law (short vectors over the touching pairs, the same
 * operations in the same order as a scalar evaluation of the equations
 * above). */
GR_DEFINE_KERNELS(GR_LAW_HERTZ, granula__hertz_kernel)
