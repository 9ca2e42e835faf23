/* Internal shared machinery: context, errors, logging, allocation, threads.
 * Not installed.  Internal non-static symbols are prefixed granula__ and have
 * hidden visibility (the linker version script exports granula_* only). */
#ifndef GRANULA_CORE_H
#define GRANULA_CORE_H

#include "../../granula.h"
#include <stdarg.h>
#include <stdint.h>

#if defined(__GNUC__)
#define GRANULA__PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define GRANULA__PRINTF(a, b)
#endif

/* ---- errors and logging ---- */
/* Record status + message as the context's last error, pass it to the log
 * callback at GRANULA_LOG_ERROR, and return status.  Thread-safe. */
int granula__error(granula_ctx *ctx, int status, const char *fmt, ...) GRANULA__PRINTF(3, 4);
/* Log a message (no error recorded).  Thread-safe. */
void granula__log(granula_ctx *ctx, int level, const char *fmt, ...) GRANULA__PRINTF(3, 4);
/* Nonzero if a message at this level would reach the host (to skip
 * formatting work). */
int granula__log_enabled(const granula_ctx *ctx, int level);

/* ---- allocation (through the host's hook; sizes tracked) ---- */
/* All return NULL on failure; none records an error (the caller does, so
 * that the message names the operation).  granula__free(ctx, NULL) is a no-op.
 * Blocks are 16-byte aligned; granula__malloc_aligned gives 64-byte
 * alignment and must be released with granula__free_aligned. */
void *granula__malloc(granula_ctx *ctx, size_t size);
void *granula__calloc(granula_ctx *ctx, size_t count, size_t size);
void *granula__realloc(granula_ctx *ctx, void *ptr, size_t size);
void granula__free(granula_ctx *ctx, void *ptr);
void *granula__malloc_aligned(granula_ctx *ctx, size_t size);
void granula__free_aligned(granula_ctx *ctx, void *ptr);
/* n * size with overflow check: returns 0 and sets *out, or -1 on overflow. */
int granula__mul_size(size_t n, size_t size, size_t *out);

/* ---- handle bookkeeping: a context refuses destruction while handles live ---- */
void granula__ctx_retain(granula_ctx *ctx);
void granula__ctx_release(granula_ctx *ctx);

/* ---- threads ---- */
/* Work function: process items [begin, end) as worker number `worker`
 * (0 = the calling thread). */
typedef void (*granula__range_fn)(void *arg, int64_t begin, int64_t end, int worker);

/* The number of workers parallel_for will use (>= 1). */
int granula__threads(const granula_ctx *ctx);

/* Run fn over [0, n) split into granula__threads(ctx) contiguous chunks,
 * each a multiple of `grain` items (except the last).  Returns when all
 * chunks are done.  Starts the pool on first use; if a worker cannot be
 * started the work runs on fewer threads (logged at WARN).
 * Never fails.  Not reentrant: fn must not call parallel_for. */
void granula__parallel_for(granula_ctx *ctx, int64_t n, int64_t grain, granula__range_fn fn, void *arg);

/* Like granula__parallel_for, but the items go out in blocks of `grain`
 * claimed one at a time by whichever thread is free (an atomic counter):
 * for passes whose cost per item varies a lot (neighbour rows in a dense
 * and a dilute region).  fn may run several times per worker and in any
 * order, so it must write only per-item results (no reductions). */
void granula__parallel_for_dynamic(granula_ctx *ctx, int64_t n, int64_t grain, granula__range_fn fn, void *arg);

/* A sense-reversing barrier for a fixed team of `count` threads that are
 * all running (inside one parallel_for job, one chunk each).  A waiter
 * spins with a pause instruction for up to ~50 us (the other thread is
 * about to arrive), then yields the core between checks (an
 * oversubscribed machine).  Zero-initialise, set count, then
 * granula__barrier_wait(b, &local) with a per-thread int local = 0. */
typedef struct {
  _Atomic int arrived, sense;
  int count;
} granula__barrier;
void granula__barrier_wait(granula__barrier *b, int *local);

/* Fixed block size for deterministic reductions: partial sums over blocks
 * of GRANULA__BLOCK items, then summed in block order, independent of the
 * number of threads. */
#define GRANULA__BLOCK 2048

#endif
