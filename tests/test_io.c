/* Suite io: VTK XML writers and .pvd collections.
 *
 * The files are parsed back here without VTK: the XML is searched for each
 * DataArray's offset, the appended block headers are decoded (UInt64
 * nblocks, blocksize, lastblocksize, compressed sizes) and every zlib block
 * is inflated; the values must equal the library's getters bit for bit
 * (tolerance 0: the writer copies doubles, it computes nothing but
 * |F_n|, checked against the same sqrt expression).  VTK's own reader is
 * used on the same kind of files by bindings/python/test_vtk.py. */
#include "check_util.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

/* ---------------------------------------------------------------- memory sink */
typedef struct {
  unsigned char *p;
  size_t len, cap;
  int calls, fail_at; /* fail the fail_at-th call (1-based); 0 = never */
} sink;

static int sink_write(void *user, const void *data, size_t n) {
  sink *s = (sink *)user;
  if (s->fail_at && ++s->calls >= s->fail_at) return 1;
  if (s->len + n > s->cap) {
    size_t cap = (s->len + n) * 2;
    unsigned char *p = realloc(s->p, cap);
    if (!p) return 1;
    s->p = p;
    s->cap = cap;
  }
  memcpy(s->p + s->len, data, n);
  s->len += n;
  return 0;
}

static void sink_free(sink *s) {
  free(s->p);
  memset(s, 0, sizeof *s);
}

/* ---------------------------------------------------------------- a reader */
/* The raw bytes of the DataArray named `name` (the first after `after` in
 * the XML, if given); *nbytes gets their count.  Fails the test on any
 * format error.  The caller frees the result. */
static unsigned char *read_array(const sink *s, const char *after, const char *name, size_t *nbytes) {
  char *text = malloc(s->len + 1);
  memcpy(text, s->p, s->len);
  text[s->len] = '\0';
  const char *app = strstr(text, "<AppendedData encoding=\"raw\">");
  ck_assert_ptr_nonnull(app);
  const char *us = strchr(app, '_');
  ck_assert_ptr_nonnull(us);
  size_t base = (size_t)(us - text) + 1;
  int compressed = strstr(text, "compressor=\"vtkZLibDataCompressor\"") != NULL;
  ck_assert_ptr_nonnull(strstr(text, "header_type=\"UInt64\""));
  const char *from = text;
  if (after) {
    from = strstr(text, after);
    ck_assert_msg(from != NULL, "no '%s' in the file", after);
  }
  char key[128];
  snprintf(key, sizeof key, "Name=\"%s\"", name);
  const char *el = strstr(from, key);
  ck_assert_msg(el != NULL && el < app, "no DataArray %s", name);
  const char *off = strstr(el, "offset=\"");
  ck_assert_ptr_nonnull(off);
  size_t o = (size_t)strtoull(off + 8, NULL, 10);
  free(text);
  const unsigned char *d = s->p + base + o;
  uint64_t h[3];
  if (!compressed) {
    memcpy(h, d, 8);
    *nbytes = (size_t)h[0];
    unsigned char *out = malloc(*nbytes + 1);
    memcpy(out, d + 8, *nbytes);
    return out;
  }
  memcpy(h, d, sizeof h);
  uint64_t nb = h[0], bs = h[1], last = h[2];
  ck_assert_uint_eq(bs, 32768);
  size_t total = nb == 0 ? 0 : (size_t)((nb - 1) * bs + (last ? last : bs));
  unsigned char *out = malloc(total + 1);
  const unsigned char *blk = d + (3 + nb) * 8;
  size_t pos = 0;
  for (uint64_t b = 0; b < nb; b++) {
    uint64_t cs;
    memcpy(&cs, d + (3 + b) * 8, 8);
    uLongf len = (uLongf)(b + 1 < nb || !last ? bs : last);
    uLongf got = len;
    ck_assert_int_eq(uncompress(out + pos, &got, blk, (uLong)cs), Z_OK);
    ck_assert_uint_eq(got, len);
    pos += len;
    blk += cs;
  }
  ck_assert_msg(blk <= s->p + s->len, "blocks run past the end of the file");
  *nbytes = total;
  return out;
}

static void expect_doubles(const sink *s, const char *after, const char *name, const double *ref, size_t n) {
  size_t nb;
  unsigned char *got = read_array(s, after, name, &nb);
  ck_assert_msg(nb == n * sizeof(double), "%s: %zu bytes, expected %zu", name, nb, n * sizeof(double));
  ck_assert_msg(n == 0 || memcmp(got, ref, nb) == 0, "%s: values differ", name);
  free(got);
}

/* ---------------------------------------------------------------- a scene */
/* n particles on a jittered lattice with overlaps, a few steps taken so that
 * velocities, forces and contacts are non-trivial. */
static granula_particles *scene(granula_ctx *ctx, int n) {
  granula_particles *ps;
  GR_OK(ctx, granula_particles_create(ctx, &ps));
  int mat;
  GR_OK(ctx, granula_particles_add_material(ps, &mat));
  GR_OK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_DENSITY, 2650.0));
  GR_OK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_KN, 1.0e5));
  GR_OK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_KS, 0.5e5));
  GR_OK(ctx, granula_particles_set_material(ps, mat, GRANULA_MAT_FRICTION, 0.5));
  GR_OK(ctx, granula_particles_set_timestep(ps, 1.0e-6));
  double g[3] = {0.0, 0.0, -9.81};
  GR_OK(ctx, granula_particles_set_gravity(ps, g));
  double *pos = malloc(sizeof(double) * 3 * (size_t)n), *vel = malloc(sizeof(double) * 3 * (size_t)n);
  double *rad = malloc(sizeof(double) * (size_t)n);
  int *mats = malloc(sizeof(int) * (size_t)n);
  uint32_t seed = 12345;
  for (int i = 0; i < n; i++) {
    for (int k = 0; k < 3; k++) {
      seed = seed * 1664525u + 1013904223u;
      double u = (double)(seed >> 8) / 16777216.0;
      int c = k == 0 ? i % 16 : k == 1 ? (i / 16) % 16 : i / 256;
      pos[3 * i + k] = 0.002 * c + 1e-5 * u;
      vel[3 * i + k] = 0.1 * (u - 0.5);
    }
    rad[i] = 0.001 + 2e-6 * (i % 7);
    mats[i] = mat;
  }
  GR_OK(ctx, granula_particles_add(ps, (size_t)n, pos, vel, rad, mats, NULL));
  /* a floor the bottom layer overlaps, for wall contacts */
  double wp[3] = {0.0, 0.0, -0.0008}, wn[3] = {0.0, 0.0, 1.0};
  int wall;
  GR_OK(ctx, granula_particles_add_wall(ps, wp, wn, mat, &wall));
  GR_OK(ctx, granula_particles_step(ps, 3));
  free(pos);
  free(vel);
  free(rad);
  free(mats);
  return ps;
}

static double *field(granula_ctx *ctx, granula_particles *ps, int f, int nc, int64_t n) {
  double *d = malloc(sizeof(double) * (size_t)(nc * n + 1));
  GR_OK(ctx, granula_particles_get(ps, f, 0, n, d));
  return d;
}

static void check_particles_file(granula_ctx *ctx, granula_particles *ps, const sink *s) {
  int64_t n;
  GR_OK(ctx, granula_particles_count(ps, &n));
  static const struct {
    int f, nc;
    const char *name;
  } fl[] = {{GRANULA_P_POSITION, 3, "Points"}, {GRANULA_P_RADIUS, 1, "radius"},     {GRANULA_P_VELOCITY, 3, "velocity"},
            {GRANULA_P_OMEGA, 3, "omega"},     {GRANULA_P_FORCE, 3, "force"},       {GRANULA_P_FLUID_FORCE, 3, "fluid_force"}};
  for (size_t i = 0; i < sizeof fl / sizeof fl[0]; i++) {
    double *d = field(ctx, ps, fl[i].f, fl[i].nc, n);
    expect_doubles(s, NULL, fl[i].name, d, (size_t)(fl[i].nc * n));
    free(d);
  }
  /* ids, material, coordination, fixed: integers */
  int64_t *ids = malloc(sizeof(int64_t) * (size_t)(n + 1));
  GR_OK(ctx, granula_particles_get_ids(ps, 0, n, ids));
  size_t nb;
  unsigned char *got = read_array(s, NULL, "id", &nb);
  ck_assert_uint_eq(nb, (size_t)n * 8);
  ck_assert_int_eq(memcmp(got, ids, nb), 0);
  free(got);
  free(ids);
  const int ifl[] = {GRANULA_P_MATERIAL, GRANULA_P_COORDINATION};
  const char *iname[] = {"material", "coordination"};
  for (int k = 0; k < 2; k++) {
    double *d = field(ctx, ps, ifl[k], 1, n);
    got = read_array(s, NULL, iname[k], &nb);
    ck_assert_uint_eq(nb, (size_t)n * 4);
    for (int64_t i = 0; i < n; i++) {
      int32_t v;
      memcpy(&v, got + 4 * i, 4);
      ck_assert_int_eq(v, (int32_t)d[i]);
    }
    free(got);
    free(d);
  }
  /* vertex cells 0..n-1 */
  got = read_array(s, "<Verts>", "offsets", &nb);
  ck_assert_uint_eq(nb, (size_t)n * 8);
  for (int64_t i = 0; i < n; i += 97) {
    int64_t v;
    memcpy(&v, got + 8 * i, 8);
    ck_assert_int_eq(v, i + 1);
  }
  free(got);
  double t;
  GR_OK(ctx, granula_particles_measure(ps, GRANULA_M_TIME, &t));
  expect_doubles(s, NULL, "TimeValue", &t, 1);
}

START_TEST(particles_round_trip) {
  granula_ctx *ctx = gr_ctx();
  granula_particles *ps = scene(ctx, 3000); /* 3000 x 24 B = 2.2 blocks per vector field */
  granula_vtk *v;
  GR_OK(ctx, granula_vtk_create(ctx, &v));
  sink s6 = {0}, s0 = {0}, s1 = {0}, s2 = {0};
  GR_OK(ctx, granula_vtk_write_particles(v, ps, sink_write, &s6));
  check_particles_file(ctx, ps, &s6);
  GR_OK(ctx, granula_vtk_set_compression(v, 0));
  GR_OK(ctx, granula_vtk_write_particles(v, ps, sink_write, &s0));
  ck_assert_ptr_null(strstr((const char *)s0.p, "compressor="));
  check_particles_file(ctx, ps, &s0);
  ck_assert_uint_lt(s6.len, s0.len);
  /* the bytes do not depend on the thread count */
  GR_OK(ctx, granula_vtk_set_compression(v, 1));
  GR_OK(ctx, granula_vtk_write_particles(v, ps, sink_write, &s1));
  GR_OK(ctx, granula_ctx_set_threads(ctx, 2));
  GR_OK(ctx, granula_vtk_write_particles(v, ps, sink_write, &s2));
  check_particles_file(ctx, ps, &s2);
  ck_assert_uint_eq(s1.len, s2.len);
  ck_assert_int_eq(memcmp(s1.p, s2.p, s1.len), 0);
  sink_free(&s6);
  sink_free(&s0);
  sink_free(&s1);
  sink_free(&s2);
  GR_OK(ctx, granula_vtk_destroy(v));
  GR_OK(ctx, granula_particles_destroy(ps));
  GR_OK(ctx, granula_ctx_destroy(ctx));
}
END_TEST

START_TEST(empty_system) {
  granula_ctx *ctx = gr_ctx();
  granula_particles *ps;
  GR_OK(ctx, granula_particles_create(ctx, &ps));
  granula_vtk *v;
  GR_OK(ctx, granula_vtk_create(ctx, &v));
  sink s = {0};
  GR_OK(ctx, granula_vtk_write_particles(v, ps, sink_write, &s));
  ck_assert_ptr_nonnull(strstr((const char *)s.p, "NumberOfPoints=\"0\""));
  expect_doubles(&s, NULL, "Points", NULL, 0);
  sink_free(&s);
  GR_OK(ctx, granula_vtk_write_contacts(v, ps, sink_write, &s));
  ck_assert_ptr_nonnull(strstr((const char *)s.p, "NumberOfLines=\"0\""));
  sink_free(&s);
  granula_vtk_destroy(v);
  granula_particles_destroy(ps);
  GR_OK(ctx, granula_ctx_destroy(ctx));
}
END_TEST

START_TEST(contacts_round_trip) {
  granula_ctx *ctx = gr_ctx();
  granula_particles *ps = scene(ctx, 600);
  double mc;
  GR_OK(ctx, granula_particles_measure(ps, GRANULA_M_CONTACTS, &mc));
  int64_t m = (int64_t)mc, n;
  ck_assert_int_gt(m, 10);
  GR_OK(ctx, granula_particles_count(ps, &n));
  int64_t *cid = malloc(sizeof(int64_t) * (size_t)(2 * m));
  double *cd = malloc(sizeof(double) * (size_t)(GRANULA_CONTACT_DATA * m));
  GR_OK(ctx, granula_particles_get_contacts(ps, 0, m, cid, cd));
  double *pos = field(ctx, ps, GRANULA_P_POSITION, 3, n);
  int64_t *ids = malloc(sizeof(int64_t) * (size_t)n);
  GR_OK(ctx, granula_particles_get_ids(ps, 0, n, ids));

  granula_vtk *v;
  GR_OK(ctx, granula_vtk_create(ctx, &v));
  sink s = {0};
  GR_OK(ctx, granula_vtk_write_contacts(v, ps, sink_write, &s));
  size_t nb;
  unsigned char *got = read_array(&s, NULL, "ids", &nb);
  ck_assert_uint_eq(nb, (size_t)(2 * m) * 8);
  ck_assert_int_eq(memcmp(got, cid, nb), 0);
  free(got);
  double *pts = malloc(sizeof(double) * (size_t)(6 * m)), *fn = malloc(sizeof(double) * (size_t)(3 * m)),
         *ft = malloc(sizeof(double) * (size_t)(3 * m)), *mag = malloc(sizeof(double) * (size_t)m);
  for (int64_t c = 0; c < m; c++) {
    int64_t r = 0;
    while (ids[r] != cid[2 * c]) r++;
    const double *d = cd + GRANULA_CONTACT_DATA * c;
    for (int k = 0; k < 3; k++) {
      pts[6 * c + k] = pos[3 * r + k];
      pts[6 * c + 3 + k] = pos[3 * r + k] + d[3 + k]; /* centre of j = centre of i + branch */
      fn[3 * c + k] = d[6 + k];
      ft[3 * c + k] = d[9 + k];
    }
    mag[c] = sqrt(d[6] * d[6] + d[7] * d[7] + d[8] * d[8]);
  }
  expect_doubles(&s, "<Points>", "Points", pts, (size_t)(6 * m));
  expect_doubles(&s, NULL, "normal_force", fn, (size_t)(3 * m));
  expect_doubles(&s, NULL, "tangential_force", ft, (size_t)(3 * m));
  expect_doubles(&s, NULL, "normal_force_magnitude", mag, (size_t)m);
  int64_t nwall = 0;
  for (int64_t c = 0; c < m; c++) nwall += cid[2 * c + 1] < 0;
  ck_assert_int_gt(nwall, 0); /* wall contacts are lines to the contact point */
  got = read_array(&s, "<Lines>", "offsets", &nb);
  ck_assert_uint_eq(nb, (size_t)m * 8);
  int64_t last;
  memcpy(&last, got + nb - 8, 8);
  ck_assert_int_eq(last, 2 * m);
  free(got);
  free(pts);
  free(fn);
  free(ft);
  free(mag);
  free(pos);
  free(ids);
  free(cid);
  free(cd);
  sink_free(&s);
  granula_vtk_destroy(v);
  granula_particles_destroy(ps);
  GR_OK(ctx, granula_ctx_destroy(ctx));
}
END_TEST

/* ---------------------------------------------------------------- grid */
static double attr3(const sink *s, const char *name, int k) {
  char *text = malloc(s->len + 1);
  memcpy(text, s->p, s->len);
  text[s->len] = '\0';
  char key[64];
  snprintf(key, sizeof key, " %s=\"", name);
  char *p = strstr(text, key);
  ck_assert_ptr_nonnull(p);
  p += strlen(key);
  double v = 0.0;
  for (int i = 0; i <= k; i++) v = strtod(p, &p);
  free(text);
  return v;
}

START_TEST(grid_round_trip) {
  granula_ctx *ctx = gr_ctx();
  const int64_t n[3] = {40, 30, 20}; /* 24000 cells: 18 blocks per vector field */
  const double lo[3] = {-0.5, 0.0, 0.25}, hi[3] = {1.5, 0.3, 0.45};
  granula_grid *g;
  GR_OK(ctx, granula_grid_create(ctx, n, lo, hi, &g));
  size_t nc = (size_t)(n[0] * n[1] * n[2]);
  double *a = malloc(sizeof(double) * 3 * nc), *b = malloc(sizeof(double) * 3 * nc);
  for (size_t i = 0; i < nc; i++) {
    a[i] = 0.35 + 0.6 * (double)((i * 7919) % 1000) / 1000.0;
    for (int k = 0; k < 3; k++) b[3 * i + k] = 0.01 * sin(0.1 * (double)i + k);
  }
  GR_OK(ctx, granula_grid_set(g, GRANULA_G_POROSITY, a));
  GR_OK(ctx, granula_grid_set(g, GRANULA_G_VELOCITY, b));
  granula_vtk *v;
  GR_OK(ctx, granula_vtk_create(ctx, &v));
  sink s = {0};
  GR_OK(ctx, granula_vtk_write_grid(v, g, sink_write, &s));
  ck_assert_ptr_nonnull(strstr((const char *)s.p, "type=\"ImageData\""));
  ck_assert_ptr_nonnull(strstr((const char *)s.p, "WholeExtent=\"0 40 0 30 0 20\""));
  double h[3];
  GR_OK(ctx, granula_grid_get_geometry(g, NULL, NULL, NULL, h));
  for (int k = 0; k < 3; k++) {
    ck_assert(attr3(&s, "Origin", k) == lo[k]); /* %.17g reads back exactly */
    ck_assert(attr3(&s, "Spacing", k) == h[k]);
  }
  static const struct {
    int f, nc;
    const char *name;
  } fl[] = {{GRANULA_G_VELOCITY, 3, "velocity"}, {GRANULA_G_PRESSURE, 1, "pressure"}, {GRANULA_G_POROSITY, 1, "porosity"}};
  for (size_t i = 0; i < 3; i++) {
    GR_OK(ctx, granula_grid_get(g, fl[i].f, b));
    expect_doubles(&s, NULL, fl[i].name, b, nc * (size_t)fl[i].nc);
  }
  ck_assert_ptr_null(strstr((const char *)s.p, "Name=\"k\"")); /* laminar: no k-epsilon arrays */
  double t;
  GR_OK(ctx, granula_grid_measure(g, GRANULA_GM_TIME, &t));
  expect_doubles(&s, NULL, "TimeValue", &t, 1);
  /* the path form writes the same bytes */
  char path[] = "/tmp/granula_io_grid_XXXXXX";
  int fd = mkstemp(path);
  ck_assert_int_ge(fd, 0);
  close(fd);
  GR_OK(ctx, granula_vtk_save_grid(v, g, path));
  FILE *fp = fopen(path, "rb");
  sink f = {0};
  unsigned char buf[65536];
  size_t r;
  while ((r = fread(buf, 1, sizeof buf, fp)) > 0) sink_write(&f, buf, r);
  fclose(fp);
  remove(path);
  ck_assert_uint_eq(f.len, s.len);
  ck_assert_int_eq(memcmp(f.p, s.p, s.len), 0);
  /* with k-epsilon the turbulence fields are written too */
  int st = granula_grid_set_turbulence(g, GRANULA_TURB_K_EPSILON);
  if (st == GRANULA_OK) {
    sink k = {0};
    GR_OK(ctx, granula_vtk_write_grid(v, g, sink_write, &k));
    static const struct {
      int f;
      const char *name;
    } tf[] = {{GRANULA_G_K, "k"}, {GRANULA_G_EPSILON, "epsilon"}, {GRANULA_G_NU_T, "nu_t"}};
    for (size_t i = 0; i < 3; i++) {
      GR_OK(ctx, granula_grid_get(g, tf[i].f, b));
      expect_doubles(&k, NULL, tf[i].name, b, nc);
    }
    sink_free(&k);
  } else {
    ck_assert_int_eq(st, GRANULA_E_UNSUPPORTED);
  }
  ck_assert_int_eq(granula_vtk_write_grid(v, NULL, sink_write, &s), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_vtk_write_grid(v, g, NULL, NULL), GRANULA_E_INVALID);
  sink bad = {0};
  bad.fail_at = 2;
  ck_assert_int_eq(granula_vtk_write_grid(v, g, sink_write, &bad), GRANULA_E_IO);
  sink_free(&bad);
  sink_free(&s);
  sink_free(&f);
  free(a);
  free(b);
  granula_vtk_destroy(v);
  granula_grid_destroy(g);
  GR_OK(ctx, granula_ctx_destroy(ctx));
}
END_TEST

/* ---------------------------------------------------------------- pvd */
START_TEST(pvd_collection) {
  granula_ctx *ctx = gr_ctx();
  granula_pvd *p;
  GR_OK(ctx, granula_pvd_create(ctx, &p));
  GR_OK(ctx, granula_pvd_add(p, 0.0, "out/p_0000.vtp"));
  GR_OK(ctx, granula_pvd_add(p, 0.1, "a&b<\"c\">.vtp"));
  GR_OK(ctx, granula_pvd_add(p, 1.0 / 3.0, "p_0002.vtp"));
  int64_t n;
  GR_OK(ctx, granula_pvd_count(p, &n));
  ck_assert_int_eq(n, 3);
  sink s = {0};
  GR_OK(ctx, granula_pvd_write(p, sink_write, &s));
  sink_write(&s, "", 1);
  const char *want = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n"
                     "    <DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"out/p_0000.vtp\"/>\n"
                     "    <DataSet timestep=\"0.10000000000000001\" group=\"\" part=\"0\" "
                     "file=\"a&amp;b&lt;&quot;c&quot;&gt;.vtp\"/>\n"
                     "    <DataSet timestep=\"0.33333333333333331\" group=\"\" part=\"0\" file=\"p_0002.vtp\"/>\n"
                     "  </Collection>\n</VTKFile>\n";
  ck_assert_str_eq((const char *)s.p, want);
  /* 17 significant digits read back exactly */
  const char *t = strstr((const char *)s.p, "timestep=\"0.333");
  ck_assert(strtod(t + 10, NULL) == 1.0 / 3.0);
  /* invalid entries change nothing */
  ck_assert_int_eq(granula_pvd_add(p, NAN, "x.vtp"), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_pvd_add(p, 1.0, ""), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_pvd_add(p, 1.0, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_pvd_add(p, 1.0, "a\nb"), GRANULA_E_INVALID);
  char msg[256];
  ck_assert_int_eq(granula_ctx_last_error(ctx, msg, sizeof msg), GRANULA_E_INVALID);
  ck_assert_ptr_nonnull(strstr(msg, "granula_pvd_add"));
  GR_OK(ctx, granula_pvd_count(p, &n));
  ck_assert_int_eq(n, 3);
  /* a failing callback gives E_IO */
  sink bad = {0};
  bad.fail_at = 1;
  ck_assert_int_eq(granula_pvd_write(p, sink_write, &bad), GRANULA_E_IO);
  ck_assert_int_eq(granula_pvd_write(p, NULL, NULL), GRANULA_E_INVALID);
  sink_free(&s);
  ck_assert_int_eq(granula_ctx_destroy(ctx), GRANULA_E_STATE); /* the pvd still lives */
  GR_OK(ctx, granula_pvd_destroy(p));
  GR_OK(ctx, granula_ctx_destroy(ctx));
}
END_TEST

/* ---------------------------------------------------------------- files */
START_TEST(save_to_path) {
  granula_ctx *ctx = gr_ctx();
  granula_particles *ps = scene(ctx, 100);
  granula_vtk *v;
  GR_OK(ctx, granula_vtk_create(ctx, &v));
  char dir[] = "/tmp/granula_io_XXXXXX";
  ck_assert_ptr_nonnull(mkdtemp(dir));
  char path[256], tmp[300], pvdp[256];
  snprintf(path, sizeof path, "%s/p.vtp", dir);
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  snprintf(pvdp, sizeof pvdp, "%s/p.pvd", dir);
  GR_OK(ctx, granula_vtk_save_particles(v, ps, path));
  ck_assert_int_ne(access(tmp, F_OK), 0); /* renamed away */
  /* the file equals the callback output */
  sink s = {0}, f = {0};
  GR_OK(ctx, granula_vtk_write_particles(v, ps, sink_write, &s));
  FILE *fp = fopen(path, "rb");
  ck_assert_ptr_nonnull(fp);
  unsigned char buf[65536];
  size_t r;
  while ((r = fread(buf, 1, sizeof buf, fp)) > 0) sink_write(&f, buf, r);
  fclose(fp);
  ck_assert_uint_eq(f.len, s.len);
  ck_assert_int_eq(memcmp(f.p, s.p, s.len), 0);
  /* a directory that does not exist: E_IO, message names the path */
  char badp[300];
  snprintf(badp, sizeof badp, "%s/no/such/dir/p.vtp", dir);
  ck_assert_int_eq(granula_vtk_save_particles(v, ps, badp), GRANULA_E_IO);
  char msg[512];
  granula_ctx_last_error(ctx, msg, sizeof msg);
  ck_assert_ptr_nonnull(strstr(msg, "no/such/dir"));
  ck_assert_int_eq(granula_vtk_save_particles(v, ps, ""), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_vtk_save_particles(v, ps, NULL), GRANULA_E_INVALID);
  GR_OK(ctx, granula_vtk_save_contacts(v, ps, path));
  granula_pvd *p;
  GR_OK(ctx, granula_pvd_create(ctx, &p));
  GR_OK(ctx, granula_pvd_add(p, 0.0, "p.vtp"));
  GR_OK(ctx, granula_pvd_save(p, pvdp));
  ck_assert_int_eq(access(pvdp, R_OK), 0);
  remove(path);
  remove(pvdp);
  rmdir(dir);
  sink_free(&s);
  sink_free(&f);
  granula_pvd_destroy(p);
  granula_vtk_destroy(v);
  granula_particles_destroy(ps);
  GR_OK(ctx, granula_ctx_destroy(ctx));
}
END_TEST

/* ---------------------------------------------------------------- errors */
START_TEST(error_paths) {
  granula_ctx *ctx = gr_ctx();
  granula_vtk *v = NULL;
  ck_assert_int_eq(granula_vtk_create(NULL, &v), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_vtk_create(ctx, NULL), GRANULA_E_INVALID);
  GR_OK(ctx, granula_vtk_create(ctx, &v));
  ck_assert_int_eq(granula_vtk_set_compression(v, 10), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_vtk_set_compression(v, -1), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_vtk_set_compression(NULL, 1), GRANULA_E_INVALID);
  sink s = {0};
  ck_assert_int_eq(granula_vtk_write_particles(v, NULL, sink_write, &s), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_vtk_write_contacts(v, NULL, sink_write, &s), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_vtk_write_particles(NULL, NULL, sink_write, &s), GRANULA_E_INVALID);
  granula_particles *ps = scene(ctx, 50);
  ck_assert_int_eq(granula_vtk_write_particles(v, ps, NULL, NULL), GRANULA_E_INVALID);
  /* a callback failing at its 1st, 2nd, 3rd call */
  for (int k = 1; k <= 3; k++) {
    sink bad = {0};
    bad.fail_at = k;
    ck_assert_int_eq(granula_vtk_write_particles(v, ps, sink_write, &bad), GRANULA_E_IO);
    bad.calls = 0;
    ck_assert_int_eq(granula_vtk_write_contacts(v, ps, sink_write, &bad), GRANULA_E_IO);
    sink_free(&bad);
  }
  /* still usable */
  GR_OK(ctx, granula_vtk_write_particles(v, ps, sink_write, &s));
  check_particles_file(ctx, ps, &s);
  sink_free(&s);
  ck_assert_int_eq(granula_pvd_create(NULL, NULL), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_pvd_add(NULL, 0.0, "x"), GRANULA_E_INVALID);
  ck_assert_int_eq(granula_pvd_save(NULL, "x"), GRANULA_E_INVALID);
  GR_OK(ctx, granula_vtk_destroy(NULL));
  GR_OK(ctx, granula_pvd_destroy(NULL));
  granula_particles_destroy(ps);
  granula_vtk_destroy(v);
  GR_OK(ctx, granula_ctx_destroy(ctx));
}
END_TEST

/* Allocation failure after k allocations: E_NOMEM for every k, nothing
 * leaked, the writer usable afterwards and its output unchanged. */
START_TEST(alloc_failures) {
  gr_fail_alloc fa = {-1, 0, 0};
  granula_ctx *ctx = NULL;
  ck_assert_int_eq(granula_ctx_create(gr_fail_alloc_fn, &fa, &ctx), GRANULA_OK);
  GR_OK(ctx, granula_ctx_set_threads(ctx, 2));
  granula_particles *ps = scene(ctx, 1500);
  sink ref = {0};
  {
    granula_vtk *v;
    GR_OK(ctx, granula_vtk_create(ctx, &v));
    GR_OK(ctx, granula_vtk_write_particles(v, ps, sink_write, &ref));
    /* a second frame of the same size allocates nothing */
    long before = fa.count;
    sink again = {0};
    GR_OK(ctx, granula_vtk_write_particles(v, ps, sink_write, &again));
    ck_assert_int_eq(fa.count, before);
    sink_free(&again);
    granula_vtk_destroy(v);
  }
  long live0 = fa.live;
  int succeeded = 0;
  for (long k = 0; k < 200 && !succeeded; k++) {
    fa.budget = fa.count + k;
    granula_vtk *v = NULL;
    int st = granula_vtk_create(ctx, &v);
    if (st == GRANULA_OK) {
      sink s = {0};
      st = granula_vtk_write_particles(v, ps, sink_write, &s);
      int st2 = granula_vtk_write_contacts(v, ps, sink_write, &s);
      ck_assert(st2 == GRANULA_OK || st2 == GRANULA_E_NOMEM);
      if (st == GRANULA_OK && st2 == GRANULA_OK) succeeded = 1;
      ck_assert(st == GRANULA_OK || st == GRANULA_E_NOMEM);
      /* usable after the failure */
      fa.budget = -1;
      sink s2 = {0};
      GR_OK(ctx, granula_vtk_write_particles(v, ps, sink_write, &s2));
      ck_assert_uint_eq(s2.len, ref.len);
      ck_assert_int_eq(memcmp(s2.p, ref.p, ref.len), 0);
      sink_free(&s);
      sink_free(&s2);
      granula_vtk_destroy(v);
    } else {
      ck_assert_int_eq(st, GRANULA_E_NOMEM);
      ck_assert_ptr_null(v);
    }
    fa.budget = -1;
    ck_assert_int_eq(fa.live, live0);
  }
  ck_assert(succeeded);
  /* the grid writer */
  {
    const int64_t gn[3] = {30, 20, 10};
    const double glo[3] = {0, 0, 0}, ghi[3] = {3, 2, 1};
    granula_grid *g;
    GR_OK(ctx, granula_grid_create(ctx, gn, glo, ghi, &g));
    long gl0 = fa.live;
    succeeded = 0;
    for (long k = 0; k < 100 && !succeeded; k++) {
      fa.budget = fa.count + k;
      granula_vtk *v = NULL;
      int st = granula_vtk_create(ctx, &v);
      if (st == GRANULA_OK) {
        sink s = {0};
        st = granula_vtk_write_grid(v, g, sink_write, &s);
        ck_assert(st == GRANULA_OK || st == GRANULA_E_NOMEM);
        succeeded = st == GRANULA_OK;
        fa.budget = -1;
        GR_OK(ctx, granula_vtk_write_grid(v, g, sink_write, &s));
        sink_free(&s);
        granula_vtk_destroy(v);
      }
      fa.budget = -1;
      ck_assert_int_eq(fa.live, gl0);
    }
    ck_assert(succeeded);
    granula_grid_destroy(g);
  }
  /* pvd */
  granula_pvd *p;
  GR_OK(ctx, granula_pvd_create(ctx, &p));
  for (long k = 0; k < 20; k++) {
    fa.budget = fa.count + k;
    int st = granula_pvd_add(p, (double)k, "frame.vtp");
    ck_assert(st == GRANULA_OK || st == GRANULA_E_NOMEM);
    sink s = {0};
    st = granula_pvd_write(p, sink_write, &s);
    ck_assert(st == GRANULA_OK || st == GRANULA_E_NOMEM);
    sink_free(&s);
  }
  fa.budget = -1;
  granula_pvd_destroy(p);
  sink_free(&ref);
  granula_particles_destroy(ps);
  GR_OK(ctx, granula_ctx_destroy(ctx));
  ck_assert_int_eq(fa.live, 0);
}
END_TEST

Suite *granula_suite_io(void) {
  Suite *s = suite_create("io");
  TCase *tc = tcase_create("vtk");
  tcase_set_timeout(tc, 120);
  tcase_add_test(tc, particles_round_trip);
  tcase_add_test(tc, empty_system);
  tcase_add_test(tc, contacts_round_trip);
  tcase_add_test(tc, save_to_path);
  tcase_add_test(tc, error_paths);
  tcase_add_test(tc, alloc_failures);
  tcase_add_test(tc, grid_round_trip);
  suite_add_tcase(s, tc);
  TCase *tp = tcase_create("pvd");
  tcase_add_test(tp, pvd_collection);
  suite_add_tcase(s, tp);
  return s;
}
