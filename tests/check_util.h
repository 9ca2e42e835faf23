/* Shared helpers for the Check test suites. */
#ifndef GRANULA_CHECK_UTIL_H
#define GRANULA_CHECK_UTIL_H

#include <check.h>
#include <math.h>
#include <stdlib.h>

#include "granula.h"

/* Assert a granula call succeeds, printing the context's message if not. */
#define GR_OK(ctx, call)                                                                 \
  do {                                                                                   \
    int gr_st_ = (call);                                                                 \
    if (gr_st_ != GRANULA_OK) {                                                          \
      char gr_msg_[1024];                                                                \
      granula_ctx_last_error((ctx), gr_msg_, sizeof gr_msg_);                            \
      ck_abort_msg("%s failed: %s (%s)", #call, granula_status_name(gr_st_), gr_msg_);   \
    }                                                                                    \
  } while (0)

/* Relative difference |a - b| / max(|b|, tiny). */
static inline double gr_reldiff(double a, double b) {
  double d = fabs(b) > 1e-300 ? fabs(b) : 1e-300;
  return fabs(a - b) / d;
}

/* A context with fresh state, in the test's own process (Check forks). */
static inline granula_ctx *gr_ctx(void) {
  granula_ctx *c = NULL;
  ck_assert_int_eq(granula_ctx_create(NULL, NULL, &c), GRANULA_OK);
  return c;
}

/* Allocator that fails once `budget` successful allocations have been made
 * (resizes count as allocations, frees never fail).  Tracks live blocks. */
typedef struct {
  long budget; /* allocations allowed before failing; < 0 = unlimited */
  long count;  /* allocations made */
  long live;   /* blocks currently allocated */
} gr_fail_alloc;

static inline void *gr_fail_alloc_fn(void *user, void *ptr, size_t old_size, size_t new_size) {
  gr_fail_alloc *a = (gr_fail_alloc *)user;
  (void)old_size;
  if (new_size == 0) {
    if (ptr) a->live--;
    free(ptr);
    return NULL;
  }
  if (a->budget >= 0 && a->count >= a->budget) return NULL;
  a->count++;
  void *p = realloc(ptr, new_size);
  if (p && !ptr) a->live++;
  return p;
}

#endif
