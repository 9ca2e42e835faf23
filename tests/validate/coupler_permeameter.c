/* Flow through a fixed porous bed (Zhao thesis Ch. 6.1), samples A and B, every drag model.
 *
 * Sample A: D = 2 mm, n = 0.64, spheres on a simple cubic lattice of 20^3 in a 45 mm cube of
 *   10^3 cells (commensurate: uniform cell porosity); and 22^3 = 10648 spheres (the thesis's
 *   count), incommensurate, with and without smoothing.
 * Sample B: D uniform (by number) in [1.8, 3.8] mm, n = 0.47, 0.05 m cube of 10^3 cells of 5 mm
 *   (the thesis's); a bed of exactly uniform cell porosity (each cell gets its solid volume), and
 *   the same grains at random positions (a Poisson bed).
 * Darcy permeability k = V / i at Re ~ 1e-3 against Eq. 6.11 generalised to a size
 * distribution (the exact value for the drag law on a bed of uniform porosity), Kozeny-Carman
 * (Eq. 6.2) and the thesis's simulated values (0.48, 0.102 m/s); the hydraulic gradient against
 * Ergun (Eq. 6.3) and Trussell & Chang (Eq. 6.4, a = 128.5, b = 1.5) up to Re ~ 1000 (thesis
 * Figs. 6-5, 6-6), for the thesis's Di Felice, the published Di Felice (1994) and Ergun/Wen-Yu.
 * Re = rho_f d V / mu with V superficial and d = D (A) or the Sauter diameter d32 (B).
 * Usage: coupler_permeameter */
#include "coupler_bed.h"
#include "report.h"

#define EA "Fixed bed, sample A (Ch. 6.1)"
#define EB "Fixed bed, sample B (Ch. 6.1)"
#define EG "Hydraulic gradient (Figs. 6-5, 6-6)"

static const int MODELS[3] = {GRANULA_DRAG_DIFELICE_THESIS, GRANULA_DRAG_DIFELICE, GRANULA_DRAG_ERGUN_WENYU};
static const char *NAMES[3] = {"Di Felice (thesis)", "Di Felice (1994)", "Ergun / Wen-Yu"};
static const double T_MAX = 4.0, I0 = 1e-6;
/* the Poisson beds (cell porosity 0.05-0.93) approach their steady flux slowly: 40-80 s of flow
 * (docs/theory-coupling.md section 9) */
static const double T_MAX_POISSON = 120.0;

/* fluid step: 5 ms in the Darcy regime (Courant ~1e-5; convergence is set by the drag
 * relaxation time rho_f n / beta ~ 0.08 s); at higher gradients 40% of the cell crossing time at
 * the Ergun estimate of the interstitial velocity */
static double dt_fluid(const cp_bed *b, double i) {
  const double n = b->n, d = b->s3 / b->s2, h = b->L / b->nc, a = 1.75 * (1 - n) / (9.81 * d * n * n * n),
               c = 150 * (1 - n) * (1 - n) * 1e-3 / (1000 * 9.81 * d * d * n * n * n);
  const double V = (-c + sqrt(c * c + 4 * a * i)) / (2 * a), dt = 0.4 * h * n / (3 * V);
  return dt < 5e-3 ? dt : 5e-3;
}

/* With a porosity that varies from cell to cell the steady state used to depend on the fluid
 * step (22^3 lattice, thesis Di Felice: k = 0.497, 0.580, 0.735 m/s at 5e-3, 1e-3, 5e-4 s); since
 * the boundary-face and exchange-term fixes (docs/theory-coupling.md section 9) it is 0.48693 m/s
 * at all three.  Those rows stay information only (the references are for uniform beds). */
static void flow_t(const cp_bed *b, int m, int method, double sm, double i, double t_max, cp_flow *f) {
  int st = cp_bed_flow(b, MODELS[m], method, sm, i, dt_fluid(b, i), t_max, f);
  if (st) {
    fprintf(stderr, "coupler_permeameter: flow run failed (%s)\n", granula_status_name(st));
    exit(2);
  }
}
static void flow(const cp_bed *b, int m, int method, double sm, double i, cp_flow *f) {
  flow_t(b, m, method, sm, i, T_MAX, f);
}

/* the Darcy rows of one bed of uniform porosity */
static void darcy(vr_report *r, const char *exp, const cp_bed *b, const char *thesis_k, double thesis_val) {
  char o[64], th[64], rf[96], e[64], note[512];
  for (int m = 0; m < 3; m++) {
    double t0 = vr_now();
    cp_flow f;
    flow(b, m, GRANULA_POROSITY_OVERLAP, 0, I0, &f);
    const double k = f.V / I0, kref = cp_bed_k(b, MODELS[m]);
    snprintf(o, sizeof o, "%.4f m/s", k);
    snprintf(rf, sizeof rf, "%.4f (%s)", kref,
             m == 2 ? "Kozeny-Carman, d^2 = S3/S1" : m == 0 ? "Eq. 6.11, d^2 = S3/S1" : "n^-2 Eq. 6.11");
    snprintf(th, sizeof th, "%s", m == 0 ? thesis_k : "—");
    snprintf(note, sizeof note,
             "Darcy permeability V/i at i = 1e-6 (Re %.1e), cell porosity %.4f..%.4f; the reference is exact for this "
             "drag on a bed of uniform porosity (Eq. 6.6 summed over the grains, S_k = sum d^k); tolerance 1%%%s",
             1000 * sqrt(b->s3 / b->s1) * f.V / 1e-3, f.nmin, f.nmax,
             m == 0 && thesis_val > 0 ? "; the thesis's value is for its random packing (info)" : "");
    vr_row(r, exp, NAMES[m], o, th, rf, vr_relerr(e, sizeof e, k, kref), vr_now() - t0,
           fabs(k / kref - 1) <= 0.01 ? VR_PASS : VR_FAIL, note);
  }
}

int main(void) {
  setvbuf(stdout, NULL, _IOLBF, 0);
  vr_report r;
  vr_open(&r, "coupler_permeameter");
  char o[64], th[64], rf[96], e[64], note[600], path[512];
  vr_text(&r, EA,
          "Fixed spheres (no motion, no contacts), lateral periodic, pressure inlet on top and outlet at the bottom, "
          "laminar fluid solver; one DEM step per exchange and a fluid step of 5 ms in the Darcy regime (down to 40%% of "
          "the cell crossing time at high Re) until the outlet flux is steady to 1e-6. Sample A as the thesis (D = 2 mm, n = 0.64) in a 45 mm cube of 10^3 cells (thesis: 50 mm, 5 mm cells) "
          "so that a simple cubic lattice of 20^3 spheres is commensurate with the cells and the porosity is uniform; "
          "the thesis's count (10648 = 22^3 on the same lattice) is not, and shows what porosity noise at the cell "
          "scale does to k.");
  cp_bed A;
  if (cp_bed_lattice(&A, 20, 10)) return 2;
  darcy(&r, EA, &A, "0.48", 0.48);
  {
    const double kc = cp_bed_k(&A, GRANULA_DRAG_ERGUN_WENYU);
    snprintf(o, sizeof o, "%.4f m/s", kc);
    vr_row(&r, EA, "Kozeny-Carman (Eq. 6.2) at n = 0.64", o, "0.529", "—", vr_relerr(e, sizeof e, kc, 0.529), 0,
           fabs(kc / 0.529 - 1) < 0.005 ? VR_PASS : VR_FAIL, "the empirical value the thesis quotes, recomputed (0.5%)");
  }
  cp_bed A22;
  if (cp_bed_lattice(&A22, 22, 10)) return 2;
  for (int sm = 0; sm < 2; sm++) {
    double t0 = vr_now();
    cp_flow f;
    flow(&A22, 0, GRANULA_POROSITY_OVERLAP, sm ? A22.L / 10 : 0.0, I0, &f);
    const double k = f.V / I0, kref = cp_bed_k(&A22, GRANULA_DRAG_DIFELICE_THESIS);
    snprintf(o, sizeof o, "%.4f m/s", k);
    snprintf(rf, sizeof rf, "%.4f (Eq. 6.11)", kref);
    snprintf(note, sizeof note, "22^3 spheres, lattice incommensurate with the cells; cell porosity %.3f..%.3f; fluid step "
             "5e-3 s; the steady value does not depend on the step (0.48693 m/s at 5e-3, 1e-3 and 5e-4 s without "
             "smoothing; before the fixes of docs/theory-coupling.md section 9: 0.497, 0.580, 0.735); %s",
             f.nmin, f.nmax, sm ? "smoothing length one cell" : "no smoothing: the flow channels through the looser columns");
    vr_row(&r, EA, sm ? "thesis count 10648, smoothed, DF thesis" : "thesis count 10648, DF thesis", o, "0.48", rf,
           vr_relerr(e, sizeof e, k, kref), vr_now() - t0, VR_INFO, note);
  }

  cp_bed B, Bp;
  if (cp_bed_sample_b(&B, 10, 0.005, 1, 7) || cp_bed_sample_b(&Bp, 10, 0.005, 0, 7)) return 2;
  const double d32 = B.s3 / B.s2, dv = sqrt(B.s3 / B.s1);
  vr_text(&r, EB,
          "Sample B: %d spheres with D uniform by number in [1.8, 3.8] mm (number D10 = 2.0 mm, d32 = %.3f mm, sqrt(S3/S1) = "
          "%.3f mm), n = %.4f, in the thesis's 0.05 m cube of 10^3 cells of 5 mm. Uniform bed: the grains are dealt to the cells "
          "so that each cell holds the same solid volume (diameters scaled by < 2%% per cell) and each grain lies inside its "
          "cell, so the porosity is uniform and the exact permeability of each drag law follows from summing its Stokes-limit "
          "coefficient over the grains. The thesis's values use D10 = 2.0 mm: Kozeny-Carman 0.097 and Eq. 6.11 0.056 m/s; "
          "its bed (8651 grains, a mean grain volume 40%% below this PSD's) was a random packing, whose simulated k = 0.102 "
          "is the comparison for the Poisson bed (the same grains at random positions, overlap porosity).",
          B.np, 1e3 * d32, 1e3 * dv, B.n);
  darcy(&r, EB, &B, "0.102", 0.102);
  {
    double kc10 = 0.47 * 0.47 * 0.47 * 1000 * 9.81 * 4e-6 / (150 * 1e-3 * 0.53 * 0.53),
           ka10 = pow(0.47, 5.7) * 1000 * 9.81 * 4e-6 / (18 * 1e-3 * 0.53);
    snprintf(o, sizeof o, "%.4f / %.4f m/s", kc10, ka10);
    vr_row(&r, EB, "Kozeny-Carman / Eq. 6.11 at D10 = 2 mm", o, "0.097 / 0.056", "—", vr_relerr(e, sizeof e, kc10, 0.097), 0,
           fabs(kc10 / 0.097 - 1) < 0.01 && fabs(ka10 / 0.056 - 1) < 0.01 ? VR_PASS : VR_FAIL,
           "the thesis's two reference values recomputed with D10 = 2.0 mm (1%): they identify its diameter");
  }
  for (int m = 0; m < 3; m += 2)
    for (int sm = 0; sm < 2; sm++) {
      if (m == 2 && sm) continue;
      double t0 = vr_now();
      cp_flow f;
      flow_t(&Bp, m, GRANULA_POROSITY_OVERLAP, sm ? 0.005 : 0.0, I0, T_MAX_POISSON, &f);
      const double k = f.V / I0;
      snprintf(o, sizeof o, "%.4f m/s", k);
      snprintf(rf, sizeof rf, "%.4f (uniform n)", cp_bed_k(&Bp, MODELS[m]));
      snprintf(note, sizeof note, "Poisson bed (random positions, overlap porosity%s), cell porosity %.3f..%.3f, fluid step 5e-3 s, "
               "run to a steady flux (%.0f s of flow%s; the steady value no longer depends on the fluid step, docs/theory-coupling.md "
               "section 9). Before the face-weight fix of session 4 this row read 0.102 at 4 s, a transient of a flow heading "
               "for 2.03 m/s",
               sm ? ", smoothing one cell" : "", f.nmin, f.nmax, f.exchanges * f.dt_f,
               f.exchanges * f.dt_f >= T_MAX_POISSON - 1e-9 ? ", NOT steady at the cap" : "");
      snprintf(th, sizeof th, "%s", m == 0 ? "0.102" : "—");
      vr_row(&r, EB, sm ? "random bed, smoothed" : (m == 0 ? "random bed, DF thesis" : "random bed, Ergun / Wen-Yu"), o, th, rf,
             m == 0 ? vr_relerr(e, sizeof e, k, 0.102) : "—", vr_now() - t0, VR_INFO, note);
    }

  /* hydraulic gradient up to Re ~ 1000 */
  vr_text(&r, EG,
          "Imposed gradient i, measured superficial velocity V; the rows give i against Ergun (Eq. 6.3) and Trussell & "
          "Chang (Eq. 6.4) at that V, with d = D (A) or d32 (B). For the Ergun/Wen-Yu drag the exact reference is Ergun "
          "with d^2 = S3/S1 in the viscous and d32 in the inertial term (the grain sums of the Gidaspow form); it must agree "
          "within 0.5%%. The Di Felice rows are information: the thesis found its model close to Ergun at low Re and to "
          "Trussell & Chang up to Re 1000 for sample B, while for sample A (n = 0.64, outside both correlations' range "
          "0.4-0.6) they lay above the simulation at high Re.");
  FILE *csv = fopen(vr_csv_path(path, sizeof path, "coupler_permeameter"), "w");
  if (csv) fprintf(csv, "# sample model Re i_sim i_ergun i_trussell_chang  (blocks: sample A models 0 1 2, sample B models 0 1 2)\n");
  const double iA[4] = {0.01, 0.3, 3.0, 8.0}, iB[4] = {0.05, 1.0, 8.0, 40.0};
  for (int smp = 0; smp < 2; smp++) {
    const cp_bed *b = smp ? &B : &A;
    const double *ig = smp ? iB : iA, dref = smp ? d32 : 2e-3, dvv = smp ? dv : 2e-3;
    for (int m = 0; m < 3; m++) {
      for (int k = 0; k < 4; k++) {
        double gi = ig[k] * (m == 1 ? 0.5 : 1.0) * (smp == 0 && k == 3 && m != 1 ? 3.0 : 1.0);
        double t0 = vr_now();
        cp_flow f;
        flow(b, m, GRANULA_POROSITY_OVERLAP, 0, gi, &f);
        const double V = f.V, re = 1000 * dref * V / 1e-3;
        const double er = cp_ergun(b->n, V, dref, dref, 150, 1.75), tc = cp_ergun(b->n, V, dref, dref, 128.5, 1.5);
        const double exact = cp_ergun(b->n, V, dvv, dref, 150, 1.75);
        if (csv) fprintf(csv, "%d %d %.2f %.5g %.5g %.5g\n", smp, m, re, gi, er, tc);
        snprintf(o, sizeof o, "i = %.4g", gi);
        snprintf(rf, sizeof rf, "Ergun %.4g, T-C %.4g", er, tc);
        if (m == 2) {
          snprintf(note, sizeof note, "V = %.4g m/s; against the exact Ergun sum %.4g: %+.2f%% (tolerance 0.5%%)", V, exact,
                   100 * (gi / exact - 1));
        } else if (smp) { /* the thesis's diameter for sample B is D10 = 2 mm (its Kozeny-Carman 0.097) */
          const double e10 = cp_ergun(b->n, V, 2e-3, 2e-3, 150, 1.75), t10 = cp_ergun(b->n, V, 2e-3, 2e-3, 128.5, 1.5);
          snprintf(note, sizeof note,
                   "V = %.4g m/s; against Trussell-Chang %+.1f%%; with the thesis's D10 = 2 mm (Re %.0f): Ergun %.4g "
                   "(%+.1f%%), Trussell-Chang %.4g (%+.1f%%)",
                   V, 100 * (gi / tc - 1), 1000 * 2e-3 * V / 1e-3, e10, 100 * (gi / e10 - 1), t10, 100 * (gi / t10 - 1));
        } else {
          snprintf(note, sizeof note, "V = %.4g m/s; against Trussell-Chang %+.1f%%", V, 100 * (gi / tc - 1));
        }
        char q[96];
        snprintf(q, sizeof q, "%s %s, Re %.0f", smp ? "B" : "A", NAMES[m], re);
        vr_row(&r, EG, q, o, "—", rf, vr_relerr(e, sizeof e, gi, er), vr_now() - t0,
               m == 2 ? (fabs(gi / exact - 1) <= 0.005 ? VR_PASS : VR_FAIL) : VR_INFO, note);
        fflush(stdout);
      }
      if (csv) fprintf(csv, "\n\n");
    }
  }
  if (csv) fclose(csv);
  vr_plot(&r, EG, "coupler_permeameter",
          "Hydraulic gradient over Ergun's (Eq. 6.3) at the simulated velocity against Re, samples A and B, three drag "
          "models; Trussell & Chang (Eq. 6.4) over Ergun as the line");
  cp_bed_free(&A), cp_bed_free(&A22), cp_bed_free(&B), cp_bed_free(&Bp);
  return vr_close(&r);
}
