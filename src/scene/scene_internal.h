/* Internal helpers of the scene/measurement module (src/scene). */
#ifndef GRANULA_SCENE_INTERNAL_H
#define GRANULA_SCENE_INTERNAL_H

#include "../core/core.h"

#include <math.h>
#include <stdint.h>

/* xoshiro256** (Blackman and Vigna 2018), seeded through splitmix64 so
 * that any 64-bit seed, including 0, gives a good state. */
typedef struct {
  uint64_t s[4];
} granula__rng;

static inline uint64_t granula__splitmix64(uint64_t *x) {
  uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

static inline void granula__rng_seed(granula__rng *r, uint64_t seed) {
  uint64_t x = seed;
  for (int k = 0; k < 4; k++) r->s[k] = granula__splitmix64(&x);
}

static inline uint64_t granula__rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

static inline uint64_t granula__rng_next(granula__rng *r) {
  uint64_t *s = r->s;
  uint64_t result = granula__rotl(s[1] * 5, 7) * 9;
  uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = granula__rotl(s[3], 45);
  return result;
}

/* Uniform double in [0, 1) with 53 random bits. */
static inline double granula__rng_uniform(granula__rng *r) {
  return (double)(granula__rng_next(r) >> 11) * 0x1.0p-53;
}

/* psd.c: one diameter from the handle's stream; the handle's context. */
double granula__psd_draw(granula_psd *p);
granula_ctx *granula__psd_ctx(const granula_psd *p);

/* Copy-out helpers over a particle system (allocate through its context).
 * Each returns a status with the message already recorded. */
int granula__scene_fetch(const granula_particles *ps, int field, int comps, int64_t n, double **out);
granula_ctx *granula__scene_ctx(const granula_particles *ps);

#endif
