/* Context, status codes, version, logging, allocation and the thread pool. */
#include "check_util.h"
#include "core/core.h"

#include <string.h>

START_TEST(version_matches_header) {
  ck_assert_int_eq(granula_version_number(), GRANULA_VERSION_NUMBER);
  ck_assert_str_eq(granula_version_string(), GRANULA_VERSION_STRING);
}
END_TEST

START_TEST(version_mismatch_refused) {
  granula_ctx *c = (granula_ctx *)1;
  ck_assert_int_eq(granula_ctx_create_(NULL, NULL, GRANULA_VERSION_NUMBER + 100, &c), GRANULA_E_VERSION);
  ck_assert_ptr_null(c);
  ck_assert_int_eq(granula_ctx_create_(NULL, NULL, GRANULA_VERSION_NUMBER, NULL), GRANULA_E_INVALID);
}
END_TEST

START_TEST(status_table) {
  ck_assert_str_eq(granula_status_name(GRANULA_OK), "GRANULA_OK");
  ck_assert_str_eq(granula_status_name(GRANULA_E_NOMEM), "GRANULA_E_NOMEM");
  ck_assert_str_eq(granula_status_name(GRANULA_E_FORMAT), "GRANULA_E_FORMAT");
  ck_assert_str_eq(granula_status_name(12345), "GRANULA_UNKNOWN");
  ck_assert_str_eq(granula_strerror(GRANULA_E_NOMEM), "out of memory");
  ck_assert_str_eq(granula_strerror(-999), "unknown status");
  /* values are fixed forever (append-only) */
  ck_assert_int_eq(GRANULA_E_NOMEM, -1);
  ck_assert_int_eq(GRANULA_E_INVALID, -2);
  ck_assert_int_eq(GRANULA_E_STATE, -3);
  ck_assert_int_eq(GRANULA_E_VERSION, -4);
  ck_assert_int_eq(GRANULA_E_UNSTABLE, -5);
  ck_assert_int_eq(GRANULA_E_FORMAT, -6);
}
END_TEST

typedef struct {
  int calls;
  int level;
  char last[256];
} log_rec;

static void rec_log(void *user, int level, const char *msg) {
  log_rec *r = user;
  r->calls++;
  r->level = level;
  strncpy(r->last, msg, sizeof r->last - 1);
}

START_TEST(errors_and_log) {
  granula_ctx *c = gr_ctx();
  log_rec r = {0};
  char buf[64];
  ck_assert_int_eq(granula_ctx_last_error(c, buf, sizeof buf), GRANULA_OK);
  ck_assert_str_eq(buf, "");
  ck_assert_int_eq(granula_ctx_set_log(c, 99, rec_log, &r), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_ctx_last_error(c, buf, sizeof buf), GRANULA_E_INVALID);
  ck_assert_ptr_nonnull(strstr(buf, "level 99"));
  ck_assert_int_eq(granula_ctx_set_log(c, GRANULA_LOG_WARN, rec_log, &r), GRANULA_OK);
  ck_assert_int_eq(granula_ctx_set_threads(c, -3), GRANULA_E_INVALID);
  ck_assert_int_eq(r.calls, 1);
  ck_assert_int_eq(r.level, GRANULA_LOG_ERROR);
  ck_assert_ptr_nonnull(strstr(r.last, "-3"));
  granula__log(c, GRANULA_LOG_INFO, "below the threshold");
  ck_assert_int_eq(r.calls, 1);
  /* truncation always terminates */
  char tiny[4];
  ck_assert_int_eq(granula_ctx_last_error(c, tiny, sizeof tiny), GRANULA_E_INVALID);
  ck_assert_uint_eq(strlen(tiny), 3);
  ck_assert_int_eq(granula_ctx_last_error(c, NULL, 0), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_ctx_clear_error(c), GRANULA_OK);
  ck_assert_int_eq(granula_ctx_last_error(c, buf, sizeof buf), GRANULA_OK);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
  ck_assert_int_eq(granula_ctx_destroy(NULL), GRANULA_OK);
}
END_TEST

START_TEST(allocator_hook_and_accounting) {
  gr_fail_alloc a = {-1, 0, 0};
  granula_ctx *c = NULL;
  ck_assert_int_eq(granula_ctx_create(gr_fail_alloc_fn, &a, &c), GRANULA_OK);
  ck_assert_int_eq(a.live, 1);
  int64_t use, peak;
  void *p = granula__malloc(c, 1000);
  ck_assert_ptr_nonnull(p);
  p = granula__realloc(c, p, 5000);
  ck_assert_ptr_nonnull(p);
  void *q = granula__malloc_aligned(c, 100);
  ck_assert_uint_eq((uintptr_t)q % 64, 0);
  granula_ctx_memory(c, &use, &peak);
  ck_assert_int_eq(use, 5000 + 100 + 64);
  granula__free(c, p);
  granula__free_aligned(c, q);
  granula_ctx_memory(c, &use, &peak);
  ck_assert_int_eq(use, 0);
  ck_assert_int_ge(peak, 5164);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
  ck_assert_int_eq(a.live, 0);
  /* failure on the very first allocation */
  gr_fail_alloc z = {0, 0, 0};
  ck_assert_int_eq(granula_ctx_create(gr_fail_alloc_fn, &z, &c), GRANULA_E_NOMEM);
  ck_assert_ptr_null(c);
  ck_assert_int_eq(z.live, 0);
}
END_TEST

START_TEST(handles_keep_context_alive) {
  granula_ctx *c = gr_ctx();
  granula__ctx_retain(c);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_E_STATE);
  granula__ctx_release(c);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
}
END_TEST

/* A parallel sum in fixed blocks gives the same bits on any thread count. */
typedef struct {
  const double *x;
  double *partial;
  int64_t n;
  int hits[8];
} sum_job;

static void sum_blocks(void *arg, int64_t b, int64_t e, int worker) {
  sum_job *j = arg;
  j->hits[worker]++;
  for (int64_t blk = b; blk < e; blk++) {
    double s = 0;
    int64_t lo = blk * GRANULA__BLOCK, hi = lo + GRANULA__BLOCK < j->n ? lo + GRANULA__BLOCK : j->n;
    for (int64_t i = lo; i < hi; i++) s += j->x[i];
    j->partial[blk] = s;
  }
}

static double block_sum(int threads, const double *x, int64_t n, int *workers_used) {
  granula_ctx *c = gr_ctx();
  ck_assert_int_eq(granula_ctx_set_threads(c, threads), GRANULA_OK);
  int64_t nb = (n + GRANULA__BLOCK - 1) / GRANULA__BLOCK;
  sum_job j = {x, calloc((size_t)nb, sizeof(double)), n, {0}};
  for (int rep = 0; rep < 50; rep++) granula__parallel_for(c, nb, 1, sum_blocks, &j);
  double s = 0;
  for (int64_t b = 0; b < nb; b++) s += j.partial[b];
  *workers_used = 0;
  for (int w = 0; w < 8; w++) *workers_used += j.hits[w] > 0;
  int nt;
  granula_ctx_get_threads(c, &nt);
  ck_assert_int_eq(nt, threads);
  free(j.partial);
  ck_assert_int_eq(granula_ctx_destroy(c), GRANULA_OK);
  return s;
}

START_TEST(thread_pool_deterministic) {
  int64_t n = 1000003;
  double *x = malloc((size_t)n * sizeof *x);
  unsigned s = 12345;
  for (int64_t i = 0; i < n; i++) {
    s = s * 1103515245u + 12345u;
    x[i] = (double)(s >> 8) * 1e-7 - 800.0;
  }
  int w1, w2, w3;
  double a = block_sum(1, x, n, &w1), b = block_sum(2, x, n, &w2), c = block_sum(3, x, n, &w3);
  ck_assert_int_eq(w1, 1);
  ck_assert_int_eq(w2, 2);
  ck_assert_int_eq(w3, 3);
  ck_assert(memcmp(&a, &b, sizeof a) == 0);
  ck_assert(memcmp(&a, &c, sizeof a) == 0);
  free(x);
}
END_TEST

Suite *granula_suite_core(void) {
  Suite *s = suite_create("core");
  TCase *t = tcase_create("core");
  tcase_add_test(t, version_matches_header);
  tcase_add_test(t, version_mismatch_refused);
  tcase_add_test(t, status_table);
  tcase_add_test(t, errors_and_log);
  tcase_add_test(t, allocator_hook_and_accounting);
  tcase_add_test(t, handles_keep_context_alive);
  tcase_add_test(t, thread_pool_deterministic);
  suite_add_tcase(s, t);
  return s;
}
