/* field: the populations of one slab, the only place that knows their layout.
 *
 * Structure of arrays: population i of cell n is f[i * ncell + n]. Cells carry
 * one ghost layer on every side; cell (x, y, z), with x in [-1, nx] and y, z in
 * [-1, n], has index ((x + 1) ly + y + 1) lz + z + 1, so z is contiguous and an
 * x plane of one population is one contiguous block (what the halo sends).
 *
 * Streaming is in place with the AA pattern (Bailey et al. 2009): one copy of
 * the populations, 19 values per cell. After an even step the post-collision
 * population i of cell n sits in slot opp(i) of n; after an odd step each slot
 * holds the pre-collision population of the next step in the natural place.
 * A step pair therefore leaves the field in the natural layout.
 *
 * What is stored is f_i - w_i, each population's deviation from the rest
 * state at density 1 (the "shifted" populations of Lehmann et al. 2022). In
 * float the rest state would take most of the 24 bits; shifted, a flow at
 * Mach 0.01 keeps nearly all of them. Every code that touches f directly
 * (the sweeps, the link fixups, the grains) knows it; field_get and
 * field_set give and take the full populations. */
#ifndef SALTO_FIELD_H
#define SALTO_FIELD_H

#include <stddef.h>
#include <stdint.h>

#include "decomp.h"
#include "lattice.h"

/* The storage type of the populations, chosen when building (make
 * PRECISION=single): float halves the memory traffic of a step. The sweeps
 * then collide in float too (collide.h's _f operators), since double
 * arithmetic on 16-lane float data would bound the step instead of memory;
 * boundaries, grains and diagnostics stay in double. */
#ifdef SALTO_FLOAT32
typedef float lb_real_t;
#define LB_REAL_MPI MPI_FLOAT
#define LB_PRECISION "single"
#else
typedef double lb_real_t;
#define LB_REAL_MPI MPI_DOUBLE
#define LB_PRECISION "double"
#endif

typedef struct {
  int nx, ny, nz;        /* interior cells */
  int lx, ly, lz;        /* cells with ghosts */
  size_t ncell;          /* cells per population array, padded */
  ptrdiff_t sx, sy;      /* index strides of x and y (z: 1) */
  ptrdiff_t off[LB_Q];   /* index offset of c_i */
  lb_real_t *f;          /* owned: LB_Q * ncell populations */
  uint8_t *solid;        /* owned: ncell cell kinds (CELL_* of boundary.h, ghosts included), 0 = fluid */
} field_t;

int field_create(int nx, int ny, int nz, field_t **out);
void field_free(field_t **fd);

static inline size_t field_index(const field_t *fd, int x, int y, int z) {
  return (size_t)(((ptrdiff_t)(x + 1) * fd->ly + (y + 1)) * fd->lz + (z + 1));
}

/* Natural-layout access to one cell's full populations (valid between step
 * pairs). */
static inline void field_get(const field_t *fd, size_t n, double f[LB_Q]) {
  for (int i = 0; i < LB_Q; ++i)
    f[i] = fd->f[(size_t)i * fd->ncell + n] + lb_w[i];
}

static inline void field_set(field_t *fd, size_t n, const double f[LB_Q]) {
  for (int i = 0; i < LB_Q; ++i)
    fd->f[(size_t)i * fd->ncell + n] = (lb_real_t)(f[i] - lb_w[i]);
}

/* Where a cell's populations are between the two steps of a pair, for code
 * that works on single links between the sweeps (odd: after the odd step,
 * the natural layout; else after the even one):
 * post: the post-collision population k of cell n;
 * next: the population k that cell n receives for the next step;
 * back: where the value returning to n along link (n, k) must be written. */
static inline size_t field_post(const field_t *fd, int odd, size_t n, int k) {
  return odd ? (size_t)k * fd->ncell + n + fd->off[k] : (size_t)lb_opp[k] * fd->ncell + n;
}

static inline size_t field_next(const field_t *fd, int odd, size_t n, int k) {
  return odd ? (size_t)k * fd->ncell + n : (size_t)lb_opp[k] * fd->ncell + n - fd->off[k];
}

static inline size_t field_back(const field_t *fd, int odd, size_t n, int k) {
  return odd ? (size_t)lb_opp[k] * fd->ncell + n : (size_t)k * fd->ncell + n + fd->off[k];
}

/* Sets every cell, ghosts included, to the rest equilibrium at density rho. */
void field_fill_rest(field_t *fd, double rho);

/* Periodic y/z ghosts of interior plane x. Fill copies into the ghosts the
 * populations that interior cells will pull from them; fold moves back into
 * the interior what the odd step pushed into them. Only for periodic axes. */
void field_fill_yz(field_t *fd, int x, const int periodic[3]);
void field_fold_yz(field_t *fd, int x, const int periodic[3]);

/* Split-phase exchange of the five populations that cross each x face.
 * FIELD_HALO_PULL (before an odd step) brings the neighbours' edge planes into
 * our ghost planes; FIELD_HALO_PUSH (after it) sends our ghost planes back to
 * the neighbours' edge planes. Collective over the decomposition's
 * communicator; handles one rank (neighbour is self) and two ranks. */
typedef enum { FIELD_HALO_PULL, FIELD_HALO_PUSH } field_halo_dir_t;

typedef struct field_halo_s field_halo_t;

int field_halo_create(const field_t *fd, const decomp_t *d, field_halo_t **out);
void field_halo_free(field_halo_t **h);
int field_halo_start(field_halo_t *h, field_halo_dir_t dir);
int field_halo_finish(field_halo_t *h);

#endif
