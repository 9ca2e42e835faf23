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
#define GRANULA_G_EXCHANGE 5 /* 1, implicit exchange coefficient beta >= 0, kg/(m^3 s): adds -beta u */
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
/* Destroy (NULL accepted). */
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

/* ---- grid: end ---- */

/* ======================================================================
 * Coupler: DEM-CFD
 * ====================================================================== */

/* ---- coupler: begin ---- */

typedef struct granula_coupler granula_coupler;

/* ---- coupler: end ---- */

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
 * by the checkpoint's. */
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

/* ---- checkpoint: end ---- */

#ifdef __cplusplus
}
#endif

#endif /* GRANULA_H */
