/* Checkpoint streams: chunked, deflated, checksummed (see stream.h and
 * docs/restart.md).  zlib allocates through the context's allocator. */
#include "stream.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* The fuzz build (mk/fuzz.mk) ignores CRC mismatches so that mutations reach
 * the parser instead of stopping at the checksums; never in the library. */
#ifdef GRANULA_FUZZ_NO_CRC
#define GRANULA__FUZZ_NO_CRC 1
#else
#define GRANULA__FUZZ_NO_CRC 0
#endif

/* ------------------------------------------------------------ helpers */

static voidpf z_alloc(voidpf opaque, uInt items, uInt size) {
  size_t total;
  if (granula__mul_size(items, size, &total)) return Z_NULL;
  return granula__malloc((granula_ctx *)opaque, total);
}

static void z_free(voidpf opaque, voidpf p) { granula__free((granula_ctx *)opaque, p); }

static void le32(unsigned char *b, uint32_t v) {
  for (int i = 0; i < 4; i++) b[i] = (unsigned char)(v >> (8 * i));
}
static void le64(unsigned char *b, uint64_t v) {
  for (int i = 0; i < 8; i++) b[i] = (unsigned char)(v >> (8 * i));
}
static uint32_t get32(const unsigned char *b) {
  uint32_t v = 0;
  for (int i = 0; i < 4; i++) v |= (uint32_t)b[i] << (8 * i);
  return v;
}
static uint64_t get64(const unsigned char *b) {
  uint64_t v = 0;
  for (int i = 0; i < 8; i++) v |= (uint64_t)b[i] << (8 * i);
  return v;
}
/* The bits of a double as an integer: the integer's byte order is the host's
 * and so is the double's on every platform we target, so le64 of these bits
 * writes the IEEE pattern little-endian. */
static uint64_t dbits(double d) {
  uint64_t u;
  memcpy(&u, &d, sizeof u);
  return u;
}
static double bitsd(uint64_t u) {
  double d;
  memcpy(&d, &u, sizeof d);
  return d;
}

/* zlib's crc32 takes uInt lengths: feed large blocks in pieces. */
static uint32_t crc_update(uint32_t crc, const unsigned char *p, size_t n) {
  while (n > 0) {
    uInt m = n > (1u << 30) ? (1u << 30) : (uInt)n;
    crc = (uint32_t)crc32(crc, p, m);
    p += m;
    n -= m;
  }
  return crc;
}

void granula__tag_str(uint32_t tag, char out[5]) {
  for (int i = 0; i < 4; i++) {
    unsigned char c = (unsigned char)(tag >> (8 * i));
    out[i] = c == 0 ? '0' : (c >= 32 && c < 127 ? (char)c : '?');
  }
  out[4] = '\0';
}

/* ------------------------------------------------------------ writer */

static int w_host(granula__wstream *w, const unsigned char *p, size_t n) {
  if (n == 0) return GRANULA_OK;
  if (w->write(w->user, p, n) != 0) {
    w->status = granula__error(w->ctx, GRANULA_E_IO, "%s: the write callback failed (writing %zu bytes)", w->fn, n);
    return w->status;
  }
  w->crc_all = crc_update(w->crc_all, p, n);
  return GRANULA_OK;
}

/* Deflate the staged bytes (flush = Z_NO_FLUSH or Z_FINISH). */
static int w_deflate(granula__wstream *w, int flush) {
  w->z.next_in = w->stage;
  w->z.avail_in = (uInt)w->nstage;
  for (;;) {
    w->z.next_out = w->out;
    w->z.avail_out = sizeof w->out;
    int zs = deflate(&w->z, flush);
    if (zs == Z_STREAM_ERROR) {
      w->status = granula__error(w->ctx, GRANULA_E_STATE, "%s: deflate failed (%s)", w->fn, w->z.msg ? w->z.msg : "?");
      return w->status;
    }
    if (w_host(w, w->out, sizeof w->out - w->z.avail_out)) return w->status;
    if (flush == Z_FINISH ? zs == Z_STREAM_END : (w->z.avail_in == 0 && w->z.avail_out != 0)) break;
  }
  w->nstage = 0;
  return GRANULA_OK;
}

static int w_raw(granula__wstream *w, const void *data, size_t n) {
  if (w->status) return w->status;
  const unsigned char *p = data;
  while (n > 0) {
    size_t m = sizeof w->stage - w->nstage;
    if (m > n) m = n;
    memcpy(w->stage + w->nstage, p, m);
    w->nstage += m;
    p += m;
    n -= m;
    if (w->nstage == sizeof w->stage && w_deflate(w, Z_NO_FLUSH)) return w->status;
  }
  return GRANULA_OK;
}

int granula__wstream_open(granula__wstream *w, granula_ctx *ctx, const char *fn, uint32_t kind, granula_write_fn write,
                          void *user) {
  memset(w, 0, offsetof(granula__wstream, stage));
  w->ctx = ctx;
  w->fn = fn;
  w->write = write;
  w->user = user;
  w->nstage = 0;
  w->z.zalloc = z_alloc;
  w->z.zfree = z_free;
  w->z.opaque = ctx;
  /* level 1: checkpoint fields are mostly incompressible doubles; the
   * faster level loses little (docs/restart.md has the numbers) */
  int zs = deflateInit(&w->z, 1);
  if (zs != Z_OK) {
    w->status = granula__error(ctx, zs == Z_MEM_ERROR ? GRANULA_E_NOMEM : GRANULA_E_STATE,
                               "%s: %s starting deflate", fn, zs == Z_MEM_ERROR ? "out of memory" : "zlib failure");
    return w->status;
  }
  w->zinit = 1;
  unsigned char h[16];
  memcpy(h, GRANULA__CKPT_MAGIC, 8);
  h[8] = GRANULA__CKPT_MAJOR & 0xff;
  h[9] = GRANULA__CKPT_MAJOR >> 8;
  h[10] = GRANULA__CKPT_MINOR & 0xff;
  h[11] = GRANULA__CKPT_MINOR >> 8;
  le32(h + 12, kind);
  return w_host(w, h, sizeof h);
}

int granula__w_begin(granula__wstream *w, uint32_t tag, uint64_t length) {
  if (w->status) return w->status;
  if (w->in_chunk) {
    char t[5];
    granula__tag_str(w->tag, t);
    w->status = granula__error(w->ctx, GRANULA_E_STATE, "%s: internal error: chunk %s not closed", w->fn, t);
    return w->status;
  }
  unsigned char b[12];
  le32(b, tag);
  le64(b + 4, length);
  if (w_raw(w, b, sizeof b)) return w->status;
  w->in_chunk = 1;
  w->tag = tag;
  w->declared = length;
  w->written = 0;
  w->crc_chunk = (uint32_t)crc32(0L, Z_NULL, 0);
  return GRANULA_OK;
}

int granula__w_end(granula__wstream *w) {
  if (w->status) return w->status;
  if (!w->in_chunk || w->written != w->declared) {
    char t[5];
    granula__tag_str(w->tag, t);
    w->status = granula__error(w->ctx, GRANULA_E_STATE,
                               "%s: internal error: chunk %s declared %llu bytes but %llu were written", w->fn, t,
                               (unsigned long long)w->declared, (unsigned long long)w->written);
    return w->status;
  }
  unsigned char b[4];
  le32(b, w->crc_chunk);
  w->in_chunk = 0;
  w->nchunks++;
  return w_raw(w, b, sizeof b);
}

int granula__w_bytes(granula__wstream *w, const void *p, size_t n) {
  if (w->status) return w->status;
  if (!w->in_chunk || n > w->declared - w->written) {
    char t[5];
    granula__tag_str(w->tag, t);
    w->status = granula__error(w->ctx, GRANULA_E_STATE, "%s: internal error: writing %zu bytes past chunk %s (%llu declared)",
                               w->fn, n, t, (unsigned long long)w->declared);
    return w->status;
  }
  w->crc_chunk = crc_update(w->crc_chunk, p, n);
  w->written += n;
  return w_raw(w, p, n);
}

int granula__w_u32(granula__wstream *w, uint32_t v) {
  unsigned char b[4];
  le32(b, v);
  return granula__w_bytes(w, b, 4);
}
int granula__w_u64(granula__wstream *w, uint64_t v) {
  unsigned char b[8];
  le64(b, v);
  return granula__w_bytes(w, b, 8);
}
int granula__w_i64(granula__wstream *w, int64_t v) { return granula__w_u64(w, (uint64_t)v); }
int granula__w_f64(granula__wstream *w, double v) { return granula__w_u64(w, dbits(v)); }

int granula__w_f64s(granula__wstream *w, const double *v, size_t n) {
  unsigned char b[4096];
  while (n > 0 && !w->status) {
    size_t m = n > 512 ? 512 : n;
    for (size_t i = 0; i < m; i++) le64(b + 8 * i, dbits(v[i]));
    granula__w_bytes(w, b, 8 * m);
    v += m;
    n -= m;
  }
  return w->status;
}

int granula__w_i64s(granula__wstream *w, const int64_t *v, size_t n) {
  unsigned char b[4096];
  while (n > 0 && !w->status) {
    size_t m = n > 512 ? 512 : n;
    for (size_t i = 0; i < m; i++) le64(b + 8 * i, (uint64_t)v[i]);
    granula__w_bytes(w, b, 8 * m);
    v += m;
    n -= m;
  }
  return w->status;
}

int granula__wstream_finish(granula__wstream *w) {
  if (!w->status) {
    uint64_t n = w->nchunks;
    granula__w_begin(w, GRANULA__TAG('E', 'N', 'D', 0), 8);
    granula__w_u64(w, n);
    granula__w_end(w);
  }
  if (!w->status) w_deflate(w, Z_FINISH);
  if (!w->status) {
    unsigned char b[4];
    le32(b, w->crc_all);
    if (w->write(w->user, b, 4) != 0)
      w->status = granula__error(w->ctx, GRANULA_E_IO, "%s: the write callback failed (writing the trailer)", w->fn);
  }
  granula__wstream_abort(w);
  return w->status;
}

void granula__wstream_abort(granula__wstream *w) {
  if (w->zinit) deflateEnd(&w->z);
  w->zinit = 0;
}

/* ------------------------------------------------------------ reader */

int granula__r_fail(granula__rstream *r, const char *fmt, ...) {
  if (r->status) return r->status;
  char msg[512];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  if (r->in_chunk) {
    char t[5];
    granula__tag_str(r->tag, t);
    r->status = granula__error(r->ctx, GRANULA_E_FORMAT, "%s: chunk %s (#%llu): %s", r->fn, t,
                               (unsigned long long)r->nchunks + 1, msg);
  } else {
    r->status = granula__error(r->ctx, GRANULA_E_FORMAT, "%s: %s", r->fn, msg);
  }
  return r->status;
}

/* Refill the raw input buffer; returns the bytes available (0 at EOF). */
static size_t r_fill(granula__rstream *r) {
  if (r->status) return 0;
  if (r->inpos < r->inlen) return r->inlen - r->inpos;
  r->inpos = r->inlen = 0;
  if (r->eof) return 0;
  size_t got = r->read(r->user, r->in, sizeof r->in);
  if (got == (size_t)-1) {
    r->status = granula__error(r->ctx, GRANULA_E_IO, "%s: the read callback failed", r->fn);
    return 0;
  }
  if (got > sizeof r->in) {
    r->status = granula__error(r->ctx, GRANULA_E_IO, "%s: the read callback returned %zu bytes for a %zu-byte buffer", r->fn,
                               got, sizeof r->in);
    return 0;
  }
  if (got == 0) r->eof = 1;
  r->inlen = got;
  return got;
}

/* n raw (uncompressed-layer) bytes: the header and the trailer. */
static int r_rawbytes(granula__rstream *r, unsigned char *p, size_t n, int count_crc, const char *what) {
  while (n > 0) {
    size_t a = r_fill(r);
    if (r->status) return r->status;
    if (a == 0) return granula__r_fail(r, "the stream ends inside the %s (truncated)", what);
    size_t m = a < n ? a : n;
    memcpy(p, r->in + r->inpos, m);
    if (count_crc) r->crc_all = crc_update(r->crc_all, r->in + r->inpos, m);
    r->inpos += m;
    p += m;
    n -= m;
  }
  return GRANULA_OK;
}

/* Inflate more data into the output buffer. */
static int r_inflate(granula__rstream *r) {
  if (r->z_end) return granula__r_fail(r, "the compressed data ends before the END chunk (truncated)");
  r->outpos = r->outlen = 0;
  while (r->outlen == 0) {
    if (r->inpos == r->inlen) {
      r_fill(r);
      if (r->status) return r->status;
      if (r->inlen == 0) return granula__r_fail(r, "the stream ends inside the compressed data (truncated)");
    }
    r->z.next_in = r->in + r->inpos;
    r->z.avail_in = (uInt)(r->inlen - r->inpos);
    r->z.next_out = r->out;
    r->z.avail_out = sizeof r->out;
    int zs = inflate(&r->z, Z_NO_FLUSH);
    size_t used = (size_t)(r->z.next_in - (r->in + r->inpos));
    r->crc_all = crc_update(r->crc_all, r->in + r->inpos, used);
    r->inpos += used;
    r->outlen = sizeof r->out - r->z.avail_out;
    if (zs == Z_STREAM_END) {
      r->z_end = 1;
      if (r->outlen == 0) return granula__r_fail(r, "the compressed data ends before the END chunk (truncated)");
      break;
    }
    if (zs == Z_MEM_ERROR) {
      r->status = granula__error(r->ctx, GRANULA_E_NOMEM, "%s: out of memory in inflate", r->fn);
      return r->status;
    }
    if (zs != Z_OK && zs != Z_BUF_ERROR)
      return granula__r_fail(r, "corrupted compressed data (zlib: %s)", r->z.msg ? r->z.msg : "error");
  }
  return GRANULA_OK;
}

/* n bytes of inflated data (chunk framing and payload alike). */
static int r_data(granula__rstream *r, unsigned char *p, size_t n) {
  while (n > 0) {
    if (r->status) return r->status;
    if (r->outpos == r->outlen && r_inflate(r)) return r->status;
    size_t m = r->outlen - r->outpos;
    if (m > n) m = n;
    if (p) {
      memcpy(p, r->out + r->outpos, m);
      p += m;
    }
    r->outpos += m;
    n -= m;
  }
  return r->status;
}

int granula__rstream_open(granula__rstream *r, granula_ctx *ctx, const char *fn, uint32_t kind, granula_read_fn read,
                          void *user) {
  memset(r, 0, offsetof(granula__rstream, in));
  r->ctx = ctx;
  r->fn = fn;
  r->read = read;
  r->user = user;
  r->crc_all = (uint32_t)crc32(0L, Z_NULL, 0);
  unsigned char h[16];
  if (r_rawbytes(r, h, sizeof h, 1, "16-byte header")) return r->status;
  if (memcmp(h, GRANULA__CKPT_MAGIC, 8) != 0)
    return granula__r_fail(r, "not a granula checkpoint (the first 8 bytes are not \"%s\")", GRANULA__CKPT_MAGIC);
  unsigned major = h[8] | (unsigned)h[9] << 8;
  r->minor = h[10] | (unsigned)h[11] << 8;
  r->kind = get32(h + 12);
  if (major != GRANULA__CKPT_MAJOR)
    return granula__r_fail(r, "format version %u.%u; this library reads major version %d only%s", major, r->minor,
                           GRANULA__CKPT_MAJOR, major > GRANULA__CKPT_MAJOR ? " (written by a newer granula)" : "");
  static const char *kinds[] = {"?", "particles", "grid", "coupler"};
  if (r->kind != kind)
    return granula__r_fail(r, "the stream holds a %s checkpoint (kind %u), not a %s one", r->kind <= 3 ? kinds[r->kind] : "unknown",
                           (unsigned)r->kind, kinds[kind <= 3 ? kind : 0]);
  r->z.zalloc = z_alloc;
  r->z.zfree = z_free;
  r->z.opaque = ctx;
  r->z.next_in = Z_NULL;
  r->z.avail_in = 0;
  int zs = inflateInit(&r->z);
  if (zs != Z_OK) {
    r->status = granula__error(ctx, zs == Z_MEM_ERROR ? GRANULA_E_NOMEM : GRANULA_E_STATE, "%s: %s starting inflate", fn,
                               zs == Z_MEM_ERROR ? "out of memory" : "zlib failure");
    return r->status;
  }
  r->zinit = 1;
  return GRANULA_OK;
}

int granula__r_next(granula__rstream *r, uint32_t *tag, uint64_t *length) {
  *tag = 0;
  *length = 0;
  if (r->status) return r->status;
  if (r->in_chunk) granula__r_end(r);
  unsigned char b[12];
  if (r_data(r, b, sizeof b)) return r->status;
  uint32_t t = get32(b);
  uint64_t len = get64(b + 4);
  r->in_chunk = 1;
  r->tag = t;
  r->length = r->left = len;
  r->crc_chunk = (uint32_t)crc32(0L, Z_NULL, 0);
  if (len > GRANULA__CKPT_MAX_CHUNK)
    return granula__r_fail(r, "payload length %llu exceeds the limit of %llu bytes", (unsigned long long)len,
                           (unsigned long long)GRANULA__CKPT_MAX_CHUNK);
  if (t == GRANULA__TAG('E', 'N', 'D', 0)) {
    uint64_t count;
    if (len != 8) return granula__r_fail(r, "payload of %llu bytes (expected 8)", (unsigned long long)len);
    if (granula__r_u64(r, &count) || granula__r_end(r)) return r->status;
    if (count != r->nchunks - 1)
      return granula__r_fail(r, "the END chunk counts %llu chunks but %llu were read", (unsigned long long)count,
                             (unsigned long long)(r->nchunks - 1));
    /* the deflate stream must end here */
    if (r->outpos != r->outlen) return granula__r_fail(r, "data follows the END chunk inside the compressed stream");
    while (!r->z_end) {
      if (r->inpos == r->inlen) {
        r_fill(r);
        if (r->status) return r->status;
        if (r->inlen == 0) return granula__r_fail(r, "the stream ends inside the compressed data (truncated)");
      }
      unsigned char one[64];
      r->z.next_in = r->in + r->inpos;
      r->z.avail_in = (uInt)(r->inlen - r->inpos);
      r->z.next_out = one;
      r->z.avail_out = sizeof one;
      int zs = inflate(&r->z, Z_NO_FLUSH);
      size_t used = (size_t)(r->z.next_in - (r->in + r->inpos));
      r->crc_all = crc_update(r->crc_all, r->in + r->inpos, used);
      r->inpos += used;
      if (r->z.avail_out != sizeof one) return granula__r_fail(r, "data follows the END chunk inside the compressed stream");
      if (zs == Z_STREAM_END) r->z_end = 1;
      else if (zs == Z_MEM_ERROR) {
        r->status = granula__error(r->ctx, GRANULA_E_NOMEM, "%s: out of memory in inflate", r->fn);
        return r->status;
      } else if (zs != Z_OK && zs != Z_BUF_ERROR)
        return granula__r_fail(r, "corrupted compressed data (zlib: %s)", r->z.msg ? r->z.msg : "error");
    }
    unsigned char tr[4];
    uint32_t expect = r->crc_all;
    if (r_rawbytes(r, tr, 4, 0, "trailer (CRC-32 of the stream)")) return r->status;
    if (get32(tr) != expect && !GRANULA__FUZZ_NO_CRC)
      return granula__r_fail(r, "stream CRC-32 mismatch (stored 0x%08x, computed 0x%08x): corrupted", (unsigned)get32(tr),
                             (unsigned)expect);
    size_t more = r_fill(r);
    if (r->status) return r->status;
    if (more) return granula__r_fail(r, "unexpected data after the end of the checkpoint");
    return GRANULA_OK;
  }
  *tag = t;
  *length = len;
  return GRANULA_OK;
}

int granula__r_end(granula__rstream *r) {
  if (r->status) return r->status;
  if (!r->in_chunk) return GRANULA_OK;
  unsigned char buf[4096];
  while (r->left > 0) {
    size_t m = r->left > sizeof buf ? sizeof buf : (size_t)r->left;
    if (r_data(r, buf, m)) return r->status;
    r->crc_chunk = crc_update(r->crc_chunk, buf, m);
    r->left -= m;
  }
  unsigned char b[4];
  if (r_data(r, b, 4)) return r->status;
  if (get32(b) != r->crc_chunk && !GRANULA__FUZZ_NO_CRC)
    return granula__r_fail(r, "payload CRC-32 mismatch (stored 0x%08x, computed 0x%08x): corrupted", (unsigned)get32(b),
                           (unsigned)r->crc_chunk);
  r->in_chunk = 0;
  r->nchunks++;
  return GRANULA_OK;
}

int granula__r_bytes(granula__rstream *r, void *p, size_t n) {
  if (r->status) return r->status;
  if (!r->in_chunk || n > r->left)
    return granula__r_fail(r, "the payload (%llu bytes) is too short: needs %llu more", (unsigned long long)r->length,
                           (unsigned long long)(n - r->left));
  if (r_data(r, p, n)) return r->status;
  r->crc_chunk = crc_update(r->crc_chunk, p, n);
  r->left -= n;
  return GRANULA_OK;
}

int granula__r_u32(granula__rstream *r, uint32_t *v) {
  unsigned char b[4] = {0};
  int st = granula__r_bytes(r, b, 4);
  *v = st ? 0 : get32(b);
  return st;
}
int granula__r_u64(granula__rstream *r, uint64_t *v) {
  unsigned char b[8] = {0};
  int st = granula__r_bytes(r, b, 8);
  *v = st ? 0 : get64(b);
  return st;
}
int granula__r_i64(granula__rstream *r, int64_t *v) {
  uint64_t u;
  int st = granula__r_u64(r, &u);
  *v = (int64_t)u;
  return st;
}
int granula__r_f64(granula__rstream *r, double *v) {
  uint64_t u;
  int st = granula__r_u64(r, &u);
  *v = st ? 0.0 : bitsd(u);
  return st;
}

int granula__r_f64s(granula__rstream *r, double *v, size_t n) {
  unsigned char b[4096];
  if (!r->status && n > r->left / 8)
    return granula__r_fail(r, "the payload (%llu bytes) is too short for %zu doubles", (unsigned long long)r->length, n);
  while (n > 0 && !r->status) {
    size_t m = n > 512 ? 512 : n;
    if (granula__r_bytes(r, b, 8 * m)) break;
    for (size_t i = 0; i < m; i++) v[i] = bitsd(get64(b + 8 * i));
    v += m;
    n -= m;
  }
  return r->status;
}

int granula__r_i64s(granula__rstream *r, int64_t *v, size_t n) {
  unsigned char b[4096];
  if (!r->status && n > r->left / 8)
    return granula__r_fail(r, "the payload (%llu bytes) is too short for %zu integers", (unsigned long long)r->length, n);
  while (n > 0 && !r->status) {
    size_t m = n > 512 ? 512 : n;
    if (granula__r_bytes(r, b, 8 * m)) break;
    for (size_t i = 0; i < m; i++) v[i] = (int64_t)get64(b + 8 * i);
    v += m;
    n -= m;
  }
  return r->status;
}

int granula__r_int(granula__rstream *r, int *v, int64_t lo, int64_t hi, const char *what) {
  uint32_t u;
  *v = 0;
  if (granula__r_u32(r, &u)) return r->status;
  int64_t s = (int32_t)u;
  if (s < lo || s > hi) return granula__r_fail(r, "%s = %lld is not in [%lld, %lld]", what, (long long)s, (long long)lo, (long long)hi);
  *v = (int)s;
  return GRANULA_OK;
}

void granula__rstream_close(granula__rstream *r) {
  if (r->zinit) inflateEnd(&r->z);
  r->zinit = 0;
}

/* ------------------------------------------------------------ files */

int granula__file_write(void *user, const void *data, size_t n) {
  granula__file *f = user;
  return fwrite(data, 1, n, (FILE *)f->fp) == n ? 0 : 1;
}

size_t granula__file_read(void *user, void *buf, size_t n) {
  granula__file *f = user;
  size_t got = fread(buf, 1, n, (FILE *)f->fp);
  if (got < n && ferror((FILE *)f->fp)) return (size_t)-1;
  return got;
}

static char *str_dup(granula_ctx *ctx, const char *s, const char *suffix) {
  size_t a = strlen(s), b = strlen(suffix);
  char *p = granula__malloc(ctx, a + b + 1);
  if (!p) return NULL;
  memcpy(p, s, a);
  memcpy(p + a, suffix, b + 1);
  return p;
}

int granula__file_open(granula__file *f, granula_ctx *ctx, const char *fn, const char *path, int writing) {
  memset(f, 0, sizeof *f);
  f->ctx = ctx;
  if (!path) return granula__error(ctx, GRANULA_E_INVALID, "%s: path is NULL", fn);
  f->path = str_dup(ctx, path, "");
  f->tmp = writing ? str_dup(ctx, path, ".tmp") : NULL;
  if (!f->path || (writing && !f->tmp)) {
    granula__free(ctx, f->path);
    granula__free(ctx, f->tmp);
    f->path = f->tmp = NULL;
    return granula__error(ctx, GRANULA_E_NOMEM, "%s: out of memory (path)", fn);
  }
  errno = 0;
  f->fp = fopen(writing ? f->tmp : f->path, writing ? "wb" : "rb");
  if (!f->fp) {
    int e = errno;
    int st = granula__error(ctx, GRANULA_E_IO, "%s: cannot open \"%s\" for %s: %s", fn, writing ? f->tmp : f->path,
                            writing ? "writing" : "reading", e ? strerror(e) : "unknown error");
    granula__free(ctx, f->path);
    granula__free(ctx, f->tmp);
    f->path = f->tmp = NULL;
    return st;
  }
  return GRANULA_OK;
}

int granula__file_close(granula__file *f, const char *fn, int status) {
  if (!f->fp) return status;
  int writing = f->tmp != NULL;
  if (fclose((FILE *)f->fp) != 0 && status == GRANULA_OK && writing) {
    int e = errno;
    status = granula__error(f->ctx, GRANULA_E_IO, "%s: closing \"%s\" failed: %s", fn, f->tmp, strerror(e));
  }
  f->fp = NULL;
  if (writing) {
    if (status == GRANULA_OK) {
      if (rename(f->tmp, f->path) != 0) {
        int e = errno;
        status = granula__error(f->ctx, GRANULA_E_IO, "%s: renaming \"%s\" to \"%s\" failed: %s", fn, f->tmp, f->path,
                                strerror(e));
        remove(f->tmp);
      }
    } else {
      remove(f->tmp);
    }
  }
  granula__free(f->ctx, f->path);
  granula__free(f->ctx, f->tmp);
  f->path = f->tmp = NULL;
  return status;
}
