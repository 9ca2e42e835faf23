/* Path-taking output helpers: write through a temporary file, then rename,
 * so that a failed save never leaves a truncated file in place of a good one. */
#include "io.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

typedef struct {
  FILE *f;
  int err; /* errno of the first failure */
} file_sink;

static int file_write(void *user, const void *data, size_t n) {
  file_sink *s = (file_sink *)user;
  if (n == 0) return 0;
  if (fwrite(data, 1, n, s->f) != n) {
    s->err = errno ? errno : EIO;
    return 1;
  }
  return 0;
}

int granula__save_file(granula_ctx *ctx, const char *who, const char *path, granula__emit_fn emit, void *arg) {
  if (!path || !path[0]) return granula__error(ctx, GRANULA_E_INVALID, "%s: path is NULL or empty", who);
  size_t len = strlen(path);
  char local[4096];
  char *tmp = len + 5 <= sizeof local ? local : granula__malloc(ctx, len + 5);
  if (!tmp) return granula__error(ctx, GRANULA_E_NOMEM, "%s: out of memory for the temporary file name", who);
  memcpy(tmp, path, len);
  memcpy(tmp + len, ".tmp", 5);
  errno = 0;
  file_sink s = {fopen(tmp, "wb"), 0};
  if (!s.f) {
    int e = errno;
    int st = granula__error(ctx, GRANULA_E_IO, "%s: cannot create '%s': %s", who, tmp, strerror(e));
    if (tmp != local) granula__free(ctx, tmp);
    return st;
  }
  int st = emit(arg, file_write, &s);
  int closed = fclose(s.f);
  if (st == GRANULA_OK && closed != 0)
    st = granula__error(ctx, GRANULA_E_IO, "%s: writing '%s' failed: %s", who, tmp, strerror(errno));
  else if (st == GRANULA_E_IO && s.err)
    st = granula__error(ctx, GRANULA_E_IO, "%s: writing '%s' failed: %s", who, tmp, strerror(s.err));
  if (st == GRANULA_OK && rename(tmp, path) != 0)
    st = granula__error(ctx, GRANULA_E_IO, "%s: cannot rename '%s' to '%s': %s", who, tmp, path, strerror(errno));
  if (st != GRANULA_OK) remove(tmp);
  if (tmp != local) granula__free(ctx, tmp);
  return st;
}

/* ---------------------------------------------------------------- buffers */
int granula__buf_reserve(granula_ctx *ctx, granula__buf *b, size_t extra) {
  if (extra > SIZE_MAX - b->len) return -1;
  size_t need = b->len + extra;
  if (need <= b->cap) return 0;
  size_t cap = b->cap ? b->cap : 4096;
  while (cap < need) cap = cap > SIZE_MAX / 2 ? need : cap * 2;
  unsigned char *p = granula__realloc(ctx, b->p, cap);
  if (!p) return -1;
  b->p = p;
  b->cap = cap;
  return 0;
}

int granula__buf_put(granula_ctx *ctx, granula__buf *b, const void *data, size_t n) {
  if (granula__buf_reserve(ctx, b, n)) return -1;
  if (n) memcpy(b->p + b->len, data, n);
  b->len += n;
  return 0;
}

int granula__buf_printf(granula_ctx *ctx, granula__buf *b, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(NULL, 0, fmt, ap);
  va_end(ap);
  if (n < 0 || granula__buf_reserve(ctx, b, (size_t)n + 1)) return -1;
  va_start(ap, fmt);
  vsnprintf((char *)b->p + b->len, (size_t)n + 1, fmt, ap);
  va_end(ap);
  b->len += (size_t)n;
  return 0;
}

int granula__buf_put_xml(granula_ctx *ctx, granula__buf *b, const char *s) {
  for (; *s; s++) {
    const char *e = NULL;
    switch (*s) {
    case '&': e = "&amp;"; break;
    case '<': e = "&lt;"; break;
    case '>': e = "&gt;"; break;
    case '"': e = "&quot;"; break;
    case '\'': e = "&apos;"; break;
    default: break;
    }
    if (e ? granula__buf_put(ctx, b, e, strlen(e)) : granula__buf_put(ctx, b, s, 1)) return -1;
  }
  return 0;
}

void granula__buf_free(granula_ctx *ctx, granula__buf *b) {
  granula__free(ctx, b->p);
  b->p = NULL;
  b->len = b->cap = 0;
}
