/* Test helpers: a box of fluid on MPI_COMM_WORLD, set to a flow given by a
 * function of the global cell, run, and summed over the ranks. */
#ifndef SALTO_LB_BOX_H
#define SALTO_LB_BOX_H

#include <math.h>

#include "error.h"
#include "initial.h"
#include "lbm.h"
#include "mpi_test.h"

static inline double sum_all(double v) {
  double s = 0.0;
  MPI_Allreduce(&v, &s, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  return s;
}

typedef struct {
  decomp_t d;
  lbm_t *lb;
} box_t;

static inline void box_open(box_t *b, int nx, int ny, int nz, const int periodic[3],
                            const collide_params_t *cp, lbm_solid_fn solid, void *ctx) {
  const int n[3] = {nx, ny, nz};
  assert_int_equal(decomp_init(&b->d, MPI_COMM_WORLD, n, periodic), SALTO_OK);
  assert_int_equal(lbm_create(&b->d, cp, solid, ctx, &b->lb), SALTO_OK);
}

/* A sphere of solid cells for box_open: ctx is its centre x, y, z and radius. */
static inline int box_sphere_solid(void *ctx, int x, int y, int z) {
  const double *s = ctx;
  const double dx = x + 0.5 - s[0], dy = y + 0.5 - s[1], dz = z + 0.5 - s[2];
  return dx * dx + dy * dy + dz * dz < s[3] * s[3];
}

static inline void box_close(box_t *b) {
  lbm_free(&b->lb);
  assert_null(b->lb);
}

/* Gives density, velocity and velocity gradient du[a][b] = d u_b / d x_a;
 * called with rho = 1 and u, du zero, as initial_fn is. */
typedef void (*init_fn)(const int g[3], const int n[3], double *rho, double u[3], double du[3][3]);

/* init with the box's size, as initial_set calls a flow. */
typedef struct {
  init_fn init;
  const int *n;
} box_flow_t;

static inline void box_flow(void *ctx, const int g[3], double *rho, double u[3], double du[3][3]) {
  const box_flow_t *f = ctx;
  f->init(g, f->n, rho, u, du);
}

/* Sets every fluid cell to the equilibrium of the (rho, u) that init gives,
 * plus the non-equilibrium part of its velocity gradient, as a run sets its
 * initial flow (initial.h). */
static inline void box_init(box_t *b, init_fn init) {
  box_flow_t f = {init, b->d.n};
  initial_set(lbm_field(b->lb), b->d.x0, 1.0 / lbm_collide_params(b->lb)->omega, box_flow, &f);
}

/* Two time steps of the fluid alone; the tests read no timings. */
static inline int fluid_step_pair(lbm_t *lb) {
  timing_t tm = {{0}};
  const int rc = lbm_half_step(lb, 0, &tm);
  return rc ? rc : lbm_half_step(lb, 1, &tm);
}

static inline void box_run(box_t *b, int steps) {
  int rc = SALTO_OK;
  for (int s = 0; s < steps && !rc; s += 2)
    rc = fluid_step_pair(b->lb);
  assert_all_true(rc == SALTO_OK);
}

static inline void rest_init(const int g[3], const int n[3], double *rho, double u[3], double du[3][3]) {
  (void)g, (void)n, (void)du;
  *rho = 1.0;
  u[0] = u[1] = u[2] = 0.0;
}

/* Small enough that the vortex decays as a linear wave. */
static const double tg_u0 = 1e-4;

/* The solver's vortex (initial.kind = taylor_green) at amplitude tg_u0. */
static inline void taylor_green_init(const int g[3], const int n[3], double *rho, double u[3],
                                     double du[3][3]) {
  initial_taylor_green(n[0], tg_u0, g, rho, u, du);
}

static inline double box_energy(box_t *b) {
  field_t *fd = lbm_field(b->lb);
  double e = 0.0;
  for (int x = 0; x < fd->nx; ++x)
    for (int y = 0; y < fd->ny; ++y)
      for (int z = 0; z < fd->nz; ++z) {
        double rho, u[3];
        lbm_cell_moments(b->lb, field_index(fd, x, y, z), &rho, u);
        e += 0.5 * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
      }
  return sum_all(e);
}

#endif
