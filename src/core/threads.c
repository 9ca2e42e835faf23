/* Per-context pthread pool, started lazily.  One job at a time: the caller
 * publishes (fn, arg, n, grain), bumps an atomic generation counter, runs
 * chunk 0 itself and waits until every worker has finished its chunk.
 *
 * Hand-off: a worker that has finished a job spins on the generation
 * counter (with a pause instruction) for up to GRANULA__SPIN_NS, so that
 * the back-to-back passes of a time step are handed over in well under a
 * microsecond; after that it sleeps on a condition variable, so an idle
 * pool burns no CPU.  The caller waits for the workers the same way.  The
 * sleep/wake protocol: a sleeper announces itself (atomic counter) and then
 * re-checks the condition under the mutex; the waker changes the condition
 * and then, if it sees a sleeper, broadcasts under the mutex.  With
 * sequentially consistent atomics one of the two always sees the other, so
 * no wake-up is lost.  The chunking does not depend on the hand-off. */
#include "ctx_internal.h"

#include <sched.h>
#include <stdatomic.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define GR_PAUSE() _mm_pause()
#elif defined(__aarch64__)
#define GR_PAUSE() __asm__ __volatile__("yield")
#else
#define GR_PAUSE() ((void)0)
#endif

/* How long an idle thread spins before it sleeps (ns). */
#ifndef GRANULA__SPIN_NS
#define GRANULA__SPIN_NS 20000
#endif

typedef struct {
  double budget; /* ns; 0: block at once */
  unsigned waits;
} spin_state;

struct granula__pool {
  int nworkers; /* threads besides the caller */
  pthread_t *threads;
  pthread_mutex_t lock;
  pthread_cond_t start, done;
  atomic_ulong generation; /* bumped once per job */
  atomic_int pending;      /* workers still running the current job */
  atomic_int quit;
  atomic_int sleepers;     /* workers asleep (or about to be) on `start` */
  atomic_int caller_sleeps; /* the caller is asleep (or about to be) on `done` */
  spin_state caller_spin;   /* the caller's spin budget (see spin_adapt) */
  /* the current job (written before the generation bump, read after it) */
  granula__range_fn fn;
  void *arg;
  int64_t n, grain;
  int nchunks;
};

struct worker_arg {
  struct granula__pool *pool;
  int index; /* 1..nworkers */
};

static double now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

static void chunk_range(int64_t n, int64_t grain, int nchunks, int k, int64_t *b, int64_t *e) {
  int64_t nblocks = (n + grain - 1) / grain;
  int64_t b0 = nblocks * k / nchunks, b1 = nblocks * (k + 1) / nchunks;
  *b = b0 * grain;
  *e = b1 * grain < n ? b1 * grain : n;
}

/* Spin-wait step i of a wait that started at *t0: pause; every 16 steps
 * look at the clock.  Returns 0 once `budget` ns are used up.  (No
 * sched_yield: on a busy machine a thread that yields in a loop loses its
 * scheduling priority, and a sleeper that is woken gains it.) */
static int spin_step(unsigned i, double *t0, double budget) {
  if (budget <= 0) return 0;
  GR_PAUSE();
  if ((i & 15) != 0) return 1;
  double t = now_ns();
  if (*t0 == 0) *t0 = t;
  return t - *t0 <= budget;
}

/* Adaptive spin budget (as adaptive mutexes do): a wait that ended while
 * spinning doubles it (up to GRANULA__SPIN_NS), one that had to sleep
 * halves it, and below GRANULA__SPIN_MIN_NS it drops to 0 (block at once).
 * On an idle machine the partner thread is running and the spin wins; on
 * an oversubscribed one the partner is often descheduled -- maybe waiting
 * for the very core we spin on -- and the pool falls back to blocking
 * hand-offs, probing with a full spin every 64th wait. */
#define GRANULA__SPIN_MIN_NS 2000.0

static double spin_budget(spin_state *st) {
  st->waits++;
  if (st->budget > 0) return st->budget;
  /* a probe must outlast one wake-up of the partner, or blocking would be
   * absorbing (a sleeping partner never answers a short spin) */
  return (st->waits & 63) == 0 ? GRANULA__SPIN_NS : 0.0;
}

static void spin_adapt(spin_state *st, int spun) {
  double b = st->budget;
  if (spun)
    b = b > 0 ? 2 * b : GRANULA__SPIN_MIN_NS;
  else
    b = 0.5 * b < GRANULA__SPIN_MIN_NS ? 0.0 : 0.5 * b;
  st->budget = b > GRANULA__SPIN_NS ? GRANULA__SPIN_NS : b;
}

/* Spin until the generation differs from `seen` or quit is set; 1 if it
 * did within the spin budget. */
static int spin_for_job(struct granula__pool *pool, unsigned long seen, double budget) {
  double t0 = 0;
  for (unsigned i = 1;; i++) {
    if (atomic_load(&pool->generation) != seen || atomic_load(&pool->quit)) return 1;
    if (!spin_step(i, &t0, budget)) return 0;
  }
}

static void *worker_main(void *p) {
  struct worker_arg *wa = p;
  struct granula__pool *pool = wa->pool;
  int index = wa->index;
  unsigned long seen = 0;
  spin_state sp = {GRANULA__SPIN_NS, 0};
  for (;;) {
    int spun = spin_for_job(pool, seen, spin_budget(&sp));
    spin_adapt(&sp, spun);
    if (!spun) {
      pthread_mutex_lock(&pool->lock);
      atomic_fetch_add(&pool->sleepers, 1);
      while (!atomic_load(&pool->quit) && atomic_load(&pool->generation) == seen) pthread_cond_wait(&pool->start, &pool->lock);
      atomic_fetch_sub(&pool->sleepers, 1);
      pthread_mutex_unlock(&pool->lock);
    }
    if (atomic_load(&pool->quit)) return NULL;
    seen = atomic_load(&pool->generation);
    granula__range_fn fn = pool->fn;
    void *arg = pool->arg;
    int64_t n = pool->n, grain = pool->grain;
    int nchunks = pool->nchunks;

    if (index < nchunks) {
      int64_t b, e;
      chunk_range(n, grain, nchunks, index, &b, &e);
      if (b < e) fn(arg, b, e, index);
    }

    if (atomic_fetch_sub(&pool->pending, 1) == 1 && atomic_load(&pool->caller_sleeps)) {
      pthread_mutex_lock(&pool->lock);
      pthread_cond_signal(&pool->done);
      pthread_mutex_unlock(&pool->lock);
    }
  }
}

static int online_cores(void) {
  long c = sysconf(_SC_NPROCESSORS_ONLN);
  return c < 1 ? 1 : (c > 1024 ? 1024 : (int)c);
}

int granula_ctx_set_threads(granula_ctx *ctx, int nthreads) {
  if (!ctx) return GRANULA_E_INVALID;
  if (nthreads < 0 || nthreads > 1024)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_ctx_set_threads: %d is not in [0, 1024]", nthreads);
  if (nthreads != ctx->threads_requested) {
    granula__pool_destroy(ctx); /* restarted lazily with the new size */
    ctx->threads_requested = nthreads;
  }
  return GRANULA_OK;
}

int granula__threads(const granula_ctx *ctx) {
  if (ctx->pool) return ctx->pool->nworkers + 1;
  return ctx->threads_requested == 0 ? online_cores() : ctx->threads_requested;
}

int granula_ctx_get_threads(const granula_ctx *ctx, int *nthreads) {
  if (!ctx || !nthreads) return GRANULA_E_INVALID;
  *nthreads = granula__threads(ctx);
  return GRANULA_OK;
}

static void pool_stop(granula_ctx *ctx, struct granula__pool *pool, int started) {
  pthread_mutex_lock(&pool->lock);
  atomic_store(&pool->quit, 1);
  pthread_cond_broadcast(&pool->start);
  pthread_mutex_unlock(&pool->lock);
  for (int i = 0; i < started; i++) pthread_join(pool->threads[i], NULL);
  pthread_cond_destroy(&pool->start);
  pthread_cond_destroy(&pool->done);
  pthread_mutex_destroy(&pool->lock);
  granula__free(ctx, pool->threads);
  granula__free(ctx, pool);
}

void granula__pool_destroy(granula_ctx *ctx) {
  if (!ctx->pool) return;
  struct granula__pool *pool = ctx->pool;
  ctx->pool = NULL;
  pool_stop(ctx, pool, pool->nworkers);
}

/* Start the pool; on any failure run with as many workers as started. */
static void pool_start(granula_ctx *ctx) {
  int want = (ctx->threads_requested == 0 ? online_cores() : ctx->threads_requested) - 1;
  if (want <= 0) return;
  struct granula__pool *pool = granula__calloc(ctx, 1, sizeof *pool);
  if (!pool) goto fail;
  /* worker args live after the thread array */
  pool->threads = granula__malloc(ctx, (size_t)want * (sizeof(pthread_t) + sizeof(struct worker_arg)));
  if (!pool->threads) {
    granula__free(ctx, pool);
    goto fail;
  }
  if (pthread_mutex_init(&pool->lock, NULL) || pthread_cond_init(&pool->start, NULL) ||
      pthread_cond_init(&pool->done, NULL)) {
    granula__free(ctx, pool->threads);
    granula__free(ctx, pool);
    goto fail;
  }
  atomic_init(&pool->generation, 0);
  atomic_init(&pool->pending, 0);
  atomic_init(&pool->quit, 0);
  atomic_init(&pool->sleepers, 0);
  atomic_init(&pool->caller_sleeps, 0);
  pool->caller_spin.budget = GRANULA__SPIN_NS;
  struct worker_arg *args = (struct worker_arg *)(pool->threads + want);
  int started = 0;
  for (; started < want; started++) {
    args[started].pool = pool;
    args[started].index = started + 1;
    if (pthread_create(&pool->threads[started], NULL, worker_main, &args[started]) != 0) break;
  }
  if (started == 0) {
    pool_stop(ctx, pool, 0);
    goto fail;
  }
  if (started < want) granula__log(ctx, GRANULA_LOG_WARN, "thread pool: started %d of %d worker threads", started, want);
  pool->nworkers = started;
  ctx->pool = pool;
  return;
fail:
  granula__log(ctx, GRANULA_LOG_WARN, "thread pool: could not start worker threads; running on the calling thread");
  ctx->threads_requested = 1;
}

void granula__parallel_for(granula_ctx *ctx, int64_t n, int64_t grain, granula__range_fn fn, void *arg) {
  if (n <= 0) return;
  if (grain < 1) grain = 1;
  if (!ctx->pool && ctx->threads_requested != 1) pool_start(ctx);
  struct granula__pool *pool = ctx->pool;
  int64_t nblocks = (n + grain - 1) / grain;
  if (!pool || nblocks < 2) {
    fn(arg, 0, n, 0);
    return;
  }
  int nchunks = pool->nworkers + 1;
  if (nblocks < nchunks) nchunks = (int)nblocks;
  pool->fn = fn;
  pool->arg = arg;
  pool->n = n;
  pool->grain = grain;
  pool->nchunks = nchunks;
  atomic_store(&pool->pending, pool->nworkers);
  atomic_fetch_add(&pool->generation, 1); /* publishes the job (seq_cst) */
  if (atomic_load(&pool->sleepers) > 0) {
    pthread_mutex_lock(&pool->lock);
    pthread_cond_broadcast(&pool->start);
    pthread_mutex_unlock(&pool->lock);
  }

  int64_t b, e;
  chunk_range(n, grain, nchunks, 0, &b, &e);
  if (b < e) fn(arg, b, e, 0);

  /* wait for the workers: spin, then sleep */
  double t0 = 0, budget = spin_budget(&pool->caller_spin);
  int spun = 1;
  for (unsigned i = 1; atomic_load(&pool->pending) > 0; i++) {
    if (spin_step(i, &t0, budget)) continue;
    spun = 0;
    pthread_mutex_lock(&pool->lock);
    atomic_store(&pool->caller_sleeps, 1);
    while (atomic_load(&pool->pending) > 0) pthread_cond_wait(&pool->done, &pool->lock);
    atomic_store(&pool->caller_sleeps, 0);
    pthread_mutex_unlock(&pool->lock);
    break;
  }
  spin_adapt(&pool->caller_spin, spun);
}

/* ------------------------------------------------------------------ dynamic blocks */

typedef struct {
  granula__range_fn fn;
  void *arg;
  int64_t n, grain;
  char pad0[64];
  atomic_llong next; /* the next unclaimed block (own cache line) */
  char pad1[64];
} dyn_job;

static void dyn_run(void *arg, int64_t b, int64_t e, int worker) {
  (void)b;
  (void)e;
  dyn_job *j = arg;
  for (;;) {
    const int64_t k = (int64_t)atomic_fetch_add(&j->next, 1);
    const int64_t lo = k * j->grain;
    if (lo >= j->n) return;
    const int64_t hi = lo + j->grain < j->n ? lo + j->grain : j->n;
    j->fn(j->arg, lo, hi, worker);
  }
}

void granula__parallel_for_dynamic(granula_ctx *ctx, int64_t n, int64_t grain, granula__range_fn fn, void *arg) {
  if (n <= 0) return;
  if (grain < 1) grain = 1;
  const int64_t nblocks = (n + grain - 1) / grain;
  const int T = granula__threads(ctx);
  if (T < 2 || nblocks < 2) {
    fn(arg, 0, n, 0);
    return;
  }
  dyn_job j;
  j.fn = fn;
  j.arg = arg;
  j.n = n;
  j.grain = grain;
  atomic_init(&j.next, 0);
  /* one chunk per thread, each claiming blocks until none are left */
  granula__parallel_for(ctx, nblocks < T ? nblocks : T, 1, dyn_run, &j);
}

/* ------------------------------------------------------------------ barrier */

/* How long a barrier waiter spins before it yields between checks (ns). */
#ifndef GRANULA__BARRIER_SPIN_NS
#define GRANULA__BARRIER_SPIN_NS 50000
#endif

void granula__barrier_wait(granula__barrier *b, int *local) {
  const int s = !*local;
  *local = s;
  if (atomic_fetch_add(&b->arrived, 1) == b->count - 1) {
    atomic_store(&b->arrived, 0);
    atomic_store(&b->sense, s);
    return;
  }
  /* spin (pause; the clock every 64 checks), then yield between checks: a
   * yield is a system call (~2 us on a VM), too slow to answer a partner
   * that is about to arrive, but it lets a descheduled partner run */
  double t0 = 0;
  for (unsigned i = 1; atomic_load_explicit(&b->sense, memory_order_acquire) != s; i++) {
    if (t0 < 0) {
      sched_yield();
      continue;
    }
    GR_PAUSE();
    if ((i & 63) != 0) continue;
    const double t = now_ns();
    if (t0 == 0)
      t0 = t;
    else if (t - t0 > GRANULA__BARRIER_SPIN_NS)
      t0 = -1;
  }
}
