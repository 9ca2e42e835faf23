/* The context structure, shared by ctx.c and threads.c only. */
#ifndef GRANULA_CTX_INTERNAL_H
#define GRANULA_CTX_INTERNAL_H

#include "core.h"
#include <pthread.h>
#include <stdatomic.h>

#define GRANULA__ERRMSG 1024

struct granula__pool; /* threads.c */

struct granula_ctx {
  granula_alloc_fn alloc;
  void *alloc_user;

  granula_log_fn log_fn;
  void *log_user;
  int log_min;

  pthread_mutex_t err_lock;
  int err_status;
  char err_msg[GRANULA__ERRMSG];

  atomic_llong mem_in_use;
  atomic_llong mem_peak;
  atomic_int live_handles;

  int threads_requested; /* as set: 0 = all cores */
  struct granula__pool *pool;
};

void granula__pool_destroy(granula_ctx *ctx);

#endif
