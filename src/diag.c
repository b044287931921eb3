#include "diag.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"

/* Every rank's per-plane values (nx planes of k values each) in global plane
 * order, on every rank: all holds n[0] * k values. */
static int gather_planes(const decomp_t *d, const double *planes, int k, double *all) {
  int *counts = malloc((size_t)d->size * sizeof *counts);
  int *displs = malloc((size_t)d->size * sizeof *displs);
  if (!counts || !displs) {
    free(counts), free(displs);
    return err_set(SALTO_ERR_SYSTEM, "out of memory for a reduction");
  }
  for (int r = 0; r < d->size; ++r) {
    int x0, nx;
    decomp_slab(d->n[0], d->size, r, &x0, &nx);
    counts[r] = nx * k;
    displs[r] = x0 * k;
  }
  MPI_Allgatherv(planes, d->nx * k, MPI_DOUBLE, all, counts, displs, MPI_DOUBLE, d->comm);
  free(counts), free(displs);
  return SALTO_OK;
}

/* Adds per-plane partial sums in global plane order: the same bits on any
 * number of ranks. */
static int ordered_sum(const decomp_t *d, const double *planes, int k, double *total) {
  return diag_sum_planes(d, planes, k, 0, d->n[0], total);
}

int diag_sum_plane_ranges(const decomp_t *d, const double *planes, int k, int nranges,
                          const int *edges, double *totals) {
  double *all = malloc((size_t)d->n[0] * k * sizeof *all);
  if (!all)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for a reduction");
  const int rc = gather_planes(d, planes, k, all);
  for (int r = 0; r < nranges && !rc; ++r)
    for (int v = 0; v < k; ++v) {
      double s = 0.0;
      for (int x = edges[r]; x < edges[r + 1]; ++x)
        s += all[(size_t)x * k + v];
      totals[(size_t)r * k + v] = s;
    }
  free(all);
  return rc;
}

int diag_sum_planes(const decomp_t *d, const double *planes, int k, int x_lo, int x_hi,
                    double *total) {
  const int edges[2] = {x_lo, x_hi};
  return diag_sum_plane_ranges(d, planes, k, 1, edges, total);
}

static uint64_t mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

static uint64_t cell_hash(const field_t *fd, size_t n, uint64_t global) {
  uint64_t h = 0;
  for (int i = 0; i < LB_Q; ++i) {
    uint64_t bits = 0;
    memcpy(&bits, &fd->f[(size_t)i * fd->ncell + n], sizeof fd->f[0]);
    h ^= mix64(bits ^ mix64(global * LB_Q + (uint64_t)i));
  }
  return h;
}

/* One fluid cell of this slab: its local plane, global coordinates, index,
 * density and velocity. */
typedef struct {
  int x, g[3];
  size_t n;
  double rho, u[3];
} fluid_cell_t;

typedef void (*cell_visit_fn)(void *ctx, const fluid_cell_t *c);

/* Calls fn for every fluid cell of the slab, in global (x, y, z) order. */
static void visit_fluid(const lbm_t *lb, cell_visit_fn fn, void *ctx) {
  const decomp_t *d = lbm_decomp(lb);
  const field_t *fd = lbm_field((lbm_t *)lb);
  fluid_cell_t c;
  for (c.x = 0; c.x < fd->nx; ++c.x)
    for (c.g[1] = 0; c.g[1] < fd->ny; ++c.g[1])
      for (c.g[2] = 0; c.g[2] < fd->nz; ++c.g[2]) {
        c.g[0] = d->x0 + c.x;
        c.n = field_index(fd, c.x, c.g[1], c.g[2]);
        if (fd->solid[c.n])
          continue;
        lbm_cell_moments(lb, c.n, &c.rho, c.u);
        fn(ctx, &c);
      }
}

/* The passes that run every few steps (the flow-rate controller's flux, the
 * stability guard) take the fluid runs in pieces of up to PIECE cells: the
 * moments of a piece in one loop across its cells, which vectorises, then the
 * cells' terms added in cell order, as visit_fluid's callbacks add them. With
 * a callback and lbm_cell_moments per cell they took 14% of the d30 periodic
 * conduit's step (issue 14). */
enum { PIECE = 64 };

/* Population i's term in the moments of cell n + k: lb_moments's, less the
 * products with c = 0. Adding +-0 leaves a sum that starts at +0 as it is,
 * and where an infinite or NaN population is dropped so, the velocity is NaN
 * either way. */
#define PIECE_TERM(i)                                                    \
  {                                                                      \
    const double f = fd->f[(size_t)(i) * fd->ncell + n + (size_t)k] + lb_w[i]; \
    r += f;                                                              \
    if (lb_c[i][0])                                                      \
      jx += f * lb_c[i][0];                                              \
    if (naxes > 1 && lb_c[i][1])                                         \
      jy += f * lb_c[i][1];                                              \
    if (naxes > 1 && lb_c[i][2])                                         \
      jz += f * lb_c[i][2];                                              \
  }

/* Density and the first naxes (1 or 3) velocity components of the len <=
 * PIECE cells from index n along z: bit for bit lbm_cell_moments's (its
 * nonzero terms in its order). */
__attribute__((always_inline)) static inline void piece_moments(const field_t *fd,
                                                                const double g[3], size_t n,
                                                                int len, int naxes,
                                                                double rho[PIECE],
                                                                double u[3][PIECE]) {
  _Pragma("omp simd")
  for (int k = 0; k < len; ++k) {
    double r = 0.0, jx = 0.0, jy = 0.0, jz = 0.0;
    LB_FOR_EACH(PIECE_TERM)
    rho[k] = r;
    u[0][k] = (jx + 0.5 * r * g[0]) / r;
    if (naxes > 1) {
      u[1][k] = (jy + 0.5 * r * g[1]) / r;
      u[2][k] = (jz + 0.5 * r * g[2]) / r;
    }
  }
}
#undef PIECE_TERM

/* The sum of rho u_x over the fluid cells of local plane x, in (y, z) order.
 * The runs hold the cells a moving grain covers too (the sweeps take them):
 * not part of the flow, they are skipped. */
static double plane_flux(const lbm_t *lb, int x) {
  const field_t *fd = lbm_field((lbm_t *)lb);
  const double *g = lbm_collide_params(lb)->g;
  double rho[PIECE], u[3][PIECE], sum = 0.0;
  for (size_t s = lbm_plane_run(lb, x); s < lbm_plane_run(lb, x + 1); ++s)
    for (int p = 0, len = lbm_run_len(lb, s); p < len; p += PIECE) {
      const int m = len - p < PIECE ? len - p : PIECE;
      const size_t n = lbm_run_first(lb, s) + (size_t)p;
      piece_moments(fd, g, n, m, 1, rho, u);
      for (int k = 0; k < m; ++k)
        if (fd->solid[n + (size_t)k] == CELL_FLUID)
          sum += rho[k] * u[0][k];
    }
  return sum;
}

/* k sums over the fluid cells, each cell adding to the k values of its plane. */
typedef struct {
  double *planes;
  int k;
  void (*add)(void *ctx, const fluid_cell_t *c, double *p);
  void *ctx;
} plane_sum_t;

static void add_to_plane(void *ctx, const fluid_cell_t *c) {
  plane_sum_t *ps = ctx;
  ps->add(ps->ctx, c, ps->planes + (size_t)c->x * ps->k);
}

static int fluid_sums(const lbm_t *lb, int k, void (*add)(void *, const fluid_cell_t *, double *),
                      void *ctx, double *total) {
  plane_sum_t ps = {.k = k, .add = add, .ctx = ctx};
  ps.planes = calloc((size_t)lbm_field((lbm_t *)lb)->nx * k, sizeof *ps.planes);
  if (!ps.planes)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for a sum over the fluid");
  visit_fluid(lb, add_to_plane, &ps);
  const int rc = ordered_sum(lbm_decomp(lb), ps.planes, k, total);
  free(ps.planes);
  return rc;
}

enum { NTOT = 6 };

typedef struct {
  const lbm_t *lb;
  double vmax;
  uint64_t hash;
} totals_ctx_t;

static void add_totals(void *ctx, const fluid_cell_t *c, double *p) {
  totals_ctx_t *t = ctx;
  const decomp_t *d = lbm_decomp(t->lb);
  const double u2 = c->u[0] * c->u[0] + c->u[1] * c->u[1] + c->u[2] * c->u[2];
  p[0] += c->rho;
  for (int a = 0; a < 3; ++a)
    p[1 + a] += c->rho * c->u[a];
  p[4] += 0.5 * c->rho * u2;
  p[5] += 1.0;
  t->vmax = fmax(t->vmax, sqrt(u2));
  const uint64_t global = ((uint64_t)c->g[0] * d->n[1] + c->g[1]) * d->n[2] + c->g[2];
  t->hash ^= cell_hash(lbm_field((lbm_t *)t->lb), c->n, global);
}

int diag_totals(const lbm_t *lb, diag_totals_t *t) {
  const decomp_t *d = lbm_decomp(lb);
  totals_ctx_t ctx = {.lb = lb};
  double tot[NTOT];
  CHECK(fluid_sums(lb, NTOT, add_totals, &ctx, tot));
  t->mass = tot[0];
  for (int a = 0; a < 3; ++a)
    t->momentum[a] = tot[1 + a];
  t->energy = tot[4];
  t->fluid_cells = tot[5];
  MPI_Allreduce(&ctx.vmax, &t->max_speed, 1, MPI_DOUBLE, MPI_MAX, d->comm);
  MPI_Allreduce(&ctx.hash, &t->hash, 1, MPI_UINT64_T, MPI_BXOR, d->comm);
  return SALTO_OK;
}

int diag_check(const lbm_t *lb, long step, double max_speed, double *mean_density) {
  const decomp_t *d = lbm_decomp(lb);
  const field_t *fd = lbm_field((lbm_t *)lb);
  const double *g = lbm_collide_params(lb)->g;
  /* per local plane: the sum of rho - 1 and the count of fluid cells */
  double *planes = calloc(2 * (size_t)d->nx, sizeof *planes);
  if (!planes)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the stability check");
  long long first = LLONG_MAX; /* global index of the first bad cell, LLONG_MAX: none */
  double seen[2] = {0.0, 0.0}; /* its density and speed */
  double rho[PIECE], u[3][PIECE];
  for (int x = 0; x < d->nx; ++x)
    for (size_t s = lbm_plane_run(lb, x); s < lbm_plane_run(lb, x + 1); ++s)
      for (int p = 0, len = lbm_run_len(lb, s); p < len; p += PIECE) {
        const int m = len - p < PIECE ? len - p : PIECE;
        const size_t n = lbm_run_first(lb, s) + (size_t)p;
        piece_moments(fd, g, n, m, 3, rho, u);
        const uint8_t *solid = fd->solid + n; /* grain-covered cells: as in plane_flux */
        for (int k = 0; k < m; ++k)
          if (solid[k] == CELL_FLUID) {
            /* rho - 1, not rho: the sum keeps the digits of a small excess. */
            planes[2 * x] += rho[k] - 1.0;
            planes[2 * x + 1] += 1.0;
          }
        for (int k = 0; k < m && first == LLONG_MAX; ++k) {
          if (solid[k] != CELL_FLUID)
            continue;
          const double speed = sqrt(u[0][k] * u[0][k] + u[1][k] * u[1][k] + u[2][k] * u[2][k]);
          if (!(isfinite(rho[k]) && rho[k] > 0.0 && speed <= max_speed)) {
            const size_t c = n + (size_t)k; /* field_index's inverse: y, z of the cell */
            const long long y = (long long)(c / fd->lz % fd->ly) - 1;
            const long long z = (long long)(c % fd->lz) - 1;
            first = ((long long)(d->x0 + x) * d->n[1] + y) * d->n[2] + z;
            seen[0] = rho[k];
            seen[1] = speed;
          }
        }
      }
  double sums[2];
  const int rc = ordered_sum(d, planes, 2, sums);
  free(planes);
  CHECK(rc);
  *mean_density = 1.0 + sums[0] / sums[1];
  long long global_first = LLONG_MAX;
  MPI_Allreduce(&first, &global_first, 1, MPI_LONG_LONG, MPI_MIN, d->comm);
  if (global_first == LLONG_MAX)
    return SALTO_OK;
  /* The owner of the first bad cell tells everyone what it saw. */
  int owner = first == global_first ? d->rank : -1, root = -1;
  MPI_Allreduce(&owner, &root, 1, MPI_INT, MPI_MAX, d->comm);
  MPI_Bcast(seen, 2, MPI_DOUBLE, root, d->comm);
  const int gz = (int)(global_first % d->n[2]), gy = (int)(global_first / d->n[2] % d->n[1]);
  const int gx = (int)(global_first / ((long long)d->n[1] * d->n[2]));
  return err_set(SALTO_ERR_UNSTABLE,
                 "unstable at step %ld: cell (%d, %d, %d) has density %.6g and speed %.6g "
                 "(lattice units; the speed limit is %.3g)",
                 step, gx, gy, gz, seen[0], seen[1], max_speed);
}

/* An analytic velocity profile: component `flow` of it at a cell. */
typedef struct {
  int flow, wall;
  double g, nu, H;          /* plane Poiseuille: walls across axis `wall`, H cells apart */
  double R, yc, zc;         /* Hagen-Poiseuille: radius and axis */
} reference_t;

static void add_plane_poiseuille(void *ctx, const fluid_cell_t *c, double *p) {
  const reference_t *r = ctx;
  const double s = c->g[r->wall] + 0.5, ua = r->g / (2.0 * r->nu) * s * (r->H - s);
  p[0] += (c->u[r->flow] - ua) * (c->u[r->flow] - ua);
  p[1] += ua * ua;
}

static void add_pipe_poiseuille(void *ctx, const fluid_cell_t *c, double *p) {
  const reference_t *r = ctx;
  const double dy = c->g[1] + 0.5 - r->yc, dz = c->g[2] + 0.5 - r->zc;
  const double ua = r->g * (r->R * r->R - dy * dy - dz * dz) / (4.0 * r->nu);
  p[0] += (c->u[0] - ua) * (c->u[0] - ua);
  p[1] += ua * ua;
}

int diag_pipe_poiseuille_error(const lbm_t *lb, double R, double yc, double zc, double g, double nu,
                               double *err) {
  reference_t r = {.g = g, .nu = nu, .R = R, .yc = yc, .zc = zc};
  double tot[2];
  CHECK(fluid_sums(lb, 2, add_pipe_poiseuille, &r, tot));
  *err = sqrt(tot[0] / tot[1]);
  return SALTO_OK;
}

int diag_poiseuille_error(const lbm_t *lb, int wall, int flow, double g, double nu, double *err) {
  reference_t r = {.flow = flow, .wall = wall, .g = g, .nu = nu, .H = lbm_decomp(lb)->n[wall]};
  double tot[2];
  CHECK(fluid_sums(lb, 2, add_plane_poiseuille, &r, tot));
  *err = sqrt(tot[0] / tot[1]);
  return SALTO_OK;
}

int diag_flow_rates(const lbm_t *lb, double *first, double *last) {
  const decomp_t *d = lbm_decomp(lb);
  double *planes = calloc((size_t)d->nx, sizeof *planes);
  double *all = malloc((size_t)d->n[0] * sizeof *all);
  int rc = planes && all ? SALTO_OK : err_set(SALTO_ERR_SYSTEM, "out of memory for the flow rates");
  if (!rc) {
    for (int x = 0; x < d->nx; ++x)
      planes[x] = plane_flux(lb, x);
    rc = gather_planes(d, planes, 1, all);
  }
  if (!rc) {
    *first = all[0];
    *last = all[d->n[0] - 1];
  }
  free(planes);
  free(all);
  return rc;
}

int diag_mean_flux(const lbm_t *lb, double *mean) {
  const decomp_t *d = lbm_decomp(lb);
  double *planes = calloc((size_t)d->nx, sizeof *planes);
  if (!planes)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the flow rate");
  for (int x = 0; x < d->nx; ++x)
    planes[x] = plane_flux(lb, x);
  double total = 0.0;
  const int rc = diag_sum_planes(d, planes, 1, 0, d->n[0], &total);
  free(planes);
  *mean = total / d->n[0];
  return rc;
}
