/* In-memory write and read callbacks for the checkpoint tests
 * (granula_write_fn / granula_read_fn): a growing buffer that can be told
 * to fail after k writes, and a source that hands out bounded pieces and
 * can fail at a given offset. */
#ifndef GRANULA_CHECK_MEMSTREAM_H
#define GRANULA_CHECK_MEMSTREAM_H

#include <check.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  unsigned char *data;
  size_t len, cap;
  int fail_after; /* write callback fails after this many calls (< 0: never) */
  int calls;
} membuf;

static inline int mem_write(void *user, const void *p, size_t n) {
  membuf *m = user;
  if (m->fail_after >= 0 && m->calls >= m->fail_after) return 1;
  m->calls++;
  if (m->len + n > m->cap) {
    size_t c = m->cap ? m->cap : 4096;
    while (c < m->len + n) c *= 2;
    m->data = realloc(m->data, c);
    ck_assert_ptr_nonnull(m->data);
    m->cap = c;
  }
  memcpy(m->data + m->len, p, n);
  m->len += n;
  return 0;
}

typedef struct {
  const unsigned char *data;
  size_t len, pos;
  size_t piece;    /* at most this many bytes per call (0: as many as asked) */
  long fail_at;    /* the callback fails once pos reaches this (< 0: never) */
} memsrc;

static inline size_t mem_read(void *user, void *buf, size_t n) {
  memsrc *s = user;
  if (s->fail_at >= 0 && s->pos >= (size_t)s->fail_at) return (size_t)-1;
  size_t m = s->len - s->pos;
  if (m > n) m = n;
  if (s->piece && m > s->piece) m = s->piece;
  memcpy(buf, s->data + s->pos, m);
  s->pos += m;
  return m;
}

static inline memsrc src_of(const unsigned char *d, size_t n) {
  memsrc s = {d, n, 0, 0, -1};
  return s;
}

#endif
