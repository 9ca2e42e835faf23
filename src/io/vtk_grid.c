/* The fluid grid as VTK ImageData (.vti): cell data on the regular grid,
 * x varying fastest (the layout of granula_grid_get and of VTK's cell
 * ordering), origin = lo, spacing = the cell sizes. */
#include "vtk_internal.h"

/* The turbulence model is not public: read it from the grid's internals
 * (GRANULA_G_K / _EPSILON exist only with k-epsilon, and probing them would
 * record and log an error).  To replace by a public getter when the grid
 * offers one. */
#include "../grid/grid_internal.h"

#include <string.h>

static int grid_fail(granula_vtk *v, const char *who, const char *what, int st) {
  return granula__error(v->ctx, st, "%s: %s failed (%s)", who, what, granula_status_name(st));
}

int granula_vtk_write_grid(granula_vtk *v, const granula_grid *g, granula_write_fn write, void *user) {
  static const char who[] = "granula_vtk_write_grid";
  if (!v) return GRANULA_E_INVALID;
  if (!g) return granula__error(v->ctx, GRANULA_E_INVALID, "%s: grid is NULL", who);
  if (!write) return granula__error(v->ctx, GRANULA_E_INVALID, "%s: write callback is NULL", who);
  int64_t n[3];
  double lo[3], h[3], t;
  int st = granula_grid_get_geometry(g, n, lo, NULL, h);
  if (st) return grid_fail(v, who, "granula_grid_get_geometry", st);
  if ((st = granula_grid_measure(g, GRANULA_GM_TIME, &t))) return grid_fail(v, who, "granula_grid_measure", st);
  size_t ncell = (size_t)n[0] * (size_t)n[1] * (size_t)n[2];
  double *buf = granula__vtk_scratch(v, 0, ncell * 3 * sizeof(double));
  if (!buf) return granula__error(v->ctx, GRANULA_E_NOMEM, "%s: out of memory for %zu cells", who, ncell);

  int turbulent = g->turb == GRANULA_TURB_K_EPSILON;

  granula__vtk_begin(v, "ImageData");
  granula__vtk_xml(v,
                   "  <ImageData WholeExtent=\"0 %lld 0 %lld 0 %lld\" Origin=\"%.17g %.17g %.17g\" "
                   "Spacing=\"%.17g %.17g %.17g\">\n",
                   (long long)n[0], (long long)n[1], (long long)n[2], lo[0], lo[1], lo[2], h[0], h[1], h[2]);
  granula__vtk_time(v, "    ", t);
  granula__vtk_xml(v, "    <Piece Extent=\"0 %lld 0 %lld 0 %lld\">\n      <PointData>\n      </PointData>\n",
                   (long long)n[0], (long long)n[1], (long long)n[2]);
  granula__vtk_xml(v, "      <CellData Scalars=\"pressure\" Vectors=\"velocity\">\n");
  static const struct {
    int field, ncomp, turb;
    const char *name;
  } f[] = {{GRANULA_G_VELOCITY, 3, 0, "velocity"}, {GRANULA_G_PRESSURE, 1, 0, "pressure"},
           {GRANULA_G_POROSITY, 1, 0, "porosity"}, {GRANULA_G_K, 1, 1, "k"},
           {GRANULA_G_EPSILON, 1, 1, "epsilon"},   {GRANULA_G_NU_T, 1, 1, "nu_t"}};
  for (size_t i = 0; i < sizeof f / sizeof f[0]; i++) {
    if (f[i].turb && !turbulent) continue;
    if ((st = granula_grid_get(g, f[i].field, buf))) return grid_fail(v, who, "granula_grid_get", st);
    granula__vtk_array(v, "        ", "Float64", f[i].name, f[i].ncomp, buf, ncell * (size_t)f[i].ncomp * sizeof(double));
  }
  granula__vtk_xml(v, "      </CellData>\n    </Piece>\n");
  return granula__vtk_finish(v, who, "ImageData", write, user);
}

typedef struct {
  granula_vtk *v;
  const granula_grid *g;
} grid_arg;

static int emit_grid(void *arg, granula_write_fn write, void *user) {
  grid_arg *a = (grid_arg *)arg;
  return granula_vtk_write_grid(a->v, a->g, write, user);
}

int granula_vtk_save_grid(granula_vtk *v, const granula_grid *g, const char *path) {
  if (!v) return GRANULA_E_INVALID;
  grid_arg a = {v, g};
  return granula__save_file(v->ctx, "granula_vtk_save_grid", path, emit_grid, &a);
}
