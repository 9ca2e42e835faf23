/* make validate: still-air drag on the dry column collapse, the thesis's
 * "semi-coupling" (Zhao thesis Ch. 5.4.10, Eqs. 5.20-5.21, ERRATA 4: air
 * viscosity 1.81e-5 Pa s, buoyancy opposing gravity), at a = 3.3 (two
 * seeds) and a = 10 (one), each with and without drag.  Set-up, reductions
 * and the drag implementation: collapse_common.h (cc_air_drag_update).
 *
 * The runout of a ~1000-grain column is chaotic: two runs that differ by
 * any small force end as far apart as two seeds.  So the deterministic
 * measure of the drag's effect is the energy it removes, -W_drag/E0, set
 * against the energy the grains dissipate, E_diss/E0 ~ 0.7; the runout
 * change is reported next to the seed-to-seed spread.  Pass: the drag
 * removes less than 2% of E0 at a = 3.3 (the thesis: identical runouts
 * for a < 7). */
#define _POSIX_C_SOURCE 200809L
#include "collapse_common.h"
#include "report.h"

int main(void) {
  vr_report R;
  vr_open(&R, "collapse_drag");
  const char *EXP = "Column collapse: still-air drag (Ch. 5.4.10)";
  const char *sc = getenv("GRANULA_COLLAPSE_SCALE");
  double f = sc && *sc ? atof(sc) : 1.0;
  if (!(f >= 0.3 && f <= 1.0)) f = 1.0;
  /* the same columns as collapse_validate.c: a = 3.3 with L0 = 12 D10, a = 10 with 6.5 D10 */
  enum { NJ = 6 };
  cc_params P[NJ];
  cc_result Res[NJ];
  memset(P, 0, sizeof P);
  for (int j = 0; j < NJ; j++) {
    int big = j >= 4;
    P[j].a = big ? 10.0 : 3.3;
    P[j].L0_d = fmax(4.0, f * (big ? 6.5 : 12.0));
    P[j].eta = 0.1, P[j].eps_mult = 10.0;
    P[j].seed = (j / 2) == 1 ? 101 : 1;
    P[j].air_drag = j % 2;
  }
  double t0 = cc_now();
  int jobs = cc_jobs();
  cc_run_all(P, Res, NJ, jobs);
  double wall = cc_now() - t0, cpu = 0;
  for (int j = 0; j < NJ; j++) {
    cpu += Res[j].cpu;
    if (Res[j].status) {
      vr_row(&R, EXP, "simulation", granula_status_name(Res[j].status), "—", "—", "—", Res[j].wall, VR_FAIL, "a run failed");
      return vr_close(&R);
    }
  }
  vr_text(&R, EXP,
          "Drag F = -C_d rho_f (pi d^2/4) |v| v / 2 from still air (rho_f = 1.204 kg/m^3, mu = 1.81e-5 Pa s, not the "
          "thesis's 1.702: ERRATA 4), C_d of Eq. 5.21 (Brown and Lawler 2003) at Re = rho_f d |v|/mu, plus buoyancy "
          "rho_f g V_p upward. It goes through the engine's per-particle linear drag toward u = 0 "
          "(GRANULA_P_DRAG_COEFF = C_d rho_f pi d^2 |v|/8, integrated exactly, refreshed from the velocities every "
          "0.05 [T]) and GRANULA_P_EXTERNAL_FORCE; tests/test_collapse.c checks the terminal velocity of a falling "
          "grain against Eqs. 5.20-5.21 to 0.5%%. Columns as in the series (%.1f and %.1f D10 wide%s). %d runs: %.0f s "
          "wall on %d host threads, %.0f CPU s.",
          P[0].L0_d, P[4].L0_d, f != 1.0 ? ", GRANULA_COLLAPSE_SCALE applied" : "", NJ, wall, jobs, cpu);
  char b1[128], b2[64], b3[64], note[512];
  double spread = fabs(Res[0].runout - Res[2].runout);
  for (int k = 0; k < 3; k++) {
    const cc_result *nd = &Res[2 * k], *d = &Res[2 * k + 1];
    char qn[128];
    snprintf(qn, sizeof qn, "energy removed by the air, a = %.1f (seed %d)", P[2 * k].a, (int)P[2 * k].seed);
    snprintf(b1, sizeof b1, "%.2f%% of E0 (E_diss %.0f%%)", -100 * d->ext_work, 100 * d->diss_final);
    int small = P[2 * k].a < 7;
    vr_row(&R, EXP, qn, b1, small ? "negligible (a < 7)" : "slight effect (a > 7)", "—", "—", d->wall,
           small ? (-d->ext_work < 0.02 ? VR_PASS : VR_FAIL) : VR_INFO,
           small ? "-W_ext/E0 over the flow (drag + buoyancy work); band 2% of E0" : "-W_ext/E0 over the flow");
    snprintf(qn, sizeof qn, "runout with / without air, a = %.1f (seed %d)", P[2 * k].a, (int)P[2 * k].seed);
    snprintf(b1, sizeof b1, "%.2f / %.2f", d->runout, nd->runout);
    snprintf(b2, sizeof b2, "%+.1f%%", 100 * (d->runout - nd->runout) / nd->runout);
    snprintf(note, sizeof note, "same seed; the seed-to-seed spread of the runout without air at a = 3.3 is %.2f", spread);
    snprintf(b3, sizeof b3, "%s", small ? "identical (a < 7)" : "slightly different");
    vr_row(&R, EXP, qn, b1, b3, "—", b2, d->wall, VR_INFO, note);
  }
  return vr_close(&R);
}
