#include "lbm.h"

#include <assert.h>
#include <stdlib.h>

#include "error.h"

struct lbm_s {
  const decomp_t *d;   /* borrowed */
  field_t *fd;         /* owned */
  field_halo_t *halo;  /* owned */
  collide_params_t cp;
  /* Runs of fluid cells along z; the runs of plane x are [plane_span[x], plane_span[x + 1]). */
  size_t *span_first;  /* owned */
  int *span_len;       /* owned */
  size_t *plane_span;  /* owned: nx + 1 entries */
  size_t fluid_cells;
  boundary_t *bound;   /* owned */
};

/* Global coordinate a of a local one, wrapped on periodic axes; -1 outside. */
static int global_coord(const decomp_t *d, int axis, int local) {
  int g = axis == 0 ? d->x0 + local : local;
  const int n = d->n[axis];
  if (g >= 0 && g < n)
    return g;
  if (!d->periodic[axis])
    return -1;
  return (g % n + n) % n;
}

/* What lies beyond a closed x end: the inlet or outlet where the scene has
 * one and the cell just inside is fluid, else what the geometry says there. */
static unsigned char beyond_x(const lbm_options_t *o, int gx, int gy, int gz, int nx) {
  const int inside = gx < 0 ? 0 : nx - 1;
  const int kind = o->solid ? o->solid(o->solid_ctx, inside, gy, gz) : CELL_FLUID;
  if (kind != CELL_FLUID)
    return (unsigned char)kind;
  if (gx < 0 && o->boundary.inlet)
    return CELL_INLET;
  if (gx >= nx && o->open_outlet)
    return CELL_OUTLET;
  return CELL_WALL;
}

static void build_mask(lbm_t *lb, const lbm_options_t *o) {
  field_t *fd = lb->fd;
  const decomp_t *d = lb->d;
  for (int x = -1; x <= fd->nx; ++x)
    for (int y = -1; y <= fd->ny; ++y)
      for (int z = -1; z <= fd->nz; ++z) {
        const int gx = global_coord(d, 0, x), gy = global_coord(d, 1, y),
                  gz = global_coord(d, 2, z);
        unsigned char kind;
        if (gy < 0 || gz < 0)
          kind = CELL_WALL;
        else if (gx < 0)
          kind = beyond_x(o, d->x0 + x, gy, gz, d->n[0]);
        else
          kind = o->solid ? (unsigned char)o->solid(o->solid_ctx, gx, gy, gz) : CELL_FLUID;
        fd->solid[field_index(fd, x, y, z)] = kind;
      }
}

static int build_spans(lbm_t *lb) {
  field_t *fd = lb->fd;
  const size_t max_spans = (size_t)fd->nx * fd->ny * ((fd->nz + 1) / 2);
  assert(fd->nx > 0 && fd->ny > 0 && fd->nz > 0); /* decomp refuses an empty slab */
  lb->span_first = malloc(max_spans * sizeof *lb->span_first);
  lb->span_len = malloc(max_spans * sizeof *lb->span_len);
  lb->plane_span = malloc(((size_t)fd->nx + 1) * sizeof *lb->plane_span);
  if (!lb->span_first || !lb->span_len || !lb->plane_span)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the fluid runs");
  size_t s = 0;
  lb->fluid_cells = 0;
  for (int x = 0; x < fd->nx; ++x) {
    lb->plane_span[x] = s;
    for (int y = 0; y < fd->ny; ++y)
      for (int z = 0; z < fd->nz;) {
        const size_t n = field_index(fd, x, y, z);
        if (fd->solid[n] != CELL_FLUID) {
          ++z;
          continue;
        }
        int len = 0;
        while (z + len < fd->nz && fd->solid[n + len] == CELL_FLUID)
          ++len;
        lb->span_first[s] = n;
        lb->span_len[s] = len;
        lb->fluid_cells += len;
        ++s;
        z += len;
      }
  }
  lb->plane_span[fd->nx] = s;
  return SALTO_OK;
}

/* The outlet extrapolates from the two planes upstream of it, which must be
 * on the same rank. */
static int check_outlet_slab(const decomp_t *d, const lbm_options_t *o) {
  if (o->open_outlet && d->rank == d->size - 1 && d->nx < 3)
    return err_set(SALTO_ERR_INPUT, "the last slab has %d planes; an outlet needs 3: use at most "
                   "%d ranks", d->nx, d->n[0] / 3);
  return SALTO_OK;
}

int lbm_create_with(const decomp_t *d, const lbm_options_t *o, lbm_t **out) {
  *out = NULL;
  CHECK(err_agree(d->comm, check_outlet_slab(d, o)));
  lbm_t *lb = calloc(1, sizeof *lb);
  if (!lb)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the solver");
  lb->d = d;
  lb->cp = o->collide;
  int rc = field_create(d->nx, d->n[1], d->n[2], &lb->fd);
  if (!rc) rc = field_halo_create(lb->fd, d, &lb->halo);
  if (!rc) {
    field_fill_rest(lb->fd, 1.0);
    build_mask(lb, o);
    rc = build_spans(lb);
  }
  if (!rc) rc = boundary_create(lb->fd, d, &o->boundary, &lb->bound);
  rc = err_agree(d->comm, rc); /* memory and slab size can fail on some ranks only */
  if (rc) {
    lbm_free(&lb);
    return rc;
  }
  *out = lb;
  return SALTO_OK;
}

int lbm_create(const decomp_t *d, const collide_params_t *cp, lbm_solid_fn solid, void *ctx,
               lbm_t **out) {
  const lbm_options_t o = {.collide = *cp, .solid = solid, .solid_ctx = ctx,
                           .boundary = {.wall = WALL_HALFWAY}};
  return lbm_create_with(d, &o, out);
}

void lbm_free(lbm_t **lb) {
  if (!lb || !*lb)
    return;
  lbm_t *l = *lb;
  field_halo_free(&l->halo);
  field_free(&l->fd);
  free(l->span_first);
  free(l->span_len);
  free(l->plane_span);
  boundary_free(&l->bound);
  free(l);
  *lb = NULL;
}

/* The two sweeps of the AA pattern, instantiated for every collision operator
 * with and without the Smagorinsky model (op and les are compile-time
 * constants in each instance, so the plain kernels carry no trace of LES).
 *
 * Even step on planes [x0, x1): collide in place, post-collision population i
 * stored in slot opp(i) of the same cell.
 * Odd step: pull population i from slot opp(i) of cell n - c_i, collide, push
 * it to slot i of cell n + c_i. Each cell reads and writes only its own set of
 * slots, so neither loop carries a dependency: ivdep says so. (Not "omp simd":
 * GCC privatises the cell's array c per SIMD lane, cannot vectorise the stores
 * into it and leaves the whole sweep scalar.) */
#ifdef __clang__
#define SWEEP_CELLS _Pragma("omp simd")
#else
#define SWEEP_CELLS _Pragma("GCC ivdep")
#endif

__attribute__((always_inline)) static inline void collide_cell(lb_real_t c[LB_Q],
                                                               const collide_params_t *cp,
                                                               collide_kind_t op, int force) {
  switch (op) {
  case COLLIDE_BGK: COLLIDE_REAL(collide_bgk)(c, cp, 0, force); break;
  case COLLIDE_TRT: COLLIDE_REAL(collide_trt)(c, cp, 0, force); break;
  case COLLIDE_MRT: COLLIDE_REAL(collide_mrt)(c, cp, 0, force); break;
  default: COLLIDE_REAL(collide_regularized)(c, cp, 0, force); break;
  }
}

typedef COLLIDE_REAL(collide_les_flux_t) les_flux_t;

__attribute__((always_inline)) static inline les_flux_t les_flux(const lb_real_t c[LB_Q],
                                                                 const collide_params_t *cp,
                                                                 collide_kind_t op, int force) {
  switch (op) {
  case COLLIDE_BGK: return COLLIDE_REAL(collide_bgk_les_flux)(c, cp, force);
  case COLLIDE_TRT: return COLLIDE_REAL(collide_trt_les_flux)(c, cp, force);
  case COLLIDE_MRT: return COLLIDE_REAL(collide_mrt_les_flux)(c, cp, force);
  default: return COLLIDE_REAL(collide_regularized_les_flux)(c, cp, force);
  }
}

__attribute__((always_inline)) static inline void collide_cell_at(lb_real_t c[LB_Q],
                                                                  const collide_params_t *cp,
                                                                  collide_kind_t op,
                                                                  lb_real_t omega, int force) {
  switch (op) {
  case COLLIDE_BGK: COLLIDE_REAL(collide_bgk_at)(c, cp, omega, force); break;
  case COLLIDE_TRT: COLLIDE_REAL(collide_trt_at)(c, cp, omega, force); break;
  case COLLIDE_MRT: COLLIDE_REAL(collide_mrt_at)(c, cp, omega, force); break;
  default: COLLIDE_REAL(collide_regularized_at)(c, cp, omega, force); break;
  }
}

/* With the Smagorinsky model a cell's rate hangs on two square roots and two
 * divisions in a row; inside the collision that chain stalls the loop (the
 * next cells' loads cannot start while it is in flight): the sweep ran at 60%
 * of plain BGK's speed. So an LES sweep goes in runs of LES_RUN cells and
 * three loops: the flux of every cell (no division), the rates (a loop of
 * square roots and divisions only, many in flight at once), then the
 * collision at them, its loads now in L1. */
#define LES_RUN 64

/* The slot cell n reads population i from and writes it back to: in the even
 * step its own, stored in the opposite slot; in the odd step pulled from
 * n - c_i, pushed to n + c_i. odd is a compile-time constant in each sweep. */
#define SWEEP_LOAD(i) c[i] = f[odd ? (size_t)lb_opp[i] * N + n - off[i] : (size_t)(i) * N + n];
#define SWEEP_STORE(i) f[odd ? (size_t)(i) * N + n + off[i] : (size_t)lb_opp[i] * N + n] = c[i];

__attribute__((always_inline)) static inline void sweep(lbm_t *lb, int x0, int x1,
                                                        collide_kind_t op, int les, int force,
                                                        int odd) {
  lb_real_t *restrict f = lb->fd->f;
  const size_t N = lb->fd->ncell;
  const collide_params_t cp = lb->cp;
  ptrdiff_t off[LB_Q];
  for (int i = 0; i < LB_Q; ++i)
    off[i] = lb->fd->off[i];
  for (size_t s = lb->plane_span[x0]; s < lb->plane_span[x1]; ++s) {
    const size_t first = lb->span_first[s], last = first + (size_t)lb->span_len[s];
    if (!les) {
    SWEEP_CELLS
      for (size_t n = first; n < last; ++n) {
        lb_real_t c[LB_Q];
        LB_FOR_EACH(SWEEP_LOAD)
        collide_cell(c, &cp, op, force);
        LB_FOR_EACH(SWEEP_STORE)
      }
      continue;
    }
    for (size_t r = first; r < last; r += LES_RUN) {
      const size_t end = r + LES_RUN < last ? r + LES_RUN : last;
      lb_real_t norm2[LES_RUN], scale[LES_RUN], rate[LES_RUN];
    SWEEP_CELLS
      for (size_t n = r; n < end; ++n) {
        lb_real_t c[LB_Q];
        LB_FOR_EACH(SWEEP_LOAD)
        const les_flux_t q = les_flux(c, &cp, op, force);
        norm2[n - r] = q.norm2;
        scale[n - r] = q.scale;
      }
    SWEEP_CELLS
      for (size_t k = 0; k < end - r; ++k)
        rate[k] = COLLIDE_REAL(collide_les_rate)(norm2[k], scale[k], &cp);
    SWEEP_CELLS
      for (size_t n = r; n < end; ++n) {
        lb_real_t c[LB_Q];
        LB_FOR_EACH(SWEEP_LOAD)
        collide_cell_at(c, &cp, op, rate[n - r], force);
        LB_FOR_EACH(SWEEP_STORE)
      }
    }
  }
}

#define DEFINE_SWEEPS(name, op, les, force)                                             \
  static void even_##name##_##les##force(lbm_t *lb, int x0, int x1) {                    \
    sweep(lb, x0, x1, op, les, force, 0);                                                \
  }                                                                                      \
  static void odd_##name##_##les##force(lbm_t *lb, int x0, int x1) {                     \
    sweep(lb, x0, x1, op, les, force, 1);                                                \
  }
#define DEFINE_OPERATOR_SWEEPS(name, op) \
  DEFINE_SWEEPS(name, op, 0, 0) DEFINE_SWEEPS(name, op, 0, 1) \
  DEFINE_SWEEPS(name, op, 1, 0) DEFINE_SWEEPS(name, op, 1, 1)

DEFINE_OPERATOR_SWEEPS(bgk, COLLIDE_BGK)
DEFINE_OPERATOR_SWEEPS(trt, COLLIDE_TRT)
DEFINE_OPERATOR_SWEEPS(mrt, COLLIDE_MRT)
DEFINE_OPERATOR_SWEEPS(regularized, COLLIDE_REGULARIZED)

typedef void (*sweep_fn)(lbm_t *lb, int x0, int x1);

#define OPERATOR_SWEEPS(name)                                                        \
  {{{even_##name##_00, odd_##name##_00}, {even_##name##_01, odd_##name##_01}},       \
   {{even_##name##_10, odd_##name##_10}, {even_##name##_11, odd_##name##_11}}}

/* Indexed by operator, the Smagorinsky flag and the force flag. */
static const struct {
  sweep_fn even, odd;
} sweeps[COLLIDE_NKINDS][2][2] = {
    [COLLIDE_BGK] = OPERATOR_SWEEPS(bgk),
    [COLLIDE_TRT] = OPERATOR_SWEEPS(trt),
    [COLLIDE_MRT] = OPERATOR_SWEEPS(mrt),
    [COLLIDE_REGULARIZED] = OPERATOR_SWEEPS(regularized),
};

static int has_force(const collide_params_t *cp) {
  return cp->g[0] != 0.0 || cp->g[1] != 0.0 || cp->g[2] != 0.0;
}

static void even_planes(lbm_t *lb, int x0, int x1) {
  sweeps[lb->cp.kind][lb->cp.smagorinsky > 0][has_force(&lb->cp)].even(lb, x0, x1);
}

static void odd_planes(lbm_t *lb, int x0, int x1) {
  sweeps[lb->cp.kind][lb->cp.smagorinsky > 0][has_force(&lb->cp)].odd(lb, x0, x1);
}

static void fill_planes(lbm_t *lb, int x0, int x1) {
  for (int x = x0; x < x1; ++x)
    field_fill_yz(lb->fd, x, lb->d->periodic);
}

static void fold_planes(lbm_t *lb, int x0, int x1) {
  for (int x = x0; x < x1; ++x)
    field_fold_yz(lb->fd, x, lb->d->periodic);
}

/* The planes of a slab: nx of them, the second edge plane last (0 where the
 * slab has one plane) and the inner ones [inner0, inner1). */
typedef struct {
  int nx, last, inner0, inner1;
} planes_t;

static planes_t planes_of(const lbm_t *lb) {
  const int nx = lb->fd->nx;
  return (planes_t){.nx = nx, .last = nx > 1 ? nx - 1 : 0, .inner0 = 1,
                    .inner1 = nx > 1 ? nx - 1 : 1};
}

/* The edge planes 0 and nx-1 are swept first, so that the halo exchange
 * overlaps the inner planes (any order of the cells is the same step: each
 * reads and writes only its own slots). The inner planes go one by one, each
 * plane's link fixups (walls, bed) applied as soon as the planes beside it
 * are complete, while its populations are still in cache: after an even
 * sweep once the next plane is swept and its ghosts filled; after an odd
 * sweep once the next plane's pushes have arrived and the ghosts of the
 * planes on both sides are folded. The edge planes' fixups wait for the
 * halo. Every even-step fixup comes before any odd sweep: an interpolated
 * wall or an open boundary reads slots of the cells upstream, which their odd
 * sweep would overwrite. */
static int even_half(lbm_t *lb, timing_t *tm) {
  field_t *fd = lb->fd;
  const planes_t p = planes_of(lb);
  double t = MPI_Wtime();
  even_planes(lb, 0, 1);
  if (p.last)
    even_planes(lb, p.last, p.nx);
  timing_lap(tm, STAGE_SWEEPS, &t);
  fill_planes(lb, 0, 1);
  if (p.last)
    fill_planes(lb, p.last, p.nx);
  CHECK(field_halo_start(lb->halo, FIELD_HALO_PULL));
  timing_lap(tm, STAGE_GHOSTS, &t);
  for (int x = p.inner0; x <= p.inner1; ++x) {
    if (x < p.inner1) {
      even_planes(lb, x, x + 1);
      timing_lap(tm, STAGE_SWEEPS, &t);
      fill_planes(lb, x, x + 1);
      timing_lap(tm, STAGE_GHOSTS, &t);
    }
    if (x - 1 >= p.inner0) /* its neighbours x - 2 and x are complete */
      boundary_apply_planes(lb->bound, fd, 0, x - 1, x);
    timing_lap(tm, STAGE_BOUNDARIES, &t);
  }
  CHECK(field_halo_finish(lb->halo));
  timing_lap(tm, STAGE_HALO_WAIT, &t);
  boundary_apply(lb->bound, fd, LINKS_EDGE, 0);
  timing_lap(tm, STAGE_BOUNDARIES, &t);
  return SALTO_OK;
}

static int odd_half(lbm_t *lb, timing_t *tm) {
  field_t *fd = lb->fd;
  const planes_t p = planes_of(lb);
  double t = MPI_Wtime();
  odd_planes(lb, 0, 1);
  if (p.last)
    odd_planes(lb, p.last, p.nx);
  timing_lap(tm, STAGE_SWEEPS, &t);
  CHECK(field_halo_start(lb->halo, FIELD_HALO_PUSH));
  timing_lap(tm, STAGE_GHOSTS, &t);
  for (int x = p.inner0; x <= p.inner1 + 1; ++x) {
    if (x < p.inner1) {
      odd_planes(lb, x, x + 1);
      timing_lap(tm, STAGE_SWEEPS, &t);
    }
    if (x - 1 >= p.inner0 && x - 1 < p.inner1) { /* every push into plane x - 1 has arrived */
      fold_planes(lb, x - 1, x);
      timing_lap(tm, STAGE_GHOSTS, &t);
    }
    if (x - 2 >= p.inner0) /* the planes beside x - 2 are folded */
      boundary_apply_planes(lb->bound, fd, 1, x - 2, x - 1);
    timing_lap(tm, STAGE_BOUNDARIES, &t);
  }
  CHECK(field_halo_finish(lb->halo));
  timing_lap(tm, STAGE_HALO_WAIT, &t);
  fold_planes(lb, 0, 1);
  if (p.last)
    fold_planes(lb, p.last, p.nx);
  timing_lap(tm, STAGE_GHOSTS, &t);
  boundary_apply(lb->bound, fd, LINKS_EDGE, 1);
  timing_lap(tm, STAGE_BOUNDARIES, &t);
  return SALTO_OK;
}

int lbm_half_step(lbm_t *lb, int odd, timing_t *tm) {
  return odd ? odd_half(lb, tm) : even_half(lb, tm);
}

field_t *lbm_field(lbm_t *lb) { return lb->fd; }
const decomp_t *lbm_decomp(const lbm_t *lb) { return lb->d; }
const collide_params_t *lbm_collide_params(const lbm_t *lb) { return &lb->cp; }

void lbm_set_acceleration(lbm_t *lb, const double g[3]) {
  for (int a = 0; a < 3; ++a)
    lb->cp.g[a] = g[a];
}
size_t lbm_plane_run(const lbm_t *lb, int x) { return lb->plane_span[x]; }
size_t lbm_run_first(const lbm_t *lb, size_t s) { return lb->span_first[s]; }
int lbm_run_len(const lbm_t *lb, size_t s) { return lb->span_len[s]; }
size_t lbm_fluid_cells(const lbm_t *lb) { return lb->fluid_cells; }
boundary_t *lbm_boundary(lbm_t *lb) { return lb->bound; }

void lbm_cell_moments(const lbm_t *lb, size_t n, double *rho, double u[3]) {
  double f[LB_Q], j[3];
  field_get(lb->fd, n, f);
  lb_moments(f, rho, j);
  for (int a = 0; a < 3; ++a)
    u[a] = (j[a] + 0.5 * *rho * lb->cp.g[a]) / *rho;
}

void lbm_run_moments(const lbm_t *lb, size_t n, int len, double *rho, double *u[3]) {
  const field_t *fd = lb->fd;
  double *ux = u[0], *uy = u[1], *uz = u[2];
  for (int k = 0; k < len; ++k)
    rho[k] = ux[k] = uy[k] = uz[k] = 0.0;
  for (int i = 0; i < LB_Q; ++i) {
    const lb_real_t *fi = fd->f + (size_t)i * fd->ncell + n;
    const double cx = lb_c[i][0], cy = lb_c[i][1], cz = lb_c[i][2];
    for (int k = 0; k < len; ++k) {
      rho[k] += fi[k];
      ux[k] += cx * fi[k];
      uy[k] += cy * fi[k];
      uz[k] += cz * fi[k];
    }
  }
  const double *g = lb->cp.g;
  for (int k = 0; k < len; ++k) {
    rho[k] += 1.0; /* the stored populations are f - w, and sum w = 1 */
    ux[k] = (ux[k] + 0.5 * rho[k] * g[0]) / rho[k];
    uy[k] = (uy[k] + 0.5 * rho[k] * g[1]) / rho[k];
    uz[k] = (uz[k] + 0.5 * rho[k] * g[2]) / rho[k];
  }
}
