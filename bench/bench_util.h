/* Helpers shared by the bench programs: a failing call ends the program with its status and
 * message (a bench has no use for a half-run scene), a monotonic clock, and an in-memory stream
 * for the checkpoint callbacks (granula_write_fn / granula_read_fn). */
#ifndef GRANULA_BENCH_UTIL_H
#define GRANULA_BENCH_UTIL_H

#include "granula.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define CHECK(ctx, call)                                                                  \
  do {                                                                                    \
    int st_ = (call);                                                                     \
    if (st_) {                                                                            \
      char m_[512];                                                                       \
      granula_ctx_last_error(ctx, m_, sizeof m_);                                         \
      fprintf(stderr, "%s failed: %s (%s)\n", #call, granula_status_name(st_), m_);       \
      exit(1);                                                                            \
    }                                                                                     \
  } while (0)

static inline double bench_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* a growing buffer: written from n = 0, read from pos = 0 */
typedef struct {
  unsigned char *d;
  size_t n, cap, pos;
} bench_mem;

static inline int bench_mem_write(void *user, const void *p, size_t n) {
  bench_mem *m = user;
  if (m->n + n > m->cap) {
    size_t c = m->cap ? 2 * m->cap : 1 << 20;
    while (c < m->n + n) c *= 2;
    unsigned char *q = realloc(m->d, c);
    if (!q) return 1;
    m->d = q;
    m->cap = c;
  }
  memcpy(m->d + m->n, p, n);
  m->n += n;
  return 0;
}

static inline size_t bench_mem_read(void *user, void *buf, size_t n) {
  bench_mem *m = user;
  size_t k = m->n - m->pos < n ? m->n - m->pos : n;
  memcpy(buf, m->d + m->pos, k);
  m->pos += k;
  return k;
}

#endif
