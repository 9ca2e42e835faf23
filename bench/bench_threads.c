/* Thread-pool hand-off cost: microseconds per granula__parallel_for call
 * with an empty work function (so the number is the pool's overhead alone),
 * on 1 and 2 threads, for
 *  - back-to-back calls (the passes of a time step: workers are spinning),
 *  - calls after the pool went idle for 1 ms (workers asleep on the
 *    condition variable: the wake-up path),
 *  - a small pass over N doubles (y += a x, N = 4096) to show the break-even.
 * The machine is shared: the calls run in batches of 200; the table gives
 * the best batch (the cost when both threads had a core) and the median
 * batch (what a busy machine gives).
 * Usage: bench_threads [calls=20000] [reps=5] */
#include "granula.h"
#include "core/core.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp_d(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

/* best and median per-call microseconds over batches of `batch` calls */
static void batches(granula_ctx *ctx, long calls, long batch, int64_t n, int64_t grain, granula__range_fn fn, void *arg,
                    double *best, double *median) {
  long nb = calls / batch > 0 ? calls / batch : 1;
  double *t = malloc((size_t)nb * sizeof *t);
  for (long b = 0; b < nb; b++) {
    double t0 = now();
    for (long k = 0; k < batch; k++) granula__parallel_for(ctx, n, grain, fn, arg);
    t[b] = (now() - t0) / (double)batch * 1e6;
  }
  qsort(t, (size_t)nb, sizeof *t, cmp_d);
  *best = t[0];
  *median = t[nb / 2];
  free(t);
}

static void noop(void *arg, int64_t b, int64_t e, int worker) {
  (void)arg;
  (void)b;
  (void)e;
  (void)worker;
}

typedef struct {
  double *x, *y, a;
} axpy_arg;

static void axpy(void *arg, int64_t b, int64_t e, int worker) {
  axpy_arg *p = arg;
  (void)worker;
  for (int64_t i = b; i < e; i++) p->y[i] += p->a * p->x[i];
}

int main(int argc, char **argv) {
  long calls = argc > 1 ? atol(argv[1]) : 20000;
  int reps = argc > 2 ? atoi(argv[2]) : 5;
  if (calls < 1 || reps < 1) return 1;
  enum { N = 4096 };
  (void)memset;
  static double x[N], y[N];
  for (int i = 0; i < N; i++) x[i] = 1e-3 * i;
  printf("granula %s thread-pool bench: best of %d x %ld calls; microseconds per parallel_for call\n",
         granula_version_string(), reps, calls);
  printf("%3s %22s %22s %22s\n", "thr", "back-to-back", "after 1 ms idle", "axpy 4096");
  printf("%3s %11s %10s %11s %10s %11s %10s\n", "", "best", "median", "best", "median", "best", "median");
  for (int thr = 1; thr <= 2; thr++) {
    granula_ctx *ctx;
    if (granula_ctx_create(NULL, NULL, &ctx) || granula_ctx_set_threads(ctx, thr)) return 1;
    granula__parallel_for(ctx, 2, 1, noop, NULL); /* start the pool */
    double b2b[2], ax[2], idle[2];
    batches(ctx, calls * reps, 200, 2, 1, noop, NULL, &b2b[0], &b2b[1]);
    axpy_arg a = {x, y, 1e-9};
    batches(ctx, calls * reps / 4, 200, N, 256, axpy, &a, &ax[0], &ax[1]);
    /* wake-up path: sleep 1 ms (longer than the spin budget), then one call */
    int ni = 50 * reps;
    double *ti = malloc((size_t)ni * sizeof *ti);
    for (int k = 0; k < ni; k++) {
      struct timespec ts = {0, 1000000};
      nanosleep(&ts, NULL);
      double t1 = now();
      granula__parallel_for(ctx, 2, 1, noop, NULL);
      ti[k] = (now() - t1) * 1e6;
    }
    qsort(ti, (size_t)ni, sizeof *ti, cmp_d);
    idle[0] = ti[0];
    idle[1] = ti[ni / 2];
    free(ti);
    printf("%3d %11.3f %10.3f %11.3f %10.3f %11.3f %10.3f\n", thr, b2b[0], b2b[1], idle[0], idle[1], ax[0], ax[1]);
    granula_ctx_destroy(ctx);
  }
  return 0;
}
