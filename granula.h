/*
 * granula.h -- the public interface of granula, a library for coupled
 * DEM (discrete element) and CFD (unresolved fluid) simulation of granular
 * materials and their pore fluid.
 *
 * This header is the reference manual.  Conventions that hold everywhere:
 *
 *  - Every function returns an int status: GRANULA_OK (0) on success, a
 *    negative GRANULA_E_* code on failure.  A failed call changes nothing:
 *    the handle is left exactly as it was.  The detailed message of the last
 *    failure is kept in the context (granula_ctx_last_error) and is also
 *    passed to the host's log callback, if one is set.  The library never
 *    prints, never calls exit() or abort().
 *  - The library copies what it is given and copies out what it gives.  No
 *    pointer passed in is retained after a call returns (except the user
 *    pointers of callbacks, and the borrowed handles of a coupler).
 *  - All quantities are SI: metres, seconds, kilograms, newtons, pascals.
 *  - Vectors are 3 doubles; arrays of vectors are interleaved x0 y0 z0 x1 ...
 *  - A handle may be used by one host thread at a time.  Different contexts
 *    are fully independent and may be used concurrently.
 *  - Only plain ABI types appear: double, int, int64_t, size_t, pointers.
 *    Enumerated values are passed as int.
 *
 * Includes only <stddef.h> and <stdint.h>; it compiles as C11 and as C++.
 */
#ifndef GRANULA_H
#define GRANULA_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ======================================================================
 * Version
 * ====================================================================== */

#define GRANULA_VERSION_MAJOR 0
#define GRANULA_VERSION_MINOR 1
#define GRANULA_VERSION_PATCH 0
#define GRANULA_VERSION_STRING "0.1.0"
/* MAJOR*10000 + MINOR*100 + PATCH */
#define GRANULA_VERSION_NUMBER \
  (GRANULA_VERSION_MAJOR * 10000 + GRANULA_VERSION_MINOR * 100 + GRANULA_VERSION_PATCH)

#if defined(_WIN32) && defined(GRANULA_BUILDING)
#define GRANULA_API __declspec(dllexport)
#elif defined(__GNUC__)
#define GRANULA_API __attribute__((visibility("default")))
#else
#define GRANULA_API
#endif

/* The version of the library actually linked, as GRANULA_VERSION_NUMBER. */
GRANULA_API int granula_version_number(void);
/* The version of the library actually linked, e.g. "0.1.0" (static string). */
GRANULA_API const char *granula_version_string(void);

/* ======================================================================
 * Status codes
 *
 * One table makes the values, granula_strerror() and granula_status_name()
 * and the Fortran constants.  Codes are append-only and never renumbered.
 * X(name, value, description)
 * ====================================================================== */

#define GRANULA_STATUS_LIST(X)                                                         \
  X(GRANULA_OK, 0, "success")                                                          \
  X(GRANULA_E_NOMEM, -1, "out of memory")                                              \
  X(GRANULA_E_INVALID, -2, "invalid argument")                                         \
  X(GRANULA_E_STATE, -3, "operation not allowed in the current state")                 \
  X(GRANULA_E_VERSION, -4, "header and library versions do not match")                 \
  X(GRANULA_E_UNSTABLE, -5, "numerical instability detected")                          \
  X(GRANULA_E_FORMAT, -6, "malformed, corrupted or incompatible data stream")          \
  X(GRANULA_E_IO, -7, "a read or write callback failed")                               \
  X(GRANULA_E_NOTFOUND, -8, "no such id, wall, material or key")                       \
  X(GRANULA_E_THREAD, -9, "could not start a worker thread")                           \
  X(GRANULA_E_CONVERGENCE, -10, "iterative solver did not converge")                   \
  X(GRANULA_E_UNSUPPORTED, -11, "feature not supported in this build or configuration")

#define GRANULA__STATUS_ENUM(name, value, text) name = value,
enum { GRANULA_STATUS_LIST(GRANULA__STATUS_ENUM) GRANULA__STATUS_END_ = -1000 };
#undef GRANULA__STATUS_ENUM

/* A short English description of a status ("out of memory").  Unknown
 * codes give "unknown status".  Never NULL, static storage. */
GRANULA_API const char *granula_strerror(int status);
/* The symbolic name of a status ("GRANULA_E_NOMEM"), or "GRANULA_UNKNOWN". */
GRANULA_API const char *granula_status_name(int status);

/* ======================================================================
 * Context
 *
 * A context carries the allocator, the thread pool, the log callback and
 * the last error.  There are no process globals: create as many contexts
 * as you like.  Every handle is created from a context and must be
 * destroyed before it.
 * ====================================================================== */

typedef struct granula_ctx granula_ctx;

/* Allocator hook, in the manner of lua_Alloc.  Called with
 *   new_size > 0, ptr == NULL       : allocate new_size bytes;
 *   new_size > 0, ptr != NULL       : resize the block ptr (of old_size bytes);
 *   new_size == 0                   : free ptr (old_size bytes); return NULL.
 * Returns NULL on failure (the block ptr is then left unchanged).  The
 * returned memory must be aligned for any type (16 bytes on x86-64).
 * It must be thread-safe if the context uses more than one thread. */
typedef void *(*granula_alloc_fn)(void *user, void *ptr, size_t old_size, size_t new_size);

/* Log levels, passed as int. */
#define GRANULA_LOG_DEBUG 0
#define GRANULA_LOG_INFO 1
#define GRANULA_LOG_WARN 2
#define GRANULA_LOG_ERROR 3
#define GRANULA_LOG_NONE 4

/* Log callback: receives a level and a null-terminated message (no
 * trailing newline), valid only during the call. */
typedef void (*granula_log_fn)(void *user, int level, const char *message);

/* Create a context.  alloc may be NULL (malloc/realloc/free are used).
 * Use the macro granula_ctx_create(); it passes the header's version so
 * that a header/library mismatch fails with GRANULA_E_VERSION.
 * On failure *ctx is set to NULL. */
GRANULA_API int granula_ctx_create_(granula_alloc_fn alloc, void *alloc_user, int header_version,
                                    granula_ctx **ctx);
#define granula_ctx_create(alloc, alloc_user, ctx) \
  granula_ctx_create_((alloc), (alloc_user), GRANULA_VERSION_NUMBER, (ctx))

/* Destroy a context and its thread pool.  NULL is accepted.  Handles made
 * from it must have been destroyed first (otherwise GRANULA_E_STATE is
 * returned and nothing is freed). */
GRANULA_API int granula_ctx_destroy(granula_ctx *ctx);

/* Number of threads used by computations in this context: 0 = one per
 * online core, 1 = no worker threads (the calling thread only), n > 1 = n.
 * The pool is started lazily at the first parallel computation.  Results
 * are bitwise identical for every thread count. Default: 1. */
GRANULA_API int granula_ctx_set_threads(granula_ctx *ctx, int nthreads);
/* The number of threads that will be used (resolves 0 to the core count). */
GRANULA_API int granula_ctx_get_threads(const granula_ctx *ctx, int *nthreads);

/* Route messages of level >= min_level to fn (NULL disables logging). */
GRANULA_API int granula_ctx_set_log(granula_ctx *ctx, int min_level, granula_log_fn fn, void *user);

/* Copy the message of the last failed call on this context (or of any
 * handle made from it) into buf (always null-terminated, truncated to
 * bufsize-1 characters; buf may be NULL if bufsize is 0).  Returns the
 * status of that failure (GRANULA_OK if none so far). */
GRANULA_API int granula_ctx_last_error(const granula_ctx *ctx, char *buf, size_t bufsize);

/* Forget the last error (granula_ctx_last_error then returns GRANULA_OK). */
GRANULA_API int granula_ctx_clear_error(granula_ctx *ctx);

/* Bytes currently allocated through this context and the peak so far
 * (either pointer may be NULL). */
GRANULA_API int granula_ctx_memory(const granula_ctx *ctx, int64_t *in_use, int64_t *peak);

/* ======================================================================
 * Particles: the DEM engine
 * ====================================================================== */

/* ---- particles: begin (section owned by the DEM engine) ---- */

typedef struct granula_particles granula_particles;

/* Contact laws (granula_particles_set_contact_law). */
#define GRANULA_CONTACT_LINEAR 1       /* linear springs, thesis Eqs. 3.3-3.4 */
#define GRANULA_CONTACT_HERTZ_MINDLIN 2 /* Hertz normal, Mindlin tangential */

/* Material keys (granula_particles_set_material / set_pair), SI units.
 * Keys start at 1 so that zeroed memory is never a valid key. */
#define GRANULA_MAT_DENSITY 1             /* kg/m^3 */
#define GRANULA_MAT_KN 2                  /* normal stiffness, N/m (linear law) */
#define GRANULA_MAT_KS 3                  /* tangential stiffness, N/m (linear law) */
#define GRANULA_MAT_FRICTION 4            /* Coulomb coefficient mu = tan(theta) */
#define GRANULA_MAT_ROLLING_BETA 5        /* rolling stiffness factor, K_r = beta K_s rbar^2 */
#define GRANULA_MAT_ROLLING_ETA 6         /* rolling plastic cap, M_p = eta rbar |F_n| */
#define GRANULA_MAT_DAMPING_NORMAL 7      /* fraction of critical damping, normal */
#define GRANULA_MAT_DAMPING_TANGENTIAL 8  /* fraction of critical damping, tangential */
#define GRANULA_MAT_YOUNG 9               /* Young's modulus, Pa (Hertz-Mindlin) */
#define GRANULA_MAT_POISSON 10            /* Poisson's ratio (Hertz-Mindlin) */
#define GRANULA_MAT_CG_FACTOR 11          /* coarse-graining factor (coupler), >= 1 */

/* Particle fields (granula_particles_get / set). */
#define GRANULA_P_POSITION 1       /* 3 per particle */
#define GRANULA_P_VELOCITY 2       /* 3 */
#define GRANULA_P_OMEGA 3          /* 3, angular velocity, rad/s */
#define GRANULA_P_FORCE 4          /* 3, contact + gravity + external force of the last step (read only;
                                      the drag is in GRANULA_P_FLUID_FORCE) */
#define GRANULA_P_TORQUE 5         /* 3, total torque of the last step (read only) */
#define GRANULA_P_RADIUS 6         /* 1 */
#define GRANULA_P_MASS 7           /* 1 (read only; from radius and density) */
#define GRANULA_P_MATERIAL 8       /* 1, material index as a double */
#define GRANULA_P_FIXED 9          /* 1, 1.0 if fixed, 0.0 otherwise (read only) */
#define GRANULA_P_EXTERNAL_FORCE 10 /* 3, constant force added every step until changed */
#define GRANULA_P_DRAG_COEFF 11    /* 1, linear drag coefficient c (kg/s), see below */
#define GRANULA_P_DRAG_VELOCITY 12 /* 3, velocity u the drag pulls toward, m/s */
#define GRANULA_P_FLUID_FORCE 13   /* 3, external + drag force of the last step (read only) */
#define GRANULA_P_COORDINATION 14  /* 1, number of contacts of the last step (read only) */

/* Fluid forces on particles (set by a coupler, or by the host for e.g. air
 * drag): every step each particle feels F_ext + c (u - v), with F_ext =
 * GRANULA_P_EXTERNAL_FORCE, c = GRANULA_P_DRAG_COEFF and u =
 * GRANULA_P_DRAG_VELOCITY.  The drag term is integrated exactly (the
 * velocity relaxes exponentially toward u with time constant m / c), so it
 * is stable for any c.  A scene that never sets these pays nothing. */

/* Measures (granula_particles_measure); number of doubles written in (). */
#define GRANULA_M_TIME 1                   /* (1) simulated time, s */
#define GRANULA_M_STEP 2                   /* (1) steps taken */
#define GRANULA_M_KINETIC_TRANSLATIONAL 3  /* (1) J */
#define GRANULA_M_KINETIC_ROTATIONAL 4     /* (1) J */
#define GRANULA_M_POTENTIAL 5              /* (1) sum of -m g.x, J */
#define GRANULA_M_ELASTIC 6                /* (1) energy in normal, tangential, rolling springs */
#define GRANULA_M_DISSIPATED 7             /* (1) cumulative: friction, rolling, damping */
#define GRANULA_M_MOMENTUM 8               /* (3) sum of m v */
#define GRANULA_M_CONTACTS 9               /* (1) number of contacts (incl. walls) */
#define GRANULA_M_COORDINATION 10          /* (1) mean contacts per non-fixed particle */
#define GRANULA_M_LOST 11                  /* (1) particles removed for leaving the box */
#define GRANULA_M_EXTERNAL_WORK 12         /* (1) cumulative work of external, drag and wall-motion forces */
#define GRANULA_M_REBUILDS 13              /* (1) neighbour-list rebuilds so far */
#define GRANULA_M_TIMING 14                /* (3) wall-clock seconds so far in neighbour search, contact
                                              kernels, integration (incl. gather) */
#define GRANULA_M_NEIGHBOR_PAIRS 15        /* (1) pairs in the Verlet list (within the skin) */

/* Create an empty particle system in ctx.  Defaults: dt = 0 (must be set),
 * gravity 0, no box (unbounded, non-periodic), linear contact law. */
GRANULA_API int granula_particles_create(granula_ctx *ctx, granula_particles **ps);
/* Destroy (NULL accepted).  Returns GRANULA_E_STATE if a coupler still uses it. */
GRANULA_API int granula_particles_destroy(granula_particles *ps);

/* Time step, s (> 0).  granula_particles_step refuses a step above the
 * critical step of the current scene with GRANULA_E_UNSTABLE. */
GRANULA_API int granula_particles_set_timestep(granula_particles *ps, double dt);
GRANULA_API int granula_particles_set_gravity(granula_particles *ps, const double g[3]);
/* Simulation box.  Along a periodic axis positions wrap and contacts act
 * across the faces; along a non-periodic axis a particle that leaves the
 * box is removed (counted in GRANULA_M_LOST and logged at WARN). */
GRANULA_API int granula_particles_set_box(granula_particles *ps, const double lo[3], const double hi[3],
                                          const int periodic[3]);

/* Neighbour-list skin, m (>= 0; 0 = automatic, 0.05 x the largest diameter,
 * the default).  Pairs closer than R_i + R_j + skin are listed; the list is
 * rebuilt when a particle (plus the fastest wall) has moved skin/2. */
GRANULA_API int granula_particles_set_skin(granula_particles *ps, double skin);

/* Energy bookkeeping (on = 1, the default; 0 = off).  With it on, every
 * step counts the energy dissipated by friction slip, the rolling cap and
 * the dampers (GRANULA_M_DISSIPATED) and the work of drag, external forces
 * and moving walls (GRANULA_M_EXTERNAL_WORK).  Off, the linear-law kernels
 * skip the dissipation (about 5 % of the instructions of a step on a
 * flowing column) and the kicks skip the work terms (about 11 % of a step
 * with drag); GRANULA_M_DISSIPATED and GRANULA_M_EXTERNAL_WORK stay at the
 * values reached while it was on.  Positions, velocities, forces, springs
 * and every other output are bitwise the same either way.  The
 * Hertz-Mindlin kernels always count dissipation.  Returns
 * GRANULA_E_INVALID for on other than 0 or 1. */
GRANULA_API int granula_particles_set_energy_tracking(granula_particles *ps, int on);

/* Add a material with default values; its index is written to *mat. */
GRANULA_API int granula_particles_add_material(granula_particles *ps, int *mat);
/* Set one property (GRANULA_MAT_*) of a material. */
GRANULA_API int granula_particles_set_material(granula_particles *ps, int mat, int key, double value);
GRANULA_API int granula_particles_get_material(const granula_particles *ps, int mat, int key, double *value);
/* Override the mixed value of a pair property (symmetric in a, b). */
GRANULA_API int granula_particles_set_pair(granula_particles *ps, int mat_a, int mat_b, int key, double value);
/* GRANULA_CONTACT_LINEAR or GRANULA_CONTACT_HERTZ_MINDLIN. */
GRANULA_API int granula_particles_set_contact_law(granula_particles *ps, int law);

/* Add n particles.  pos: 3n; vel: 3n or NULL (at rest); radius: n; mat: n.
 * New ids (consecutive, never reused) are written to ids_out if not NULL. */
GRANULA_API int granula_particles_add(granula_particles *ps, size_t n, const double *pos, const double *vel,
                                      const double *radius, const int *mat, int64_t *ids_out);
/* Remove particles by id (their contacts go with them). */
GRANULA_API int granula_particles_remove(granula_particles *ps, size_t n, const int64_t *ids);
/* Fix (fixed != 0) or free particles by id.  A fixed particle never moves:
 * its velocity and spin are zero (setting them is ignored), it has no wall
 * contacts and no contact with another fixed particle. */
GRANULA_API int granula_particles_set_fixed(granula_particles *ps, size_t n, const int64_t *ids, int fixed);

/* Plane wall through point with the given normal; particles interact with
 * it on the side the normal points to.  Its index is written to *wall. */
GRANULA_API int granula_particles_add_wall(granula_particles *ps, const double point[3], const double normal[3],
                                           int mat, int *wall);
GRANULA_API int granula_particles_wall_set_velocity(granula_particles *ps, int wall, const double v[3]);
GRANULA_API int granula_particles_wall_remove(granula_particles *ps, int wall);
/* Force the particles exerted on the wall during the last step. */
GRANULA_API int granula_particles_wall_force(const granula_particles *ps, int wall, double f[3]);

/* Advance nsteps explicit steps.  Returns GRANULA_E_UNSTABLE (and stops at
 * the last good state) on NaN, runaway overlap, or dt above critical. */
GRANULA_API int granula_particles_step(granula_particles *ps, int64_t nsteps);

GRANULA_API int granula_particles_count(const granula_particles *ps, int64_t *n);
/* Copy a field for particles first .. first+count-1 in ascending id order
 * (that is, ranks, not ids).  out holds count * (components) doubles. */
GRANULA_API int granula_particles_get(const granula_particles *ps, int field, int64_t first, int64_t count,
                                      double *out);
GRANULA_API int granula_particles_set(granula_particles *ps, int field, int64_t first, int64_t count,
                                      const double *in);
GRANULA_API int granula_particles_get_ids(const granula_particles *ps, int64_t first, int64_t count, int64_t *ids);
GRANULA_API int granula_particles_measure(const granula_particles *ps, int quantity, double *out);
/* Contacts of the last step (count them with GRANULA_M_CONTACTS), in a
 * deterministic order (ascending id pair; wall contacts after particle
 * contacts).  For contacts first .. first+count-1:
 *   ids:  2 per contact, (id_i, id_j) with id_i < id_j; for a wall contact
 *         id_j = -1 - wall_index.  May be NULL.
 *   data: GRANULA_CONTACT_DATA doubles per contact: contact point (3),
 *         branch vector from the centre of i to the centre of j (3; to the
 *         contact point for a wall), normal force on i (3), tangential
 *         force on i (3).  May be NULL. */
#define GRANULA_CONTACT_DATA 12
GRANULA_API int granula_particles_get_contacts(const granula_particles *ps, int64_t first, int64_t count,
                                               int64_t *ids, double *data);
/* min over free particles of sqrt(m / K_n), K_n the largest pair stiffness of
 * the particle's material (linear law), or of the Rayleigh time
 * pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (Hertz-Mindlin); INFINITY if there
 * are no free particles.  granula_particles_step refuses dt above it. */
GRANULA_API int granula_particles_critical_timestep(const granula_particles *ps, double *dt);

/* Configuration queries (copies out what the setters stored).
 * The box: lo, hi and the periodic flags (0 or 1) of granula_particles_set_box;
 * without a box (the default) lo = -INFINITY, hi = +INFINITY, periodic = 0
 * on every axis.  Any pointer may be NULL.  GRANULA_E_INVALID if ps is NULL. */
GRANULA_API int granula_particles_get_box(const granula_particles *ps, double lo[3], double hi[3], int periodic[3]);
/* The time step of granula_particles_set_timestep, s (0 if never set).
 * GRANULA_E_INVALID if ps or dt is NULL. */
GRANULA_API int granula_particles_get_timestep(const granula_particles *ps, double *dt);
/* Gravity, m/s^2 (default 0).  GRANULA_E_INVALID if ps or g is NULL. */
GRANULA_API int granula_particles_get_gravity(const granula_particles *ps, double g[3]);
/* The context ps was created in: borrowed (not retained), valid while ps
 * lives.  NULL if ps is NULL.  Lets code that holds only the handle report
 * errors or create sibling handles in the same context. */
GRANULA_API granula_ctx *granula_particles_context(const granula_particles *ps);

/* ---- particles: end ---- */

/* ======================================================================
 * Fluid grid: unresolved porosity-weighted incompressible flow
 * ====================================================================== */

/* ---- grid: begin (section owned by the fluid solver) ---- */

/* An unresolved ("locally averaged") incompressible flow solver on a fixed
 * Cartesian grid (docs/theory-fluid.md).  Unknowns are the interstitial
 * velocity u and the pressure p of a fluid filling the volume fraction n
 * (the porosity) of each cell:
 *   dn/dt + div(n u) = 0
 *   d(rho n u)/dt + div(rho n u u) = -n grad p + n div tau + n rho g + f - beta u
 * (Zhao thesis Eqs. 3.20, 3.42/3.46).  Finite volumes on a staggered (MAC)
 * grid: p, n, f, beta at cell centres, each velocity component on the faces
 * normal to it.  Each step is one PISO step (Issa 1986): an implicit
 * momentum predictor and >= 2 pressure correctors; the pressure equation is
 * solved by conjugate gradients preconditioned with a geometric multigrid
 * V-cycle.  Results are bitwise identical for every thread count.
 *
 * Cell (i, j, k), 0 <= i < n[0] ..., has linear index i + n[0] (j + n[1] k)
 * (x fastest) in every field array; vectors are interleaved per cell. */

typedef struct granula_grid granula_grid;

/* Boundary types (granula_grid_set_bc).  Defaults: NOSLIP at rest on all faces. */
#define GRANULA_BC_NOSLIP 1   /* wall; value = wall velocity (tangential components used) */
#define GRANULA_BC_SLIP 2     /* free-slip wall: no normal flow, no shear */
#define GRANULA_BC_PERIODIC 3 /* must be set on both faces of an axis */
#define GRANULA_BC_VELOCITY 4 /* inflow: value = interstitial velocity at the face; the */
                              /* superficial inflow is n * value (n of the adjacent cell) */
#define GRANULA_BC_PRESSURE 5 /* fixed static pressure value[0] at the face; normal velocity */
                              /* zero-gradient, tangential velocity zero (open top, reservoir) */
#define GRANULA_BC_OUTFLOW 6  /* fixed reference pressure value[0]; zero-gradient velocity */

/* Turbulence models (granula_grid_set_turbulence). */
#define GRANULA_TURB_LAMINAR 1
#define GRANULA_TURB_K_EPSILON 2

/* Grid fields (granula_grid_get / set); cell-centred, x varies fastest.
 * VELOCITY get: the average of the two face values of each component (the
 * staggered unknowns) at the cell centre.  VELOCITY set: every face takes
 * the average of its two adjacent cells (the inverse of get for fields
 * linear in each direction); faces on walls and inlets keep their boundary
 * value, faces on pressure/outflow boundaries take the adjacent cell's.
 * POROSITY set: defines n at the end of the next step (the solver takes
 * dn/dt = (n_set - n_last) / dt from the porosity of the last completed
 * step); before the first step it sets the initial porosity as well. */
#define GRANULA_G_VELOCITY 1 /* 3 per cell, interstitial velocity u, m/s */
#define GRANULA_G_PRESSURE 2 /* 1, Pa */
#define GRANULA_G_POROSITY 3 /* 1, fluid volume fraction n in (0, 1] */
#define GRANULA_G_SOURCE 4   /* 3, explicit momentum source f, N/m^3 */
#define GRANULA_G_EXCHANGE 5 /* 1, implicit exchange coefficient beta >= 0, kg/(m^3 s): adds -beta u; while a
                                coupler uses the grid it adds -beta_f (u - u_old), the drag stabilisation
                                (docs/theory-coupling.md section 9) */
#define GRANULA_G_K 6        /* 1, turbulent kinetic energy, m^2/s^2 (k-epsilon only) */
#define GRANULA_G_EPSILON 7  /* 1, dissipation rate, m^2/s^3 (k-epsilon only) */
#define GRANULA_G_NU_T 8     /* 1, turbulent kinematic viscosity, m^2/s (read only; 0 if laminar) */

/* Grid measures (granula_grid_measure). */
#define GRANULA_GM_TIME 1             /* (1) s */
#define GRANULA_GM_STEP 2             /* (1) */
#define GRANULA_GM_COURANT 3          /* (1) max over faces of |u_d| dt / dx_d (thesis Eq. 4.2 with the */
                                      /*     fluid velocity, ERRATA 6) */
#define GRANULA_GM_DIVERGENCE 4       /* (1) max |div(n u) + dn/dt| dt over cells, last step */
#define GRANULA_GM_KINETIC_ENERGY 5   /* (1) sum over faces of 1/2 rho n u_d^2 V_face, J */
#define GRANULA_GM_PRESSURE_ITERS 6   /* (1) pressure-solver (MG-PCG) iterations of the last step, */
                                      /*     summed over its PISO correctors */
#define GRANULA_GM_MOMENTUM 7         /* (3) sum over faces of rho n u_d V_face, kg m/s */
#define GRANULA_GM_MASS 8             /* (1) sum of rho n V, kg */
#define GRANULA_GM_PRESSURE_RESIDUAL 9 /* (1) final |r|_2 / |b|_2 of the last pressure solve */
#define GRANULA_GM_MOMENTUM_ITERS 10  /* (1) momentum-predictor sweeps of the last step (max over components) */

/* Solver parameters (granula_grid_set_param / get_param). */
#define GRANULA_GP_PISO_CORRECTORS 1  /* pressure correctors per step, 2..20 (default 2) */
#define GRANULA_GP_PRESSURE_RTOL 2    /* stop when |r|_2 <= rtol max(|b|_2, |r_0|_2) (or at the round-off */
                                      /* floor 1e-13 of the flux sizes), in [1e-14, 1e-2] (default 1e-9) */
#define GRANULA_GP_PRESSURE_MAXITER 3 /* MG-PCG iterations per solve, 1..10000 (default 200) */
#define GRANULA_GP_MOMENTUM_RTOL 4    /* predictor sweeps stop at |r| <= rtol |r0|, [1e-14, 0.1] (default 1e-8) */
#define GRANULA_GP_MOMENTUM_MAXITER 5 /* max red-black Gauss-Seidel sweeps (default 100) */
#define GRANULA_GP_COURANT_MAX 6      /* step refused above this Courant number, (0, 10] (default 1) */
#define GRANULA_GP_CONVECTION 7       /* GRANULA_CONV_UPWIND or GRANULA_CONV_VAN_LEER (default) */
#define GRANULA_CONV_UPWIND 1         /* first-order upwind (bounded) */
#define GRANULA_CONV_VAN_LEER 2       /* van Leer (1974) TVD limiter by deferred correction (bounded) */

/* Create a grid of n[0] x n[1] x n[2] cells (each >= 1) covering the box
 * [lo, hi] (hi > lo).  Defaults: water (1000 kg/m^3, 1.0e-3 Pa s), no
 * gravity, no-slip walls at rest, laminar, dt unset, fluid at rest, p = 0,
 * n = 1, no source, beta = 0.  All memory of the solver is allocated here. */
GRANULA_API int granula_grid_create(granula_ctx *ctx, const int64_t n[3], const double lo[3], const double hi[3],
                                    granula_grid **g);
/* Destroy (NULL accepted).  Refused with GRANULA_E_STATE while a coupler
 * uses the grid. */
GRANULA_API int granula_grid_destroy(granula_grid *g);
/* Fluid density (kg/m^3) and dynamic viscosity (Pa s), both finite and > 0. */
GRANULA_API int granula_grid_set_fluid(granula_grid *g, double density, double viscosity);
/* Gravity, m/s^2 (finite). */
GRANULA_API int granula_grid_set_gravity(granula_grid *g, const double gravity[3]);
/* face 0..5 = x-, x+, y-, y+, z-, z+; value may be NULL where unused (taken
 * as zeros).  Consistency (periodic pairs, a pressure reference where the
 * inflow or the porosity change requires one) is checked at the next step. */
GRANULA_API int granula_grid_set_bc(granula_grid *g, int face, int type, const double value[3]);
/* GRANULA_TURB_LAMINAR (default) or GRANULA_TURB_K_EPSILON (allocates the
 * k, epsilon and nu_t fields; initial k, epsilon from thesis Eqs. 3.60-3.61
 * with |U| the initial maximum speed (or 1e-3 m/s), I = 0.05, l = 0.07 of the
 * smallest box extent, epsilon >= 1e-6 m^2/s^3 as in thesis Ch. 3.4.4). */
GRANULA_API int granula_grid_set_turbulence(granula_grid *g, int model);
/* Time step, s (finite, > 0). */
GRANULA_API int granula_grid_set_timestep(granula_grid *g, double dt);
/* Solver parameters GRANULA_GP_* (see above for ranges). */
GRANULA_API int granula_grid_set_param(granula_grid *g, int key, double value);
GRANULA_API int granula_grid_get_param(const granula_grid *g, int key, double *value);
/* Advance nsteps PISO steps.  Refuses to start (GRANULA_E_STATE) if dt is
 * unset or the boundary set is inconsistent, (GRANULA_E_UNSTABLE) if the
 * Courant number exceeds GRANULA_GP_COURANT_MAX.  A step that produces NaN
 * or a runaway velocity returns GRANULA_E_UNSTABLE, a pressure solve that
 * misses its tolerance GRANULA_E_CONVERGENCE; either way the fields are
 * rolled back to the last completed step, which stays readable.
 * Convection and viscosity are implicit; on strongly anisotropic cells
 * (aspect ratio >> 1) keep the viscous number nu dt / h_min^2 below ~80,
 * see docs/theory-fluid.md. */
GRANULA_API int granula_grid_step(granula_grid *g, int64_t nsteps);
/* Copy a whole field out / in (ncells * components doubles, x fastest).
 * set validates every value (porosity in (0, 1], beta >= 0, all finite)
 * and changes nothing on failure. */
GRANULA_API int granula_grid_get(const granula_grid *g, int field, double *out);
GRANULA_API int granula_grid_set(granula_grid *g, int field, const double *in);
GRANULA_API int granula_grid_measure(const granula_grid *g, int quantity, double *out);
/* Geometry: number of cells per axis, box corners and cell sizes (any
 * pointer may be NULL). */
GRANULA_API int granula_grid_get_geometry(const granula_grid *g, int64_t n[3], double lo[3], double hi[3],
                                          double h[3]);
/* Outward mass flux through a boundary face (0..5) at the end of the last
 * step, kg/s: sum over the face of rho n u.normal A.  Periodic faces give
 * the flux leaving through that side. */
GRANULA_API int granula_grid_boundary_flux(const granula_grid *g, int face, double *mass_flux);

/* Configuration queries (copies out what the setters stored).
 * Fluid density (kg/m^3) and viscosity (Pa s); either pointer may be NULL.
 * GRANULA_E_INVALID if g is NULL. */
GRANULA_API int granula_grid_get_fluid(const granula_grid *g, double *density, double *viscosity);
/* Gravity, m/s^2 (default 0).  GRANULA_E_INVALID if g or gravity is NULL. */
GRANULA_API int granula_grid_get_gravity(const granula_grid *g, double gravity[3]);
/* Boundary condition of face 0..5 (x-, x+, y-, y+, z-, z+): its GRANULA_BC_*
 * type and value as stored by granula_grid_set_bc (a no-slip wall keeps only
 * its tangential velocity: the normal component reads 0).  type or value
 * may be NULL.  GRANULA_E_INVALID if g is NULL or face is out of range.  An
 * axis is periodic when both of its faces are GRANULA_BC_PERIODIC. */
GRANULA_API int granula_grid_get_bc(const granula_grid *g, int face, int *type, double value[3]);

/* ---- grid: end ---- */

/* ======================================================================
 * Coupler: DEM-CFD
 * ====================================================================== */

/* ---- coupler: begin ---- */

/* The coupler joins one particle system and one fluid grid into the
 * unresolved DEM-CFD method (Zhao thesis Ch. 3.2, 3.5; docs/theory-coupling.md).
 * Each exchange it (1) computes the porosity of every cell from the
 * particles, (2) interpolates fluid velocity, porosity and pressure
 * gradient to the particles, (3) sets on each particle the pressure-gradient
 * force -V_p grad p (Eq. 3.9) as GRANULA_P_EXTERNAL_FORCE and the drag as
 * GRANULA_P_DRAG_COEFF / GRANULA_P_DRAG_VELOCITY (integrated exactly by the
 * DEM: stable for any drag relaxation time), and gives the fluid the
 * reaction of the drag with the same cell weights as the porosity
 * (GRANULA_G_SOURCE, and GRANULA_G_EXCHANGE for its implicit part), then
 * (4) runs `substeps` DEM steps and one fluid step over the same interval
 * (the coupler sets the grid's time step to the DEM time just advanced). */

typedef struct granula_coupler granula_coupler;

/* Drag models (granula_coupler_set_drag, granula_drag_particle).  Each gives
 * a linear coefficient c (kg/s) per particle, F = c (u - v), u the
 * interstitial fluid velocity, with w = |u - v|, Re = rho_f d w / mu: */
#define GRANULA_DRAG_NONE 1           /* c = 0 */
#define GRANULA_DRAG_STOKES 2         /* c = 3 pi mu d (Stokes 1851), no voidage correction */
#define GRANULA_DRAG_DIFELICE_THESIS 3 /* c = 3 pi mu d phi(Re) n^-chi(Re) (Zhao thesis Eqs. 3.13-3.14 as
                                         its reported permeabilities require, ERRATA 1). Default. */
#define GRANULA_DRAG_DIFELICE 4       /* published Di Felice (1994): c = 3 pi mu d phi(n Re) n^(2-chi(n Re)),
                                         i.e. F = C_d(Re_s) rho_f pi d^2/8 n^(3-chi) w (u-v), Re_s = n Re */
#define GRANULA_DRAG_ERGUN_WENYU 5    /* Ergun (n < 0.8) / Wen & Yu (n >= 0.8), Gidaspow form (Eqs. 3.11-3.12,
                                         ERRATA 7); its own C_d (Schiller-Naumann), ignores set_cd */
/* chi(Re) = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2) (Eq. 3.14), 3.7 at Re = 0;
 * phi(Re) = C_d(Re) Re / 24 of the chosen drag-coefficient law: */
#define GRANULA_CD_BROWN_LAWLER 1     /* 24/Re (1 + 0.150 Re^0.681) + 0.407/(1 + 8710/Re) (Eq. 3.15). Default. */
#define GRANULA_CD_DALLAVALLE 2       /* (0.63 + 4.8/sqrt(Re))^2 (Dallavalle 1948; CFDEM, Lethe) */
#define GRANULA_CD_SCHILLER_NAUMANN 3 /* 24/Re (1 + 0.15 Re^0.687), Re < 1000; 0.44 above (1935) */

/* Porosity methods (granula_coupler_set_porosity). */
#define GRANULA_POROSITY_CENTROID 1 /* the whole particle volume to the cell holding its centre */
#define GRANULA_POROSITY_OVERLAP 2  /* exact sphere-cell overlap volume (closed form). Default. */

/* Execution modes (granula_coupler_set_mode). */
#define GRANULA_COUPLE_SEQUENTIAL 1 /* DEM sub-steps, then the fluid step. Default. */
#define GRANULA_COUPLE_CONCURRENT 2 /* the coupling work (porosity, fluid step, interpolation, drag
                                       factors) runs on a second thread while the DEM advances the
                                       next interval: the fluid uses the particle impulses and
                                       porosity of one exchange earlier, and the DEM the forces from
                                       the fluid and particles of one exchange earlier (a lag of one
                                       exchange); continued across calls bit for bit */

/* Diagnostics (granula_coupler_diagnostics); number of doubles written in ().
 * All refer to the last exchange (call granula_coupler_update first if no
 * step has been taken yet).  Response times are tau_p = m / c of each
 * particle, which for a coarse-grained parcel equals that of the real
 * grain it stands for (diameter D / alpha). */
#define GRANULA_CDIAG_COURANT 1         /* (1) fluid Courant number max |u_i| dt_f / dx_i */
#define GRANULA_CDIAG_RESPONSE_RATIO 2  /* (1) exchange interval dt_f over min tau_p (> 1: the drag velocity is
                                           stale over an interval; an accuracy, not a stability, limit) */
#define GRANULA_CDIAG_STOKES_RANGE 3    /* (2) min, max particle Stokes number tau_p |u - v| / d_real */
#define GRANULA_CDIAG_VOLUME_RATIO 4    /* (1) min over particles of V_cell / V_p (below ~240, i.e. D_mesh/D < 5,
                                           the results depend on the mesh, thesis Fig. 6-9: consider smoothing) */
#define GRANULA_CDIAG_POROSITY_RANGE 5  /* (2) min, max cell porosity after the clamp */
#define GRANULA_CDIAG_SOLID_VOLUME 6    /* (2) solid volume deposited on the grid, total particle volume */
#define GRANULA_CDIAG_REYNOLDS_RANGE 7  /* (2) min, max particle Reynolds number rho_f d_real |u - v| / mu */
#define GRANULA_CDIAG_EXCHANGES 8       /* (1) exchanges (fluid steps) taken */
#define GRANULA_CDIAG_TIME 9            /* (1) coupled time, s */
#define GRANULA_CDIAG_MIN_RESPONSE_TIME 10 /* (1) min tau_p, s */
#define GRANULA_CDIAG_TIMING 11         /* (3) cumulative wall seconds in the DEM, in the fluid (in
                                           concurrent mode: waiting for it), in the coupling itself */
#define GRANULA_CDIAG_PENDING_MOMENTUM 12 /* (3) concurrent mode: momentum (kg m/s) the particles gave up in
                                             the last interval, still to be handed to the fluid by the next
                                             fluid step (0 in sequential mode) */

/* C_d(Re) of a drag-coefficient law (GRANULA_CD_*), Re > 0 and finite
 * (C_d is infinite at Re = 0).  ctx may be NULL (then no message is kept). */
GRANULA_API int granula_drag_coefficient(granula_ctx *ctx, int law, double re, double *cd);
/* The linear drag coefficient c (kg/s, F = c (u - v)) of one sphere of
 * diameter d at porosity n in (0, 1] and relative speed w >= 0 (w = 0 gives
 * the finite Stokes-limit value), for a model (GRANULA_DRAG_*) and C_d law.
 * Pure function; ctx may be NULL. */
GRANULA_API int granula_drag_particle(granula_ctx *ctx, int model, int cd_law, double rho_f, double mu, double d,
                                      double n, double w, double *c);

/* Create a coupler of the particle system ps and the grid g.  Both are
 * borrowed, not copied: they must outlive the coupler.  While it lives,
 * granula_particles_destroy(ps) and granula_grid_destroy(g) are refused
 * with GRANULA_E_STATE.  The coupling fields of every particle
 * (GRANULA_P_EXTERNAL_FORCE, GRANULA_P_DRAG_COEFF, GRANULA_P_DRAG_VELOCITY)
 * and the grid's porosity, source and exchange fields are owned by the
 * coupler from now on.  The fluid density and viscosity used by the drag
 * laws are the grid's (granula_grid_get_fluid); the periodic axes are those
 * of the particle box (granula_particles_get_box), which must equal the
 * grid's (an axis whose two faces are GRANULA_BC_PERIODIC), else
 * GRANULA_E_INVALID: set the box and the grid's boundaries first.  Both are
 * read again at every granula_coupler_update / _step, so later changes to
 * the grid's fluid are followed; axes that no longer agree then give
 * GRANULA_E_STATE.  On failure *c is NULL. */
GRANULA_API int granula_coupler_create(granula_ctx *ctx, granula_particles *ps, granula_grid *g,
                                       granula_coupler **c);
/* Destroy (NULL accepted).  Resets the particles' coupling fields to zero. */
GRANULA_API int granula_coupler_destroy(granula_coupler *c);
/* Drag model GRANULA_DRAG_* (default GRANULA_DRAG_DIFELICE_THESIS). */
GRANULA_API int granula_coupler_set_drag(granula_coupler *c, int model);
/* Drag-coefficient law GRANULA_CD_* (default GRANULA_CD_BROWN_LAWLER). */
GRANULA_API int granula_coupler_set_cd(granula_coupler *c, int law);
/* Porosity method GRANULA_POROSITY_*; smoothing_length >= 0 (m): each
 * particle's volume is spread uniformly over a concentric sphere of radius
 * max(r, smoothing_length) (for parcels larger than cells; volume is
 * conserved exactly); min_porosity in [0, 1): the lower clamp (default
 * 0.05).  Default: overlap, 0, 0.05. */
GRANULA_API int granula_coupler_set_porosity(granula_coupler *c, int method, double smoothing_length,
                                             double min_porosity);
/* DEM steps per fluid step (the thesis's "coupling frequency"), k >= 1
 * (default 100).  The grid's time step is set to k times the DEM's. */
GRANULA_API int granula_coupler_set_substeps(granula_coupler *c, int k);
/* GRANULA_COUPLE_SEQUENTIAL or GRANULA_COUPLE_CONCURRENT.  Concurrent mode
 * runs the fluid on a thread of the coupler's own (started at the first
 * concurrent exchange, asleep between jobs, joined by
 * granula_coupler_destroy; if it cannot be started, the step logs a
 * warning and runs the same jobs on the caller); it requires that ps and
 * g do not share a thread pool at the same time, so if the coupler's
 * context has more than one thread the step returns GRANULA_E_STATE (give
 * ps and g separate contexts, or keep one thread per context). */
GRANULA_API int granula_coupler_set_mode(granula_coupler *c, int mode);
/* Deprecated, kept for ABI stability; a no-op.  The coupler takes the
 * fluid from the grid (set it with granula_grid_set_fluid).  The arguments
 * are still checked (finite, > 0: else GRANULA_E_INVALID); values that
 * differ from the grid's are ignored with a warning in the log. */
GRANULA_API int granula_coupler_set_fluid(granula_coupler *c, double density, double viscosity);
/* Deprecated, kept for ABI stability; a no-op.  The periodic axes are the
 * particle box's and the grid's, which must agree (see
 * granula_coupler_create).  periodic must not be NULL (GRANULA_E_INVALID);
 * flags that differ from the box's are ignored with a warning in the log. */
GRANULA_API int granula_coupler_set_periodic(granula_coupler *c, const int periodic[3]);
/* Compute porosity, interpolation and forces for the current state and
 * hand them to ps and g, without stepping.  (granula_coupler_step does this
 * itself at its start, except in concurrent mode with a reaction pending,
 * where it continues with the forces already in ps's drag fields.) */
GRANULA_API int granula_coupler_update(granula_coupler *c);
/* Advance ncfd_steps exchanges: each is `substeps` DEM steps and one fluid
 * step.  Errors of the engines (e.g. GRANULA_E_UNSTABLE) are passed on;
 * each engine then holds its last good state (in concurrent mode the fluid
 * may have completed the step that the DEM failed, or the reverse). */
GRANULA_API int granula_coupler_step(granula_coupler *c, int64_t ncfd_steps);
/* A diagnostic GRANULA_CDIAG_* of the last exchange into out. */
GRANULA_API int granula_coupler_diagnostics(const granula_coupler *c, int quantity, double *out);

/* -- Excess pore pressure (measure_pore.c) ---------------------------
 * The grid's pressure includes its hydrostatic part (gravity is a body
 * force in the fluid momentum, granula_grid_set_gravity), so the excess
 * pore pressure of the thesis (Zhao thesis Ch. 6.2.2, 7.5.4, 7.6.2.4) is
 *   u_e(x) = p(x) - p_h(x),   p_h(x) = p_datum + rho_f g . (x - datum),
 * with rho_f and g the grid's own fluid density and gravity (an open top at
 * z_top with GRANULA_BC_PRESSURE value p_top: datum (any x, y, z_top),
 * p_datum = p_top).  The thesis normalises u_e by the initial effective
 * stress at the base of a column of height H_i and porosity n,
 * p0 = (1 - n)(rho_s - rho_f) g H_i (Ch. 7.5.4).  The effective stress is
 * the contact (Love-Weber) stress of the particles: granula_measure_stress. */

/* Excess pressure of every cell (ncells doubles, x fastest, as
 * granula_grid_get) into excess.  datum: 3 finite doubles; p_datum finite.
 * Copies; allocates nothing. */
GRANULA_API int granula_excess_pressure_field(const granula_grid *g, const double datum[3], double p_datum,
                                              double *excess);
/* Statistics of the excess pressure over the cells whose centres lie in
 * [lo, hi) and whose porosity (the value the coupler last set) is at most
 * max_porosity (pass 1 for all cells; e.g. 0.9 keeps cells holding grains):
 * out[GRANULA_PORE_MIN], [GRANULA_PORE_MAX], [GRANULA_PORE_MEAN] (Pa;
 * volume mean; all three 0 if no cell qualifies) and [GRANULA_PORE_CELLS]
 * (their number, as a double).  A probe at the base of a column is the
 * bottom row of cells under it. */
#define GRANULA_PORE_MIN 0
#define GRANULA_PORE_MAX 1
#define GRANULA_PORE_MEAN 2
#define GRANULA_PORE_CELLS 3
#define GRANULA_PORE_COUNT 4
GRANULA_API int granula_measure_excess_pressure(const granula_grid *g, const double datum[3], double p_datum,
                                                const double lo[3], const double hi[3], double max_porosity,
                                                double out[GRANULA_PORE_COUNT]);

/* ---- coupler: end ---- */

/* ---- scene: begin ---- */

/* ======================================================================
 * Scene building and measurements (the thesis's experiments)
 *
 * Helpers built on the public particles API only: particle-size
 * distributions, random loose packing, rough floors, gravity deposition,
 * servo-controlled triaxial walls, and the micro-macro measurements of
 * Zhao thesis Ch. 3.1.3-3.1.4, 4.3 and 5.  See docs/experiments.md and
 * docs/measurements.md for the equations and their sources.
 *
 * Functions named granula_measure_* read a granula_particles; functions
 * named after a quantity without a handle (granula_stress_from_contacts,
 * granula_porosity_spheres, ...) work on caller arrays, so that the same
 * formula can be applied to hand-made or saved data.  Stress is reported
 * with compression positive, as in the thesis (ERRATA 5).
 * ====================================================================== */

/* -- Particle-size distributions ------------------------------------- */

typedef struct granula_psd granula_psd;

/* Basis of a tabulated cumulative curve (granula_psd_create_table). */
#define GRANULA_PSD_BY_NUMBER 1 /* fraction of the number of particles finer than d */
#define GRANULA_PSD_BY_MASS 2   /* fraction of the mass finer than d (a sieve curve) */

/* A tabulated cumulative curve: npts >= 2 strictly increasing diameters
 * diam[] (m, > 0) and non-decreasing percent_passing[] from 0 (first) to
 * 100 (last).  Between table points the cumulative curve is linear in d
 * (so the chosen basis has a piecewise-uniform density in d).  With
 * basis GRANULA_PSD_BY_MASS (e.g. thesis Fig. 4-1) particles are drawn so
 * that their MASS follows the curve: the number density is the mass
 * density times d^-3.  The PRNG (xoshiro256**, seeded through splitmix64)
 * lives in the handle: the same seed gives the same diameters on every
 * platform.  Tables are copied.  On failure *psd is NULL. */
GRANULA_API int granula_psd_create_table(granula_ctx *ctx, size_t npts, const double *diam,
                                         const double *percent_passing, int basis, int64_t seed,
                                         granula_psd **psd);
/* Uniform in diameter (by number) over [dmin, dmax]; dmin == dmax gives a
 * monodisperse sample. */
GRANULA_API int granula_psd_create_uniform(granula_ctx *ctx, double dmin, double dmax, int64_t seed,
                                           granula_psd **psd);
/* NULL accepted. */
GRANULA_API int granula_psd_destroy(granula_psd *psd);
/* Restart the handle's random stream from seed. */
GRANULA_API int granula_psd_seed(granula_psd *psd, int64_t seed);
/* Draw n diameters (m) into diam[n] (advances the stream). */
GRANULA_API int granula_psd_sample(granula_psd *psd, size_t n, double *diam);
/* Cumulative fraction (0..1) finer than d, by number (basis =
 * GRANULA_PSD_BY_NUMBER) or by mass (GRANULA_PSD_BY_MASS), whatever basis
 * the distribution was created with. */
GRANULA_API int granula_psd_cdf(const granula_psd *psd, double d, int basis, double *fraction);
/* Smallest and largest diameter that can be drawn (either may be NULL). */
GRANULA_API int granula_psd_range(const granula_psd *psd, double *dmin, double *dmax);
/* Mean particle volume, E[pi d^3 / 6] by number (m^3): box volume times
 * (1 - porosity) / mean volume is the particle count of a target porosity. */
GRANULA_API int granula_psd_mean_volume(const granula_psd *psd, double *volume);

/* -- Samples ---------------------------------------------------------- */

/* Random non-overlapping insertion (a loose, random-sequential-addition
 * packing) of up to n spheres with diameters drawn from psd into the box
 * [lo, hi].  Along a non-periodic axis every sphere lies wholly inside the
 * box; along a periodic axis (periodic[k] != 0; periodic may be NULL)
 * centres fill [lo, hi) and separations use the nearest image.  Spheres
 * are placed largest first, each at up to max_tries (>= 1) uniformly random
 * centres from a PRNG seeded with seed, and dropped if every try overlaps
 * (surface gap below gap >= 0).  Writes the placed spheres' centres
 * (pos[3n]) and radii (radius[n]) in placement order, their number to
 * *placed and the box porosity 1 - sum V_p / V_box to *porosity (either
 * may be NULL).  Reproducible from the two seeds.  Uses a cell grid: cost
 * is O(n * max_tries) for a loose packing.  Nothing is added to a particle
 * system: pass the arrays to granula_particles_add. */
GRANULA_API int granula_pack_random(granula_psd *psd, int64_t seed, const double lo[3], const double hi[3],
                                    const int periodic[3], size_t n, int max_tries, double gap, double *pos,
                                    double *radius, size_t *placed, double *porosity);

/* A rough floor: one layer of fixed particles (diameters from psd, material
 * mat) on a hexagonal lattice of spacing dmax(1 + 1e-6) covering
 * x in [lo[0], hi[0]), y in [lo[1], hi[1]), each resting on the plane
 * z = z_floor (centre at z_floor + r).  The lattice spacing is stretched so
 * that it tiles a periodic axis exactly.  The particles are added to ps and
 * fixed (granula_particles_set_fixed); their count is written to *count and
 * the first id to *first_id (ids are consecutive; either may be NULL).
 * Along a non-periodic axis the grains lie wholly inside [lo, hi], so
 * that a floor laid in pieces leaves no grain straddling a wall plane
 * between them (a gate).  Holes in the layer are smaller than dmax: add a
 * plane wall at z_floor if small grains must not fall through. */
GRANULA_API int granula_scene_add_floor(granula_particles *ps, granula_psd *psd, const double lo[2],
                                        const double hi[2], const int periodic[2], double z_floor, int mat,
                                        int64_t *first_id, int64_t *count);

/* Gravity deposition: step ps in chunks of check_every (>= 1) steps until
 * the translational kinetic energy of the particles falls below
 * ke_threshold (J) while no longer growing, or t_max (s) of simulated time
 * has passed (rotation is left out: a grain spinning in place about its
 * contact normal meets no resistance in these contact laws).  *settled (may be NULL) is 1 if the threshold was reached, 0
 * if t_max ran out (both return GRANULA_OK; the state has advanced).  If
 * box_lo and box_hi are not NULL, the porosity of that box (as
 * granula_measure_porosity) is written to *porosity.  A stepping error is
 * returned as is. */
GRANULA_API int granula_scene_deposit(granula_particles *ps, double ke_threshold, double t_max,
                                      int64_t check_every, const double box_lo[3], const double box_hi[3],
                                      double *porosity, int *settled);

/* -- Servo-controlled (stress-controlled) walls: drained triaxial tests -- */

typedef struct granula_triaxial granula_triaxial;

/* Values written by granula_triaxial_state (GRANULA_TX_STATE
 * doubles).  Stresses are wall forces over the current face areas,
 * compression positive; axis 2 (z) is axial ("1" in soil mechanics),
 * x and y are lateral.  Strains are compression positive (thesis 4.3.1.2):
 * eps_i = -(l_i - L_i) / L_i, eps_v = -(V - V_0) / V_0, with L, V_0 taken
 * at the start of shearing (at creation before that). */
#define GRANULA_TX_SXX 0      /* mean of the two x walls, Pa */
#define GRANULA_TX_SYY 1
#define GRANULA_TX_SZZ 2
#define GRANULA_TX_P 3        /* mean stress (s1 + s2 + s3) / 3, Eq. 4.4 */
#define GRANULA_TX_Q 4        /* deviator s_zz - (s_xx + s_yy) / 2, Eq. 4.5 */
#define GRANULA_TX_EPS_AXIAL 5
#define GRANULA_TX_EPS_VOL 6
#define GRANULA_TX_SIN_PHI 7  /* mobilised (s1 - s3) / (s1 + s3), s1 = s_zz, s3 = lateral mean */
#define GRANULA_TX_POROSITY 8 /* 1 - sum V_p / V_box of the free particles (all inside) */
#define GRANULA_TX_VOLUME 9   /* current box volume, m^3 */
#define GRANULA_TX_LX 10      /* current box edge lengths, m (3 values) */
#define GRANULA_TX_LO 13      /* current wall planes x-, y-, z- (3 values) */
#define GRANULA_TX_HI 16      /* current wall planes x+, y+, z+ (3 values) */
#define GRANULA_TX_STATE 19

/* Create a triaxial cell: six plane walls of material wall_mat on the faces
 * of [lo, hi], normals inward, added to ps (which should hold the sample,
 * entirely inside the box, and no gravity).  kn is the particle-wall normal
 * stiffness (N/m) used for the servo gain.  The walls stay in ps after
 * destruction of the handle.  Quasi-static tests scale the particle
 * density (ERRATA 13, thesis Ch. 4.3.1: 2.65e12 kg/m^3); without gravity
 * this only rescales time, and the inertial number
 * I = rate d sqrt(rho / p0) is what must stay small (about 1e-3). */
GRANULA_API int granula_triaxial_create(granula_particles *ps, const double lo[3], const double hi[3],
                                        int wall_mat, double kn, granula_triaxial **tx);
GRANULA_API int granula_triaxial_destroy(granula_triaxial *tx);
/* Servo parameters.  Every `interval` steps (>= 1) each servo wall gets the
 * velocity v = G (sigma - sigma_target), with the gain of Itasca PFC's
 * servo, G = alpha A / (kn N_c interval dt), N_c the wall's contact count
 * (at least 1), A its area, 0 < alpha <= 1 the fraction of the stress error
 * removed per update (default 0.5), plus an integral term (0.1 G times
 * the error in shear, 0.01 G in compression, accumulated per update; it
 * removes the lag of a purely proportional servo behind a sample that
 * keeps dilating or creeping), and |v| capped
 * at vmax (m/s; 0 = 1% of the smallest diameter per update).  Defaults:
 * interval 2, alpha 0.5, vmax 0.  N_c is recounted every 25 updates, or
 * at once when a servo wall has no contact or its stress has moved by a
 * quarter of its target since the last count (counting copies out every
 * contact of the sample and cost more than the steps themselves). */
GRANULA_API int granula_triaxial_set_servo(granula_triaxial *tx, double alpha, int64_t interval, double vmax);
/* Isotropic compression: servo all six walls toward the pressure p0 (Pa,
 * > 0), in chunks of `interval` steps, until every wall stress is within
 * rel_tol of p0 and the free particles' translational kinetic energy is
 * below ke_threshold (J), or max_steps steps have been taken (rotation is
 * left out, as in granula_scene_deposit: spin about a contact normal meets
 * no resistance).  *reached (may be
 * NULL) is 1 if converged.  The walls are stopped on return. */
GRANULA_API int granula_triaxial_compress(granula_triaxial *tx, double p0, double rel_tol, double ke_threshold,
                                          int64_t max_steps, int *reached);
/* Start deviatoric shear: the reference lengths and volume are taken now;
 * the two z walls then approach each other at the constant engineering
 * axial strain rate `rate` (1/s, > 0), each with speed rate L_z0 / 2,
 * while the four lateral walls are servo-controlled to the lateral stress
 * sigma3 (Pa, > 0). */
GRANULA_API int granula_triaxial_start_shear(granula_triaxial *tx, double rate, double sigma3);
/* Advance nsteps (rounded up to whole servo intervals) in the current
 * stage (shear if started, else holding the last compression target). */
GRANULA_API int granula_triaxial_step(granula_triaxial *tx, int64_t nsteps);
/* Copy the current state (GRANULA_TX_STATE doubles, GRANULA_TX_*). */
GRANULA_API int granula_triaxial_state(const granula_triaxial *tx, double *state);
/* Wall indices in ps, order x-, x+, y-, y+, z-, z+ (6 ints). */
GRANULA_API int granula_triaxial_walls(const granula_triaxial *tx, int walls[6]);

/* -- Stress, porosity, coordination ------------------------------------ */

/* Love-Weber average stress (ERRATA 5; Thornton and Antony 2000; Zhao
 * thesis Eq. 3.7) over the box [lo, hi] from ncontacts contacts in the
 * layout of granula_particles_get_contacts (GRANULA_CONTACT_DATA doubles
 * each):  sigma_ij = -(1/V) sum_c f_i^c l_j^c, f the force (normal +
 * tangential) on particle i, l the branch vector from i's centre to j's
 * centre (to the contact point for a wall contact), summed over contacts
 * whose contact point lies in [lo, hi).  Compression positive.  A wall
 * contributes only its particle's half, so over a box holding a whole
 * sample in equilibrium the result equals the wall tractions.  sigma is
 * 9 doubles, row-major (not symmetrised). */
GRANULA_API int granula_stress_from_contacts(granula_ctx *ctx, size_t ncontacts, const double *data,
                                             const double lo[3], const double hi[3], double sigma[9]);
/* The same from the contacts of the last step of ps. */
GRANULA_API int granula_measure_stress(const granula_particles *ps, const double lo[3], const double hi[3],
                                       double sigma[9]);
/* Principal values of the symmetric part of the 3x3 tensor s (row-major),
 * in descending order (closed-form trigonometric solution of the cubic,
 * Smith 1961), and optionally (vectors != NULL) unit eigenvectors as the
 * rows of vectors[9].  ctx may be NULL (no message recorded). */
GRANULA_API int granula_principal_values(granula_ctx *ctx, const double s[9], double values[3], double *vectors);

/* Porosity 1 - V_solid / V_box of the box [lo, hi] holding n spheres
 * (centres pos[3n], radii radius[n] > 0): each sphere's volume inside the
 * box is the exact closed-form sphere-box intersection (the same as the
 * coupler's overlap porosity; exact to rounding, any box size).
 * *error_bound (may be NULL) is set to 0: kept for ABI compatibility with
 * 0.1.0, whose face-cap estimate reported a bound there. */
GRANULA_API int granula_porosity_spheres(granula_ctx *ctx, size_t n, const double *pos, const double *radius,
                                         const double lo[3], const double hi[3], double *porosity,
                                         double *error_bound);
/* The same for all particles (free and fixed) of ps. */
GRANULA_API int granula_measure_porosity(const granula_particles *ps, const double lo[3], const double hi[3],
                                         double *porosity, double *error_bound);
/* Bulk coordination number (Zhao thesis Eq. 3.8): the mean number of
 * contacts of the free particles whose centres lie in [lo, hi), counting
 * particle-particle contacts and, if with_walls != 0, wall contacts.
 * *n_particles (may be NULL) gets the number of particles averaged over;
 * with none, *coordination is 0. */
GRANULA_API int granula_measure_coordination(const granula_particles *ps, const double lo[3], const double hi[3],
                                             int with_walls, double *coordination, int64_t *n_particles);
/* The load the fluid carries (Zhao thesis Eq. 6.24: the floor carries the
 * grains' buoyant weight as contact force plus excess pore pressure): over
 * the free particles whose centres lie in [lo, hi), the fluid force of the
 * last step (GRANULA_P_FLUID_FORCE: the drag and the external force, with a
 * coupler drag plus -V grad p) along the upward vertical e = -g/|g|, less
 * the hydrostatic buoyancy rho_f V |g|, and their buoyant weight
 * (m - rho_f V)|g|, with V = 4/3 pi r^3 and g the particles' gravity.
 * out[GRANULA_LOAD_FORCE] = sum (F . e - rho_f V |g|) (N),
 * out[GRANULA_LOAD_WEIGHT] = sum (m - rho_f V)|g| (N),
 * out[GRANULA_LOAD_SHARE] = force / weight (0 when the weight is not
 * positive): 1 when the fluid carries the particles (a settling suspension,
 * a fluidised bed: their weight reaches the floor as excess pressure), 0 at
 * rest in still fluid (the contacts carry it all), negative when the fluid
 * pulls them down (flow into a dilating mass); out[GRANULA_LOAD_PARTICLES]
 * their number.  rho_f >= 0 and finite (kg/m^3, the fluid's density as the
 * grid's: granula_grid_get_fluid); lo, hi finite.  GRANULA_E_STATE if the
 * gravity is zero (no vertical).  A failed call leaves out unchanged. */
#define GRANULA_LOAD_FORCE 0
#define GRANULA_LOAD_WEIGHT 1
#define GRANULA_LOAD_SHARE 2
#define GRANULA_LOAD_PARTICLES 3
#define GRANULA_LOAD_COUNT 4
GRANULA_API int granula_measure_fluid_load(const granula_particles *ps, double rho_f, const double lo[3],
                                           const double hi[3], double out[GRANULA_LOAD_COUNT]);

/* -- Flow front, deposit profile, energies, fluxes (Zhao thesis Ch. 5) -- */

/* Flow front (thesis Ch. 5.1): the coordinate x_f along axis (0, 1, 2) of
 * the centre of the particle at which the mass counted from the front
 * (largest coordinate) first reaches fraction (0 < fraction < 1, 0.01 for
 * the thesis's 99%/1% split) of the total: less than fraction of the mass
 * lies strictly ahead of x_f.  Arrays: pos[3n], mass[n]. */
GRANULA_API int granula_front_position(granula_ctx *ctx, size_t n, const double *pos, const double *mass,
                                       int axis, double fraction, double *x_front);
/* The same over the free particles of ps. */
GRANULA_API int granula_measure_front(const granula_particles *ps, int axis, double fraction, double *x_front);
/* Where the grains of the outermost `fraction` came from (thesis Eq. 5.19):
 * for the particles strictly ahead of the front of pos_final (as
 * granula_front_position), writes hbar = (h0_i - z_base) / height, h0 the
 * initial heights (n doubles, same order as pos_final), to hbar[] (room
 * for n) and their number to *count. */
GRANULA_API int granula_front_origin(granula_ctx *ctx, size_t n, const double *pos_final, const double *mass,
                                     const double *h0, int axis, double fraction, double z_base, double height,
                                     double *hbar, size_t *count);

/* Deposit surface profile from contact points (thesis Ch. 5.3.1): split
 * [x0, x1) along axis into nbins equal bins and write to height[b] the
 * largest `up` coordinate (axis index up != axis) of the contact points of
 * particle-particle contacts (ids with id_j >= 0; ids as in
 * granula_particles_get_contacts) falling in bin b, NaN if none.  Grains
 * with no contact (loose, flying) do not count.  The deposit height H_f
 * is the largest value. */
GRANULA_API int granula_profile_from_contacts(granula_ctx *ctx, size_t ncontacts, const int64_t *ids,
                                              const double *data, int axis, int up, double x0, double x1,
                                              size_t nbins, double *height);
/* The same from the contacts of the last step of ps. */
GRANULA_API int granula_measure_profile(const granula_particles *ps, int axis, int up, double x0, double x1,
                                        size_t nbins, double *height);

/* Energies of the column collapse (thesis Eqs. 5.8-5.11), written to
 * out[GRANULA_ENERGY_COUNT]: E0 = M |g| H / 2, Ep = sum m |g| h (h the
 * height above the point ref along -g), Ek translational, Ek rotational
 * (I = 2 m r^2 / 5), E_diss = E0 - Ep - Ek.  Arrays: pos, vel, omega
 * (3n each; omega may be NULL), mass, radius (n each).  g: gravity vector
 * (nonzero); H: initial column height. */
#define GRANULA_ENERGY_E0 0
#define GRANULA_ENERGY_EP 1
#define GRANULA_ENERGY_EK_TRANS 2
#define GRANULA_ENERGY_EK_ROT 3
#define GRANULA_ENERGY_DISS 4
#define GRANULA_ENERGY_COUNT 5
GRANULA_API int granula_energies(granula_ctx *ctx, size_t n, const double *pos, const double *vel,
                                 const double *omega, const double *mass, const double *radius, const double g[3],
                                 const double ref[3], double height, double *out);
/* The same over the free particles of ps (M is their total mass). */
GRANULA_API int granula_measure_energies(const granula_particles *ps, const double g[3], const double ref[3],
                                         double height, double *out);

/* Fluxes through a vertical section (thesis Eqs. 5.13-5.16).  A particle
 * crosses the plane x_axis = xs between two samples if its coordinate went
 * from below xs to at least xs (counted +1) or back (-1).  Crossings are
 * binned by their `up` coordinate after the step into nlayers equal layers
 * of [z_lo, z_hi) (crossings outside go to the total only).  For the total
 * (row 0) and each layer (rows 1..nlayers, bottom up) five values are
 * written, GRANULA_FLUX_COUNT per row:
 *   P  = (dE / dt) 2 / (M sqrt(g^3 H))   normalised kinetic-energy flux, Eq. 5.14
 *         (E = translational + rotational kinetic energy of the crossers)
 *   Fx, Fy, Fz = (dp / dt) / (M g)        normalised momentum flux, Eq. 5.16
 *   Q  = (dm / M) / (dt / sqrt(H / g))    normalised mass flux (thesis Fig. 5-29c)
 * with M the column mass, H its initial height, g = |gravity|.
 * x_before[n]: the particles' coordinate along axis at the previous sample;
 * pos, vel, omega (omega may be NULL), mass, radius: their state now;
 * dt: time between the samples.  out: (nlayers + 1) * GRANULA_FLUX_COUNT. */
#define GRANULA_FLUX_P 0
#define GRANULA_FLUX_FX 1
#define GRANULA_FLUX_FY 2
#define GRANULA_FLUX_FZ 3
#define GRANULA_FLUX_MASS 4
#define GRANULA_FLUX_COUNT 5
GRANULA_API int granula_section_flux(granula_ctx *ctx, size_t n, const double *x_before, const double *pos,
                                     const double *vel, const double *omega, const double *mass,
                                     const double *radius, int axis, double xs, int up, double z_lo, double z_hi,
                                     size_t nlayers, double dt, double M, double H, double g, double *out);

/* A section tracker over a particle system: remembers each free
 * particle's coordinate (by id) at the last sample, so that successive
 * calls of granula_section_sample give the fluxes over each interval. */
typedef struct granula_section granula_section;
/* Parameters as granula_section_flux; the first sample is taken now. */
GRANULA_API int granula_section_create(granula_particles *ps, int axis, double xs, int up, double z_lo,
                                       double z_hi, size_t nlayers, double M, double H, double g,
                                       granula_section **sec);
GRANULA_API int granula_section_destroy(granula_section *sec);
/* Fluxes since the previous sample (out as granula_section_flux; the
 * interval is the simulated time elapsed, which must be > 0).  Particles
 * added or removed in between are ignored. */
GRANULA_API int granula_section_sample(granula_section *sec, double *out);

/* ---- scene: end ---- */

/* ======================================================================
 * Output, checkpoint and restart
 * ====================================================================== */

/* ---- io: begin ---- */

/* Write callback: write n bytes from data; return 0 on success, nonzero on
 * failure (the calling function then returns GRANULA_E_IO). */
typedef int (*granula_write_fn)(void *user, const void *data, size_t n);
/* Read callback: read up to n bytes into buf; return the number of bytes
 * read (0 at end of stream), or (size_t)-1 on failure. */
typedef size_t (*granula_read_fn)(void *user, void *buf, size_t n);

/* ---- VTK XML output for ParaView ----
 *
 * A writer handle turns the public state of particles (and of a grid) into
 * VTK XML files that ParaView and VTK read natively: binary appended data,
 * header_type UInt64, each array compressed with zlib in 32 KiB blocks
 * (compressor="vtkZLibDataCompressor").  The writer keeps its scratch buffers
 * between calls: writing a frame no larger than an earlier one allocates
 * nothing through the context (the *_save_* forms: at most the temporary
 * file name, for paths over 4 KiB).  Blocks are compressed on the context's threads; the bytes are
 * the same for every thread count.
 *
 * Every file carries the simulated time as field data "TimeValue".  The
 * *_write_* forms stream the file through a write callback (called several
 * times, in order); the *_save_* forms write to a path, through a temporary
 * file "path.tmp" renamed over path on success, so that a failed save leaves
 * an existing file untouched.  Host-owned I/O: nothing is written unless the
 * host calls these. */
typedef struct granula_vtk granula_vtk;

/* Create a VTK writer in ctx, zlib level 1 (on particle data levels 6 and 9
 * were measured to save under 1.5 % of the size for 2-15 times the time;
 * docs/paraview.md). */
GRANULA_API int granula_vtk_create(granula_ctx *ctx, granula_vtk **vtk);
/* Destroy (NULL accepted). */
GRANULA_API int granula_vtk_destroy(granula_vtk *vtk);
/* zlib level 1 (fastest) .. 9 (smallest), or 0 for uncompressed binary
 * (no compressor attribute; each array is a UInt64 byte count + raw data). */
GRANULA_API int granula_vtk_set_compression(granula_vtk *vtk, int level);

/* Particles as PolyData (.vtp): one point and one vertex cell per particle,
 * in ascending id order.  Point data: "id" (Int64), "radius", "velocity",
 * "omega", "force", "fluid_force" (Float64; 1 or 3 components, the fields
 * GRANULA_P_*), "material", "coordination" (Int32), "fixed" (UInt8). */
GRANULA_API int granula_vtk_write_particles(granula_vtk *vtk, const granula_particles *ps, granula_write_fn write,
                                            void *user);
GRANULA_API int granula_vtk_save_particles(granula_vtk *vtk, const granula_particles *ps, const char *path);

/* Contacts of the last step as PolyData lines for force chains
 * (granula_particles_get_contacts order): contact c is the line from the
 * centre of particle i to the centre of j (to the contact point for a wall
 * contact), points 2c and 2c+1.  Cell data: "ids" (Int64, 2: id_i, id_j,
 * id_j = -1 - wall for a wall), "normal_force", "tangential_force" (Float64,
 * 3, force on i), "normal_force_magnitude" (Float64), "contact_point" (3). */
GRANULA_API int granula_vtk_write_contacts(granula_vtk *vtk, const granula_particles *ps, granula_write_fn write,
                                           void *user);
GRANULA_API int granula_vtk_save_contacts(granula_vtk *vtk, const granula_particles *ps, const char *path);

/* The fluid grid as ImageData (.vti): WholeExtent 0..n per axis, Origin =
 * lo, Spacing = the cell sizes (granula_grid_get_geometry); cell data, x
 * fastest: "velocity" (3), "pressure", "excess_pore_pressure", "porosity",
 * and with the k-epsilon model "k", "epsilon", "nu_t" (Float64).  The excess
 * pore pressure is p - p_ref - rho g . (x - x_ref) at the cell centres x,
 * with the grid's density and gravity; the reference is the fixed-pressure
 * face (GRANULA_BC_PRESSURE or _OUTFLOW) highest against gravity (x_ref its
 * centre, p_ref its value), or without one the centre of the box and the
 * mean cell pressure (docs/paraview.md). */
GRANULA_API int granula_vtk_write_grid(granula_vtk *vtk, const granula_grid *g, granula_write_fn write, void *user);
GRANULA_API int granula_vtk_save_grid(granula_vtk *vtk, const granula_grid *g, const char *path);

/* ---- .pvd collections (time series for ParaView) ----
 * A list of (time, file name) entries written as a ParaView collection.
 * File names are stored as given (copied); ParaView resolves relative names
 * against the directory of the .pvd file.  Rewriting the collection after
 * each frame lets ParaView open a run while it is in progress. */
typedef struct granula_pvd granula_pvd;

GRANULA_API int granula_pvd_create(granula_ctx *ctx, granula_pvd **pvd);
GRANULA_API int granula_pvd_destroy(granula_pvd *pvd);
/* Append an entry (time finite; file a non-empty null-terminated string
 * without control characters, copied). */
GRANULA_API int granula_pvd_add(granula_pvd *pvd, double time, const char *file);
/* Number of entries. */
GRANULA_API int granula_pvd_count(const granula_pvd *pvd, int64_t *n);
/* Write the collection through a callback, or to a path (via path.tmp). */
GRANULA_API int granula_pvd_write(const granula_pvd *pvd, granula_write_fn write, void *user);
GRANULA_API int granula_pvd_save(const granula_pvd *pvd, const char *path);

/* ---- io: end ---- */

/* ---- checkpoint: begin ---- */

/* Checkpoint and restart (docs/restart.md).  A checkpoint is a versioned,
 * self-describing stream: a 16-byte header ("GRNLCKPT", format major and
 * minor, kind), a zlib-compressed sequence of CRC-32-checked chunks, and a
 * CRC-32 of the whole.  It holds everything the next step depends on, so
 * that N steps give bitwise the same state as N/2 steps, save, load into a
 * fresh handle, N/2 steps.  Numbers are stored little-endian with their
 * exact bits: a checkpoint written on one host restarts bitwise on another
 * of the same floating-point behaviour.
 *
 * Save streams through a write callback (called many times, with blocks of
 * at most 16 KiB); load pulls through a read callback and expects the
 * checkpoint to be all the callback delivers (data after it is an error).
 * Load parses the whole stream into new memory first and only then replaces
 * the target's state, so a failed load (truncated, corrupted, foreign or
 * newer-major stream: GRANULA_E_FORMAT with a message naming what is wrong;
 * GRANULA_E_IO if the callback failed; GRANULA_E_NOMEM) leaves the target
 * exactly as it was.  Load needs memory for a second copy of the state.
 * Streams of an older or newer minor version of the same major load (chunks
 * and fields a reader does not know are skipped). */
#define GRANULA_CHECKPOINT_FORMAT_MAJOR 1
#define GRANULA_CHECKPOINT_FORMAT_MINOR 0

/* Save the complete state of a fluid grid: geometry, fluid properties,
 * gravity, boundary conditions, turbulence model, solver parameters, dt,
 * time, step, every field (face velocities, pressure, porosity and the
 * porosity of the last completed step, sources, exchange coefficient, k and
 * epsilon) and the diagnostics of the last step.  The grid is not changed.
 * Returns GRANULA_E_IO if the write callback fails. */
GRANULA_API int granula_grid_save(const granula_grid *g, granula_write_fn write, void *user);
/* Load a grid checkpoint into g, which must have the same number of cells
 * and the same box (bit for bit) as the grid that was saved: otherwise
 * GRANULA_E_FORMAT (an incompatible stream) and g is unchanged.  Everything
 * else (fluid, BCs, turbulence model, parameters, fields, time) is replaced
 * by the checkpoint's.  GRANULA_E_STATE while a coupler uses g. */
GRANULA_API int granula_grid_load(granula_grid *g, granula_read_fn read, void *user);
/* The same through a file: save writes "path.tmp" and renames it over path
 * only when complete, so a failed save leaves an existing checkpoint
 * intact.  GRANULA_E_IO (message with the system's reason) if the file
 * cannot be opened, written or renamed. */
GRANULA_API int granula_grid_save_file(const granula_grid *g, const char *path);
GRANULA_API int granula_grid_load_file(granula_grid *g, const char *path);

/* Save the complete state of a particle system: configuration (dt,
 * gravity, box, contact law, skin), materials and pair overrides, walls
 * (with velocity, motion origin and last forces), every particle in storage
 * order (id, material, fixed flag, position, radius, velocity, spin, force
 * and torque of the last step, energy accumulators, fluid-force fields),
 * the tangential, rolling and damping contact histories keyed by id pairs,
 * the neighbour-list state (positions at the last rebuild), time, step,
 * the id counter, lost count and energy accounts.  Not changed. */
GRANULA_API int granula_particles_save(const granula_particles *ps, granula_write_fn write, void *user);
/* Replace the whole state of ps (any particle system, e.g. a fresh one)
 * by a particle checkpoint; on failure ps is unchanged.  GRANULA_E_STATE if
 * a coupler uses ps. */
GRANULA_API int granula_particles_load(granula_particles *ps, granula_read_fn read, void *user);
/* Path helpers, as granula_grid_save_file / granula_grid_load_file. */
GRANULA_API int granula_particles_save_file(const granula_particles *ps, const char *path);
GRANULA_API int granula_particles_load_file(granula_particles *ps, const char *path);

/* Save a coupler together with the particle system and the grid it
 * borrows, as one checkpoint (kind 3): the coupler's settings (drag model,
 * C_d law, porosity method, smoothing and clamp, mode, substeps; also the
 * fluid and periodic axes, which the coupler takes again from the grid and
 * the particle box at every step), its counters (exchanges, coupled time, the last exchange
 * interval), in concurrent mode the reaction of the last DEM interval still
 * to be given to the fluid, the diagnostics of the last exchange and the
 * cumulative timing, followed by everything granula_particles_save and
 * granula_grid_save write.  Nothing is changed.  GRANULA_E_IO if the write
 * callback fails. */
GRANULA_API int granula_coupler_save(const granula_coupler *c, granula_write_fn write, void *user);
/* Load a coupler checkpoint into c and the two handles it borrows (e.g. a
 * fresh coupler created on a fresh particle system and a fresh grid of the
 * same cells and box as the saved one): the coupler's settings and state,
 * the whole particle state and the whole grid state are replaced, so that
 * granula_coupler_step continues bitwise as the saved run would have.  The
 * stream is parsed and validated completely before any of the three is
 * changed: on failure (GRANULA_E_FORMAT for a truncated, corrupted,
 * foreign, other-kind, newer-major or incompatible stream, e.g. of another
 * grid; GRANULA_E_IO; GRANULA_E_NOMEM) c, its particles and its grid are
 * all exactly as they were.  This is the way to restart borrowed handles
 * (granula_particles_load and granula_grid_load refuse them). */
GRANULA_API int granula_coupler_load(granula_coupler *c, granula_read_fn read, void *user);
/* Path helpers, as granula_grid_save_file / granula_grid_load_file. */
GRANULA_API int granula_coupler_save_file(const granula_coupler *c, const char *path);
GRANULA_API int granula_coupler_load_file(granula_coupler *c, const char *path);

/* ---- checkpoint: end ---- */

#ifdef __cplusplus
}
#endif

#endif /* GRANULA_H */
