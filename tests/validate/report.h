/* The rows of docs/validation.md.
 *
 * Every `make validate` program reports what it measured through these
 * helpers; tests/validate/report.sh turns the rows (and the plots) into
 * docs/validation.md.  Files go under $GRANULA_VALIDATE_OUT (the Makefile
 * sets build/validate/out; "." when unset):
 *
 *   <out>/<prog>.tsv   one line per row, tab separated:
 *       R  experiment  quantity  ours  thesis  reference  error  wall_s  status  note
 *       P  experiment  png-path  caption          (a plot to show)
 *       T  experiment  text                       (a paragraph: reductions, reasons)
 *   <out>/<name>.csv   data for plots (vr_csv_path builds the path)
 *
 * Plots: a gnuplot script tests/validate/plots/<name>.gp reads
 * $GRANULA_VALIDATE_OUT/<name>.csv (gnuplot variable `out`) and writes the
 * PNG named by the gnuplot variable `png`; report.sh runs it with
 * png = docs/validation/<name>.png and the program announces it with
 * vr_plot(exp, "<name>", caption).
 *
 * status: VR_PASS, VR_FAIL (outside the stated tolerance) or VR_INFO (no
 * pass/fail criterion; reported for comparison).  A program's exit status
 * is non-zero when one of its rows is VR_FAIL (vr_close returns it).
 */
#ifndef GRANULA_VALIDATE_REPORT_H
#define GRANULA_VALIDATE_REPORT_H

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

enum { VR_PASS = 0, VR_FAIL = 1, VR_INFO = 2 };

typedef struct {
  FILE *f;
  int fails;
  char prog[128];
} vr_report;

static inline const char *vr_outdir(void) {
  const char *d = getenv("GRANULA_VALIDATE_OUT");
  return d && *d ? d : ".";
}

/* path of an output file in the validation directory */
static inline const char *vr_csv_path(char *buf, size_t n, const char *name) {
  snprintf(buf, n, "%s/%s.csv", vr_outdir(), name);
  return buf;
}

static inline double vr_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Opens (truncates) <out>/<prog>.tsv; on failure rows go nowhere but are
 * still counted, so a run without a writable directory still fails/passes. */
static inline void vr_open(vr_report *r, const char *prog) {
  char p[512];
  snprintf(p, sizeof p, "%s/%s.tsv", vr_outdir(), prog);
  r->f = fopen(p, "w");
  r->fails = 0;
  snprintf(r->prog, sizeof r->prog, "%s", prog);
  if (!r->f) fprintf(stderr, "report: cannot write %s (rows are printed only)\n", p);
}

static inline void vr_clean(char *s) {
  for (; *s; s++)
    if (*s == '\t' || *s == '\n') *s = ' ';
}

/* One row.  ours/thesis/reference/error are preformatted strings so that a
 * row can say "0.180 ρ_f g H" or "≈ 45° + φ/2"; use "—" for none. */
static inline void vr_row(vr_report *r, const char *exp, const char *quantity, const char *ours,
                          const char *thesis, const char *reference, const char *error, double wall_s,
                          int status, const char *note) {
  const char *fields[8] = {exp, quantity, ours, thesis, reference, error, NULL, note ? note : ""};
  char w[32], buf[8][512];
  snprintf(w, sizeof w, "%.1f", wall_s);
  fields[6] = w;
  for (int i = 0; i < 8; i++) {
    snprintf(buf[i], sizeof buf[i], "%s", fields[i] ? fields[i] : "—");
    vr_clean(buf[i]);
  }
  static const char *st[3] = {"pass", "FAIL", "info"};
  if (status == VR_FAIL) r->fails++;
  printf("%-22s %-34s ours %-14s thesis %-12s ref %-12s err %-10s %s\n", buf[0], buf[1], buf[2], buf[3],
         buf[4], buf[5], st[status]);
  if (r->f)
    fprintf(r->f, "R\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n", buf[0], buf[1], buf[2], buf[3], buf[4], buf[5],
            buf[6], st[status], buf[7]);
}

/* A paragraph of explanation under the experiment's heading. */
static inline void vr_text(vr_report *r, const char *exp, const char *fmt, ...) {
  char b[4096], e[256];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(b, sizeof b, fmt, ap);
  va_end(ap);
  snprintf(e, sizeof e, "%s", exp);
  vr_clean(b);
  vr_clean(e);
  if (r->f) fprintf(r->f, "T\t%s\t%s\n", e, b);
}

/* A plot made by tests/validate/plots/<name>.gp from <out>/<name>.csv. */
static inline void vr_plot(vr_report *r, const char *exp, const char *name, const char *caption) {
  char e[256], c[1024];
  snprintf(e, sizeof e, "%s", exp);
  snprintf(c, sizeof c, "%s", caption);
  vr_clean(e);
  vr_clean(c);
  if (r->f) fprintf(r->f, "P\t%s\t%s\t%s\n", e, name, c);
}

/* relative error as a string ("1.2%"), or "—" when the reference is 0 */
static inline const char *vr_relerr(char *buf, size_t n, double ours, double ref) {
  if (ref == 0) snprintf(buf, n, "—");
  else snprintf(buf, n, "%+.1f%%", 100.0 * (ours - ref) / ref);
  return buf;
}

static inline int vr_close(vr_report *r) {
  if (r->f) fclose(r->f);
  r->f = NULL;
  if (r->fails) printf("%s: %d row(s) outside tolerance\n", r->prog, r->fails);
  return r->fails ? 1 : 0;
}

#endif
