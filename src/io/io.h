/* Internal helpers shared by the output writers (src/io). */
#ifndef GRANULA_IO_H
#define GRANULA_IO_H

#include "../core/core.h"

/* Produce a whole file through a write callback; returns a status (and has
 * recorded the error in ctx). */
typedef int (*granula__emit_fn)(void *arg, granula_write_fn write, void *user);

/* Run emit into "path.tmp", then rename it over path.  On failure the
 * temporary file is removed and an existing path is left as it was.
 * `who` names the public function for messages. */
int granula__save_file(granula_ctx *ctx, const char *who, const char *path, granula__emit_fn emit, void *arg);

/* A growable byte buffer allocated through the context. */
typedef struct {
  unsigned char *p;
  size_t len, cap;
} granula__buf;

/* Make room for `extra` more bytes; 0 or -1 (out of memory, buffer unchanged). */
int granula__buf_reserve(granula_ctx *ctx, granula__buf *b, size_t extra);
/* Append n bytes / a formatted string; 0 or -1 (out of memory). */
int granula__buf_put(granula_ctx *ctx, granula__buf *b, const void *data, size_t n);
int granula__buf_printf(granula_ctx *ctx, granula__buf *b, const char *fmt, ...) GRANULA__PRINTF(3, 4);
/* Append s with the XML attribute specials & < > " ' escaped. */
int granula__buf_put_xml(granula_ctx *ctx, granula__buf *b, const char *s);
void granula__buf_free(granula_ctx *ctx, granula__buf *b);

#endif
