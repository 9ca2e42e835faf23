/* Grid checkpoint: save and load the complete state of a fluid grid through
 * the host's callbacks (docs/restart.md).
 *
 * What the next PISO step reads from the previous one: the face velocities
 * (the momentum predictor's old value and initial guess, the convecting
 * flux), the pressure (the pressure solver's initial guess), the porosity
 * of the next step and of the last completed one (dn/dt), the sources and
 * exchange coefficient, k and epsilon; everything else (momentum
 * coefficients, HbyA, fluxes, multigrid levels, nu_t) is rebuilt from these
 * at the start of a step.  Padded arrays are stored whole (ghost layers
 * included), so the restarted state is the saved one bit for bit.
 *
 * Chunks (all in the grid kind, format 1.0):
 *   GGEO  n[3] (i64), lo[3], hi[3]                        must come first
 *   GPAR  rho, mu, gravity[3], dt, turbulence (u32), bc type[6] (u32),
 *         bc value[6][3], PISO correctors, p maxiter, m maxiter, convection
 *         (u32 each), p rtol, m rtol, Courant limit
 *   GSTA  time, step (i64), last pressure iterations, last momentum sweeps
 *         (u32), last pressure residual, last divergence, boundary flux[6]
 *   GFLD  field code (u32), count (u64), count doubles   one per field
 */
#include "grid_internal.h"

#include "../core/stream.h"

#include <string.h>

#define TAG_GEO GRANULA__TAG('G', 'G', 'E', 'O')
#define TAG_PAR GRANULA__TAG('G', 'P', 'A', 'R')
#define TAG_STA GRANULA__TAG('G', 'S', 'T', 'A')
#define TAG_FLD GRANULA__TAG('G', 'F', 'L', 'D')

/* field codes of GFLD chunks */
enum { F_U0 = 1, F_U1, F_U2, F_P, F_POR, F_PORO, F_SRC0, F_SRC1, F_SRC2, F_BETA, F_K, F_EPS, F_COUNT };
static const char *field_name[F_COUNT] = {"?",      "u_x",   "u_y",   "u_z",   "pressure", "porosity", "old porosity",
                                          "src_x",  "src_y", "src_z", "exchange", "k",     "epsilon"};

#define PAR_BYTES (6 * 8 + 4 + 6 * 4 + 18 * 8 + 4 * 4 + 3 * 8)
#define STA_BYTES (8 + 8 + 4 + 4 + 8 + 8 + 6 * 8)

static double **field_ptr(granula_grid *g, int code) {
  switch (code) {
  case F_U0: return &g->u[0];
  case F_U1: return &g->u[1];
  case F_U2: return &g->u[2];
  case F_P: return &g->p;
  case F_POR: return &g->por;
  case F_PORO: return &g->poro;
  case F_SRC0: return &g->src[0];
  case F_SRC1: return &g->src[1];
  case F_SRC2: return &g->src[2];
  case F_BETA: return &g->beta;
  case F_K: return &g->k;
  default: return &g->eps;
  }
}

/* ------------------------------------------------------------ save */

static int grid_write(const granula_grid *gc, granula__wstream *w) {
  granula_grid *g = (granula_grid *)gc; /* field_ptr is shared with load; nothing is written */
  granula__w_begin(w, TAG_GEO, 72);
  for (int d = 0; d < 3; d++) granula__w_i64(w, g->n[d]);
  granula__w_f64s(w, g->lo, 3);
  granula__w_f64s(w, g->hi, 3);
  granula__w_end(w);

  granula__w_begin(w, TAG_PAR, PAR_BYTES);
  granula__w_f64(w, g->rho);
  granula__w_f64(w, g->mu);
  granula__w_f64s(w, g->grav, 3);
  granula__w_f64(w, g->dt);
  granula__w_u32(w, (uint32_t)g->turb);
  for (int f = 0; f < 6; f++) granula__w_u32(w, (uint32_t)g->bc[f]);
  for (int f = 0; f < 6; f++) granula__w_f64s(w, g->bcv[f], 3);
  granula__w_u32(w, (uint32_t)g->piso_corr);
  granula__w_u32(w, (uint32_t)g->p_maxit);
  granula__w_u32(w, (uint32_t)g->m_maxit);
  granula__w_u32(w, (uint32_t)g->conv);
  granula__w_f64(w, g->p_rtol);
  granula__w_f64(w, g->m_rtol);
  granula__w_f64(w, g->cmax);
  granula__w_end(w);

  granula__w_begin(w, TAG_STA, STA_BYTES);
  granula__w_f64(w, g->time);
  granula__w_i64(w, g->step);
  granula__w_u32(w, (uint32_t)g->last_piters);
  granula__w_u32(w, (uint32_t)g->last_miters);
  granula__w_f64(w, g->last_pres);
  granula__w_f64(w, g->last_div);
  granula__w_f64s(w, g->bflux, 6);
  granula__w_end(w);

  int nf = g->turb == GRANULA_TURB_K_EPSILON ? F_EPS : F_BETA;
  for (int code = 1; code <= nf; code++) {
    granula__w_begin(w, TAG_FLD, 12 + 8 * (uint64_t)g->ntot);
    granula__w_u32(w, (uint32_t)code);
    granula__w_u64(w, (uint64_t)g->ntot);
    granula__w_f64s(w, *field_ptr(g, code), g->ntot);
    granula__w_end(w);
  }
  return w->status;
}

int granula_grid_save(const granula_grid *g, granula_write_fn write, void *user) {
  if (!g) return GRANULA_E_INVALID;
  if (!write) return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_save: write is NULL");
  granula__wstream *w = granula__malloc(g->ctx, sizeof *w);
  if (!w) return granula__error(g->ctx, GRANULA_E_NOMEM, "granula_grid_save: out of memory (stream buffers)");
  int st = granula__wstream_open(w, g->ctx, "granula_grid_save", GRANULA__CKPT_GRID, write, user);
  if (!st) st = grid_write(g, w);
  if (!st) st = granula__wstream_finish(w);
  granula__wstream_abort(w);
  granula__free(g->ctx, w);
  return st;
}

/* ------------------------------------------------------------ load */

#define NEXTRA 5 /* nut, ko, epso, mue, wk: needed when a laminar grid loads k-epsilon */

typedef struct {
  double rho, mu, grav[3], dt;
  int turb, bc[6];
  double bcv[6][3];
  int piso_corr, p_maxit, m_maxit, conv;
  double p_rtol, m_rtol, cmax;
  double time;
  int64_t step;
  int last_piters, last_miters;
  double last_pres, last_div, bflux[6];
  int have_geo, have_par, have_sta;
  double *f[F_COUNT];
  double *extra[NEXTRA];
} gload;

static void gload_free(granula_ctx *ctx, gload *L) {
  for (int i = 0; i < F_COUNT; i++) granula__free(ctx, L->f[i]);
  for (int i = 0; i < NEXTRA; i++) granula__free(ctx, L->extra[i]);
}

static int read_geo(granula__rstream *r, const granula_grid *g, uint64_t len) {
  if (len < 72) return granula__r_fail(r, "payload of %llu bytes (expected >= 72)", (unsigned long long)len);
  int64_t n[3];
  double lo[3], hi[3];
  granula__r_i64s(r, n, 3);
  granula__r_f64s(r, lo, 3);
  granula__r_f64s(r, hi, 3);
  if (r->status) return r->status;
  for (int d = 0; d < 3; d++)
    if (n[d] != g->n[d])
      return granula__r_fail(r, "the checkpoint is of a %lld x %lld x %lld grid, the target has %lld x %lld x %lld cells",
                             (long long)n[0], (long long)n[1], (long long)n[2], (long long)g->n[0], (long long)g->n[1],
                             (long long)g->n[2]);
  for (int d = 0; d < 3; d++)
    if (memcmp(&lo[d], &g->lo[d], sizeof(double)) || memcmp(&hi[d], &g->hi[d], sizeof(double)))
      return granula__r_fail(r, "axis %d of the checkpoint spans [%.17g, %.17g], the target's [%.17g, %.17g]", d, lo[d], hi[d],
                             g->lo[d], g->hi[d]);
  return GRANULA_OK;
}

static int finite_pos(double v) { return isfinite(v) && v > 0.0; }

static int read_par(granula__rstream *r, gload *L, uint64_t len) {
  if (len < PAR_BYTES) return granula__r_fail(r, "payload of %llu bytes (expected >= %d)", (unsigned long long)len, PAR_BYTES);
  granula__r_f64(r, &L->rho);
  granula__r_f64(r, &L->mu);
  granula__r_f64s(r, L->grav, 3);
  granula__r_f64(r, &L->dt);
  granula__r_int(r, &L->turb, GRANULA_TURB_LAMINAR, GRANULA_TURB_K_EPSILON, "turbulence model");
  for (int f = 0; f < 6; f++) granula__r_int(r, &L->bc[f], GRANULA_BC_NOSLIP, GRANULA_BC_OUTFLOW, "boundary type");
  for (int f = 0; f < 6; f++) granula__r_f64s(r, L->bcv[f], 3);
  granula__r_int(r, &L->piso_corr, 2, 20, "PISO correctors");
  granula__r_int(r, &L->p_maxit, 1, 10000, "pressure max iterations");
  granula__r_int(r, &L->m_maxit, 1, 100000, "momentum max sweeps");
  granula__r_int(r, &L->conv, GRANULA_CONV_UPWIND, GRANULA_CONV_VAN_LEER, "convection scheme");
  granula__r_f64(r, &L->p_rtol);
  granula__r_f64(r, &L->m_rtol);
  granula__r_f64(r, &L->cmax);
  if (r->status) return r->status;
  if (!finite_pos(L->rho) || !finite_pos(L->mu))
    return granula__r_fail(r, "fluid density %g or viscosity %g is not finite and > 0", L->rho, L->mu);
  for (int d = 0; d < 3; d++)
    if (!isfinite(L->grav[d])) return granula__r_fail(r, "gravity[%d] = %g is not finite", d, L->grav[d]);
  if (!isfinite(L->dt) || L->dt < 0.0) return granula__r_fail(r, "time step %g is not finite and >= 0", L->dt);
  for (int f = 0; f < 6; f++)
    for (int d = 0; d < 3; d++)
      if (!isfinite(L->bcv[f][d])) return granula__r_fail(r, "boundary value [%d][%d] = %g is not finite", f, d, L->bcv[f][d]);
  if (!(L->p_rtol >= 1e-14 && L->p_rtol <= 1e-2)) return granula__r_fail(r, "pressure rtol %g not in [1e-14, 1e-2]", L->p_rtol);
  if (!(L->m_rtol >= 1e-14 && L->m_rtol <= 1e-1)) return granula__r_fail(r, "momentum rtol %g not in [1e-14, 0.1]", L->m_rtol);
  if (!(L->cmax > 0.0 && L->cmax <= 10.0)) return granula__r_fail(r, "Courant limit %g not in (0, 10]", L->cmax);
  L->have_par = 1;
  return GRANULA_OK;
}

static int read_sta(granula__rstream *r, gload *L, uint64_t len) {
  if (len < STA_BYTES) return granula__r_fail(r, "payload of %llu bytes (expected >= %d)", (unsigned long long)len, STA_BYTES);
  granula__r_f64(r, &L->time);
  granula__r_i64(r, &L->step);
  granula__r_int(r, &L->last_piters, 0, INT32_MAX, "pressure iterations");
  granula__r_int(r, &L->last_miters, 0, INT32_MAX, "momentum sweeps");
  granula__r_f64(r, &L->last_pres);
  granula__r_f64(r, &L->last_div);
  granula__r_f64s(r, L->bflux, 6);
  if (r->status) return r->status;
  if (!isfinite(L->time) || L->step < 0)
    return granula__r_fail(r, "time %g or step %lld is invalid", L->time, (long long)L->step);
  L->have_sta = 1;
  return GRANULA_OK;
}

static int read_fld(granula__rstream *r, const granula_grid *g, gload *L, uint64_t len) {
  uint32_t code;
  uint64_t count;
  if (granula__r_u32(r, &code) || granula__r_u64(r, &count)) return r->status;
  if (code == 0 || code >= F_COUNT) return GRANULA_OK; /* a field of a newer minor version: skipped */
  if (L->f[code]) return granula__r_fail(r, "field %s appears twice", field_name[code]);
  if (count != g->ntot)
    return granula__r_fail(r, "field %s has %llu values, the grid %zu (padded)", field_name[code], (unsigned long long)count,
                           g->ntot);
  if (len < 12 + 8 * count)
    return granula__r_fail(r, "payload of %llu bytes is too short for %llu values", (unsigned long long)len,
                           (unsigned long long)count);
  double *a = granula__malloc(g->ctx, g->ntot * sizeof(double));
  if (!a) {
    r->status = granula__error(g->ctx, GRANULA_E_NOMEM, "%s: out of memory (field %s)", r->fn, field_name[code]);
    return r->status;
  }
  L->f[code] = a;
  if (granula__r_f64s(r, a, g->ntot)) return r->status;
  for (size_t c = 0; c < g->ntot; c++)
    if (!isfinite(a[c])) return granula__r_fail(r, "field %s value %zu is %g (not finite)", field_name[code], c, a[c]);
  /* ranges on interior cells (the setters' rules) */
  for (int64_t k = 1; k <= g->n[2]; k++)
    for (int64_t j = 1; j <= g->n[1]; j++)
      for (int64_t i = 1; i <= g->n[0]; i++) {
        int64_t c = grid_idx(g, i, j, k);
        double v = a[c];
        int bad = (code == F_POR || code == F_PORO) ? !(v > 0.0 && v <= 1.0)
                  : (code == F_BETA || code == F_K) ? v < 0.0
                  : code == F_EPS ? !(v > 0.0)
                                  : 0;
        if (bad)
          return granula__r_fail(r, "field %s of cell (%lld, %lld, %lld) is %g (out of range)", field_name[code],
                                 (long long)i - 1, (long long)j - 1, (long long)k - 1, v);
      }
  return GRANULA_OK;
}

/* One chunk; *handled = 0 for a tag that is not a grid chunk (the caller
 * skips it).  GGEO must come before the other grid chunks. */
static int grid_chunk(granula__rstream *r, const granula_grid *g, gload *L, uint32_t tag, uint64_t len, int *handled) {
  *handled = tag == TAG_GEO || tag == TAG_PAR || tag == TAG_STA || tag == TAG_FLD;
  if (!*handled) return GRANULA_OK;
  if (!L->have_geo && tag != TAG_GEO) return granula__r_fail(r, "the first grid chunk must be GGEO");
  switch (tag) {
  case TAG_GEO:
    if (L->have_geo) return granula__r_fail(r, "appears twice");
    if (read_geo(r, g, len)) return r->status;
    L->have_geo = 1;
    break;
  case TAG_PAR:
    if (L->have_par) return granula__r_fail(r, "appears twice");
    return read_par(r, L, len);
  case TAG_STA:
    if (L->have_sta) return granula__r_fail(r, "appears twice");
    return read_sta(r, L, len);
  default: return read_fld(r, g, L, len);
  }
  return GRANULA_OK;
}

/* After the END chunk: everything present, work fields allocated. */
static int grid_finish(granula__rstream *r, const granula_grid *g, gload *L) {
  if (!L->have_geo || !L->have_par || !L->have_sta)
    return granula__r_fail(r, "the checkpoint lacks its %s chunk", !L->have_geo ? "GGEO" : !L->have_par ? "GPAR" : "GSTA");
  int nf = L->turb == GRANULA_TURB_K_EPSILON ? F_EPS : F_BETA;
  for (int code = 1; code <= nf; code++)
    if (!L->f[code]) return granula__r_fail(r, "the checkpoint lacks field %s", field_name[code]);
  if (L->turb == GRANULA_TURB_K_EPSILON && g->turb != GRANULA_TURB_K_EPSILON)
    for (int i = 0; i < NEXTRA; i++)
      if (!(L->extra[i] = granula__calloc(g->ctx, g->ntot, sizeof(double)))) {
        r->status = granula__error(g->ctx, GRANULA_E_NOMEM, "%s: out of memory (k-epsilon work fields)", r->fn);
        return r->status;
      }
  return GRANULA_OK;
}

static int grid_read(granula__rstream *r, const granula_grid *g, gload *L) {
  for (;;) {
    uint32_t tag;
    uint64_t len;
    int handled;
    if (granula__r_next(r, &tag, &len)) return r->status;
    if (tag == 0) break;
    if (!L->have_geo && tag != TAG_GEO) return granula__r_fail(r, "the first chunk must be GGEO");
    /* unknown chunk of this major version: skipped by r_end */
    if (grid_chunk(r, g, L, tag, len, &handled) || granula__r_end(r)) return r->status;
  }
  return grid_finish(r, g, L);
}

/* Replace g's state by L's (cannot fail).  The replaced arrays go to L and
 * are freed with it. */
static void grid_commit(granula_grid *g, gload *L) {
  int nf = L->turb == GRANULA_TURB_K_EPSILON ? F_EPS : F_BETA;
  if (g->turb == GRANULA_TURB_K_EPSILON && L->turb != GRANULA_TURB_K_EPSILON) granula__keps_free(g);
  if (L->turb == GRANULA_TURB_K_EPSILON && g->turb != GRANULA_TURB_K_EPSILON) {
    double **x[NEXTRA] = {&g->nut, &g->ko, &g->epso, &g->mue, &g->wk};
    for (int i = 0; i < NEXTRA; i++) {
      *x[i] = L->extra[i];
      L->extra[i] = NULL;
    }
    g->k = g->eps = NULL; /* taken from L below */
  }
  for (int code = 1; code <= nf; code++) {
    double **p = field_ptr(g, code), *old = *p;
    *p = L->f[code];
    L->f[code] = old;
  }
  g->rho = L->rho;
  g->mu = L->mu;
  memcpy(g->grav, L->grav, sizeof g->grav);
  g->dt = L->dt;
  g->turb = L->turb;
  memcpy(g->bc, L->bc, sizeof g->bc);
  memcpy(g->bcv, L->bcv, sizeof g->bcv);
  for (int d = 0; d < 3; d++) g->periodic[d] = g->bc[2 * d] == GRANULA_BC_PERIODIC && g->bc[2 * d + 1] == GRANULA_BC_PERIODIC;
  g->piso_corr = L->piso_corr;
  g->p_maxit = L->p_maxit;
  g->m_maxit = L->m_maxit;
  g->conv = L->conv;
  g->p_rtol = L->p_rtol;
  g->m_rtol = L->m_rtol;
  g->cmax = L->cmax;
  g->time = L->time;
  g->step = L->step;
  g->last_piters = L->last_piters;
  g->last_miters = L->last_miters;
  g->last_pres = L->last_pres;
  g->last_div = L->last_div;
  memcpy(g->bflux, L->bflux, sizeof g->bflux);
  if (g->turb == GRANULA_TURB_K_EPSILON) granula__keps_viscosity(g); /* nu_t of the loaded k, epsilon */
}

int granula_grid_load(granula_grid *g, granula_read_fn read, void *user) {
  if (!g) return GRANULA_E_INVALID;
  if (!read) return granula__error(g->ctx, GRANULA_E_INVALID, "granula_grid_load: read is NULL");
  if (g->users > 0)
    return granula__error(g->ctx, GRANULA_E_STATE, "granula_grid_load: a coupler uses this grid; load before creating it");
  granula__rstream *r = granula__malloc(g->ctx, sizeof *r);
  if (!r) return granula__error(g->ctx, GRANULA_E_NOMEM, "granula_grid_load: out of memory (stream buffers)");
  gload L;
  memset(&L, 0, sizeof L);
  int st = granula__rstream_open(r, g->ctx, "granula_grid_load", GRANULA__CKPT_GRID, read, user);
  if (!st) st = grid_read(r, g, &L);
  granula__rstream_close(r);
  granula__free(g->ctx, r);
  if (!st) grid_commit(g, &L);
  gload_free(g->ctx, &L);
  return st;
}

int granula_grid_save_file(const granula_grid *g, const char *path) {
  if (!g) return GRANULA_E_INVALID;
  granula__file f;
  int st = granula__file_open(&f, g->ctx, "granula_grid_save_file", path, 1);
  if (st) return st;
  st = granula_grid_save(g, granula__file_write, &f);
  return granula__file_close(&f, "granula_grid_save_file", st);
}

int granula_grid_load_file(granula_grid *g, const char *path) {
  if (!g) return GRANULA_E_INVALID;
  granula__file f;
  int st = granula__file_open(&f, g->ctx, "granula_grid_load_file", path, 0);
  if (st) return st;
  st = granula_grid_load(g, granula__file_read, &f);
  return granula__file_close(&f, "granula_grid_load_file", st);
}

/* ---- the loader in pieces (src/core/stream.h), for the coupler checkpoint ---- */

struct granula__grid_loader {
  granula_grid *g;
  gload L;
};

int granula__grid_ckpt_write(const granula_grid *g, granula__wstream *w) { return grid_write(g, w); }

int granula__grid_loader_new(granula_grid *g, granula__grid_loader **out) {
  *out = granula__calloc(g->ctx, 1, sizeof **out);
  if (!*out) return granula__error(g->ctx, GRANULA_E_NOMEM, "granula_grid_load: out of memory (loader)");
  (*out)->g = g;
  return GRANULA_OK;
}

int granula__grid_loader_chunk(granula__grid_loader *G, granula__rstream *r, uint32_t tag, uint64_t len, int *handled) {
  return grid_chunk(r, G->g, &G->L, tag, len, handled);
}

int granula__grid_loader_finish(granula__grid_loader *G, granula__rstream *r) { return grid_finish(r, G->g, &G->L); }

void granula__grid_loader_commit(granula__grid_loader *G) { grid_commit(G->g, &G->L); }

void granula__grid_loader_free(granula__grid_loader *G) {
  if (!G) return;
  granula_ctx *ctx = G->g->ctx;
  gload_free(ctx, &G->L);
  granula__free(ctx, G);
}
