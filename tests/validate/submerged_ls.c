/* Large coarse-grained submerged slides (Zhao thesis Ch. 7.6, Appendix C LS1
 * loose / LS2 dense, alpha = 100): a 50 m x 150 m column (a = 3) of parcels
 * D in [1.8, 3.8] m, each standing for alpha^3 grains of D / alpha, in a fluid
 * of 0.1 Pa s.  The loose column (n = 0.49) runs out far with a positive
 * excess pore pressure up to ~0.35 p0 (Fig. 7-31); the dense one (n = 0.34)
 * slumps, with a negative excess pore pressure at its base up to ~0.60 p0
 * (Fig. 7-37); p0 = (1 - n)(rho_s - rho_f) g H_i.
 * Usage: submerged_ls [seed]; environment (all optional):
 *   LS_CASE         both (default: LS1 and LS2) | ls2 (LS2 alone, rows to <out>/submerged_ls2_<variant>.tsv)
 *   LS_SEED         the seed (instead of the argument)
 *   LS_KN           normal stiffness, N/m (1.2e8; K_s = 0.9 K_n as Appendix C)
 *   LS_DT           DEM step, s (1e-3); LS_SUBSTEPS DEM steps per fluid step (2)
 *   LS_FRICTIONLESS 1 (default): deposit the dense column with zero friction and rolling resistance
 *                   (n = 0.35, thesis 0.34); 0: with the real ones (n = 0.41)
 *   LS_MU, LS_CG    fluid viscosity (0.1 Pa s) and coarse-graining factor alpha (100): the permeability
 *   LS_ETA          rolling coefficient eta (0.1; 0.2 is the triaxial calibration, docs/scene-triaxial-repose.md 7)
 *   LS_TMAX         end of the runs, T = t (g/H0)^(1/2) (30)
 *   LS_REST         immersion rest of the dense column before release, T (10; 0.3 before session 5); recorded in
 *                   <out>/<report>_rest.dat (LS2) and the state at release is a report row
 *   LS_REST_MU, LS_REST_MU_T  viscosity (Pa s) during the first LS_REST_MU_T (T) of that rest (off): a more
 *                   permeable bed drains the excess of the immersion faster; mu is restored for the rest of it
 *   LS_CELLS_Z      cells per 11.4 m vertically (1: cubes; 2: the base row is 5.7 m = 2 parcels high)
 *   LS_TAG          suffix of the report file <out>/submerged_ls<tag>.tsv (default none)
 * The prepared columns are cached in <out>/submerged_ls_prep_*.chk. */
#include "report.h"
#include "submerged_common.h"

static double env_d(const char *k, double dflt) {
  const char *v = getenv(k);
  return v && *v ? atof(v) : dflt;
}

static char prep_path[2][512], rest_path[512];

/* immersion rest of the dense column before release, T: long enough for the excess of the immersion to drain
 * (e-folding 2.8 T, docs/submerged.md "LS2: at rest at release"), as the thesis's column is at rest at T = 0
 * (Ch. 7.6.3.5); 0.3 T until session 5 (runs named _rest0.3 since) */
#define LS_REST_DEFAULT 10.0

/* the rest variant and LS_TAG appended to a report name (nothing for the defaults: names of earlier runs kept) */
static void rest_tag(char *name, size_t len) {
  size_t k = strlen(name);
  if (env_d("LS_REST", LS_REST_DEFAULT) != LS_REST_DEFAULT)
    snprintf(name + k, len - k, "_rest%.3g", env_d("LS_REST", LS_REST_DEFAULT));
  k = strlen(name);
  if (env_d("LS_REST_MU", 0) > 0 && env_d("LS_REST_MU_T", 0) > 0)
    snprintf(name + k, len - k, "_rmu%.3g_%.3g", env_d("LS_REST_MU", 0), env_d("LS_REST_MU_T", 0));
  k = strlen(name);
  if ((int)env_d("LS_CELLS_Z", 1) > 1) snprintf(name + k, len - k, "_cz%d", (int)env_d("LS_CELLS_Z", 1));
  k = strlen(name);
  if (getenv("LS_TAG")) snprintf(name + k, len - k, "%s", getenv("LS_TAG"));
}

static sm_params ls_params(int loose, uint64_t seed, const char *csv) {
  sm_params P;
  memset(&P, 0, sizeof P);
  P.name = loose ? "LS1 loose" : "LS2 dense";
  P.psd_table = 0, P.dmin = 1.8, P.dmax = 3.8;          /* parcels, uniform in diameter (Ch. 7.6) */
  P.kn = env_d("LS_KN", 1.2e8), P.ks = 0.9 * P.kn;
  P.rho_s = 2650, P.theta_deg = 30, P.beta = 1, P.eta = env_d("LS_ETA", 0.1), P.g = 9.81;
  P.L0 = 50, P.a = 3, P.ny_pitch = 3, P.xmax_factor = 14, P.seed = seed;
  P.loose = loose, P.dense_from_loose = !loose, P.n_loose = 0.49;
  P.prep_frictionless = !loose && env_d("LS_FRICTIONLESS", 1) != 0; /* dense: n = 0.35 (thesis 0.34) instead of 0.41 */
  P.dt = env_d("LS_DT", 1e-3), P.dt_prep = 2e-3 * sqrt(1.2e8 / P.kn); /* contact-limited, lambda = 0.12 (Eq. 4.1) */
  if (P.dt_prep > 2e-3) P.dt_prep = 2e-3;
  P.fluid = 1, P.rho_f = 1000, P.mu = env_d("LS_MU", 0.1), P.cg = env_d("LS_CG", 100);
  P.substeps = (int)env_d("LS_SUBSTEPS", 2);            /* fluid step 2e-3 s */
  P.cells_y = 1, P.cells_z = (int)env_d("LS_CELLS_Z", 1), P.depth_factor = 1.4, P.smoothing = 0.5;
  P.T_min = 8, P.T_max = env_d("LS_TMAX", 30), P.T_sample = 0.25;
  P.csv = csv, P.verbose = 1;
  P.rest_T = env_d("LS_REST", LS_REST_DEFAULT), P.rest_mu = env_d("LS_REST_MU", 0), P.rest_mu_T = env_d("LS_REST_MU_T", 0);
  char etatag[32] = ""; /* the thesis's eta = 0.1 keeps the cache names of earlier runs */
  if (P.eta != 0.1) snprintf(etatag, sizeof etatag, "_eta%.3g", P.eta);
  snprintf(prep_path[loose], sizeof prep_path[loose], "%s/submerged_ls_prep_%s_%llu_kn%.3g_f%d%s.chk", vr_outdir(),
           loose ? "loose" : "dense", (unsigned long long)seed, P.kn, P.prep_frictionless, etatag);
  P.prep_cache = prep_path[loose];
  return P;
}

/* Terzaghi consolidation time of the column, H0^2 / c_v (Zhao thesis Eqs. 7.10-7.14) with the
 * permeability of the real grains d = D10 / alpha (Eq. 7.12) and m_v = D10 / K_n (Eq. 7.13) of the parcels */
static double t_consolidation(const sm_params *P, double n, double H0) {
  const double d = P->dmin / P->cg;
  const double k = P->rho_f * P->g * d * d * pow(n, 5.7) / (18 * P->mu * (1 - n));
  const double mv = P->dmin / P->kn, cv = k / (mv * P->rho_f * P->g);
  return H0 * H0 / cv;
}

/* rows of one dense run that explain its suction: packing, drainage, overlap guard, resolved pressures */
static void dense_rows(vr_report *r, const char *E, const sm_params *P, const sm_result *D) {
  char a[128], n[600];
  const double tc = t_consolidation(P, D->n0, D->H0), tau = sqrt(D->H0 / P->g);
  snprintf(a, sizeof a, "%.0f s = %.0f T", tc, tc / tau);
  snprintf(n, sizeof n,
           "H0^2 / c_v, c_v = k / (m_v rho_f g) (Eqs. 7.11-7.14): k of the real grains d = D10/alpha = %.3g m at n = %.3f "
           "(Eq. 7.12), m_v = D10/K_n (Eq. 7.13), K_n = %.3g N/m: vertical drainage only. The fluid also leaves through "
           "the gate plane: drained at the top and at x = L0, the slowest mode decays in 4 / (pi^2 c_v (1/L0^2 + "
           "1/H0^2)) = %.1f T (measured during the rest: the row below)",
           P->dmin / P->cg, D->n0, P->kn, 4 / (SM_PI * SM_PI) * tc / tau / (1 + D->H0 * D->H0 / (P->L0 * P->L0)));
  vr_row(r, E, "LS2 dense: consolidation time of the column", a, "—", "—", "—", D->wall, VR_INFO, n);
  snprintf(a, sizeof a, "%.2f at release / %.2f later", D->ov_max0, D->ov_max);
  snprintf(n, sizeof n,
           "largest |F_n|/K_n over half the smaller radius, at the samples (every 0.25 T); the engine stops at 1. A static "
           "overlap: set by the force, not by dt (K_n = %.3g N/m, DEM step %.2g s)", P->kn, P->dt);
  vr_row(r, E, "LS2 dense: contact overlap / runaway guard", a, "—", "—", "—", D->wall, VR_INFO, n);
  if (D->nexch > 0) { /* after release (none for LS_TMAX=0) */
    snprintf(a, sizeof a, "%+.3f / %+.3f (interior %+.3f / %+.3f)", D->ex_max, D->ex_min, D->exi_max, D->exi_min);
    snprintf(n, sizeof n, "every fluid step (%lld); most negative at T = %.2f, x = %.2f L0, z = %.2f H0, n = %.2f; interior: porosity <= 0.6",
             (long long)D->nexch, D->at_min[0], D->at_min[1], D->at_min[2], D->at_min[3]);
    vr_row(r, E, "LS2 dense: excess / p0 max / min, every exchange, cells with grains", a, "-0.60 (Fig. 7-37)", "—", "—",
           D->wall, VR_INFO, n);
    snprintf(a, sizeof a, "%+.3f / %+.3f (interior %+.3f / %+.3f)", D->avg_max, D->avg_min, D->avgi_max, D->avgi_min);
    vr_row(r, E, "LS2 dense: excess / p0 max / min, field averaged over each 0.25 T", a, "-0.60 (Fig. 7-37)", "—", "—",
           D->wall, VR_INFO, "cell by cell, cells with grains (interval-mean porosity <= 0.9) and interior");
    snprintf(a, sizeof a, "%+.3f (T = %.2f) / %+.3f (T = %.2f)", D->avgb_min, D->avgb_minT, D->avgb2_min, D->avgb2_minT);
    snprintf(n, sizeof n,
             "the field averaged cell by cell over each 0.25 T, cells with grains; rows of %.3g m (z < %.3f / %.3f H0); T: "
             "end of the interval", D->hz, D->hz / D->H0, 2 * D->hz / D->H0);
    vr_row(r, E, "LS2 dense: most negative 0.25 T mean at the bottom: base row under the column / two bottom rows", a,
           "-0.60 (Fig. 7-37)", "—", "—", D->wall, VR_INFO, n);
  }
  char mu[96] = "";
  if (P->rest_mu > 0 && P->rest_mu_T > 0)
    snprintf(mu, sizeof mu, " (viscosity %.3g Pa s for the first %.3g T of it)", P->rest_mu, P->rest_mu_T);
  snprintf(a, sizeof a, "base row mean %+.3f, cell max %+.3f; cells with grains %+.3f / %+.3f", D->rel_base_mean,
           D->rel_base_max, D->rel_mass_max, D->rel_mass_min);
  snprintf(n, sizeof n,
           "excess / p0 after an immersion rest of %.3g T%s; kinetic energy %.3g J (rms speed %.3g mm/s), interior porosity "
           "%.4f, sigma'_zz over the bottom 0.2 H0 %.3f p0 (0.9 for a linear profile). The thesis releases a column at rest: "
           "sigma' linear in depth, p0 at the base (Ch. 7.6.3.5, Fig. 7-38). Pass if |excess| <= 0.01 p0 in every cell "
           "with grains (the bound of SS2's hydrostatic reference)",
           D->rest_T, mu, D->rel_ke, 1e3 * D->rel_vrms, D->rel_n, D->sig_base0);
  vr_row(r, E, "LS2 dense: state at release", a, "0 (at rest)", "—", "—", D->wall_prep,
         D->ref0 <= 0.01 ? VR_PASS : VR_FAIL, n);
  if (D->rest_efold > 0) {
    snprintf(a, sizeof a, "%.1f T (settlement %.3g m over the %.3g T)", D->rest_efold, D->rest_settle, D->rest_T);
    snprintf(n, sizeof n,
             "e-folding time of the base-row mean excess over the second half of the rest; Terzaghi's slowest mode of a "
             "column drained at the top only decays in 4 H0^2 / (pi^2 c_v) = %.0f T (Eqs. 7.10-7.14), drained also "
             "through the gate plane in %.1f T",
             4 / (SM_PI * SM_PI) * tc / tau, 4 / (SM_PI * SM_PI) * tc / tau / (1 + D->H0 * D->H0 / (P->L0 * P->L0)));
    vr_row(r, E, "LS2 dense: decay of the excess during the rest", a, "—", "—", "—", D->wall_prep, VR_INFO, n);
  }
}

/* LS2 alone with the variant of the environment; rows to <out>/submerged_ls_<tag>.tsv */
static int ls2_only(uint64_t seed) {
  char prog[200], p2[512], E[256], a[128], e[64];
  snprintf(prog, sizeof prog, "submerged_ls2_kn%.3g_dt%.3g_k%d_f%d_mu%.3g_cg%.3g_seed%llu", env_d("LS_KN", 1.2e8),
           env_d("LS_DT", 1e-3), (int)env_d("LS_SUBSTEPS", 2), (int)env_d("LS_FRICTIONLESS", 1), env_d("LS_MU", 0.1),
           env_d("LS_CG", 100), (unsigned long long)seed);
  if (env_d("LS_ETA", 0.1) != 0.1) {
    size_t k = strlen(prog);
    snprintf(prog + k, sizeof prog - k, "_eta%.3g", env_d("LS_ETA", 0.1));
  }
  rest_tag(prog, sizeof prog);
  snprintf(p2, sizeof p2, "%s/%s.dat", vr_outdir(), prog);
  snprintf(rest_path, sizeof rest_path, "%s/%s_rest.dat", vr_outdir(), prog);
  snprintf(E, sizeof E, "LS2 dense study (docs/submerged.md): %s", prog + 15);
  vr_report r;
  vr_open(&r, prog);
  sm_params P = ls_params(0, seed, p2);
  P.rest_csv = rest_path;
  sm_result D;
  const int fail = sm_run(&P, &D) != 0;
  if (fail) vr_row(&r, E, "LS2 run", "stopped", "—", "—", "—", D.wall, VR_FAIL, "a stepping call failed (stderr)");
  if (!fail && P.T_max <= 0) { /* LS_TMAX=0: the immersion rest only, no release */
    dense_rows(&r, E, &P, &D);
    printf("ls2 %s rest only: %.3g T: base mean %+.4f max %+.4f mass [%+.4f, %+.4f] ke %.4g J vrms %.4g mm/s n %.4f "
           "sig'_zz,base %.3f efold %.2f T settle %.4g m wall %.0f cpu %.0f\n",
           prog, D.rest_T, D.rel_base_mean, D.rel_base_max, D.rel_mass_min, D.rel_mass_max, D.rel_ke, 1e3 * D.rel_vrms,
           D.rel_n, D.sig_base0, D.rest_efold, D.rest_settle, D.wall, D.cpu);
    return vr_close(&r);
  }
  snprintf(a, sizeof a, "%+.3f", D.base_min);
  vr_row(&r, E, "most negative excess at the base / p0", a, "-0.60", "—", vr_relerr(e, sizeof e, D.base_min, -0.60), D.wall,
         !fail && D.base_min <= -0.30 && D.base_min >= -1.2 ? VR_PASS : VR_FAIL, "pass if negative within a factor 2 of -0.60");
  snprintf(a, sizeof a, "%.3f", D.n0);
  vr_row(&r, E, "porosity before release", a, "0.34", "—", vr_relerr(e, sizeof e, D.n0, 0.34), D.wall_prep, VR_INFO, "");
  snprintf(a, sizeof a, "%.2f / %.2f", D.runout, D.height);
  vr_row(&r, E, "runout / height", a, "short / thick", "—", "—", D.wall, VR_INFO, "");
  snprintf(a, sizeof a, "%+.3f / %+.3f", D.mass_max, D.mass_min);
  vr_row(&r, E, "max / min excess / p0, all cells with grains (samples)", a, "negative at the base, small positive top", "—",
         "—", D.wall, VR_INFO, "every 0.25 T, cells of porosity <= 0.9");
  snprintf(a, sizeof a, "%+.3f", D.base_smooth_min);
  vr_row(&r, E, "base-row mean excess / p0, 0.5 T running mean, min", a, "-0.60", "—", "—", D.wall, VR_INFO, "");
  dense_rows(&r, E, &P, &D);
  printf("ls2 %s: n0 %.3f sig0 %.3f base_min %+.3f base_smooth_min %+.3f mass [%+.3f, %+.3f] exch [%+.3f, %+.3f] "
         "(min T %.2f x %.2f z %.2f n %.2f) exch-int [%+.3f, %+.3f] avg [%+.3f, %+.3f] avg-int [%+.3f, %+.3f] runout %.2f "
         "height %.2f T_end %.1f overlap %.2f/%.2f t_cons %.0f s fail %d wall %.0f (prep %.0f) cpu %.0f; release after "
         "%.3g T: base mean %+.4f max %+.4f mass [%+.4f, %+.4f] ke %.4g J vrms %.4g mm/s n %.4f efold %.1f T settle %.4g m; "
         "bottom 0.25 T means: base row %+.4f (T %.2f) two rows %+.4f (T %.2f)\n",
         prog, D.n0, D.sig_base0, D.base_min, D.base_smooth_min, D.mass_min, D.mass_max, D.ex_min, D.ex_max, D.at_min[0],
         D.at_min[1], D.at_min[2], D.at_min[3], D.exi_min, D.exi_max, D.avg_min, D.avg_max, D.avgi_min, D.avgi_max,
         D.runout, D.height, D.T_end, D.ov_max0, D.ov_max, t_consolidation(&P, D.n0, D.H0), fail, D.wall, D.wall_prep,
         D.cpu, D.rest_T, D.rel_base_mean, D.rel_base_max, D.rel_mass_min, D.rel_mass_max, D.rel_ke, 1e3 * D.rel_vrms,
         D.rel_n, D.rest_efold, D.rest_settle, D.avgb_min, D.avgb_minT, D.avgb2_min, D.avgb2_minT);
  return vr_close(&r);
}

int main(int argc, char **argv) {
  uint64_t seed = argc > 1 ? (uint64_t)atoll(argv[1]) : 7;
  if (getenv("LS_SEED")) seed = (uint64_t)atoll(getenv("LS_SEED"));
  const char *c = getenv("LS_CASE");
  if (c && !strcmp(c, "ls2")) return ls2_only(seed);
  vr_report r;
  char rep[200] = "submerged_ls";
  rest_tag(rep, sizeof rep); /* "submerged_ls" for the defaults */
  const int tagged = strcmp(rep, "submerged_ls") != 0;
  vr_open(&r, rep);
  const char *E = "Coarse-grained submerged slides (Ch. 7.6, LS1 loose / LS2 dense, alpha = 100)";
  char p1[512], p2[512];
  snprintf(p1, sizeof p1, "%s/%s1.dat", vr_outdir(), rep);
  snprintf(p2, sizeof p2, "%s/%s2.dat", vr_outdir(), rep);
  snprintf(rest_path, sizeof rest_path, "%s/%s2_rest.dat", vr_outdir(), rep);
  sm_params P1 = ls_params(1, seed, p1), P2 = ls_params(0, seed, p2);
  P2.rest_csv = rest_path;
  sm_result L, D;
  memset(&D, 0, sizeof D);
  if (sm_run(&P1, &L)) {
    vr_row(&r, E, "LS1 run", "failed", "—", "—", "—", L.wall, VR_FAIL, "a stepping call failed (stderr)");
    return vr_close(&r);
  }
  /* LS2 may stop early: its rows then report the history up to there, marked FAIL */
  const int dfail = sm_run(&P2, &D) != 0;
  char dn[256];
  snprintf(dn, sizeof dn, "LS2 stopped at T = %.1f (GRANULA_E_UNSTABLE: one contact overlapped by more than half a radius, stderr)",
           D.T_end);
  if (dfail) vr_row(&r, E, "LS2 run", "stopped", "—", "—", "—", D.wall, VR_FAIL, dn);
  sm_join_blocks(rep, p1, p2);

  vr_text(&r, E,
          "Kept from LS1/LS2 (Appendix C): L0 = 50 m, H0 = 150 m (a = 3), parcels D uniform in [1.8, 3.8] m, "
          "rho_s = 2650, tan 30, beta = 1, eta = %.2g, undamped, g = 9.81, fluid "
          "1000 kg/m^3 and 0.1 Pa s, coarse-graining alpha = 100 (GRANULA_MAT_CG_FACTOR: the drag of alpha^3 grains "
          "of D/alpha at their own Reynolds number, Eq. 7.18, rather than the thesis's alpha = D/d multiplier, "
          "Eq. 7.20), so the groups of Ch. 7.3 are the thesis's except [eps]: a, [rho] = 2.65, [S] = H0/D10 = %.0f (thesis 80), "
          "[eps] = %.3f / %.3f loose / dense (Eq. 7.5; thesis 0.082 / 0.112), Re = %.1f (Eq. 7.4 with the real "
          "grains d = D10/alpha = 2 cm; the thesis's table gives 2682, which no choice of d and mu in its table "
          "reproduces), n. Reduced: the periodic slice is W = %.1f m (3 largest parcels) instead of 30 m, giving %lld "
          "/ %lld parcels instead of 5000-25000 (plane strain either way); the DEM step is 1e-3 s, set by the contacts "
          "(lambda = 0.12 of sqrt(m_min/K_n)), instead of the thesis's 1e-5 s, which its explicit drag needed "
          "(Ch. 7.6.1.1); granula's drag is integrated exactly (stable for any relaxation time). The fluid step is "
          "2e-3 s (2 DEM steps; thesis 1e-3 s): with 1.5e-2 s the pore pressure of the dense column, lagged by one "
          "exchange, pumped its elastic vibration at immersion until a contact overlapped by half a radius. The contact "
          "stiffness is four times the thesis's (K_n = 1.2e8, K_s = 1.08e8 N/m, so [eps] is a quarter of the "
          "thesis's): with 3e7 the overlaps at the base of the 150 m column (~0.1 D on average) cross the particle "
          "engine's runaway guard (half the smaller radius) in force chains, and with 6e7 one contact of the slumping "
          "dense column still did (at T = 2.75, the same contact for fluid steps of 7.5 and 3 ms and DEM steps of 1.5 "
          "and 1 ms). "
          "Fluid cells h = W = %.1f m cubes (%lld x %lld x %lld). Loose preparation: random insertion at 0.8 of the "
          "drawn radii in the 50 x 150 m prism, then inflation to the drawn radii in 20 steps between the walls, "
          "a lid and the floor without gravity (n = %.3f, few contacts: sigma'_zz at the base %.3f p0 at release), "
          "as the thesis's generated loose prism; gravity and the gate removal start together. Dense: deposition "
          "under gravity with contact damping 0.3 (dry) and, as the thesis's dense triaxial samples (Ch. 4.3.1.1), "
          "with zero friction and rolling resistance, which are restored for a last re-settle; trim to H0, then "
          "immersion (n = %.3f measured in the interior; the thesis reports 0.34; with friction during the "
          "deposition it was 0.410), deposited from a 1.45 H0 loose prism under the buoyant weight "
          "ramped up over 12 tau (a free fall onto the base with these soft contacts overlaps beyond the guard). "
          "The immersed dense column rests %.3g T in the water before the gate is removed: the dry column settles "
          "%.2f m when immersed, and the excess pore pressure of that consolidation (+0.24 p0 in the base row after "
          "0.3 T) drains through the top and the gate plane with an e-folding time of %.1f T, so that the column "
          "is released at rest, as the thesis's (Ch. 7.6.3.5). "
          "Floor grains are the largest 15%% of the size range (so that no grain wedges into the floor). Seed %llu.",
          P1.eta, L.S, L.eps_char, D.eps_char, L.re_micro, L.W, (long long)L.ngrains, (long long)D.ngrains, L.h,
          (long long)L.ncells[0], (long long)L.ncells[1], (long long)L.ncells[2], L.n0, L.sig_base0, D.n0,
          D.rest_T, D.rest_settle, D.rest_efold, (unsigned long long)seed);
  char a[64], b[64], e[64];
  snprintf(a, sizeof a, "%+.3f", L.base_max);
  snprintf(b, sizeof b, "%.2fx", L.base_max / 0.35);
  vr_row(&r, E, "LS1 loose: largest excess at the base / p0", a, "+0.35 (Fig. 7-31)", "—", vr_relerr(e, sizeof e, L.base_max, 0.35),
         L.wall, L.base_max >= 0.175 && L.base_max <= 0.7 ? VR_PASS : VR_FAIL,
         "bottom cell row under the initial column, every 0.25 T; pass if positive within a factor 2 of 0.35");
  snprintf(a, sizeof a, "%+.3f / %+.3f", L.mass_max, L.mass_min);
  vr_row(&r, E, "LS1 loose: max / min excess, all cells with grains", a, "mainly positive, small negative front", "—", "—",
         L.wall, VR_INFO, "cells of porosity <= 0.9");
  snprintf(a, sizeof a, "%+.3f", D.base_min);
  vr_row(&r, E, "LS2 dense: most negative excess at the base / p0", a, "-0.60 (Fig. 7-37)", "—", vr_relerr(e, sizeof e, D.base_min, -0.60),
         D.wall, !dfail && D.base_min <= -0.30 && D.base_min >= -1.2 ? VR_PASS : VR_FAIL,
         dfail ? dn : "pass if negative within a factor 2 of -0.60");
  snprintf(a, sizeof a, "%+.3f / %+.3f", D.mass_max, D.mass_min);
  vr_row(&r, E, "LS2 dense: max / min excess, all cells with grains", a, "negative at the base, small positive top", "—", "—",
         D.wall, VR_INFO, "");
  snprintf(a, sizeof a, "%.2f / %.2f", L.runout, D.runout);
  vr_row(&r, E, "runout (L_f-L0)/L0 loose / dense", a, "loose far, dense short (Fig. 7-27)", "—", "—", L.wall + D.wall,
         !dfail && L.runout > 1.2 * D.runout ? VR_PASS : VR_FAIL,
         dfail ? dn : "pass if the loose runout exceeds the dense by 20%");
  snprintf(a, sizeof a, "%.2f / %.2f", L.height, D.height);
  vr_row(&r, E, "deposit height H_f/L0 loose / dense", a, "loose thin, dense thick (Fig. 7-27)", "—", "—", L.wall + D.wall,
         !dfail && L.height < D.height ? VR_PASS : VR_FAIL, dfail ? dn : "pass if loose < dense");
  snprintf(a, sizeof a, "%.3f / %.3f", L.n0, D.n0);
  vr_row(&r, E, "porosity before release, loose / dense", a, "0.49 / 0.34", "—", vr_relerr(e, sizeof e, D.n0, 0.34), L.wall_prep + D.wall_prep,
         VR_INFO, "error column: dense against 0.34");
  snprintf(a, sizeof a, "%.3f / %.3f", L.sig_base0, D.sig_base0);
  vr_row(&r, E, "effective sigma'_zz at the base at release / p0, loose / dense", a, "≈ 0 / ≈ 1 (Figs. 7-32, 7-38)", "—", "—",
         L.wall + D.wall, VR_INFO, "bottom 0.2 H0 of the column");
  snprintf(a, sizeof a, "%.1f / %.1f", L.T_end, D.T_end);
  vr_row(&r, E, "duration T = t (g/H0)^(1/2), loose / dense", a, "—", "—", "—", L.wall + D.wall, VR_INFO,
         "stopped when E_k < 1% of its peak after T = 8, or at T = 30");
  snprintf(a, sizeof a, "%+.3f / %+.3f", L.base_smooth_max, D.base_smooth_min);
  vr_row(&r, E, "base-row mean excess, 0.5 T running mean: LS1 max / LS2 min", a, "+0.35 / -0.60", "—", "—", L.wall + D.wall,
         VR_INFO, "the cell-to-cell and sample-to-sample scatter averaged out");
  snprintf(a, sizeof a, "%.2f (T = %.2f) / %+.2f (T = %.2f)", L.wl_all, L.wl_allT, D.wl_all_min, D.wl_all_minT);
  vr_row(&r, E, "share of the parcels' buoyant weight the water carries: LS1 largest / LS2 smallest 0.25 T mean", a, "—",
         "—", "—", L.wall + D.wall, VR_INFO,
         "the vertical fluid force on the free parcels beyond the hydrostatic buoyancy (drag and excess-pressure "
         "gradient) over their buoyant weight, every exchange, averaged over each 0.25 T (docs/submerged.md, session "
         "9). 1: the column floats on its pore water (no contacts carry it); negative: the water pulls the grains "
         "down, as it flows into a dilating mass");
  snprintf(a, sizeof a, "%.0f / %.0f s (CPU %.0f s)", L.wall, D.wall, D.cpu);
  vr_row(&r, E, "wall time loose / dense (preparation included)", a, "107 / 150 h (desktop PC)", "—", "—", L.wall + D.wall,
         VR_INFO, "");
  dense_rows(&r, E, &P2, &D);
  if (!tagged) /* the plot reads <out>/submerged_ls.csv */
    vr_plot(&r, E, "submerged_ls",
          "Left: runout against time, loose (LS1) and dense (LS2). Right: excess pore pressure over p0 in the bottom "
          "row of cells under the initial column (largest cell for LS1, most negative cell for LS2, and the means).");
  printf("submerged_ls: loose runout %.3f height %.3f base excess max %.3f (%.0f s); dense runout %.3f height %.3f "
         "base excess min %.3f (%.0f s)\n",
         L.runout, L.height, L.base_max, L.wall, D.runout, D.height, D.base_min, D.wall);
  return vr_close(&r);
}
