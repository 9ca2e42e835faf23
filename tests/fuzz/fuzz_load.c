/* libFuzzer harness for the checkpoint loader (make fuzz; docs/restart.md).
 *
 * An input is a mode byte and a body.  Mode even: the body is the stream
 * as stored.  Mode odd: the body is the 16-byte header and the *inflated*
 * chunk sequence, which the harness deflates and closes with the stream
 * CRC, so that mutations act on the chunk structure rather than on
 * compressed bits.  The fuzz build of the library ignores CRC mismatches
 * (GRANULA_FUZZ_NO_CRC, mk/fuzz.mk) for the same reason; CRC refusal is
 * tested by the checkpoint suite.
 *
 * Bits 1 and 2 of the mode byte select the loader: bit 2 set, the coupler
 * (kind 3); otherwise bit 1: 0 the grid, 1 the particles.
 *
 * The stream is fed to granula_grid_load (a small 4 x 3 x 2 grid), to
 * granula_particles_load (a fresh particle system) or to
 * granula_coupler_load (a fresh coupler on a fresh particle system and a
 * 4 x 3 x 2 grid) through a read callback that returns short, irregular
 * pieces.  The only statuses
 * allowed are GRANULA_OK, GRANULA_E_FORMAT and GRANULA_E_NOMEM (the context's
 * allocator refuses blocks above 64 MiB, so a forged length cannot exhaust
 * memory); anything else, a crash or a sanitizer report is a bug.  A load
 * that succeeds is followed by a save whose output must load again and save
 * to the same bytes, and by one step (any status; a loaded coupler is first
 * set to one DEM step per exchange, so that a forged substep count cannot
 * stall the run) to exercise the loaded state.
 *
 * Built with -DGRANULA_FUZZ_SEEDS instead, this file is a program that
 * writes seed inputs (valid checkpoints of the fuzzed grid) to a directory. */
#include "granula.h"

#include <zlib.h>

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FUZZ_MAX_BLOCK ((size_t)64 << 20)

static void *cap_alloc(void *user, void *ptr, size_t old_size, size_t new_size) {
  (void)user;
  (void)old_size;
  if (new_size == 0) {
    free(ptr);
    return NULL;
  }
  if (new_size > FUZZ_MAX_BLOCK) return NULL;
  return realloc(ptr, new_size);
}

typedef struct {
  const uint8_t *d;
  size_t n, pos;
} src;

static size_t rd(void *user, void *buf, size_t n) {
  src *s = user;
  size_t m = s->n - s->pos;
  if (m > n) m = n;
  /* irregular pieces: 1..997 bytes, chosen by the position */
  size_t piece = 1 + (s->pos * 2654435761u) % 997;
  if (m > piece) m = piece;
  memcpy(buf, s->d + s->pos, m);
  s->pos += m;
  return m;
}

typedef struct {
  uint8_t *d;
  size_t n, cap;
} sink;

static int wr(void *user, const void *p, size_t n) {
  sink *k = user;
  if (k->n + n > k->cap) {
    size_t c = k->cap ? 2 * k->cap : 65536;
    while (c < k->n + n) c *= 2;
    uint8_t *q = realloc(k->d, c);
    if (!q) return 1;
    k->d = q;
    k->cap = c;
  }
  memcpy(k->d + k->n, p, n);
  k->n += n;
  return 0;
}

static granula_grid *fuzz_grid(granula_ctx *c) {
  int64_t n[3] = {4, 3, 2};
  double lo[3] = {0, 0, 0}, hi[3] = {0.4, 0.3, 0.2};
  granula_grid *g = NULL;
  if (granula_grid_create(c, n, lo, hi, &g) != GRANULA_OK) return NULL;
  return g;
}

/* Turn a fuzz input into a stream (malloc'd; *n its length); NULL if empty. */
static uint8_t *fuzz_decode(const uint8_t *in, size_t size, size_t *n) {
  if (size < 1) return NULL;
  const uint8_t *b = in + 1;
  size_t bn = size - 1;
  if (!(in[0] & 1) || bn < 16) {
    uint8_t *o = malloc(bn ? bn : 1);
    if (!o) abort();
    memcpy(o, b, bn);
    *n = bn;
    return o;
  }
  uLong bound = compressBound((uLong)(bn - 16));
  uint8_t *o = malloc(16 + bound + 4);
  if (!o) abort();
  memcpy(o, b, 16);
  uLongf clen = bound;
  if (compress2(o + 16, &clen, b + 16, (uLong)(bn - 16), 1) != Z_OK) abort();
  uint32_t crc = (uint32_t)crc32(0L, o, (uInt)(16 + clen));
  for (int i = 0; i < 4; i++) o[16 + clen + i] = (uint8_t)(crc >> (8 * i));
  *n = 16 + clen + 4;
  return o;
}

#ifndef GRANULA_FUZZ_SEEDS

static void check_status(granula_ctx *c, int st) {
  if (st != GRANULA_OK && st != GRANULA_E_FORMAT && st != GRANULA_E_NOMEM) {
    char msg[1024];
    granula_ctx_last_error(c, msg, sizeof msg);
    fprintf(stderr, "unexpected status %s: %s\n", granula_status_name(st), msg);
    abort();
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  granula_ctx *c = NULL;
  if (granula_ctx_create(cap_alloc, NULL, &c) != GRANULA_OK) abort();
  size_t sn = 0;
  uint8_t *stream = fuzz_decode(data, size, &sn);
  int particles = size > 0 && (data[0] & 2), coupler = size > 0 && (data[0] & 4);
  src s = {stream, sn, 0};
  if (coupler) {
    granula_particles *ps = NULL;
    granula_coupler *cp = NULL;
    granula_grid *g = fuzz_grid(c);
    if (!g || granula_particles_create(c, &ps) != GRANULA_OK || granula_coupler_create(c, ps, g, &cp) != GRANULA_OK) abort();
    int st = stream ? granula_coupler_load(cp, rd, &s) : GRANULA_E_FORMAT;
    check_status(c, st);
    if (st == GRANULA_OK) {
      sink k = {0};
      if (granula_coupler_save(cp, wr, &k) != GRANULA_OK) abort();
      granula_particles *ps2 = NULL;
      granula_coupler *cp2 = NULL;
      granula_grid *g2 = fuzz_grid(c);
      src s2 = {k.d, k.n, 0};
      if (!g2 || granula_particles_create(c, &ps2) != GRANULA_OK || granula_coupler_create(c, ps2, g2, &cp2) != GRANULA_OK ||
          granula_coupler_load(cp2, rd, &s2) != GRANULA_OK)
        abort();
      sink k2 = {0};
      if (granula_coupler_save(cp2, wr, &k2) != GRANULA_OK || k2.n != k.n || memcmp(k.d, k2.d, k.n) != 0) abort();
      free(k.d);
      free(k2.d);
      granula_coupler_destroy(cp2);
      granula_grid_destroy(g2);
      granula_particles_destroy(ps2);
      if (granula_coupler_set_substeps(cp, 1) != GRANULA_OK) abort();
      (void)granula_coupler_step(cp, 1); /* any status */
    }
    granula_coupler_destroy(cp);
    granula_grid_destroy(g);
    granula_particles_destroy(ps);
  } else if (particles) {
    granula_particles *ps = NULL;
    if (granula_particles_create(c, &ps) != GRANULA_OK) abort();
    int st = stream ? granula_particles_load(ps, rd, &s) : GRANULA_E_FORMAT;
    check_status(c, st);
    if (st == GRANULA_OK) {
      sink k = {0};
      if (granula_particles_save(ps, wr, &k) != GRANULA_OK) abort();
      granula_particles *h = NULL;
      src s2 = {k.d, k.n, 0};
      if (granula_particles_create(c, &h) != GRANULA_OK || granula_particles_load(h, rd, &s2) != GRANULA_OK) abort();
      sink k2 = {0};
      if (granula_particles_save(h, wr, &k2) != GRANULA_OK || k2.n != k.n || memcmp(k.d, k2.d, k.n) != 0) abort();
      free(k.d);
      free(k2.d);
      granula_particles_destroy(h);
      (void)granula_particles_step(ps, 1); /* any status */
    }
    granula_particles_destroy(ps);
  } else {
    granula_grid *g = fuzz_grid(c);
    if (!g) abort();
    int st = stream ? granula_grid_load(g, rd, &s) : GRANULA_E_FORMAT;
    check_status(c, st);
    if (st == GRANULA_OK) {
      /* a stream that loads must save and load again, identically */
      sink k = {0};
      if (granula_grid_save(g, wr, &k) != GRANULA_OK) abort();
      granula_grid *h = fuzz_grid(c);
      src s2 = {k.d, k.n, 0};
      if (!h || granula_grid_load(h, rd, &s2) != GRANULA_OK) abort();
      sink k2 = {0};
      if (granula_grid_save(h, wr, &k2) != GRANULA_OK || k2.n != k.n || memcmp(k.d, k2.d, k.n) != 0) abort();
      free(k.d);
      free(k2.d);
      granula_grid_destroy(h);
      (void)granula_grid_step(g, 1); /* any status: the loaded state must not crash the solver */
    }
    granula_grid_destroy(g);
  }
  free(stream);
  if (granula_ctx_destroy(c) != GRANULA_OK) abort();
  return 0;
}

#else /* seed writer */

/* Two seeds per state: mode 0 (the stream as stored) and mode 1 (header +
 * inflated chunks). */
static int write_seeds(sink k, const char *dir, const char *name, int kindbit) {
  for (int mode = 0; mode < 2; mode++) {
    char path[1024];
    snprintf(path, sizeof path, "%s/%s-%s", dir, name, mode ? "chunks" : "stream");
    FILE *fp = fopen(path, "wb");
    if (!fp) return GRANULA_E_IO;
    fputc(mode | kindbit, fp);
    if (!mode) {
      fwrite(k.d, 1, k.n, fp);
    } else {
      fwrite(k.d, 1, 16, fp);
      uint8_t out[1 << 16];
      z_stream z;
      memset(&z, 0, sizeof z);
      inflateInit(&z);
      z.next_in = k.d + 16;
      z.avail_in = (uInt)(k.n - 20);
      int zs;
      do {
        z.next_out = out;
        z.avail_out = sizeof out;
        zs = inflate(&z, Z_NO_FLUSH);
        fwrite(out, 1, sizeof out - z.avail_out, fp);
      } while (zs == Z_OK);
      inflateEnd(&z);
    }
    fclose(fp);
  }
  free(k.d);
  return GRANULA_OK;
}

static int save_to(granula_grid *g, const char *dir, const char *name) {
  sink k = {0};
  int st = granula_grid_save(g, wr, &k);
  return st ? st : write_seeds(k, dir, name, 0);
}

/* a small frictional pile with rolling resistance, a periodic axis and walls */
static int particle_seeds(granula_ctx *c, const char *dir) {
  granula_particles *ps = NULL;
  int m, w, st = granula_particles_create(c, &ps);
  if (st) return st;
  granula_particles_add_material(ps, &m);
  granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_BETA, 1.0);
  granula_particles_set_material(ps, m, GRANULA_MAT_ROLLING_ETA, 0.1);
  granula_particles_set_material(ps, m, GRANULA_MAT_DAMPING_NORMAL, 0.2);
  double lo[3] = {0, 0, 0}, hi[3] = {0.006, 0.006, 1.0}, g[3] = {0, 0, -981};
  int per[3] = {0, 1, 0};
  granula_particles_set_box(ps, lo, hi, per);
  granula_particles_set_gravity(ps, g);
  double p0[3] = {0, 0, 0}, nx[3] = {1, 0, 0}, nz[3] = {0, 0, 1}, v[3] = {0, 0, 0.01};
  granula_particles_add_wall(ps, p0, nx, m, &w);
  granula_particles_add_wall(ps, p0, nz, m, &w);
  granula_particles_wall_set_velocity(ps, w, v);
  double pos[3 * 12], rad[12];
  int mat[12];
  for (int i = 0; i < 12; i++) {
    pos[3 * i] = 0.001 + 0.00196 * (i % 3);
    pos[3 * i + 1] = 0.001 + 0.00196 * ((i / 3) % 2);
    pos[3 * i + 2] = 0.001 + 0.00196 * (i / 6);
    rad[i] = 0.001 * (0.97 + 0.005 * i);
    mat[i] = m;
  }
  granula_particles_add(ps, 12, pos, NULL, rad, mat, NULL);
  sink k = {0};
  st = granula_particles_save(ps, wr, &k);
  if (!st) st = write_seeds(k, dir, "seed-particles-new", 2);
  double dtc;
  granula_particles_critical_timestep(ps, &dtc);
  granula_particles_set_timestep(ps, 0.2 * dtc);
  if (!st) st = granula_particles_step(ps, 200);
  sink k2 = {0};
  if (!st) st = granula_particles_save(ps, wr, &k2);
  if (!st) st = write_seeds(k2, dir, "seed-particles-stepped", 2);
  granula_particles_destroy(ps);
  return st;
}

/* coupled settling in the fuzzed grid: a fresh coupler, then sequential and
 * concurrent runs (the latter with a pending lagged reaction, chunk CLAG) */
static int coupler_seeds(granula_ctx *c, const char *dir) {
  int st = GRANULA_OK;
  for (int mode = GRANULA_COUPLE_SEQUENTIAL; mode <= GRANULA_COUPLE_CONCURRENT && !st; mode++) {
    granula_particles *ps = NULL;
    granula_coupler *cp = NULL;
    granula_grid *g = fuzz_grid(c);
    int m, w;
    if (!g || granula_particles_create(c, &ps) || granula_coupler_create(c, ps, g, &cp)) return GRANULA_E_NOMEM;
    granula_particles_add_material(ps, &m);
    granula_particles_set_material(ps, m, GRANULA_MAT_DENSITY, 2650);
    granula_particles_set_material(ps, m, GRANULA_MAT_KN, 1e4);
    granula_particles_set_material(ps, m, GRANULA_MAT_FRICTION, 0.4);
    double lo[3] = {0, 0, 0}, hi[3] = {0.4, 0.3, 0.2}, gz[3] = {0, 0, -9.81}, nz[3] = {0, 0, 1};
    int per[3] = {1, 0, 0};
    granula_particles_set_box(ps, lo, hi, per);
    granula_particles_set_gravity(ps, gz);
    granula_particles_add_wall(ps, lo, nz, m, &w);
    double pos[3 * 8], rad[8];
    int mat[8];
    for (int i = 0; i < 8; i++) {
      pos[3 * i] = 0.05 + 0.1 * (i % 4);
      pos[3 * i + 1] = 0.1 + 0.1 * (i / 4);
      pos[3 * i + 2] = 0.021 + 0.01 * (i % 3);
      rad[i] = 0.02;
      mat[i] = m;
    }
    granula_particles_add(ps, 8, pos, NULL, rad, mat, NULL);
    double dtc;
    granula_particles_critical_timestep(ps, &dtc);
    granula_particles_set_timestep(ps, 0.2 * dtc);
    granula_grid_set_gravity(g, gz);
    granula_grid_set_bc(g, 0, GRANULA_BC_PERIODIC, NULL);
    granula_grid_set_bc(g, 1, GRANULA_BC_PERIODIC, NULL);
    granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, NULL);
    granula_coupler_set_periodic(cp, per);
    granula_coupler_set_substeps(cp, 5);
    granula_coupler_set_mode(cp, mode);
    char name[64];
    sink k = {0};
    if (mode == GRANULA_COUPLE_SEQUENTIAL) {
      st = granula_coupler_save(cp, wr, &k);
      if (!st) st = write_seeds(k, dir, "seed-coupler-new", 4);
      k.d = NULL;
      k.n = k.cap = 0;
    }
    if (!st) st = granula_coupler_step(cp, 4);
    if (!st) st = granula_coupler_save(cp, wr, &k);
    snprintf(name, sizeof name, "seed-coupler-%s", mode == GRANULA_COUPLE_SEQUENTIAL ? "sequential" : "concurrent");
    if (!st) st = write_seeds(k, dir, name, 4);
    granula_coupler_destroy(cp);
    granula_grid_destroy(g);
    granula_particles_destroy(ps);
  }
  return st;
}

int main(int argc, char **argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  granula_ctx *c = NULL;
  if (granula_ctx_create(NULL, NULL, &c) != GRANULA_OK) return 1;
  granula_grid *g = fuzz_grid(c);
  int st = save_to(g, argv[1], "seed-default");
  granula_grid_set_timestep(g, 0.01);
  double lid[3] = {0.1, 0, 0};
  granula_grid_set_bc(g, 3, GRANULA_BC_NOSLIP, lid);
  granula_grid_set_bc(g, 0, GRANULA_BC_PERIODIC, NULL);
  granula_grid_set_bc(g, 1, GRANULA_BC_PERIODIC, NULL);
  granula_grid_set_bc(g, 5, GRANULA_BC_PRESSURE, NULL);
  if (!st) st = granula_grid_step(g, 3);
  if (!st) st = save_to(g, argv[1], "seed-laminar");
  if (!st) st = granula_grid_set_turbulence(g, GRANULA_TURB_K_EPSILON);
  if (!st) st = granula_grid_step(g, 3);
  if (!st) st = save_to(g, argv[1], "seed-k-epsilon");
  if (!st) st = particle_seeds(c, argv[1]);
  if (!st) st = coupler_seeds(c, argv[1]);
  if (st) {
    char msg[512];
    granula_ctx_last_error(c, msg, sizeof msg);
    fprintf(stderr, "seed writer: %s\n", msg);
  }
  granula_grid_destroy(g);
  granula_ctx_destroy(c);
  return st ? 1 : 0;
}

#endif
