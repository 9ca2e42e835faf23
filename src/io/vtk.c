/* VTK XML writers (PolyData .vtp for particles and contacts; ImageData .vti
 * for the fluid grid in vtk_grid.c) with binary appended data compressed by
 * zlib, the layout of VTK's vtkXMLWriter with header_type="UInt64" and
 * compressor="vtkZLibDataCompressor" (VTK file formats, "XML file formats",
 * kitware.com/vtk-file-formats; vtkXMLDataParser reads it):
 *
 *   appended data = '_' then, for each array at its offset attribute,
 *     compressed:   UInt64 nblocks, UInt64 blocksize, UInt64 lastblocksize
 *                   (uncompressed size of a partial last block, 0 if full),
 *                   UInt64 compressed size of each block, then the blocks,
 *                   each an independent zlib stream of blocksize bytes;
 *     uncompressed: UInt64 byte count, then the bytes.
 *
 * Blocks are independent, so they are deflated in parallel on the
 * context's threads, one reusable z_stream per worker; the output is the
 * same for every thread count. */
#include "vtk_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* ---------------------------------------------------------------- zlib */
static voidpf z_alloc(voidpf opaque, uInt items, uInt size) {
  size_t n;
  if (granula__mul_size(items, size, &n)) return Z_NULL;
  return granula__malloc((granula_ctx *)opaque, n);
}

static void z_free(voidpf opaque, voidpf p) { granula__free((granula_ctx *)opaque, p); }

static void streams_free(granula_vtk *v) {
  for (int i = 0; i < v->nzs; i++) {
    deflateEnd(v->zs[i]);
    granula__free(v->ctx, v->zs[i]);
  }
  granula__free(v->ctx, v->zs);
  v->zs = NULL;
  v->nzs = 0;
}

/* Make sure workers 0 .. nw-1 have an initialised z_stream. */
static int streams_ensure(granula_vtk *v, int nw) {
  if (nw <= v->nzs) return 0;
  z_stream **zs = granula__realloc(v->ctx, v->zs, (size_t)nw * sizeof *zs);
  if (!zs) return -1;
  v->zs = zs;
  while (v->nzs < nw) {
    z_stream *s = granula__calloc(v->ctx, 1, sizeof *s);
    if (!s) return -1;
    s->zalloc = z_alloc;
    s->zfree = z_free;
    s->opaque = v->ctx;
    if (deflateInit(s, v->level) != Z_OK) {
      granula__free(v->ctx, s);
      return -1;
    }
    v->zs[v->nzs++] = s;
  }
  return 0;
}

typedef struct {
  granula_vtk *v;
  const unsigned char *src;
  size_t nbytes;
  unsigned char *dst; /* block b goes to dst + b * bound */
  size_t bound;
  uint64_t *csize;
} zjob;

static void zjob_run(void *arg, int64_t b0, int64_t b1, int worker) {
  zjob *j = (zjob *)arg;
  z_stream *s = j->v->zs[worker];
  for (int64_t b = b0; b < b1; b++) {
    size_t off = (size_t)b * GRANULA__VTK_BLOCK;
    size_t len = j->nbytes - off < GRANULA__VTK_BLOCK ? j->nbytes - off : GRANULA__VTK_BLOCK;
    deflateReset(s);
    s->next_in = (Bytef *)(j->src + off);
    s->avail_in = (uInt)len;
    s->next_out = j->dst + (size_t)b * j->bound;
    s->avail_out = (uInt)j->bound;
    int r = deflate(s, Z_FINISH);
    /* with compressBound room deflate always finishes; mark failure otherwise */
    j->csize[b] = r == Z_STREAM_END ? j->bound - s->avail_out : UINT64_MAX;
  }
}

/* Append one array (nbytes of data) to the appended section; its offset is
 * written to *offset.  0, or -1 on out of memory (v->app unchanged). */
int granula__vtk_encode(granula_vtk *v, const void *data, size_t nbytes, uint64_t *offset) {
  granula__buf *a = &v->app;
  *offset = a->len;
  if (v->level == 0) {
    uint64_t n = nbytes;
    if (granula__buf_reserve(v->ctx, a, sizeof n + nbytes)) return -1;
    granula__buf_put(v->ctx, a, &n, sizeof n);
    granula__buf_put(v->ctx, a, data, nbytes);
    return 0;
  }
  size_t nb = (nbytes + GRANULA__VTK_BLOCK - 1) / GRANULA__VTK_BLOCK;
  size_t bound = compressBound(GRANULA__VTK_BLOCK);
  size_t hdr = (3 + nb) * sizeof(uint64_t), room;
  if (granula__mul_size(nb, bound, &room) || room > SIZE_MAX - hdr) return -1;
  if (granula__buf_reserve(v->ctx, a, hdr + room)) return -1;
  if (nb > v->csize_cap) {
    uint64_t *c = granula__realloc(v->ctx, v->csize, nb * sizeof *c);
    if (!c) return -1;
    v->csize = c;
    v->csize_cap = nb;
  }
  int nw = nb > 1 ? granula__threads(v->ctx) : 1;
  if (streams_ensure(v, nw)) return -1;
  unsigned char *base = a->p + a->len;
  zjob j = {v, (const unsigned char *)data, nbytes, base + hdr, bound, v->csize};
  if (nb > 1)
    granula__parallel_for(v->ctx, (int64_t)nb, 1, zjob_run, &j);
  else if (nb == 1)
    zjob_run(&j, 0, 1, 0);
  uint64_t h[3] = {nb, GRANULA__VTK_BLOCK, nbytes % GRANULA__VTK_BLOCK};
  memcpy(base, h, sizeof h);
  size_t pos = hdr;
  for (size_t b = 0; b < nb; b++) {
    if (v->csize[b] == UINT64_MAX) return -1; /* deflate could not finish: treated as out of memory */
    memcpy(base + (3 + b) * sizeof(uint64_t), &v->csize[b], sizeof(uint64_t));
    memmove(base + pos, base + hdr + b * bound, (size_t)v->csize[b]);
    pos += (size_t)v->csize[b];
  }
  a->len += pos;
  return 0;
}

/* ---------------------------------------------------------------- handle */
int granula_vtk_create(granula_ctx *ctx, granula_vtk **out) {
  if (!out) return ctx ? granula__error(ctx, GRANULA_E_INVALID, "granula_vtk_create: vtk is NULL") : GRANULA_E_INVALID;
  *out = NULL;
  if (!ctx) return GRANULA_E_INVALID;
  granula_vtk *v = granula__calloc(ctx, 1, sizeof *v);
  if (!v) return granula__error(ctx, GRANULA_E_NOMEM, "granula_vtk_create: out of memory");
  v->ctx = ctx;
  v->level = 1;
  granula__ctx_retain(ctx);
  *out = v;
  return GRANULA_OK;
}

int granula_vtk_destroy(granula_vtk *v) {
  if (!v) return GRANULA_OK;
  granula_ctx *ctx = v->ctx;
  streams_free(v);
  granula__buf_free(ctx, &v->xml);
  granula__buf_free(ctx, &v->app);
  for (int i = 0; i < GRANULA__VTK_SCRATCH; i++) granula__free(ctx, v->scratch[i]);
  granula__free(ctx, v->csize);
  granula__free(ctx, v);
  granula__ctx_release(ctx);
  return GRANULA_OK;
}

int granula_vtk_set_compression(granula_vtk *v, int level) {
  if (!v) return GRANULA_E_INVALID;
  if (level < 0 || level > 9)
    return granula__error(v->ctx, GRANULA_E_INVALID, "granula_vtk_set_compression: level %d is not in [0, 9]", level);
  if (level != v->level) {
    streams_free(v); /* re-initialised lazily at the new level */
    v->level = level;
  }
  return GRANULA_OK;
}

/* Scratch slot i with room for n bytes; NULL on out of memory. */
void *granula__vtk_scratch(granula_vtk *v, int i, size_t n) {
  if (n > v->scratch_cap[i]) {
    void *p = granula__realloc(v->ctx, v->scratch[i], n);
    if (!p) return NULL;
    v->scratch[i] = p;
    v->scratch_cap[i] = n;
  }
  return v->scratch[i] ? v->scratch[i] : (void *)v; /* never NULL for n == 0 */
}

/* ---------------------------------------------------------------- XML */
static int little_endian(void) {
  const uint16_t one = 1;
  unsigned char c;
  memcpy(&c, &one, 1);
  return c == 1;
}

void granula__vtk_begin(granula_vtk *v, const char *type) {
  v->xml.len = 0;
  v->app.len = 0;
  v->oom = 0;
  if (granula__buf_printf(v->ctx, &v->xml,
                          "<?xml version=\"1.0\"?>\n"
                          "<VTKFile type=\"%s\" version=\"1.0\" byte_order=\"%s\" header_type=\"UInt64\"%s>\n",
                          type, little_endian() ? "LittleEndian" : "BigEndian",
                          v->level ? " compressor=\"vtkZLibDataCompressor\"" : ""))
    v->oom = 1;
}

void granula__vtk_xml(granula_vtk *v, const char *fmt, ...) {
  if (v->oom) return;
  va_list ap;
  va_start(ap, fmt);
  char small[512];
  int n = vsnprintf(small, sizeof small, fmt, ap);
  va_end(ap);
  if (n < 0 || (size_t)n >= sizeof small) { /* element lines are short; longer text is a bug */
    v->oom = 1;
    return;
  }
  if (granula__buf_put(v->ctx, &v->xml, small, (size_t)n)) v->oom = 1;
}

void granula__vtk_array(granula_vtk *v, const char *indent, const char *type, const char *name, int ncomp,
                        const void *data, size_t nbytes) {
  if (v->oom) return;
  uint64_t off;
  if (granula__vtk_encode(v, data, nbytes, &off)) {
    v->oom = 1;
    return;
  }
  granula__vtk_xml(v, "%s<DataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\" format=\"appended\" offset=\"%llu\"/>\n",
                   indent, type, name, ncomp, (unsigned long long)off);
}

void granula__vtk_time(granula_vtk *v, const char *indent, double t) {
  if (v->oom) return;
  uint64_t off;
  if (granula__vtk_encode(v, &t, sizeof t, &off)) {
    v->oom = 1;
    return;
  }
  granula__vtk_xml(v,
                   "%s<FieldData>\n%s  <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
                   "format=\"appended\" offset=\"%llu\"/>\n%s</FieldData>\n",
                   indent, indent, (unsigned long long)off, indent);
}

int granula__vtk_finish(granula_vtk *v, const char *who, const char *type, granula_write_fn write, void *user) {
  granula__vtk_xml(v, "  </%s>\n  <AppendedData encoding=\"raw\">\n   _", type);
  if (v->oom) return granula__error(v->ctx, GRANULA_E_NOMEM, "%s: out of memory for the output buffers", who);
  static const char tail[] = "\n  </AppendedData>\n</VTKFile>\n";
  if (write(user, v->xml.p, v->xml.len) || (v->app.len && write(user, v->app.p, v->app.len)) ||
      write(user, tail, sizeof tail - 1))
    return granula__error(v->ctx, GRANULA_E_IO, "%s: the write callback failed", who);
  return GRANULA_OK;
}

/* ---------------------------------------------------------------- particles */
typedef struct {
  granula_vtk *v;
  const granula_particles *ps;
  int contacts;
} save_arg;

static int particles_fail(granula_vtk *v, const char *who, const char *what, int st) {
  return granula__error(v->ctx, st, "%s: %s failed (%s)", who, what, granula_status_name(st));
}

/* Get a Float64 field of n particles into scratch slot 0 and append it. */
static int put_field(granula_vtk *v, const granula_particles *ps, const char *who, int64_t n, int field, int ncomp,
                     const char *name) {
  size_t nbytes = (size_t)n * (size_t)ncomp * sizeof(double);
  double *buf = granula__vtk_scratch(v, 0, nbytes);
  if (!buf) {
    v->oom = 1;
    return GRANULA_OK;
  }
  if (n > 0) {
    int st = granula_particles_get(ps, field, 0, n, buf);
    if (st) return particles_fail(v, who, "granula_particles_get", st);
  }
  granula__vtk_array(v, "        ", "Float64", name, ncomp, buf, nbytes);
  return GRANULA_OK;
}

/* A field of small integers (material, coordination, fixed) as Int32 or UInt8. */
static int put_int_field(granula_vtk *v, const granula_particles *ps, const char *who, int64_t n, int field,
                         const char *name, int bytes) {
  double *d = granula__vtk_scratch(v, 0, (size_t)n * sizeof(double));
  unsigned char *o = granula__vtk_scratch(v, 1, (size_t)n * (size_t)bytes);
  if (!d || !o) {
    v->oom = 1;
    return GRANULA_OK;
  }
  if (n > 0) {
    int st = granula_particles_get(ps, field, 0, n, d);
    if (st) return particles_fail(v, who, "granula_particles_get", st);
  }
  for (int64_t i = 0; i < n; i++) {
    if (bytes == 4) {
      int32_t x = (int32_t)d[i];
      memcpy(o + 4 * i, &x, 4);
    } else {
      o[i] = d[i] != 0.0;
    }
  }
  granula__vtk_array(v, "        ", bytes == 4 ? "Int32" : "UInt8", name, 1, o, (size_t)n * (size_t)bytes);
  return GRANULA_OK;
}

static int vtk_check(granula_vtk *v, const granula_particles *ps, const char *who, double *time, int64_t *n) {
  if (!ps) return granula__error(v->ctx, GRANULA_E_INVALID, "%s: particles is NULL", who);
  int st = granula_particles_count(ps, n);
  if (st) return particles_fail(v, who, "granula_particles_count", st);
  st = granula_particles_measure(ps, GRANULA_M_TIME, time);
  if (st) return particles_fail(v, who, "granula_particles_measure(GRANULA_M_TIME)", st);
  return GRANULA_OK;
}

/* Connectivity 0..m-1 and offsets per, 2 per, ... as Int64. */
static void put_cells(granula_vtk *v, const char *tag, int64_t ncells, int64_t per) {
  size_t nb = (size_t)ncells * (size_t)per * sizeof(int64_t);
  int64_t *c = granula__vtk_scratch(v, 1, nb > (size_t)ncells * sizeof(int64_t) ? nb : (size_t)ncells * sizeof(int64_t));
  if (!c) {
    v->oom = 1;
    return;
  }
  granula__vtk_xml(v, "      <%s>\n", tag);
  for (int64_t i = 0; i < ncells * per; i++) c[i] = i;
  granula__vtk_array(v, "        ", "Int64", "connectivity", 1, c, (size_t)(ncells * per) * sizeof(int64_t));
  for (int64_t i = 0; i < ncells; i++) c[i] = (i + 1) * per;
  granula__vtk_array(v, "        ", "Int64", "offsets", 1, c, (size_t)ncells * sizeof(int64_t));
  granula__vtk_xml(v, "      </%s>\n", tag);
}

int granula_vtk_write_particles(granula_vtk *v, const granula_particles *ps, granula_write_fn write, void *user) {
  static const char who[] = "granula_vtk_write_particles";
  if (!v) return GRANULA_E_INVALID;
  if (!write) return granula__error(v->ctx, GRANULA_E_INVALID, "%s: write callback is NULL", who);
  double t;
  int64_t n;
  int st = vtk_check(v, ps, who, &t, &n);
  if (st) return st;

  granula__vtk_begin(v, "PolyData");
  granula__vtk_xml(v, "  <PolyData>\n");
  granula__vtk_time(v, "    ", t);
  granula__vtk_xml(v,
                   "    <Piece NumberOfPoints=\"%lld\" NumberOfVerts=\"%lld\" NumberOfLines=\"0\" "
                   "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
                   (long long)n, (long long)n);
  granula__vtk_xml(v, "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
  int64_t *ids = granula__vtk_scratch(v, 1, (size_t)n * sizeof(int64_t));
  if (!ids) v->oom = 1;
  if (ids && n > 0 && (st = granula_particles_get_ids(ps, 0, n, ids)))
    return particles_fail(v, who, "granula_particles_get_ids", st);
  if (ids) granula__vtk_array(v, "        ", "Int64", "id", 1, ids, (size_t)n * sizeof(int64_t));
  static const struct {
    int field, ncomp;
    const char *name;
  } f[] = {{GRANULA_P_RADIUS, 1, "radius"},  {GRANULA_P_VELOCITY, 3, "velocity"},
           {GRANULA_P_OMEGA, 3, "omega"},    {GRANULA_P_FORCE, 3, "force"},
           {GRANULA_P_FLUID_FORCE, 3, "fluid_force"}};
  for (size_t i = 0; i < sizeof f / sizeof f[0]; i++)
    if ((st = put_field(v, ps, who, n, f[i].field, f[i].ncomp, f[i].name))) return st;
  if ((st = put_int_field(v, ps, who, n, GRANULA_P_MATERIAL, "material", 4))) return st;
  if ((st = put_int_field(v, ps, who, n, GRANULA_P_COORDINATION, "coordination", 4))) return st;
  if ((st = put_int_field(v, ps, who, n, GRANULA_P_FIXED, "fixed", 1))) return st;
  granula__vtk_xml(v, "      </PointData>\n      <Points>\n");
  size_t nb = (size_t)n * 3 * sizeof(double);
  double *pos = granula__vtk_scratch(v, 0, nb);
  if (!pos) v->oom = 1;
  if (pos && n > 0 && (st = granula_particles_get(ps, GRANULA_P_POSITION, 0, n, pos)))
    return particles_fail(v, who, "granula_particles_get", st);
  if (pos) granula__vtk_array(v, "        ", "Float64", "Points", 3, pos, nb);
  granula__vtk_xml(v, "      </Points>\n");
  put_cells(v, "Verts", n, 1);
  granula__vtk_xml(v, "    </Piece>\n");
  return granula__vtk_finish(v, who, "PolyData", write, user);
}

/* ---------------------------------------------------------------- contacts */
static int64_t rank_of(const int64_t *ids, int64_t n, int64_t id) {
  int64_t lo = 0, hi = n - 1;
  while (lo <= hi) {
    int64_t mid = lo + (hi - lo) / 2;
    if (ids[mid] < id)
      lo = mid + 1;
    else if (ids[mid] > id)
      hi = mid - 1;
    else
      return mid;
  }
  return -1;
}

int granula_vtk_write_contacts(granula_vtk *v, const granula_particles *ps, granula_write_fn write, void *user) {
  static const char who[] = "granula_vtk_write_contacts";
  if (!v) return GRANULA_E_INVALID;
  if (!write) return granula__error(v->ctx, GRANULA_E_INVALID, "%s: write callback is NULL", who);
  double t, mc;
  int64_t n;
  int st = vtk_check(v, ps, who, &t, &n);
  if (st) return st;
  if ((st = granula_particles_measure(ps, GRANULA_M_CONTACTS, &mc)))
    return particles_fail(v, who, "granula_particles_measure(GRANULA_M_CONTACTS)", st);
  int64_t m = (int64_t)mc;

  /* slot 0: positions (3n) then per-contact data; slot 1: particle ids then
   * contact ids; slot 2: contact data (12 per contact); slot 3: points */
  double *pos = granula__vtk_scratch(v, 0, (size_t)n * 3 * sizeof(double));
  int64_t *pid = granula__vtk_scratch(v, 1, (size_t)(n + 2 * m) * sizeof(int64_t));
  double *data = granula__vtk_scratch(v, 2, (size_t)m * GRANULA_CONTACT_DATA * sizeof(double));
  double *pts = granula__vtk_scratch(v, 3, (size_t)m * 6 * sizeof(double));
  if (!pos || !pid || !data || !pts) return granula__error(v->ctx, GRANULA_E_NOMEM, "%s: out of memory", who);
  int64_t *cid = pid + n;
  if (n > 0 && ((st = granula_particles_get(ps, GRANULA_P_POSITION, 0, n, pos)) ||
                (st = granula_particles_get_ids(ps, 0, n, pid))))
    return particles_fail(v, who, "reading the particles", st);
  if (m > 0 && (st = granula_particles_get_contacts(ps, 0, m, cid, data)))
    return particles_fail(v, who, "granula_particles_get_contacts", st);
  for (int64_t c = 0; c < m; c++) {
    int64_t r = rank_of(pid, n, cid[2 * c]);
    if (r < 0)
      return granula__error(v->ctx, GRANULA_E_STATE, "%s: contact %lld names particle %lld, which does not exist", who,
                            (long long)c, (long long)cid[2 * c]);
    const double *d = data + GRANULA_CONTACT_DATA * c;
    for (int k = 0; k < 3; k++) {
      pts[6 * c + k] = pos[3 * r + k];
      pts[6 * c + 3 + k] = pos[3 * r + k] + d[3 + k];
    }
  }

  granula__vtk_begin(v, "PolyData");
  granula__vtk_xml(v, "  <PolyData>\n");
  granula__vtk_time(v, "    ", t);
  granula__vtk_xml(v,
                   "    <Piece NumberOfPoints=\"%lld\" NumberOfVerts=\"0\" NumberOfLines=\"%lld\" "
                   "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
                   (long long)(2 * m), (long long)m);
  granula__vtk_xml(v, "      <CellData Scalars=\"normal_force_magnitude\" Vectors=\"normal_force\">\n");
  granula__vtk_array(v, "        ", "Int64", "ids", 2, cid, (size_t)(2 * m) * sizeof(int64_t));
  /* reuse slot 0 (positions are no longer needed) for the per-contact columns */
  double *col = granula__vtk_scratch(v, 0, (size_t)m * 3 * sizeof(double));
  if (!col) return granula__error(v->ctx, GRANULA_E_NOMEM, "%s: out of memory", who);
  static const struct {
    int at, ncomp;
    const char *name;
  } cols[] = {{6, 3, "normal_force"}, {9, 3, "tangential_force"}, {6, 0, "normal_force_magnitude"},
              {0, 3, "contact_point"}};
  for (size_t k = 0; k < sizeof cols / sizeof cols[0]; k++) {
    int nc = cols[k].ncomp ? cols[k].ncomp : 1;
    for (int64_t c = 0; c < m; c++) {
      const double *d = data + GRANULA_CONTACT_DATA * c + cols[k].at;
      if (cols[k].ncomp)
        for (int q = 0; q < nc; q++) col[nc * c + q] = d[q];
      else
        col[c] = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }
    granula__vtk_array(v, "        ", "Float64", cols[k].name, nc, col, (size_t)(m * nc) * sizeof(double));
  }
  granula__vtk_xml(v, "      </CellData>\n      <Points>\n");
  granula__vtk_array(v, "        ", "Float64", "Points", 3, pts, (size_t)m * 6 * sizeof(double));
  granula__vtk_xml(v, "      </Points>\n");
  put_cells(v, "Lines", m, 2);
  granula__vtk_xml(v, "    </Piece>\n");
  return granula__vtk_finish(v, who, "PolyData", write, user);
}

/* ---------------------------------------------------------------- path forms */
static int emit_particles(void *arg, granula_write_fn write, void *user) {
  save_arg *a = (save_arg *)arg;
  return a->contacts ? granula_vtk_write_contacts(a->v, a->ps, write, user)
                     : granula_vtk_write_particles(a->v, a->ps, write, user);
}

int granula_vtk_save_particles(granula_vtk *v, const granula_particles *ps, const char *path) {
  if (!v) return GRANULA_E_INVALID;
  save_arg a = {v, ps, 0};
  return granula__save_file(v->ctx, "granula_vtk_save_particles", path, emit_particles, &a);
}

int granula_vtk_save_contacts(granula_vtk *v, const granula_particles *ps, const char *path) {
  if (!v) return GRANULA_E_INVALID;
  save_arg a = {v, ps, 1};
  return granula__save_file(v->ctx, "granula_vtk_save_contacts", path, emit_particles, &a);
}
