/* lbm: the fluid solver of one slab: the field, its solid mask, the bounce-back
 * links and the two half steps of the AA pattern, with the halo overlapped.
 *
 * Walls are halfway bounce-back on the links from a fluid cell to a solid one
 * (the paper's Eq. 4). An axis that is not periodic is closed by solid ghost
 * cells, which puts a wall half a cell outside the first and last cells. */
#ifndef SALTO_LBM_H
#define SALTO_LBM_H

#include "boundary.h"
#include "collide.h"
#include "decomp.h"
#include "field.h"
#include "timing.h"

/* What global cell (x, y, z) is: CELL_FLUID, CELL_WALL or CELL_BED;
 * coordinates are in range. */
typedef int (*lbm_solid_fn)(void *ctx, int x, int y, int z);

typedef struct {
  collide_params_t collide;
  lbm_solid_fn solid;     /* NULL: all fluid */
  void *solid_ctx;        /* borrowed */
  boundary_options_t boundary; /* an inlet if boundary.inlet is set */
  int open_outlet;        /* nonzero: the +x end is an outlet of kind boundary.outlet */
} lbm_options_t;

typedef struct lbm_s lbm_t;

/* Collective. d is borrowed and must outlive the solver. An inlet or outlet
 * needs x closed (not periodic). Populations start at rest at density 1. */
int lbm_create_with(const decomp_t *d, const lbm_options_t *o, lbm_t **out);

/* The same with halfway bounce-back walls and no open ends. */
int lbm_create(const decomp_t *d, const collide_params_t *cp, lbm_solid_fn solid, void *ctx,
               lbm_t **out);
void lbm_free(lbm_t **lb);

/* Collective: one time step of the AA pattern (odd: the second of a pair),
 * its links complete; the time it takes goes to tm's fluid stages. A pair,
 * even then odd, leaves the natural layout. */
int lbm_half_step(lbm_t *lb, int odd, timing_t *tm);

/* Borrowed view of the field, in the natural layout between step pairs. */
field_t *lbm_field(lbm_t *lb);
const decomp_t *lbm_decomp(const lbm_t *lb);
const collide_params_t *lbm_collide_params(const lbm_t *lb);

/* The body acceleration from the next half step on (a flow-rate controller's). */
void lbm_set_acceleration(lbm_t *lb, const double g[3]);

/* Density and velocity of interior cell index n, the velocity with the half
 * force shift of Guo's scheme (the physical velocity). Lattice units. */
void lbm_cell_moments(const lbm_t *lb, size_t n, double *rho, double u[3]);

/* The same for the len cells n, n + 1, ... along z, into rho[k] and u[a][k];
 * solid cells get what their slots hold (the caller masks them). */
void lbm_run_moments(const lbm_t *lb, size_t n, int len, double *rho, double *u[3]);

/* Borrowed: the boundary links (inlet scale, bed momentum). */
boundary_t *lbm_boundary(lbm_t *lb);

/* The runs of fluid cells along z, in (x, y, z) order: those of local plane x
 * are [lbm_plane_run(lb, x), lbm_plane_run(lb, x + 1)), and run s holds
 * lbm_run_len(lb, s) cells from index lbm_run_first(lb, s). */
size_t lbm_plane_run(const lbm_t *lb, int x);
size_t lbm_run_first(const lbm_t *lb, size_t s);
int lbm_run_len(const lbm_t *lb, size_t s);
/* Number of fluid cells of this slab. */
size_t lbm_fluid_cells(const lbm_t *lb);

#endif
