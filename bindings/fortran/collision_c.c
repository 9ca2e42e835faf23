/* The two-sphere head-on collision of test_collision.f90, computed through
 * the C API: the Fortran test runs the same scene through the binding and
 * compares the results bit for bit.  Compiled against the staged install. */
#include <granula.h>

/* out: x(6), v(6), time, steps in contact, dt, max overlap.  Returns a status. */
int collision_c(double zeta, int nsteps, double *out);

int collision_c(double zeta, int nsteps, double *out) {
  granula_ctx *ctx = NULL;
  granula_particles *ps = NULL;
  int st = granula_ctx_create(NULL, NULL, &ctx);
  if (st) return st;
  int mat = 0;
  double pos[6] = {-1.005e-3, 0.0, 0.0, 1.005e-3, 0.0, 0.0}, vel[6] = {0.1, 0.0, 0.0, -0.1, 0.0, 0.0};
  double rad[2] = {1.0e-3, 1.0e-3}, dtc = 0.0, x[6], v[6], t = 0.0, contacts = 0.0, incontact = 0.0, maxov = 0.0;
  int mats[2];
  if ((st = granula_particles_create(ctx, &ps)) || (st = granula_particles_add_material(ps, &mat)) ||
      (st = granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, 2500.0)) ||
      (st = granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 1.0e4)) ||
      (st = granula_particles_set_material(ps, mat, GRANULA_MAT_KS, 0.5e4)) ||
      (st = granula_particles_set_material(ps, mat, GRANULA_MAT_FRICTION, 0.5)) ||
      (st = granula_particles_set_material(ps, mat, GRANULA_MAT_DAMPING_NORMAL, zeta)))
    goto done;
  mats[0] = mats[1] = mat;
  if ((st = granula_particles_add(ps, 2, pos, vel, rad, mats, NULL)) ||
      (st = granula_particles_critical_timestep(ps, &dtc)) || (st = granula_particles_set_timestep(ps, dtc / 100.0)))
    goto done;
  for (int i = 0; i < nsteps; i++) {
    if ((st = granula_particles_step(ps, 1)) || (st = granula_particles_measure(ps, GRANULA_M_CONTACTS, &contacts)) ||
        (st = granula_particles_get(ps, GRANULA_P_POSITION, 0, 2, x)))
      goto done;
    if (contacts > 0.0) incontact += 1.0;
    double ov = 2.0e-3 - (x[3] - x[0]);
    if (ov > maxov) maxov = ov;
  }
  if ((st = granula_particles_get(ps, GRANULA_P_VELOCITY, 0, 2, v)) ||
      (st = granula_particles_measure(ps, GRANULA_M_TIME, &t)))
    goto done;
  for (int k = 0; k < 6; k++) {
    out[k] = x[k];
    out[6 + k] = v[k];
  }
  out[12] = t;
  out[13] = incontact;
  out[14] = dtc / 100.0;
  out[15] = maxov;
done:
  granula_particles_destroy(ps);
  granula_ctx_destroy(ctx);
  return st;
}
