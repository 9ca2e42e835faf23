/* Internal state of the DEM engine (granula_particles).  Not installed.
 *
 * Layout (see docs/dem-implementation.md):
 *  - per-particle arrays, structure of arrays, indexed by a storage slot.
 *    Slots 0..nlocal-1 are owned particles (re-sorted in cell order at every
 *    neighbour rebuild), slots nlocal..nlocal+nghost-1 are ghosts (periodic
 *    images, or -- later -- particles imported from a neighbouring subdomain).
 *  - the dynamic state (positions, velocities, forces, contact histories,
 *    energy accumulators) is double buffered: a step reads buffer `cur` and
 *    writes buffer `cur ^ 1`, and the buffers are swapped only when the whole
 *    step validated.  A step that fails (GRANULA_E_UNSTABLE) leaves the
 *    state exactly at the last good step, at no extra memory traffic.
 *  - a half Verlet list (CSR, owner i, partner j > i or a ghost) with the
 *    contact history stored in the pair slots; forces of a pair are computed
 *    once, the force on the owner is summed in registers, the reaction on the
 *    partner is stored in the pair slot and gathered per particle over a
 *    reverse list in a fixed order: bitwise identical for any thread count.
 */
#ifndef GRANULA_PARTICLES_INTERNAL_H
#define GRANULA_PARTICLES_INTERNAL_H

#include "../core/core.h"

#include <stdint.h>

#define GR_PI 3.14159265358979323846
#define GR_NKEYS 11 /* material keys 1..GR_NKEYS */
#define GR_MAXWORKERS 64
/* Slots per block of the external work's partial sums (wpart): every kick and drift range starts
 * at a multiple of it (the pool's grain of 256, the region's aligned splits), so each block is
 * summed by one worker in slot order: the same sums for any thread count. */
#define GR_WBLOCK 64

/* Material: indexed by key (slot 0 unused). */
typedef struct {
  double v[GR_NKEYS + 1];
} gr_material;

/* An override of a pair value (granula_particles_set_pair). */
typedef struct {
  int a, b, key;
  double value;
} gr_pair_override;

/* Mixed pair parameters, precomputed at commit (material.c). */
typedef struct {
  double kn, ks, mu;      /* linear springs, Coulomb coefficient */
  double beta_ks, eta;    /* rolling: K_r = beta_ks * rbar^2, M_p = eta rbar |F_n| */
  double cn, ct;          /* 2 zeta sqrt(k): damping coefficient = c sqrt(m_eff) (linear) */
  double zn, zt;          /* fractions of critical damping */
  double estar, gstar;    /* Hertz-Mindlin effective moduli */
  double beta;            /* rolling stiffness factor (Hertz: K_r = beta S_t rbar^2) */
} gr_pair;

/* A plane wall. */
typedef struct {
  int active;
  int mat;
  double p0[3];  /* point at the time origin of its motion */
  double n[3];   /* unit normal (particles live on this side) */
  double v[3];   /* velocity */
  double t0;     /* simulated time at which p0 was recorded */
  double force[2][3]; /* force the particles exerted on it, last step (double buffered) */
  double p_build[3];  /* point at the last list build */
  double pcur[3];     /* point at the end of the step being computed */
} gr_wall;

/* Per-worker scratch of a step (no false sharing: padded). */
typedef struct {
  double maxdisp2;
  double wall_f[3];
  int64_t bad_slot;      /* slot of the first offender, -1 if none */
  int bad_kind;          /* 0 none, 1 overlap, 2 NaN */
  double bad_value;
  int64_t bad_other;     /* partner slot, or -1 - wall */
  int64_t bad_x;         /* drift: first slot of the range with a non-finite position, -1 if none */
  double nmaxdisp2;      /* the same two for the next step's drift fused into this step's kick */
  int64_t nbad_x;
  void *batch;           /* the contact kernel's pair batch (gr_batch, 64-byte aligned; NULL until
                            granula__batches_ensure), kept across steps */
  char pad[64];
} gr_worker;


/* A carried contact history (keyed by ids), used across rebuilds. */
typedef struct {
  int64_t a, b;    /* owner id, partner id (or -1 - wall index) */
  double s[3];     /* tangential spring force on the owner */
  double r[3];     /* rolling moment on the owner */
  double fd[3];    /* damping force on the owner, last step */
} gr_carry;

typedef void (*gr_pair_kernel)(granula_particles *ps, int64_t begin, int64_t end, gr_worker *w);

struct granula_particles {
  granula_ctx *ctx;
  int users; /* handles (couplers) that borrow this system: destroy refuses while > 0 */

  /* ---- configuration ---- */
  double dt;
  double kdt; /* dt seen by the kernels (0 for a force evaluation without a step) */
  int forces_valid; /* f[cur], t[cur] are the forces of the committed state */
  int contacts_valid; /* touch/history/reactions in buffer rbuf match the list */
  double g[3];
  int has_box;
  double lo[3], hi[3];
  int periodic[3];
  int law; /* GRANULA_CONTACT_* */
  double skin_user; /* <= 0: automatic */

  int nmat, cap_mat;
  gr_material *mat;
  int nover, cap_over;
  gr_pair_override *over;

  int nwall, cap_wall;
  gr_wall *wall;

  /* ---- derived at commit ---- */
  int committed;      /* pair tables, masses and kernel selection current */
  int nmat_table;
  gr_pair *pair;      /* nmat x nmat, row major */
  int use_rolling, use_damping;
  int energy_off; /* granula_particles_set_energy_tracking(ps, 0): the linear kernels skip dissipation */
  gr_pair_kernel kernel;
  double skin, cutoff_max; /* skin; max interaction distance 2 R_max + skin */
  double dt_crit;
  double rmax;

  /* ---- particles ---- */
  int64_t nlocal, nghost, cap_local, cap_all;
  int64_t next_id;
  int cur; /* committed buffer */
  int rbuf; /* buffer holding touch flags, histories and reactions of the committed state */
  /* double-buffered dynamic state */
  double *x[2];   /* 4 per slot: x y z radius (cap_all) */
  double *v[2];   /* 3 (cap_all) */
  double *w[2];   /* 3 (cap_all) */
  double *f[2];   /* 3 (cap_local) */
  double *t[2];   /* 3 (cap_local) */
  double *diss[2]; /* 1 cumulative dissipated energy (cap_local) */
  double *vp, *wp;  /* 3+3, velocities predicted at the force time (allocated when a damping
                       kernel is first committed: has_pred) */
  int has_pred;
  /* spare state buffer (cap_all): the closing half kick of a step also
   * drifts the next step into it (the committed buffers stay intact until
   * the step validated); then it is swapped with the buffer the next step
   * writes.  Dead outside a run of steps (never permuted or compacted). */
  double *xs, *vs, *ws;
  /* the external work of the steps in flight (energy tracking on and the work changing): partial
   * sums over fixed blocks of GR_WBLOCK slots, 3 per block (cap_all doubles, spare like xs):
   * wpart[3k + wpsel] the drift's half kicks of the step being computed, wpart[3k + (wpsel ^ 1)]
   * the next step's drift (fused kick; wpsel flips at the commit), wpart[3k + 2] the closing half
   * kicks and the moving walls' work.  The commit of a step adds them in block order to
   * wext_removed (the only store of the work: there is none per slot). */
  double *wpart;
  int wpsel;
  /* static-ish per slot */
  double *mass;     /* cap_all */
  double *inv_mass; /* cap_all, 0 for fixed */
  double *inv_inertia; /* cap_local, 0 for fixed */
  int *matid;       /* cap_all */
  int64_t *id;      /* cap_all */
  unsigned char *fixed; /* cap_local */
  double *xbuild;   /* 3, positions at last build (cap_local) */
  double *own;      /* 8: force, torque on the owner from its own pairs and walls, dissipation
                       and wall work of the step (one cache line per particle) */
  int *ncontact;    /* contacts of the last step per slot (cap_local, computed on demand) */
  /* optional fluid-force fields (allocated when first set) */
  int has_fluid;
  double *fext;     /* 3 */
  double *dragc;    /* 1 */
  double *dragu;    /* 3 */
  /* F_ext + c (u - v) of the last step, 3 per slot: not written by the
   * steps; while ffluid_stale is set it equals the same expression over the
   * current fields, and it is filled (granula__ps_fluid_freeze) before the
   * host changes v, c, u or F_ext */
  double *ffluid;
  int ffluid_stale;
  /* derived drag factors of one half kick, 2 per slot: om = 1 - e^-x and
   * kf = (dt/2) phi(x) / m with x = c dt / (2 m), phi(x) = (1 - e^-x) / x.
   * Recomputed at step entry when drag_valid is 0 (a change of c, F_ext,
   * mass or fixed flag clears it) or dt changed; never stored. */
  double *dragk;
  int drag_valid;
  double drag_dt;
  int fluid_mode; /* 0: no fluid force, 1: F_ext only, 2: drag (+ F_ext) */

  /* ghosts */
  int64_t *ghost_src;  /* local slot of the source, per ghost (cap ghost) */
  double *ghost_shift; /* 4 per ghost (the 4th is 0: x + shift in one 4-wide add) */
  int64_t cap_ghost, cap_ghost_shift;

  /* rank (ascending id) bookkeeping */
  int64_t *rank_id;  /* ids of live particles ascending, nlocal entries (cap_local) */
  int32_t *slot_of_id; /* next_id entries, -1 if removed */
  int64_t cap_slot_of_id;

  /* ---- neighbour list ---- */
  int list_valid;
  int64_t npairs, cap_pairs;
  int64_t *pfirst;     /* nlocal + 1 */
  int32_t *pj;         /* partner slot (local or ghost) */
  int32_t *pown;       /* owner slot of each pair (the kernels walk the pairs of a block flat) */
  unsigned char *touch[2];
  double *hs[2];       /* 3 per pair tangential spring force on the owner */
  double *hr[2];       /* 3 per pair rolling moment on the owner (only if rolling) */
  double *hd[2];       /* 3 per pair damping force on the owner (only if damping; energy bookkeeping) */
  double *rreact;      /* 6 per pair, in reverse-list order: force, torque on the partner */
  unsigned char *rflag; /* per pair, reverse-list order: reaction written this step */
  int32_t *revpos;     /* position of pair k in the reverse list */
  int rflag_dirty;     /* rflag left set by a kernel pass without gather */
  int64_t *rfirst;     /* reverse list: nlocal + 1 */
  int64_t cap_pfirst, cap_rfirst, cap_wfirst;
  /* wall list: per owner slot */
  int64_t nwpairs, cap_wpairs;
  int64_t *wfirst;     /* nlocal + 1 */
  int32_t *wj;         /* wall index */
  unsigned char *wtouch[2];
  double *whs[2];      /* 3 */
  double *whr[2];      /* 3 */
  double *whd[2];      /* 3 */
  double *wreact[2];   /* 3: force on the wall */
  /* cell grid */
  int64_t ncell, cap_cell;
  int64_t *cell_first; /* ncell + 1 */
  int32_t *cell_items;
  int64_t cap_items;
  double glo[3], ginv;
  int64_t gn[3];
  /* task partition for the pair pass */
  int ntasks;
  int64_t task_first[GR_MAXWORKERS + 1];
  int64_t gather_first[GR_MAXWORKERS + 1]; /* ranges of the kick pass (its own cost model) */
  int64_t *scratch_i64; int64_t cap_scratch_i64;
  void *scratch; size_t cap_scratch;
  /* carried histories */
  int have_carry;
  int64_t ncarry, cap_carry;
  gr_carry *carry;
  int64_t *hash; int64_t cap_hash;

  /* ---- counters and measures ---- */
  double time;
  int64_t step;
  double lost;
  double diss_removed; /* accumulator of removed particles */
  double wext_removed; /* the cumulative external work (GRANULA_M_EXTERNAL_WORK): the steps' block
                          partials of wpart, added at each commit (removed particles keep theirs) */
  int64_t rebuilds;
  double t_neigh, t_force, t_integ; /* seconds */
  gr_worker workers[GR_MAXWORKERS];
};

/* ---- particles.c ---- */
/* A borrowing handle (the coupler) registers (+1) and unregisters (-1)
 * itself; granula_particles_destroy returns GRANULA_E_STATE while any are
 * registered.  Returns the new count. */
int granula__particles_use(granula_particles *ps, int delta);
/* Mass and moment of inertia of slot s from its radius and density. */
void granula__ps_set_mass(granula_particles *ps, int64_t s);
int granula__ps_grow_local(granula_particles *ps, int64_t need);
int granula__ps_grow_all(granula_particles *ps, int64_t need);
/* The contact kernel's pair batch of workers 0 .. n-1 (contact_linear.c): allocated once and
 * set to finite values, kept across steps (the lanes past a batch's end read stale entries);
 * GRANULA_E_NOMEM with a message naming fn; nothing else changes.  Freed by
 * granula__batches_free. */
int granula__batches_ensure(granula_particles *ps, int n, const char *fn);
void granula__batches_free(granula_particles *ps);
int granula__grow(granula_ctx *ctx, void **p, int64_t *cap, int64_t need, size_t elsize);
int granula__ps_commit(granula_particles *ps, const char *fn);
/* The fluid force F_ext + c (u - v) of slot s at the end of the last step. */
void granula__ps_fluid_force(const granula_particles *ps, int64_t s, double out[3]);
/* Store the fluid forces of the last step before v, c, u or F_ext change. */
void granula__ps_fluid_freeze(granula_particles *ps);
/* Allocate the predicted-velocity arrays of the damping kernels. */
int granula__ps_ensure_pred(granula_particles *ps);
void granula__ps_invalidate(granula_particles *ps);
double granula__now(void);

/* ---- material.c ---- */
void granula__material_defaults(gr_material *m);
int granula__material_key_ok(int key);
int granula__material_value_ok(int key, double value);
int granula__pair_tables(granula_particles *ps, const char *fn);
const char *granula__material_key_name(int key);

/* ---- neighbor.c ---- */
int granula__neighbor_rebuild(granula_particles *ps, const char *fn);
int granula__extract_history(granula_particles *ps, const char *fn);
double granula__wall_offset(const granula_particles *ps, const gr_wall *wl, double *p);

/* ---- periodic.c ---- */
/* One imported particle record (periodic image or, later, an MPI neighbour's particle). */
typedef struct {
  int64_t src;      /* local source slot (periodic) or -1 (remote) */
  double shift[3];
} gr_ghost_rec;
int granula__periodic_ghosts(granula_particles *ps, const char *fn);
void granula__ghost_forward(granula_particles *ps, int buf);
void granula__ghost_forward_range(granula_particles *ps, double *x, double *v, double *w, int64_t b, int64_t e);
void granula__periodic_wrap(granula_particles *ps);
int granula__periodic_check(granula_particles *ps, const char *fn);

/* ---- contact kernels ---- */
gr_pair_kernel granula__linear_kernel(int rolling, int damping);
gr_pair_kernel granula__hertz_kernel(int rolling, int damping);
/* Elastic energy of contacts (measure.c uses these). */
double granula__linear_elastic(const granula_particles *ps);
double granula__hertz_elastic(const granula_particles *ps);
double granula__rolling_elastic(const granula_particles *ps);

/* ---- walls.c ---- */
void granula__wall_point(const granula_particles *ps, const gr_wall *wl, double t, double p[3]);

/* ---- integrate.c ---- */
int granula__integrate(granula_particles *ps, int64_t nsteps);

/* ---- measure.c ---- */
int granula__contact_geometry(const granula_particles *ps, int64_t k, double *delta, double n[3],
                              double *rbar, double *branch);

#endif
