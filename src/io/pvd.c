/* ParaView collection files (.pvd): a time series of VTK XML files.
 * Format: <VTKFile type="Collection"><Collection><DataSet timestep=".."
 * group="" part="0" file=".."/>...</Collection></VTKFile> (ParaView's
 * vtkPVDReader).  Times are written with 17 significant digits so that they
 * read back exactly. */
#include "io.h"

#include <math.h>
#include <string.h>

typedef struct {
  double time;
  char *file;
} pvd_entry;

struct granula_pvd {
  granula_ctx *ctx;
  pvd_entry *e;
  int64_t n, cap;
};

int granula_pvd_create(granula_ctx *ctx, granula_pvd **out) {
  if (!out) return ctx ? granula__error(ctx, GRANULA_E_INVALID, "granula_pvd_create: pvd is NULL") : GRANULA_E_INVALID;
  *out = NULL;
  if (!ctx) return GRANULA_E_INVALID;
  granula_pvd *p = granula__calloc(ctx, 1, sizeof *p);
  if (!p) return granula__error(ctx, GRANULA_E_NOMEM, "granula_pvd_create: out of memory");
  p->ctx = ctx;
  granula__ctx_retain(ctx);
  *out = p;
  return GRANULA_OK;
}

int granula_pvd_destroy(granula_pvd *p) {
  if (!p) return GRANULA_OK;
  granula_ctx *ctx = p->ctx;
  for (int64_t i = 0; i < p->n; i++) granula__free(ctx, p->e[i].file);
  granula__free(ctx, p->e);
  granula__free(ctx, p);
  granula__ctx_release(ctx);
  return GRANULA_OK;
}

int granula_pvd_add(granula_pvd *p, double time, const char *file) {
  if (!p) return GRANULA_E_INVALID;
  if (!isfinite(time)) return granula__error(p->ctx, GRANULA_E_INVALID, "granula_pvd_add: time %g is not finite", time);
  if (!file || !file[0]) return granula__error(p->ctx, GRANULA_E_INVALID, "granula_pvd_add: file name is NULL or empty");
  size_t len = strlen(file);
  for (size_t i = 0; i < len; i++)
    if ((unsigned char)file[i] < 0x20)
      return granula__error(p->ctx, GRANULA_E_INVALID, "granula_pvd_add: file name has a control character at %zu", i);
  if (p->n == p->cap) {
    int64_t cap = p->cap ? 2 * p->cap : 16;
    pvd_entry *e = granula__realloc(p->ctx, p->e, (size_t)cap * sizeof *e);
    if (!e) return granula__error(p->ctx, GRANULA_E_NOMEM, "granula_pvd_add: out of memory for %lld entries", (long long)cap);
    p->e = e;
    p->cap = cap;
  }
  char *copy = granula__malloc(p->ctx, len + 1);
  if (!copy) return granula__error(p->ctx, GRANULA_E_NOMEM, "granula_pvd_add: out of memory");
  memcpy(copy, file, len + 1);
  p->e[p->n].time = time;
  p->e[p->n].file = copy;
  p->n++;
  return GRANULA_OK;
}

int granula_pvd_count(const granula_pvd *p, int64_t *n) {
  if (!p) return GRANULA_E_INVALID;
  if (!n) return granula__error(p->ctx, GRANULA_E_INVALID, "granula_pvd_count: n is NULL");
  *n = p->n;
  return GRANULA_OK;
}

int granula_pvd_write(const granula_pvd *p, granula_write_fn write, void *user) {
  if (!p) return GRANULA_E_INVALID;
  if (!write) return granula__error(p->ctx, GRANULA_E_INVALID, "granula_pvd_write: write callback is NULL");
  granula__buf b = {0};
  int bad = granula__buf_printf(p->ctx, &b,
                                "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n"
                                "  <Collection>\n");
  for (int64_t i = 0; i < p->n && !bad; i++) {
    bad = granula__buf_printf(p->ctx, &b, "    <DataSet timestep=\"%.17g\" group=\"\" part=\"0\" file=\"", p->e[i].time) ||
          granula__buf_put_xml(p->ctx, &b, p->e[i].file) || granula__buf_printf(p->ctx, &b, "\"/>\n");
  }
  if (!bad) bad = granula__buf_printf(p->ctx, &b, "  </Collection>\n</VTKFile>\n");
  int st = GRANULA_OK;
  if (bad)
    st = granula__error(p->ctx, GRANULA_E_NOMEM, "granula_pvd_write: out of memory");
  else if (write(user, b.p, b.len))
    st = granula__error(p->ctx, GRANULA_E_IO, "granula_pvd_write: the write callback failed");
  granula__buf_free(p->ctx, &b);
  return st;
}

static int emit_pvd(void *arg, granula_write_fn write, void *user) {
  return granula_pvd_write((const granula_pvd *)arg, write, user);
}

int granula_pvd_save(const granula_pvd *p, const char *path) {
  if (!p) return GRANULA_E_INVALID;
  return granula__save_file(p->ctx, "granula_pvd_save", path, emit_pvd, (void *)p);
}
