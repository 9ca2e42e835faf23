/* The fluid grid as VTK ImageData (.vti): cell data on the regular grid,
 * x varying fastest (the layout of granula_grid_get and of VTK's cell
 * ordering), origin = lo, spacing = the cell sizes. */
#include "vtk_internal.h"

/* The turbulence model, the fluid density, gravity and the boundary
 * conditions are not public: read them from the grid's internals
 * (GRANULA_G_K / _EPSILON exist only with k-epsilon, and probing them would
 * record and log an error; the excess pore pressure needs the hydrostatic
 * reference).  To replace by public getters when the grid offers them. */
#include "../grid/grid_internal.h"

#include <string.h>

/* Excess pore pressure, in place over the cell pressures p (x fastest):
 *   p_e = p - p_ref - rho g . (x_c - x_ref),
 * the pressure minus that of the fluid at rest (hydrostatic, thesis Eq.
 * 3.19 with u = 0: grad p = rho g in the fluid at any porosity), with the
 * grid's own rho and g.  The reference: if some face has a fixed pressure
 * (GRANULA_BC_PRESSURE or GRANULA_BC_OUTFLOW), the one whose centre is
 * highest against gravity (largest -g . x_f; the first in face order on a
 * tie), with p_ref its prescribed value and x_ref its centre -- the open
 * top of a column, the free surface of a reservoir.  Otherwise (closed or
 * periodic box: the solver fixes the pressure by its zero mean) x_ref is the
 * centre of the box and p_ref the mean cell pressure, so p_e has zero mean. */
static void excess_pressure(const granula_grid *g, double *p) {
  const int64_t *n = g->n;
  const double *lo = g->lo, *hi = g->hi, *h = g->h, *gv = g->grav;
  double xref[3], pref = 0.0, best = 0.0;
  int ref = -1;
  for (int f = 0; f < 6; f++) {
    if (g->bc[f] != GRANULA_BC_PRESSURE && g->bc[f] != GRANULA_BC_OUTFLOW) continue;
    double xf[3];
    for (int d = 0; d < 3; d++) xf[d] = 0.5 * (lo[d] + hi[d]);
    xf[f / 2] = f % 2 ? hi[f / 2] : lo[f / 2];
    double height = -(gv[0] * xf[0] + gv[1] * xf[1] + gv[2] * xf[2]);
    if (ref < 0 || height > best) {
      ref = f;
      best = height;
      memcpy(xref, xf, sizeof xref);
      pref = g->bcv[f][0];
    }
  }
  const size_t ncell = (size_t)n[0] * (size_t)n[1] * (size_t)n[2];
  if (ref < 0) {
    for (int d = 0; d < 3; d++) xref[d] = 0.5 * (lo[d] + hi[d]);
    double sum = 0.0;
    for (size_t c = 0; c < ncell; c++) sum += p[c];
    pref = sum / (double)ncell;
  }
  size_t c = 0;
  for (int64_t k = 0; k < n[2]; k++) {
    const double z = lo[2] + ((double)k + 0.5) * h[2] - xref[2];
    for (int64_t j = 0; j < n[1]; j++) {
      const double y = lo[1] + ((double)j + 0.5) * h[1] - xref[1];
      for (int64_t i = 0; i < n[0]; i++, c++) {
        const double x = lo[0] + ((double)i + 0.5) * h[0] - xref[0];
        p[c] -= pref + g->rho * (gv[0] * x + gv[1] * y + gv[2] * z);
      }
    }
  }
}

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
    if (f[i].field == GRANULA_G_PRESSURE) { /* the array is consumed: transform the pressure in place */
      excess_pressure(g, buf);
      granula__vtk_array(v, "        ", "Float64", "excess_pore_pressure", 1, buf, ncell * sizeof(double));
    }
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
