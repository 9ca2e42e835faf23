/* Drag laws as pure functions: Stokes limits, Re -> 0 guards, the
 * single-sphere terminal velocity of Zhao thesis Ch. 6.2.1 and the fixed-bed
 * permeability of sample A (Ch. 6.1, ERRATA 1, 7, 12) in closed form. */
#include "check_util.h"
#include "coupler/coupler_internal.h"

#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846

static const double RHO = 1000.0, MU = 1e-3, D = 2e-3, G = 9.81, RHO_S = 2650.0;

static double cpart(int model, int law, double n, double w) {
  double c = -1;
  ck_assert_int_eq(granula_drag_particle(NULL, model, law, RHO, MU, D, n, w, &c), GRANULA_OK);
  return c;
}

START_TEST(cd_laws_values) {
  double cd;
  /* Brown & Lawler (2003), thesis Eq. 3.15, at Re = 1: 24 * 1.15 + 0.407 / 8711 */
  ck_assert_int_eq(granula_drag_coefficient(NULL, GRANULA_CD_BROWN_LAWLER, 1.0, &cd), GRANULA_OK);
  ck_assert_double_eq_tol(cd, 24 * 1.15 + 0.407 / 8711.0, 1e-12);
  /* Dallavalle at Re = 100: (0.63 + 0.48)^2 */
  ck_assert_int_eq(granula_drag_coefficient(NULL, GRANULA_CD_DALLAVALLE, 100.0, &cd), GRANULA_OK);
  ck_assert_double_eq_tol(cd, 1.11 * 1.11, 1e-12);
  /* Schiller-Naumann: 0.44 above Re = 1000, and nearly continuous there (0.2% jump) */
  ck_assert_int_eq(granula_drag_coefficient(NULL, GRANULA_CD_SCHILLER_NAUMANN, 2000.0, &cd), GRANULA_OK);
  ck_assert_double_eq_tol(cd, 0.44, 1e-15);
  ck_assert_int_eq(granula_drag_coefficient(NULL, GRANULA_CD_SCHILLER_NAUMANN, 999.999, &cd), GRANULA_OK);
  ck_assert_double_eq_tol(cd, 0.44, 0.002);
  /* Brown-Lawler in the Newton regime, Re = 1e5 (Eq. 3.15 written out): 0.466 */
  ck_assert_int_eq(granula_drag_coefficient(NULL, GRANULA_CD_BROWN_LAWLER, 1e5, &cd), GRANULA_OK);
  ck_assert_double_eq_tol(cd, 24e-5 * (1 + 0.150 * pow(1e5, 0.681)) + 0.407 / (1 + 8710 / 1e5), 1e-14);
  /* errors: Re = 0 (C_d infinite), negative, NaN, unknown law */
  granula_ctx *ctx = gr_ctx();
  ck_assert_int_eq(granula_drag_coefficient(ctx, GRANULA_CD_BROWN_LAWLER, 0.0, &cd), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_drag_coefficient(ctx, GRANULA_CD_BROWN_LAWLER, -1.0, &cd), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_drag_coefficient(ctx, GRANULA_CD_BROWN_LAWLER, NAN, &cd), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_drag_coefficient(ctx, 99, 1.0, &cd), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_drag_coefficient(ctx, GRANULA_CD_BROWN_LAWLER, 1.0, NULL), GRANULA_E_INVALID);
  char msg[256];
  ck_assert_int_eq(granula_ctx_last_error(ctx, msg, sizeof msg), GRANULA_E_INVALID);
  granula_ctx_destroy(ctx);
}
END_TEST

START_TEST(stokes_limits_and_re_zero) {
  const double st = 3 * PI * MU * D;
  for (int law = 1; law <= 3; law++) {
    /* the Re -> 0 factor phi(0) of each law: 1 (Brown-Lawler, Schiller-Naumann), 0.96 (Dallavalle) */
    double phi0 = law == GRANULA_CD_DALLAVALLE ? 4.8 * 4.8 / 24 : 1.0;
    for (double n = 0.35; n <= 1.0001; n += 0.13) {
      /* Re = 0 exactly is finite and equals the analytic Stokes limit (ERRATA 1, 2) */
      ck_assert_double_eq_tol(cpart(GRANULA_DRAG_DIFELICE_THESIS, law, n, 0.0), st * phi0 * pow(n, -3.7),
                              1e-12 * st);
      ck_assert_double_eq_tol(cpart(GRANULA_DRAG_DIFELICE, law, n, 0.0), st * phi0 * pow(n, -1.7), 1e-12 * st);
      /* continuity at Re ~ 1e-8: relative change below 1e-4 (the leading corrections are
       * 0.15 Re^0.681 ~ 5e-7 and sqrt(Re) 0.63/4.8 ~ 1.3e-5; chi - 3.7 ~ e^-45) */
      double w = 1e-8 * MU / (RHO * D);
      ck_assert(gr_reldiff(cpart(GRANULA_DRAG_DIFELICE_THESIS, law, n, w), st * phi0 * pow(n, -3.7)) < 1e-4);
      ck_assert(gr_reldiff(cpart(GRANULA_DRAG_DIFELICE, law, n, w), st * phi0 * pow(n, -1.7)) < 1e-4);
    }
  }
  /* Stokes: 3 pi mu d regardless of n and w; none: 0 */
  ck_assert_double_eq_tol(cpart(GRANULA_DRAG_STOKES, 1, 0.4, 0.3), st, 1e-15 * st);
  ck_assert(cpart(GRANULA_DRAG_NONE, 1, 0.4, 0.3) == 0.0);
  /* chi(Re): 3.7 at 0, minimum 3.05 at Re = 10^1.5 */
  ck_assert_double_eq(granula__difelice_chi(0.0), 3.7);
  ck_assert_double_eq_tol(granula__difelice_chi(pow(10, 1.5)), 3.05, 1e-14);
}
END_TEST

START_TEST(ergun_wenyu_gidaspow) {
  /* against the Gidaspow beta of ERRATA 7 written out here independently: c = beta V_p / (1 - n) */
  const double vp = PI * D * D * D / 6;
  for (double n = 0.36; n < 0.99; n += 0.07)
    for (double w = 0.0; w < 0.5; w += 0.061) {
      double beta;
      if (n < 0.8) {
        beta = 150 * (1 - n) * (1 - n) * MU / (n * D * D) + 1.75 * (1 - n) * RHO * w / D;
      } else {
        double re = n * RHO * D * w / MU;
        double cdw = re < 1000 ? 24 / re * (1 + 0.15 * pow(re, 0.687)) : 0.44;
        beta = re > 0 ? 0.75 * cdw * n * (1 - n) * RHO * w / D * pow(n, -2.65)
                      : 18 * MU * (1 - n) / (D * D) * pow(n, -2.65); /* the Re -> 0 limit */
      }
      ck_assert_double_eq_tol(cpart(GRANULA_DRAG_ERGUN_WENYU, 1, n, w), beta * vp / (1 - n),
                              1e-12 * beta * vp / (1 - n));
    }
}
END_TEST

/* terminal velocity: (rho_s - rho_f) g V_p = c(w) w, solved by bisection */
static double terminal(int model, int law) {
  const double wgt = (RHO_S - RHO) * G * PI * D * D * D / 6;
  double lo = 0, hi = 10;
  for (int i = 0; i < 200; i++) {
    double w = 0.5 * (lo + hi);
    if (cpart(model, law, 1.0, w) * w > wgt) hi = w;
    else lo = w;
  }
  return 0.5 * (lo + hi);
}

START_TEST(terminal_velocity_single_sphere) {
  /* Zhao thesis Ch. 6.2.1: D = 2 mm, rho_s = 2650, water, Brown-Lawler: 0.2815 m/s (Re ~ 563).
   * n = 1 (an isolated sphere; the voidage factor is 1).  Tolerance 1%. */
  double u = terminal(GRANULA_DRAG_DIFELICE_THESIS, GRANULA_CD_BROWN_LAWLER);
  fprintf(stderr, "terminal velocity (Brown-Lawler): %.5f m/s, error vs 0.2815: %.2e\n", u, gr_reldiff(u, 0.2815));
  ck_assert_msg(gr_reldiff(u, 0.2815) < 0.01, "u = %g", u);
  /* both Di Felice variants coincide at n = 1 */
  ck_assert_double_eq_tol(terminal(GRANULA_DRAG_DIFELICE, GRANULA_CD_BROWN_LAWLER), u, 1e-12);
  /* Stokes law would give g D^2 (rho_s - rho_f) / (18 mu) = 3.6 m/s (Eq. 6.14): far outside its range */
  ck_assert_double_eq_tol(terminal(GRANULA_DRAG_STOKES, 1), G * D * D * (RHO_S - RHO) / (18 * MU), 1e-9);
}
END_TEST

/* Darcy permeability k = n U / i of a fixed bed of equal spheres from a
 * drag law: at steady state n grad p_excess = (1 - n) c U / V_p (thesis
 * Eq. 6.6), so k = n^2 rho_f g V_p / ((1 - n) c(U -> 0)). */
static double permeability(int model, double n) {
  double c = cpart(model, GRANULA_CD_BROWN_LAWLER, n, 1e-12); /* Re = 2e-9: Darcy regime */
  return n * n * RHO * G * (PI * D * D * D / 6) / ((1 - n) * c);
}

START_TEST(permeability_sample_a_closed_form) {
  const double n = 0.64;
  /* thesis variant: Eq. 6.11 k = D^2 n^5.7 rho g / (18 mu (1-n)) = 0.4758; the thesis quotes 0.475
   * (three digits) and simulated 0.48.  Tolerance 0.2%: the rounding of the quoted value. */
  double k1 = permeability(GRANULA_DRAG_DIFELICE_THESIS, n);
  ck_assert_double_eq_tol(k1, D * D * pow(n, 5.7) * RHO * G / (18 * MU * (1 - n)), 1e-6 * k1);
  ck_assert_msg(gr_reldiff(k1, 0.475) < 0.002, "k = %g", k1);
  /* Ergun (Gidaspow form) reproduces Kozeny-Carman with 150 (Eq. 6.2, ERRATA 12): 0.529 */
  double k2 = permeability(GRANULA_DRAG_ERGUN_WENYU, n);
  ck_assert_msg(gr_reldiff(k2, 0.529) < 0.002, "k = %g", k2);
  /* published Di Felice: n^2 weaker drag in the Stokes limit, so n^-2 larger permeability */
  double k3 = permeability(GRANULA_DRAG_DIFELICE, n);
  ck_assert_double_eq_tol(k3, k1 / (n * n), 1e-6 * k3);
  fprintf(stderr, "sample A permeability: thesis Di Felice %.4f (0.475), Ergun %.4f (KC 0.529), Di Felice 1994 %.4f\n",
          k1, k2, k3);
}
END_TEST

START_TEST(drag_particle_errors) {
  granula_ctx *ctx = gr_ctx();
  double c;
  ck_assert_int_eq(granula_drag_particle(ctx, 0, 1, RHO, MU, D, 0.5, 0.1, &c), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_drag_particle(ctx, 3, 9, RHO, MU, D, 0.5, 0.1, &c), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_drag_particle(ctx, 3, 1, 0, MU, D, 0.5, 0.1, &c), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_drag_particle(ctx, 3, 1, RHO, -1, D, 0.5, 0.1, &c), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_drag_particle(ctx, 3, 1, RHO, MU, 0, 0.5, 0.1, &c), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_drag_particle(ctx, 3, 1, RHO, MU, D, 0.0, 0.1, &c), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_drag_particle(ctx, 3, 1, RHO, MU, D, 1.1, 0.1, &c), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_drag_particle(ctx, 3, 1, RHO, MU, D, 0.5, -0.1, &c), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_drag_particle(ctx, 3, 1, RHO, MU, D, 0.5, NAN, &c), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_drag_particle(ctx, 3, 1, RHO, MU, D, 0.5, 0.1, NULL), GRANULA_E_INVALID);
  char msg[256];
  ck_assert_int_eq(granula_ctx_last_error(ctx, msg, sizeof msg), GRANULA_E_INVALID);
  ck_assert_ptr_nonnull(strstr(msg, "granula_drag_particle"));
  granula_ctx_destroy(ctx);
}
END_TEST

Suite *granula_suite_coupler_drag(void);
Suite *granula_suite_coupler_drag(void) {
  Suite *s = suite_create("coupler_drag");
  TCase *tc = tcase_create("laws");
  tcase_add_test(tc, cd_laws_values);
  tcase_add_test(tc, stokes_limits_and_re_zero);
  tcase_add_test(tc, ergun_wenyu_gidaspow);
  tcase_add_test(tc, terminal_velocity_single_sphere);
  tcase_add_test(tc, permeability_sample_a_closed_form);
  tcase_add_test(tc, drag_particle_errors);
  suite_add_tcase(s, tc);
  return s;
}
