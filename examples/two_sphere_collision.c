/* two_sphere_collision.c -- the smallest granula program: two spheres meet
 * head-on, and the contact duration and restitution are compared with the
 * linear spring-dashpot analytic solution
 *     T = pi / (omega_0 sqrt(1 - zeta^2)),  omega_0 = sqrt(K_n / m_eff),
 *     e = exp(-pi zeta / sqrt(1 - zeta^2)).
 *
 * Build against an installed granula:
 *     cc two_sphere_collision.c $(pkg-config --cflags --libs granula) -lm
 * Run:  ./two_sphere_collision [zeta]      (default zeta = 0.2)
 */
#include <granula.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* Every call returns a status; on failure print the context's message. */
#define CHECK(call)                                                             \
  do {                                                                          \
    int st_ = (call);                                                           \
    if (st_ != GRANULA_OK) {                                                    \
      char msg_[512];                                                           \
      granula_ctx_last_error(ctx, msg_, sizeof msg_);                           \
      fprintf(stderr, "%s: %s (%s)\n", #call, granula_status_name(st_), msg_); \
      exit(EXIT_FAILURE);                                                       \
    }                                                                           \
  } while (0)

int main(int argc, char **argv) {
  const double pi = 3.14159265358979323846;
  const double R = 1e-3, rho = 2650, kn = 3e7, v = 0.5; /* 2 mm quartz grains at 0.5 m/s each */
  double zeta = argc > 1 ? atof(argv[1]) : 0.2;

  granula_ctx *ctx = NULL;
  if (granula_ctx_create(NULL, NULL, &ctx) != GRANULA_OK) return EXIT_FAILURE;
  granula_particles *ps = NULL;
  CHECK(granula_particles_create(ctx, &ps));

  int mat;
  CHECK(granula_particles_add_material(ps, &mat));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, rho));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_KN, kn));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_FRICTION, 0.0));
  CHECK(granula_particles_set_material(ps, mat, GRANULA_MAT_DAMPING_NORMAL, zeta));

  /* two spheres 1 um apart, approaching at 2v */
  const double pos[6] = {-R - 0.5e-6, 0, 0, R + 0.5e-6, 0, 0};
  const double vel[6] = {v, 0, 0, -v, 0, 0};
  const double rad[2] = {R, R};
  const int mats[2] = {mat, mat};
  CHECK(granula_particles_add(ps, 2, pos, vel, rad, mats, NULL));

  /* time step: a small fraction of the critical step (Zhao thesis Eq. 4.1) */
  double dtc;
  CHECK(granula_particles_critical_timestep(ps, &dtc));
  double dt = dtc / 500;
  CHECK(granula_particles_set_timestep(ps, dt));

  /* The host owns the time loop: step, look, decide. */
  double t_in = -1, t_out = -1, x[6];
  for (int k = 0; k < 100000 && t_out < 0; k++) {
    CHECK(granula_particles_step(ps, 1));
    double contacts, t;
    CHECK(granula_particles_measure(ps, GRANULA_M_CONTACTS, &contacts));
    CHECK(granula_particles_measure(ps, GRANULA_M_TIME, &t));
    if (contacts > 0 && t_in < 0) t_in = t;
    if (contacts == 0 && t_in >= 0) t_out = t;
  }
  CHECK(granula_particles_get(ps, GRANULA_P_VELOCITY, 0, 2, x));
  double e = (x[3] - x[0]) / (2 * v);

  double m = rho * 4.0 / 3.0 * pi * R * R * R, meff = m / 2, w0 = sqrt(kn / meff);
  double T_exact = pi / (w0 * sqrt(1 - zeta * zeta));
  double e_exact = exp(-pi * zeta / sqrt(1 - zeta * zeta));
  printf("two spheres, R = %g m, K_n = %g N/m, zeta = %g, dt = %.3g s\n", R, kn, zeta, dt);
  printf("contact duration  %.4e s   (analytic %.4e s; resolution dt)\n", t_out - t_in, T_exact);
  printf("restitution       %.5f     (analytic %.5f)\n", e, e_exact);

  CHECK(granula_particles_destroy(ps));
  granula_ctx_destroy(ctx);
  return EXIT_SUCCESS;
}
