/* Per-context pthread pool, started lazily.  One job at a time: the caller
 * publishes (fn, arg, n, grain), bumps a generation counter, runs chunk 0
 * itself and waits until every worker has finished its chunk. */
#include "ctx_internal.h"

#include <string.h>
#include <unistd.h>

struct granula__pool {
  int nworkers; /* threads besides the caller */
  pthread_t *threads;
  pthread_mutex_t lock;
  pthread_cond_t start, done;
  unsigned long generation;
  int pending;
  int quit;
  /* the current job */
  granula__range_fn fn;
  void *arg;
  int64_t n, grain;
  int nchunks;
};

struct worker_arg {
  struct granula__pool *pool;
  int index; /* 1..nworkers */
};

static void chunk_range(int64_t n, int64_t grain, int nchunks, int k, int64_t *b, int64_t *e) {
  int64_t nblocks = (n + grain - 1) / grain;
  int64_t b0 = nblocks * k / nchunks, b1 = nblocks * (k + 1) / nchunks;
  *b = b0 * grain;
  *e = b1 * grain < n ? b1 * grain : n;
}

static void *worker_main(void *p) {
  struct worker_arg *wa = p;
  struct granula__pool *pool = wa->pool;
  int index = wa->index;
  unsigned long seen = 0;
  for (;;) {
    pthread_mutex_lock(&pool->lock);
    while (!pool->quit && pool->generation == seen) pthread_cond_wait(&pool->start, &pool->lock);
    if (pool->quit) {
      pthread_mutex_unlock(&pool->lock);
      return NULL;
    }
    seen = pool->generation;
    granula__range_fn fn = pool->fn;
    void *arg = pool->arg;
    int64_t n = pool->n, grain = pool->grain;
    int nchunks = pool->nchunks;
    pthread_mutex_unlock(&pool->lock);

    if (index < nchunks) {
      int64_t b, e;
      chunk_range(n, grain, nchunks, index, &b, &e);
      if (b < e) fn(arg, b, e, index);
    }

    pthread_mutex_lock(&pool->lock);
    if (--pool->pending == 0) pthread_cond_signal(&pool->done);
    pthread_mutex_unlock(&pool->lock);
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
  pool->quit = 1;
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
  pthread_mutex_lock(&pool->lock);
  pool->fn = fn;
  pool->arg = arg;
  pool->n = n;
  pool->grain = grain;
  pool->nchunks = nchunks;
  pool->pending = pool->nworkers;
  pool->generation++;
  pthread_cond_broadcast(&pool->start);
  pthread_mutex_unlock(&pool->lock);

  int64_t b, e;
  chunk_range(n, grain, nchunks, 0, &b, &e);
  if (b < e) fn(arg, b, e, 0);

  pthread_mutex_lock(&pool->lock);
  while (pool->pending > 0) pthread_cond_wait(&pool->done, &pool->lock);
  pthread_mutex_unlock(&pool->lock);
}
