/* Context: allocator, logging, last error, handle bookkeeping. */
#include "ctx_internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void *default_alloc(void *user, void *ptr, size_t old_size, size_t new_size) {
  (void)user;
  (void)old_size;
  if (new_size == 0) {
    free(ptr);
    return NULL;
  }
  return realloc(ptr, new_size);
}

int granula_ctx_create_(granula_alloc_fn alloc, void *alloc_user, int header_version, granula_ctx **out) {
  if (!out) return GRANULA_E_INVALID;
  *out = NULL;
  /* 0.y: minor versions may change the ABI, so both must match. */
  if (header_version / 100 != GRANULA_VERSION_NUMBER / 100) return GRANULA_E_VERSION;
  if (!alloc) alloc = default_alloc;
  granula_ctx *ctx = alloc(alloc_user, NULL, 0, sizeof *ctx);
  if (!ctx) return GRANULA_E_NOMEM;
  memset(ctx, 0, sizeof *ctx);
  ctx->alloc = alloc;
  ctx->alloc_user = alloc_user;
  ctx->log_min = GRANULA_LOG_NONE;
  ctx->threads_requested = 1;
  if (pthread_mutex_init(&ctx->err_lock, NULL) != 0) {
    alloc(alloc_user, ctx, sizeof *ctx, 0);
    return GRANULA_E_THREAD;
  }
  atomic_init(&ctx->mem_in_use, 0);
  atomic_init(&ctx->mem_peak, 0);
  atomic_init(&ctx->live_handles, 0);
  *out = ctx;
  return GRANULA_OK;
}

int granula_ctx_destroy(granula_ctx *ctx) {
  if (!ctx) return GRANULA_OK;
  if (atomic_load(&ctx->live_handles) > 0)
    return granula__error(ctx, GRANULA_E_STATE, "granula_ctx_destroy: %d handle(s) made from this context are still alive",
                          atomic_load(&ctx->live_handles));
  granula__pool_destroy(ctx);
  pthread_mutex_destroy(&ctx->err_lock);
  ctx->alloc(ctx->alloc_user, ctx, sizeof *ctx, 0);
  return GRANULA_OK;
}

int granula_ctx_set_log(granula_ctx *ctx, int min_level, granula_log_fn fn, void *user) {
  if (!ctx) return GRANULA_E_INVALID;
  if (min_level < GRANULA_LOG_DEBUG || min_level > GRANULA_LOG_NONE)
    return granula__error(ctx, GRANULA_E_INVALID, "granula_ctx_set_log: level %d is not a GRANULA_LOG_* value", min_level);
  pthread_mutex_lock(&ctx->err_lock);
  ctx->log_fn = fn;
  ctx->log_user = user;
  ctx->log_min = fn ? min_level : GRANULA_LOG_NONE;
  pthread_mutex_unlock(&ctx->err_lock);
  return GRANULA_OK;
}

int granula_ctx_last_error(const granula_ctx *ctx, char *buf, size_t bufsize) {
  if (!ctx) {
    if (buf && bufsize) buf[0] = '\0';
    return GRANULA_E_INVALID;
  }
  granula_ctx *c = (granula_ctx *)ctx; /* the lock is not part of the logical state */
  pthread_mutex_lock(&c->err_lock);
  int st = c->err_status;
  if (buf && bufsize) {
    size_t len = strlen(c->err_msg);
    if (len >= bufsize) len = bufsize - 1;
    memcpy(buf, c->err_msg, len);
    buf[len] = '\0';
  }
  pthread_mutex_unlock(&c->err_lock);
  return st;
}

int granula_ctx_clear_error(granula_ctx *ctx) {
  if (!ctx) return GRANULA_E_INVALID;
  pthread_mutex_lock(&ctx->err_lock);
  ctx->err_status = GRANULA_OK;
  ctx->err_msg[0] = '\0';
  pthread_mutex_unlock(&ctx->err_lock);
  return GRANULA_OK;
}

int granula_ctx_memory(const granula_ctx *ctx, int64_t *in_use, int64_t *peak) {
  if (!ctx) return GRANULA_E_INVALID;
  if (in_use) *in_use = (int64_t)atomic_load(&((granula_ctx *)ctx)->mem_in_use);
  if (peak) *peak = (int64_t)atomic_load(&((granula_ctx *)ctx)->mem_peak);
  return GRANULA_OK;
}

int granula__log_enabled(const granula_ctx *ctx, int level) { return ctx && ctx->log_fn && level >= ctx->log_min; }

static void vlog_locked(granula_ctx *ctx, int level, const char *msg) {
  if (ctx->log_fn && level >= ctx->log_min) ctx->log_fn(ctx->log_user, level, msg);
}

int granula__error(granula_ctx *ctx, int status, const char *fmt, ...) {
  if (!ctx) return status;
  pthread_mutex_lock(&ctx->err_lock);
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(ctx->err_msg, sizeof ctx->err_msg, fmt, ap);
  va_end(ap);
  ctx->err_status = status;
  vlog_locked(ctx, GRANULA_LOG_ERROR, ctx->err_msg);
  pthread_mutex_unlock(&ctx->err_lock);
  return status;
}

void granula__log(granula_ctx *ctx, int level, const char *fmt, ...) {
  if (!granula__log_enabled(ctx, level)) return;
  char msg[GRANULA__ERRMSG];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  pthread_mutex_lock(&ctx->err_lock);
  vlog_locked(ctx, level, msg);
  pthread_mutex_unlock(&ctx->err_lock);
}

/* ---- allocation: a 16-byte header in front of each block keeps its size ---- */
#define HDR 16

static void track(granula_ctx *ctx, long long delta) {
  long long now = atomic_fetch_add(&ctx->mem_in_use, delta) + delta;
  long long peak = atomic_load(&ctx->mem_peak);
  while (now > peak && !atomic_compare_exchange_weak(&ctx->mem_peak, &peak, now)) {
  }
}

int granula__mul_size(size_t n, size_t size, size_t *out) {
  if (size && n > SIZE_MAX / size) return -1;
  *out = n * size;
  return 0;
}

void *granula__malloc(granula_ctx *ctx, size_t size) {
  if (size > SIZE_MAX - HDR) return NULL;
  unsigned char *p = ctx->alloc(ctx->alloc_user, NULL, 0, size + HDR);
  if (!p) return NULL;
  memcpy(p, &size, sizeof size);
  track(ctx, (long long)size);
  return p + HDR;
}

void *granula__calloc(granula_ctx *ctx, size_t count, size_t size) {
  size_t total;
  if (granula__mul_size(count, size, &total)) return NULL;
  void *p = granula__malloc(ctx, total);
  if (p) memset(p, 0, total);
  return p;
}

void *granula__realloc(granula_ctx *ctx, void *ptr, size_t size) {
  if (!ptr) return granula__malloc(ctx, size);
  if (size > SIZE_MAX - HDR) return NULL;
  unsigned char *base = (unsigned char *)ptr - HDR;
  size_t old;
  memcpy(&old, base, sizeof old);
  unsigned char *p = ctx->alloc(ctx->alloc_user, base, old + HDR, size + HDR);
  if (!p) return NULL;
  memcpy(p, &size, sizeof size);
  track(ctx, (long long)size - (long long)old);
  return p + HDR;
}

void granula__free(granula_ctx *ctx, void *ptr) {
  if (!ptr) return;
  unsigned char *base = (unsigned char *)ptr - HDR;
  size_t old;
  memcpy(&old, base, sizeof old);
  track(ctx, -(long long)old);
  ctx->alloc(ctx->alloc_user, base, old + HDR, 0);
}

void *granula__malloc_aligned(granula_ctx *ctx, size_t size) {
  if (size > SIZE_MAX - 64) return NULL;
  unsigned char *raw = granula__malloc(ctx, size + 64);
  if (!raw) return NULL;
  uintptr_t a = ((uintptr_t)raw + 64) & ~(uintptr_t)63; /* at least 16 bytes above raw */
  unsigned char *p = (unsigned char *)a;
  memcpy(p - sizeof raw, &raw, sizeof raw);
  return p;
}

void granula__free_aligned(granula_ctx *ctx, void *ptr) {
  if (!ptr) return;
  unsigned char *raw;
  memcpy(&raw, (unsigned char *)ptr - sizeof raw, sizeof raw);
  granula__free(ctx, raw);
}

void granula__ctx_retain(granula_ctx *ctx) { atomic_fetch_add(&ctx->live_handles, 1); }
void granula__ctx_release(granula_ctx *ctx) { atomic_fetch_sub(&ctx->live_handles, 1); }
