/* Checkpoint streams (internal; docs/restart.md describes the format).
 *
 *   header  (16 bytes, uncompressed): "GRNLCKPT", u16 major, u16 minor, u32 kind
 *   deflate (zlib format) stream of chunks:
 *       tag (4 bytes), u64 payload length, payload, u32 CRC-32 of the payload
 *     ... and a last chunk "END\0" whose payload is the u64 number of chunks before it
 *   trailer (4 bytes, uncompressed): u32 CRC-32 of the header and the compressed bytes
 *
 * Every integer is little-endian; a double travels as the little-endian
 * bytes of its IEEE-754 bit pattern, so values round-trip bit for bit on any
 * host.  The writer streams through the host's write callback with no
 * allocation beyond zlib's own state (through the context's allocator); a
 * chunk's length is declared when it is opened and checked when it is
 * closed.  The reader pulls through the read callback; every get_* refuses to
 * run past the payload of the current chunk (GRANULA_E_FORMAT), and unknown
 * chunks of the same major version are skipped after their CRC is checked.
 *
 * Both objects carry a sticky status: after the first failure every call
 * returns it again and does nothing, so a sequence of calls may be checked
 * once at the end (but check before using a value read to size memory). */
#ifndef GRANULA_STREAM_H
#define GRANULA_STREAM_H

#include "core.h"

#include <stddef.h>
#include <stdint.h>

#include <zlib.h>

#define GRANULA__CKPT_MAGIC "GRNLCKPT"
#define GRANULA__CKPT_MAJOR 1
#define GRANULA__CKPT_MINOR 0
#define GRANULA__CKPT_PARTICLES 1u
#define GRANULA__CKPT_GRID 2u
#define GRANULA__CKPT_COUPLER 3u
/* No chunk may claim more than this (1 TiB): a sanity bound on lengths read. */
#define GRANULA__CKPT_MAX_CHUNK ((uint64_t)1 << 40)

/* A 4-character tag as a u32 (first character in the low byte). */
#define GRANULA__TAG(a, b, c, d) \
  ((uint32_t)(unsigned char)(a) | (uint32_t)(unsigned char)(b) << 8 | (uint32_t)(unsigned char)(c) << 16 | \
   (uint32_t)(unsigned char)(d) << 24)

#define GRANULA__STREAM_BUF 16384

typedef struct granula__wstream {
  granula_ctx *ctx;
  const char *fn; /* public function name, for messages */
  granula_write_fn write;
  void *user;
  z_stream z;
  int zinit;
  int status;
  uint32_t crc_all;   /* CRC-32 of every byte handed to the host */
  int in_chunk;
  uint32_t tag;
  uint64_t declared, written; /* payload bytes of the open chunk */
  uint32_t crc_chunk;
  uint64_t nchunks;
  size_t nstage;
  unsigned char stage[GRANULA__STREAM_BUF]; /* uncompressed bytes waiting for deflate */
  unsigned char out[GRANULA__STREAM_BUF];   /* compressed bytes waiting for the host */
} granula__wstream;

typedef struct granula__rstream {
  granula_ctx *ctx;
  const char *fn;
  granula_read_fn read;
  void *user;
  z_stream z;
  int zinit;
  int status;
  int z_end;          /* inflate reached the end of the deflate stream */
  int eof;            /* the read callback returned 0 */
  uint32_t kind;
  unsigned minor;
  uint32_t crc_all;   /* CRC-32 of the raw bytes consumed so far (header + compressed) */
  int in_chunk;
  uint32_t tag;
  uint64_t length, left; /* payload of the current chunk: total, not yet read */
  uint32_t crc_chunk;
  uint64_t nchunks;
  size_t inpos, inlen;   /* raw input buffer */
  size_t outpos, outlen; /* inflated bytes not yet consumed */
  unsigned char in[GRANULA__STREAM_BUF];
  unsigned char out[GRANULA__STREAM_BUF];
} granula__rstream;

/* Render a tag for messages ("GFLD"; non-printable bytes as '?'). */
void granula__tag_str(uint32_t tag, char out[5]);

/* ---- writer ---- */
/* Write the header and start deflate.  w may live on the stack (it is about
 * 33 KiB) or be allocated by the caller.  Always call wstream_finish or
 * wstream_abort afterwards, even on failure. */
int granula__wstream_open(granula__wstream *w, granula_ctx *ctx, const char *fn, uint32_t kind, granula_write_fn write,
                          void *user);
/* Open a chunk whose payload will be exactly `length` bytes. */
int granula__w_begin(granula__wstream *w, uint32_t tag, uint64_t length);
/* Close it: checks the declared length, appends the payload CRC. */
int granula__w_end(granula__wstream *w);
int granula__w_bytes(granula__wstream *w, const void *p, size_t n);
int granula__w_u32(granula__wstream *w, uint32_t v);
int granula__w_u64(granula__wstream *w, uint64_t v);
int granula__w_i64(granula__wstream *w, int64_t v);
int granula__w_f64(granula__wstream *w, double v);
int granula__w_f64s(granula__wstream *w, const double *v, size_t n);
int granula__w_i64s(granula__wstream *w, const int64_t *v, size_t n);
/* The END chunk, the end of deflate and the trailer; frees zlib's state.
 * Returns the sticky status. */
int granula__wstream_finish(granula__wstream *w);
/* Free zlib's state without finishing (after a failure). */
void granula__wstream_abort(granula__wstream *w);

/* ---- reader ---- */
/* Read and check the header (magic, major <= ours, kind), start inflate.
 * Always call rstream_close afterwards. */
int granula__rstream_open(granula__rstream *r, granula_ctx *ctx, const char *fn, uint32_t kind, granula_read_fn read,
                          void *user);
/* Next chunk header.  Returns GRANULA_OK with *tag set; at the END chunk it
 * verifies the count, the end of deflate, the trailer CRC and the end of the
 * input, and sets *tag = 0. */
int granula__r_next(granula__rstream *r, uint32_t *tag, uint64_t *length);
/* Finish the current chunk: skip unread payload (a newer minor may append
 * fields), check its CRC. */
int granula__r_end(granula__rstream *r);
/* Skip a whole chunk (unknown tag): same as r_end without reading. */
#define granula__r_skip granula__r_end
int granula__r_bytes(granula__rstream *r, void *p, size_t n);
int granula__r_u32(granula__rstream *r, uint32_t *v);
int granula__r_u64(granula__rstream *r, uint64_t *v);
int granula__r_i64(granula__rstream *r, int64_t *v);
int granula__r_f64(granula__rstream *r, double *v);
int granula__r_f64s(granula__rstream *r, double *v, size_t n);
int granula__r_i64s(granula__rstream *r, int64_t *v, size_t n);
/* u32 that must lie in [lo, hi], stored as int. */
int granula__r_int(granula__rstream *r, int *v, int64_t lo, int64_t hi, const char *what);
/* Record a format error (sticky) naming the chunk; returns GRANULA_E_FORMAT. */
int granula__r_fail(granula__rstream *r, const char *fmt, ...) GRANULA__PRINTF(2, 3);
void granula__rstream_close(granula__rstream *r);

/* ---- path helpers: FILE * callbacks ---- */
/* Open path for writing (to path.tmp, renamed over path by file_close on
 * success) or reading; on failure record GRANULA_E_IO naming the path. */
typedef struct granula__file {
  void *fp;
  char *path, *tmp;
  granula_ctx *ctx;
} granula__file;
int granula__file_open(granula__file *f, granula_ctx *ctx, const char *fn, const char *path, int writing);
/* status = result of the save/load; returns the final status (E_IO if closing
 * or renaming failed).  A failed save removes the temporary file and leaves
 * an existing file at path untouched. */
int granula__file_close(granula__file *f, const char *fn, int status);
int granula__file_write(void *user, const void *data, size_t n);
size_t granula__file_read(void *user, void *buf, size_t n);

/* ---- the kinds' chunk writers and loaders, in pieces ----
 * The particle and grid checkpoints are also parts of the coupler's
 * (src/coupler/checkpoint.c), which writes their chunks into its own stream
 * and feeds its reader's chunks to their loaders.  A loader parses into
 * new memory (loader_chunk for each chunk: *handled = 0 if the tag is not
 * its kind's; loader_finish after the END chunk, which checks completeness
 * and allocates what the commit needs); loader_commit then replaces the
 * target's state and cannot fail; loader_free releases what is left (the
 * replaced state after a commit, the parsed one otherwise). */
typedef struct granula__ps_loader granula__ps_loader;
typedef struct granula__grid_loader granula__grid_loader;

int granula__ps_ckpt_write(const granula_particles *ps, granula__wstream *w);
int granula__ps_loader_new(granula_particles *ps, granula__ps_loader **out);
int granula__ps_loader_chunk(granula__ps_loader *P, granula__rstream *r, uint32_t tag, uint64_t len, int *handled);
int granula__ps_loader_finish(granula__ps_loader *P, granula__rstream *r);
void granula__ps_loader_commit(granula__ps_loader *P);
void granula__ps_loader_free(granula__ps_loader *P);

int granula__grid_ckpt_write(const granula_grid *g, granula__wstream *w);
int granula__grid_loader_new(granula_grid *g, granula__grid_loader **out);
int granula__grid_loader_chunk(granula__grid_loader *G, granula__rstream *r, uint32_t tag, uint64_t len, int *handled);
int granula__grid_loader_finish(granula__grid_loader *G, granula__rstream *r);
void granula__grid_loader_commit(granula__grid_loader *G);
void granula__grid_loader_free(granula__grid_loader *G);

#endif
