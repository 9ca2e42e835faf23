/* The coupled settling sphere of test_coupler.f90, computed through the C
 * API in one uninterrupted run: the Fortran test runs the same scene through
 * the binding (uninterrupted, and as a checkpointed restart) and compares the
 * results bit for bit.  Compiled against the staged install. */
#include <granula.h>

/* out: position (3), velocity (3), drag velocity (3), fluid force (3), coupled
 * time, exchanges, pressure of cell 0, z velocity of the fluid in the sphere's
 * cell.  Returns a status. */
int coupler_c(int mode, int nexchanges, double *out);

int coupler_c(int mode, int nexchanges, double *out) {
  granula_ctx *ctx = NULL;
  granula_particles *ps = NULL;
  granula_grid *g = NULL;
  granula_coupler *c = NULL;
  const int64_t n[3] = {3, 3, 16};
  const double lo[3] = {0, 0, 0}, hi[3] = {0.045, 0.045, 0.24}, grav[3] = {0, 0, -9.81}, top[3] = {0, 0, 0};
  const double pos[3] = {0.0225, 0.0225, 0.2}, r = 1e-3;
  const int per[3] = {0, 0, 0};
  int mat = 0;
  double u[3 * 3 * 3 * 16], p[3 * 3 * 16];
  int st = granula_ctx_create(NULL, NULL, &ctx);
  if (st) return st;
  if ((st = granula_particles_create(ctx, &ps)) || (st = granula_particles_add_material(ps, &mat)) ||
      (st = granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, 2650.0)) ||
      (st = granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 10.0)) ||
      (st = granula_particles_set_material(ps, mat, GRANULA_MAT_KS, 9.0)) ||
      (st = granula_particles_set_timestep(ps, 1e-5)) || (st = granula_particles_set_gravity(ps, grav)) ||
      (st = granula_particles_set_box(ps, lo, hi, per)) || (st = granula_particles_add(ps, 1, pos, NULL, &r, &mat, NULL)) ||
      (st = granula_grid_create(ctx, n, lo, hi, &g)) || (st = granula_grid_set_fluid(g, 1000.0, 1e-3)) ||
      (st = granula_grid_set_gravity(g, grav)) || (st = granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, top)) ||
      (st = granula_coupler_create(ctx, ps, g, &c)) || (st = granula_coupler_set_fluid(c, 1000.0, 1e-3)) ||
      (st = granula_coupler_set_substeps(c, 10)) || (st = granula_coupler_set_mode(c, mode)) ||
      (st = granula_coupler_step(c, nexchanges)))
    goto done;
  if ((st = granula_particles_get(ps, GRANULA_P_POSITION, 0, 1, out)) ||
      (st = granula_particles_get(ps, GRANULA_P_VELOCITY, 0, 1, out + 3)) ||
      (st = granula_particles_get(ps, GRANULA_P_DRAG_VELOCITY, 0, 1, out + 6)) ||
      (st = granula_particles_get(ps, GRANULA_P_FLUID_FORCE, 0, 1, out + 9)) ||
      (st = granula_coupler_diagnostics(c, GRANULA_CDIAG_TIME, out + 12)) ||
      (st = granula_coupler_diagnostics(c, GRANULA_CDIAG_EXCHANGES, out + 13)) ||
      (st = granula_grid_get(g, GRANULA_G_PRESSURE, p)) || (st = granula_grid_get(g, GRANULA_G_VELOCITY, u)))
    goto done;
  out[14] = p[0];
  out[15] = u[3 * (1 + 3 * 1 + 9 * 13) + 2]; /* cell (1, 1, 13) holds the sphere's start */
done:
  granula_coupler_destroy(c);
  granula_grid_destroy(g);
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  return st;
}
