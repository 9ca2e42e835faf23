/* Materials, mixing rules and the pair tables precomputed at commit.
 *
 * Mixing rules for a pair of materials a, b (docs/dem-implementation.md):
 *   K_n, K_s, rolling beta: harmonic mean 2 k_a k_b / (k_a + k_b)  (two
 *        springs of stiffness 2k in series; equals k for like materials, so
 *        the thesis's K_n is the contact stiffness of two like grains);
 *   friction mu, rolling eta: the smaller value (the weaker surface decides);
 *   damping fractions zeta_n, zeta_t: arithmetic mean;
 *   Hertz-Mindlin: E* = 1 / ((1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b),
 *        G* = 1 / (2(2 - nu_a)(1 + nu_a)/E_a + 2(2 - nu_b)(1 + nu_b)/E_b)
 *        (Di Renzo & Di Maio 2004).
 * granula_particles_set_pair overrides the mixed value (for YOUNG it sets
 * E* and scales G* by the same factor). */
#include "particles_internal.h"

#include <math.h>
#include <string.h>

void granula__material_defaults(gr_material *m) {
  memset(m, 0, sizeof *m);
  m->v[GRANULA_MAT_DENSITY] = 2650.0;       /* quartz sand (Zhao thesis Table 4-1) */
  m->v[GRANULA_MAT_KN] = 3e7;               /* Table 4-1 */
  m->v[GRANULA_MAT_KS] = 2.7e7;             /* Table 4-1 */
  m->v[GRANULA_MAT_FRICTION] = 0.57735026918962573; /* tan 30 deg, Table 4-1 */
  m->v[GRANULA_MAT_ROLLING_BETA] = 0.0;     /* rolling resistance off */
  m->v[GRANULA_MAT_ROLLING_ETA] = 0.0;
  m->v[GRANULA_MAT_DAMPING_NORMAL] = 0.0;
  m->v[GRANULA_MAT_DAMPING_TANGENTIAL] = 0.0;
  m->v[GRANULA_MAT_YOUNG] = 7e10;           /* quartz */
  m->v[GRANULA_MAT_POISSON] = 0.25;
  m->v[GRANULA_MAT_CG_FACTOR] = 1.0;
}

const char *granula__material_key_name(int key) {
  static const char *names[GR_NKEYS + 1] = {"?",         "DENSITY",      "KN",       "KS",
                                            "FRICTION",  "ROLLING_BETA", "ROLLING_ETA",
                                            "DAMPING_NORMAL", "DAMPING_TANGENTIAL", "YOUNG",
                                            "POISSON",   "CG_FACTOR"};
  return key >= 1 && key <= GR_NKEYS ? names[key] : "?";
}

int granula__material_key_ok(int key) { return key >= 1 && key <= GR_NKEYS; }

int granula__material_value_ok(int key, double x) {
  if (!isfinite(x)) return 0;
  switch (key) {
    case GRANULA_MAT_DENSITY:
    case GRANULA_MAT_KN:
    case GRANULA_MAT_YOUNG: return x > 0;
    case GRANULA_MAT_KS:
    case GRANULA_MAT_FRICTION:
    case GRANULA_MAT_ROLLING_BETA:
    case GRANULA_MAT_ROLLING_ETA: return x >= 0;
    case GRANULA_MAT_DAMPING_NORMAL:
    case GRANULA_MAT_DAMPING_TANGENTIAL: return x >= 0 && x < 1;
    case GRANULA_MAT_POISSON: return x > -1 && x < 0.5;
    case GRANULA_MAT_CG_FACTOR: return x >= 1;
    default: return 0;
  }
}

int granula_particles_add_material(granula_particles *ps, int *mat) {
  if (!ps) return GRANULA_E_INVALID;
  if (!mat) return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_add_material: mat is NULL");
  if (ps->nmat >= 1024)
    return granula__error(ps->ctx, GRANULA_E_INVALID, "granula_particles_add_material: at most 1024 materials");
  int64_t cap = ps->cap_mat;
  if (granula__grow(ps->ctx, (void **)&ps->mat, &cap, ps->nmat + 1, sizeof(gr_material)))
    return granula__error(ps->ctx, GRANULA_E_NOMEM, "granula_particles_add_material: out of memory");
  ps->cap_mat = (int)cap;
  granula__material_defaults(&ps->mat[ps->nmat]);
  *mat = ps->nmat++;
  ps->committed = 0;
  return GRANULA_OK;
}

int granula_particles_set_material(granula_particles *ps, int mat, int key, double value) {
  static const char *fn = "granula_particles_set_material";
  if (!ps) return GRANULA_E_INVALID;
  if (mat < 0 || mat >= ps->nmat)
    return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: material %d does not exist (have %d)", fn, mat, ps->nmat);
  if (!granula__material_key_ok(key)) return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: unknown key %d", fn, key);
  if (!granula__material_value_ok(key, value))
    return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: %s = %g is out of range", fn, granula__material_key_name(key), value);
  ps->mat[mat].v[key] = value;
  ps->committed = 0;
  ps->forces_valid = 0;
  return GRANULA_OK;
}

int granula_particles_get_material(const granula_particles *ps, int mat, int key, double *value) {
  static const char *fn = "granula_particles_get_material";
  if (!ps) return GRANULA_E_INVALID;
  if (!value) return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: value is NULL", fn);
  if (mat < 0 || mat >= ps->nmat)
    return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: material %d does not exist (have %d)", fn, mat, ps->nmat);
  if (!granula__material_key_ok(key)) return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: unknown key %d", fn, key);
  *value = ps->mat[mat].v[key];
  return GRANULA_OK;
}

int granula_particles_set_pair(granula_particles *ps, int a, int b, int key, double value) {
  static const char *fn = "granula_particles_set_pair";
  if (!ps) return GRANULA_E_INVALID;
  if (a < 0 || a >= ps->nmat || b < 0 || b >= ps->nmat)
    return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: material pair (%d, %d) does not exist (have %d)", fn, a, b, ps->nmat);
  if (!granula__material_key_ok(key)) return granula__error(ps->ctx, GRANULA_E_NOTFOUND, "%s: unknown key %d", fn, key);
  if (key == GRANULA_MAT_DENSITY || key == GRANULA_MAT_POISSON || key == GRANULA_MAT_CG_FACTOR)
    return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: %s is a particle property, not a pair property", fn,
                          granula__material_key_name(key));
  if (!granula__material_value_ok(key, value))
    return granula__error(ps->ctx, GRANULA_E_INVALID, "%s: %s = %g is out of range", fn, granula__material_key_name(key), value);
  if (a > b) {
    int t = a;
    a = b;
    b = t;
  }
  for (int i = 0; i < ps->nover; i++)
    if (ps->over[i].a == a && ps->over[i].b == b && ps->over[i].key == key) {
      ps->over[i].value = value;
      ps->committed = 0;
      ps->forces_valid = 0;
      return GRANULA_OK;
    }
  int64_t cap = ps->cap_over;
  if (granula__grow(ps->ctx, (void **)&ps->over, &cap, ps->nover + 1, sizeof(gr_pair_override)))
    return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory", fn);
  ps->cap_over = (int)cap;
  ps->over[ps->nover++] = (gr_pair_override){a, b, key, value};
  ps->committed = 0;
  ps->forces_valid = 0;
  return GRANULA_OK;
}

static double harmonic(double a, double b) { return a + b > 0 ? 2.0 * a * b / (a + b) : 0.0; }

/* Build the nmat x nmat pair table (allocates; on failure nothing changes). */
int granula__pair_tables(granula_particles *ps, const char *fn) {
  int nm = ps->nmat;
  size_t bytes = (size_t)nm * (size_t)nm * sizeof(gr_pair);
  gr_pair *t = granula__malloc(ps->ctx, bytes ? bytes : sizeof(gr_pair));
  if (!t) return granula__error(ps->ctx, GRANULA_E_NOMEM, "%s: out of memory for the material pair table", fn);
  for (int a = 0; a < nm; a++)
    for (int b = 0; b < nm; b++) {
      const double *ma = ps->mat[a].v, *mb = ps->mat[b].v;
      double v[GR_NKEYS + 1];
      memset(v, 0, sizeof v);
      v[GRANULA_MAT_KN] = harmonic(ma[GRANULA_MAT_KN], mb[GRANULA_MAT_KN]);
      v[GRANULA_MAT_KS] = harmonic(ma[GRANULA_MAT_KS], mb[GRANULA_MAT_KS]);
      v[GRANULA_MAT_ROLLING_BETA] = harmonic(ma[GRANULA_MAT_ROLLING_BETA], mb[GRANULA_MAT_ROLLING_BETA]);
      v[GRANULA_MAT_FRICTION] = fmin(ma[GRANULA_MAT_FRICTION], mb[GRANULA_MAT_FRICTION]);
      v[GRANULA_MAT_ROLLING_ETA] = fmin(ma[GRANULA_MAT_ROLLING_ETA], mb[GRANULA_MAT_ROLLING_ETA]);
      v[GRANULA_MAT_DAMPING_NORMAL] = 0.5 * (ma[GRANULA_MAT_DAMPING_NORMAL] + mb[GRANULA_MAT_DAMPING_NORMAL]);
      v[GRANULA_MAT_DAMPING_TANGENTIAL] = 0.5 * (ma[GRANULA_MAT_DAMPING_TANGENTIAL] + mb[GRANULA_MAT_DAMPING_TANGENTIAL]);
      double Ea = ma[GRANULA_MAT_YOUNG], Eb = mb[GRANULA_MAT_YOUNG];
      double na = ma[GRANULA_MAT_POISSON], nb = mb[GRANULA_MAT_POISSON];
      /* Di Renzo & Di Maio (2004): effective Young's and shear moduli */
      double estar = 1.0 / ((1 - na * na) / Ea + (1 - nb * nb) / Eb);
      double gstar = 1.0 / (2 * (2 - na) * (1 + na) / Ea + 2 * (2 - nb) * (1 + nb) / Eb);
      v[GRANULA_MAT_YOUNG] = estar;
      int lo = a < b ? a : b, hi = a < b ? b : a;
      for (int i = 0; i < ps->nover; i++)
        if (ps->over[i].a == lo && ps->over[i].b == hi) {
          if (ps->over[i].key == GRANULA_MAT_YOUNG) gstar *= ps->over[i].value / estar;
          v[ps->over[i].key] = ps->over[i].value;
        }
      gr_pair *p = &t[a * nm + b];
      p->kn = v[GRANULA_MAT_KN];
      p->ks = v[GRANULA_MAT_KS];
      p->mu = v[GRANULA_MAT_FRICTION];
      p->beta = v[GRANULA_MAT_ROLLING_BETA];
      p->eta = v[GRANULA_MAT_ROLLING_ETA];
      p->beta_ks = p->beta * p->ks;
      p->zn = v[GRANULA_MAT_DAMPING_NORMAL];
      p->zt = v[GRANULA_MAT_DAMPING_TANGENTIAL];
      p->cn = 2.0 * p->zn * sqrt(p->kn);
      p->ct = 2.0 * p->zt * sqrt(p->ks);
      p->estar = v[GRANULA_MAT_YOUNG];
      p->gstar = gstar;
    }
  granula__free(ps->ctx, ps->pair);
  ps->pair = t;
  ps->nmat_table = nm;
  return GRANULA_OK;
}
