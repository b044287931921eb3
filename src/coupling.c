/* coupling: the links between the fluid and the moving grains.
 *
 * Bounce-back (step 1 of coupling.h), on the link from fluid cell n along c_i
 * into a grain, with the grain's surface velocity u_b where the link meets
 * the surface (its midpoint, or with the interpolated surface the crossing):
 *   ladd:    f_i'(n) = f_i*(n) - 6 w_i (c_i . u_b)   (i' = opposite of i, rho_0 = 1),
 *            or Bouzidi's interpolation of it (returning());
 *   diffuse: the same, then, over the links of n together, the density rho_bar
 *            for which the equilibria f_eq_i'(rho_bar, u_b) return the mass the
 *            bounce-back returns, and f_i'(n) = f_eq_i'(rho_bar, u_b);
 *   hdbb:    the paper's Eq. 5: Ladd's, then all 19 populations of n set to
 *            f_eq(rho(n), u_b at n's centre), n's momentum change to the grain.
 * The paper's "two-sided" bounce-back also bounces the fluid inside a grain
 * back into it; here the inside carries no physics (coupling.h), so only the
 * fluid side is done: the force is that of the outside fluid (Aidun et al.
 * 1998), which is what makes a grain lighter than Ladd's interior fluid
 * allows stable.
 *
 * Momentum exchange (the paper's Eq. 8): the link gives the grain
 * (f_i* + f_i') c_i, less the rest state's 2 w_i c_i (which sums to zero over
 * any closed surface, so only the round-off it would add goes); Wen et al.
 * 2014 take it in the wall's frame, subtracting u_b (f_i* - f_i').
 *
 * Covered and uncovered cells. A fluid cell that a grain covers gives it its
 * momentum; a cell it uncovers is refilled at the density of its fluid
 * neighbours and the grain's velocity there (plus, with Grad, the neighbours'
 * non-equilibrium stress) and takes that momentum from the grain. The
 * neighbours are those in the cell's own x plane, which one rank always holds
 * whole: the refill does not depend on the decomposition. That momentum comes
 * in lumps as the mask steps from cell to cell; it is held on the root and
 * released over cover_release updates (grain_force), so it adds no jitter.
 *
 * Exact sums. Each rank adds its links' contributions in 64-bit fixed point
 * (2^-40 of a lattice unit); integer sums do not depend on their order, so
 * the force on a grain is bitwise the same on any number of ranks. */
#include "coupling.h"

#include <assert.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "buffer.h"
#include "error.h"

enum { ACC = 6 };         /* fixed-point sums per grain: force, torque */
enum { NEAR_MAX = 1024 }; /* cells along an axis within reach of a grain */
static const double FIXED_SCALE = 1099511627776.0; /* 2^40 */

/* Temporary mask values, only inside a mask update or build_links. */
enum { CELL_GRAIN_BEFORE = 250, CELL_UNCOVERED = 251, CELL_LISTED = 252 };

typedef struct {
  size_t n;       /* fluid cell */
  int i;          /* direction into the grain */
  int grain;      /* index */
  double q;       /* where the link meets the grain's surface, from n, in units of c_i */
  double r[3];    /* from the grain's centre to n's, nearest image (arm): the grain stays put
                     until the links are rebuilt, and each half step's bounce needs it */
} link_t;

struct coupling_s {
  lbm_t *lb;               /* borrowed */
  const decomp_t *d;       /* borrowed */
  coupling_options_t o;
  int rank;
  int n;                   /* grains */
  coupling_grain_t *all;   /* owned, by id */
  grain_t *g;              /* owned: the current states */
  int *status;             /* owned: GRAIN_* */
  int *entering;           /* owned: released in this step (its volume's fluid is not its momentum) */
  unsigned char *held;     /* owned scratch: due grains held back, their place taken (release) */
  grain_t *moving;         /* owned: scratch for grain_step */
  grain_bed_t *bed;        /* owned: the world's spheres' grid, o.world.bed, built once:
                              a cluster's step then costs what it reaches, not the bed */
  /* Ownership (see "ownership" below): this rank's role for each grain
   * (ROLE_*), each grain's owner as the root last heard (root), its contact
   * cluster in this update (the index of the cluster's lowest-id grain) and
   * the rank that steps the cluster (root: every grain's; owners: their own). */
  int size;
  int *slab_x0, *slab_nx;  /* owned: every rank's slab */
  int *role, *owner, *cluster, *stepper;
  long integrated;         /* grain steps this rank has integrated */
  long clusters;           /* clusters of more than one grain this rank has stepped */
  double work_seconds;     /* coupling_work_seconds */
  grain_history_t history; /* owned: the soft contacts' springs of the grains this rank owns */
  grain_history_t one, gathered; /* owned scratch: one cluster's springs; the root's of all */
  int dt;                  /* steps between grain updates */
  /* Fixed-point sums, ACC per grain: acc holds the links' share of this rank
   * (acc[0 .. ACC n)) then the covered and uncovered cells' (cover = acc +
   * ACC n), reduced together into sum (root); reservoir (root) holds the
   * latter until it is released. */
  int64_t *acc, *cover, *sum, *reservoir;
  /* Root: each grain's last force and the sum of the squared changes from
   * update to update (a force ringing at the period of two updates). */
  double *last_force, *ringing;
  long *changes;
  long step;
  /* Cells inside a grain, local indices (ghosts included), and per local
   * cell the grain update_mask marked it for (meaningful only where the mask
   * is CELL_GRAIN; 4 bytes a cell, only in a scene with grains): a link
   * finds its grain from its cell, with no search. */
  size_t *cells, ncells, capcells;
  int32_t *grain_at;
  size_t *fresh;           /* owned scratch: candidates, uncovered cells */
  size_t nfresh, capfresh;
  /* Owned scratch: the grains an uncovered cell may have come out of, by its
   * x plane: plane l's are near[near_start[l] .. near_start[l + 1]). */
  int *near, *near_start;
  size_t capnear, capnear_start;
  link_t *links;
  size_t nlinks, caplinks;
  coupling_contact_t *log; /* root: the contact log */
  int nlog, caplog;
  int log_lost;            /* root: out of memory for the log */
  int diverged;            /* a contribution was not finite or out of range */
  int axis_list[3][NEAR_MAX]; /* scratch: local indices near a grain, per axis */
};

/* Adds the time since *t to this rank's grain work and restarts *t. */
static void lap_work(coupling_t *c, double *t) {
  const double now = MPI_Wtime();
  c->work_seconds += now - *t;
  *t = now;
}

/* Beyond this a lattice momentum means the run has diverged (and its fixed
 * point would overflow). */
static const double FIXED_RANGE = 4194304.0; /* 2^22 */

static int grow(void **p, size_t *cap, size_t need, size_t size) {
  return buffer_grow(p, cap, need, size, "the grain coupling");
}

/* ---- geometry of the slab ---- */

/* Local coordinates of index n (ghosts: -1 and n). */
static void local_of(const field_t *fd, size_t n, int l[3]) {
  const ptrdiff_t x = (ptrdiff_t)n / fd->sx, rem = (ptrdiff_t)n % fd->sx;
  l[0] = (int)x - 1;
  l[1] = (int)(rem / fd->sy) - 1;
  l[2] = (int)(rem % fd->sy) - 1;
}

static int owned(const field_t *fd, const int l[3]) {
  return l[0] >= 0 && l[0] < fd->nx && l[1] >= 0 && l[1] < fd->ny && l[2] >= 0 && l[2] < fd->nz;
}

/* Nearest-image separation along axis a of global coordinate p from c. */
static double separation(const decomp_t *d, int a, double p, double c) {
  const double s = p - c;
  if (!d->periodic[a])
    return s;
  /* round() is a libm call and most separations are within half the period,
   * where it is 0: skipping it there gives the same bits. */
  const double periods = s / d->n[a];
  return fabs(periods) < 0.5 ? s : s - d->n[a] * round(periods);
}

/* Global coordinate of local one l along a, wrapped; -1 where none. */
static int global_of(const decomp_t *d, int a, int l) {
  const int g = a == 0 ? d->x0 + l : l, n = d->n[a];
  if (g >= 0 && g < n)
    return g;
  return d->periodic[a] ? (g % n + n) % n : -1;
}

/* From grain centre x to the centre of local cell l, nearest image; 0 where l
 * has no global cell, r then meaningless but set, so that the callers on the
 * slab's own cells, which always have one, need not test it. */
static int arm(const decomp_t *d, const int l[3], const double x[3], double r[3]) {
  int on_grid = 1;
  for (int a = 0; a < 3; ++a) {
    const int g = global_of(d, a, l[a]);
    on_grid &= g >= 0;
    r[a] = separation(d, a, g + 0.5, x[a]);
  }
  return on_grid;
}

static int inside(const grain_t *g, const double r[3]) {
  return r[0] * r[0] + r[1] * r[1] + r[2] * r[2] < g->radius * g->radius;
}

enum { ROLE_NONE = 0, ROLE_OWNED = 1, ROLE_GHOST = 2 };

/* A moving grain this rank holds, as its owner or as a ghost. */
static int present(const coupling_t *c, int k) {
  return c->role[k] != ROLE_NONE && c->status[k] == GRAIN_MOVING;
}

/* The grain that contains the centre of local cell l, or -1. */
static int grain_of_cell(const coupling_t *c, const int l[3]) {
  const int gx = global_of(c->d, 0, l[0]);
  if (gx < 0)
    return -1; /* arm() fails for every grain */
  for (int k = 0; k < c->n; ++k) {
    /* The x arm alone rules most grains out, and exactly as inside() would:
     * |r_x| >= radius makes the rounded sum of squares >= radius^2. */
    if (!present(c, k) || fabs(separation(c->d, 0, gx + 0.5, c->g[k].x[0])) >= c->g[k].radius)
      continue;
    double r[3];
    if (arm(c->d, l, c->g[k].x, r) && inside(&c->g[k], r))
      return k;
  }
  return -1;
}

void coupling_set_fluid_acceleration(coupling_t *c, const double g[3]) {
  for (int a = 0; a < 3; ++a)
    c->o.mech.fluid_acceleration[a] = g[a];
}

/* The grains' part from the root's table (every grain's state), so that
 * the sum's order is the same on any number of ranks. */
int coupling_momentum(const coupling_t *c, double p[3]) {
  int64_t mine[3] = {0}, pending[3];
  for (int k = 0; k < c->n; ++k)
    for (int a = 0; a < 3; ++a)
      mine[a] += c->acc[ACC * k + a] + c->cover[ACC * k + a] + c->reservoir[ACC * k + a];
  MPI_Allreduce(mine, pending, 3, MPI_INT64_T, MPI_SUM, c->d->comm);
  for (int a = 0; a < 3; ++a) {
    p[a] = (double)pending[a] / FIXED_SCALE;
    for (int k = 0; k < c->n; ++k)
      if (c->status[k] == GRAIN_MOVING)
        p[a] += grain_mass(&c->g[k]) * c->g[k].v[a];
  }
  MPI_Bcast(p, 3, MPI_DOUBLE, 0, c->d->comm);
  return SALTO_OK;
}

int coupling_grain_at(const coupling_t *c, int x, int y, int z) {
  const int l[3] = {x - c->d->x0, y, z};
  return grain_of_cell(c, l);
}

/* Velocity of grain g's surface at arm r: v + w x r. */
static void surface_velocity(const grain_t *g, const double r[3], double u[3]) {
  u[0] = g->v[0] + g->w[1] * r[2] - g->w[2] * r[1];
  u[1] = g->v[1] + g->w[2] * r[0] - g->w[0] * r[2];
  u[2] = g->v[2] + g->w[0] * r[1] - g->w[1] * r[0];
}

/* llround(x) for |x| < 2^63, inlined: the remainder after trunc is exact,
 * so the result is llround's, bit for bit (libm's call was a large part of
 * a link's cost: six per link and half step). */
static int64_t round_half_away(double x) {
  double t = trunc(x);
  const double rest = x - t;
  if (rest >= 0.5)
    t += 1.0;
  else if (rest <= -0.5)
    t -= 1.0;
  return (int64_t)t;
}

static void add_fixed(coupling_t *c, int64_t *a, double v) {
  if (isfinite(v) && fabs(v) < FIXED_RANGE)
    *a += round_half_away(v * FIXED_SCALE);
  else
    c->diverged = 1;
}

/* Adds force p and torque t to grain k's share in sums. */
static void add_exchange(coupling_t *c, int64_t *sums, int k, const double p[3],
                         const double t[3]) {
  int64_t *a = &sums[ACC * k];
  for (int q = 0; q < 3; ++q) {
    add_fixed(c, &a[q], p[q]);
    add_fixed(c, &a[3 + q], t[q]);
  }
}

static void cross(const double r[3], const double p[3], double t[3]) {
  t[0] = r[1] * p[2] - r[2] * p[1];
  t[1] = r[2] * p[0] - r[0] * p[2];
  t[2] = r[0] * p[1] - r[1] * p[0];
}

/* Adds momentum p at arm r to grain k's share in sums (force and torque). */
static void add_momentum(coupling_t *c, int64_t *sums, int k, const double p[3],
                         const double r[3]) {
  double t[3];
  cross(r, p, t);
  add_exchange(c, sums, k, p, t);
}

/* ---- the mask ---- */

/* Beyond this |centre| the separations' own rounding could exceed the plane
 * near_axis spares for it. */
static const double FAR_CENTRE = 1099511627776.0; /* 2^40 */

/* Local indices along axis a, in order, whose cells' centres lie within
 * reach of grain g's (at most NEAR_MAX, which only a grain of some 500
 * cells' radius would reach). Only the planes about the centre and its periodic images are
 * tested, a plane to spare each side for the rounding: scanning the whole
 * slab for each grain cost the square of the grains. */
static int near_axis(const coupling_t *c, const grain_t *g, int a, double reach, int *list) {
  const field_t *fd = lbm_field(c->lb);
  const int top = a == 0 ? fd->nx : a == 1 ? fd->ny : fd->nz; /* the far ghost plane */
  const int origin = a == 0 ? c->d->x0 : 0, period = c->d->n[a];
  const int periodic = c->d->periodic[a];
  const double x = g->x[a];
  const int far = !(fabs(x) < FAR_CENTRE); /* or not finite: test every plane */
  const double centre = periodic && !far ? fmod(x, period) : x;
  int k0 = 0, k1 = 0; /* the images' range */
  if (periodic && !far) {
    k0 = (int)floor((origin - 2 - centre - reach) / period);
    k1 = (int)ceil((origin + top + 1 - centre + reach) / period);
  }
  int m = 0, next = -1; /* the first plane not yet tested */
  for (int k = k0; k <= k1; ++k) {
    const double image = centre + (double)k * period - origin - 0.5;
    const double lo = far ? -1.0 : fmax(floor(image - reach) - 1.0, next);
    const double hi = far ? top : fmin(ceil(image + reach) + 1.0, top);
    if (lo > hi)
      continue;
    for (int l = (int)lo; l <= (int)hi && m < NEAR_MAX; ++l) {
      const int gl = global_of(c->d, a, l);
      if (gl >= 0 && fabs(separation(c->d, a, gl + 0.5, x)) < reach)
        list[m++] = l;
    }
    next = (int)hi + 1;
  }
  return m;
}

/* A cell's full populations for the coming step. */
static void next_populations(const field_t *fd, int odd, size_t n, double f[LB_Q]) {
  for (int k = 0; k < LB_Q; ++k)
    f[k] = fd->f[field_next(fd, odd, n, k)] + lb_w[k];
}

static void momentum_of(const double f[LB_Q], double p[3]) {
  double rho;
  lb_moments(f, &rho, p);
}

/* Refills uncovered cell n (owned) for the coming step at the velocity of
 * grain k's surface there (k < 0, a grain that left: the neighbours' mean
 * velocity); returns its momentum. */
static void refill(coupling_t *c, int odd, size_t n, const int l[3], int k, double p[3]) {
  field_t *fd = lbm_field(c->lb);
  double rho = 0.0, pi[6] = {0}; /* neighbours' mean density and non-equilibrium stress */
  double um[3] = {0};
  int count = 0;
  for (int i = 1; i < LB_Q; ++i) {
    if (lb_c[i][0] != 0)
      continue; /* only the cell's own plane: one rank holds it */
    const size_t m = n + fd->off[i];
    int lm[3];
    local_of(fd, m, lm);
    if (!owned(fd, lm) || fd->solid[m] != CELL_FLUID)
      continue;
    double f[LB_Q], r, j[3];
    next_populations(fd, odd, m, f);
    lb_moments(f, &r, j);
    rho += r;
    for (int a = 0; a < 3; ++a)
      um[a] += j[a] / r;
    if (c->o.refill == REFILL_GRAD) {
      const int ab[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
      for (int q = 0; q < 6; ++q) {
        const int a = ab[q][0], b = ab[q][1];
        double s = 0.0;
        for (int e = 0; e < LB_Q; ++e)
          s += f[e] * lb_c[e][a] * lb_c[e][b];
        pi[q] += s - j[a] * j[b] / r - (a == b ? LB_CS2 * r : 0.0);
      }
    }
    ++count;
  }
  rho = count ? rho / count : 1.0;
  double r[3], u[3], f[LB_Q];
  if (k >= 0) {
    arm(c->d, l, c->g[k].x, r);
    surface_velocity(&c->g[k], r, u);
  } else
    for (int a = 0; a < 3; ++a)
      u[a] = count ? um[a] / count : 0.0;
  lb_equilibrium(rho, u, f);
  if (count && c->o.refill == REFILL_GRAD) {
    for (int q = 0; q < 6; ++q)
      pi[q] /= count;
    for (int e = 0; e < LB_Q; ++e) {
      const int *ce = lb_c[e];
      const double q = (ce[0] * ce[0] - LB_CS2) * pi[0] + (ce[1] * ce[1] - LB_CS2) * pi[1] +
                       (ce[2] * ce[2] - LB_CS2) * pi[2] +
                       2.0 * (ce[0] * ce[1] * pi[3] + ce[0] * ce[2] * pi[4] + ce[1] * ce[2] * pi[5]);
      f[e] += lb_w[e] * q / (2.0 * LB_CS2 * LB_CS2);
    }
  }
  for (int e = 0; e < LB_Q; ++e)
    fd->f[field_next(fd, odd, n, e)] = (lb_real_t)(f[e] - lb_w[e]);
  momentum_of(f, p);
}

/* Lists the present grains near each owned x plane, in index order, for the
 * search of an uncovered cell's grain: a grain it may pick (s < 1) has
 * |r_x| <= |r| < radius + 1, and the list's reach spares a cell over that
 * for the rounding, so the search over a plane's list picks what a search
 * over every grain would. */
static int list_near(coupling_t *c) {
  const int nx = lbm_field(c->lb)->nx;
  int *planes = c->axis_list[0];
  int rc = grow((void **)&c->near_start, &c->capnear_start, (size_t)nx + 2, sizeof *c->near_start);
  if (rc)
    return rc;
  int *start = c->near_start;
  memset(start, 0, ((size_t)nx + 2) * sizeof *start);
  /* Counted into start[l + 2], summed, then placed at start[l + 1]++, which
   * leaves plane l's at start[l] .. start[l + 1]. */
  for (int pass = 0; pass < 2 && !rc; ++pass) {
    for (int k = 0; k < c->n; ++k) {
      if (!present(c, k))
        continue;
      const int m = near_axis(c, &c->g[k], 0, c->g[k].radius + 2.0, planes);
      for (int q = 0; q < m; ++q) {
        const int l = planes[q];
        if (l < 0 || l >= nx)
          continue; /* a ghost plane: its cells are not refilled here */
        if (pass == 0)
          ++start[l + 2];
        else
          c->near[start[l + 1]++] = k;
      }
    }
    if (pass == 0) {
      for (int l = 2; l < nx + 2; ++l)
        start[l] += start[l - 1];
      rc = grow((void **)&c->near, &c->capnear, (size_t)start[nx + 1], sizeof *c->near);
    }
  }
  return rc;
}

/* Marks the cells inside the moving grains; the momentum of the fluid cells
 * they cover goes to them, the cells they leave are refilled (odd: the layout). */
static int update_mask(coupling_t *c, int odd, int exchange) {
  field_t *fd = lbm_field(c->lb);
  for (size_t q = 0; q < c->ncells; ++q)
    fd->solid[c->cells[q]] = CELL_GRAIN_BEFORE;
  const size_t before = c->ncells;
  size_t *old = c->cells;
  c->cells = NULL;
  c->ncells = c->capcells = 0;
  int rc = SALTO_OK;
  for (int k = 0; k < c->n && !rc; ++k) {
    if (!present(c, k))
      continue;
    const grain_t *g = &c->g[k];
    int *lx = c->axis_list[0], *ly = c->axis_list[1], *lz = c->axis_list[2];
    const double reach = g->radius + 1.0;
    const int mx = near_axis(c, g, 0, reach, lx), my = near_axis(c, g, 1, reach, ly),
              mz = near_axis(c, g, 2, reach, lz);
    /* Room for the grain's whole box at once: one grow per grain, not per cell. */
    rc = grow((void **)&c->cells, &c->capcells, c->ncells + (size_t)mx * my * mz, sizeof *c->cells);
    for (int a = 0; a < mx && !rc; ++a)
      for (int b = 0; b < my; ++b)
        for (int e = 0; e < mz; ++e) {
          const int l[3] = {lx[a], ly[b], lz[e]};
          const size_t n = field_index(fd, l[0], l[1], l[2]);
          double r[3];
          if (!arm(c->d, l, g->x, r) || !inside(g, r))
            continue;
          const unsigned char was = fd->solid[n];
          if (was != CELL_FLUID && was != CELL_GRAIN_BEFORE)
            continue; /* a fixed solid: a grain overlaps it only on the lattice's scale */
          if (was == CELL_FLUID && exchange && !c->entering[k] && owned(fd, l)) {
            double f[LB_Q], p[3];
            next_populations(fd, odd, n, f);
            momentum_of(f, p);
            add_momentum(c, c->cover, k, p, r);
          }
          fd->solid[n] = CELL_GRAIN; /* by the first grain that holds it, as grain_of_cell */
          c->grain_at[n] = k;
          c->cells[c->ncells++] = n;
        }
  }
  memset(c->entering, 0, (size_t)c->n * sizeof *c->entering);
  /* Cells left behind: marked first, refilled once all their neighbours are known. */
  c->nfresh = 0;
  if (!rc)
    rc = grow((void **)&c->fresh, &c->capfresh, before, sizeof *c->fresh);
  for (size_t q = 0; q < before && !rc; ++q) {
    const size_t n = old[q];
    if (fd->solid[n] != CELL_GRAIN_BEFORE)
      continue;
    fd->solid[n] = CELL_UNCOVERED;
    c->fresh[c->nfresh++] = n;
  }
  free(old);
  if (!rc && c->nfresh)
    rc = list_near(c);
  for (size_t q = 0; q < c->nfresh && !rc; ++q) {
    const size_t n = c->fresh[q];
    int l[3];
    local_of(fd, n, l);
    if (!owned(fd, l))
      continue;
    /* The grain it came out of: a moving one within a cell of it (none: the
     * grain left the run). */
    int k = -1;
    double best = INFINITY;
    for (int i = c->near_start[l[0]]; i < c->near_start[l[0] + 1]; ++i) {
      const int j = c->near[i];
      double r[3];
      if (arm(c->d, l, c->g[j].x, r)) {
        const double s = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) - c->g[j].radius;
        if (s < best && s < 1.0)
          best = s, k = j;
      }
    }
    double p[3], r[3];
    refill(c, odd, n, l, k, p);
    if (k < 0)
      continue;
    arm(c->d, l, c->g[k].x, r);
    for (int a = 0; a < 3; ++a)
      p[a] = -p[a];
    add_momentum(c, c->cover, k, p, r);
  }
  for (size_t q = 0; q < c->nfresh; ++q)
    fd->solid[c->fresh[q]] = CELL_FLUID;
  return rc;
}

/* Where the link along c_i from the cell at arm r from grain g's centre
 * first meets its surface, in (0, 1] of c_i (the cell outside, the cell
 * along c_i inside). */
static double surface_fraction(const double r[3], int i, const grain_t *g) {
  const double cc = lb_c[i][0] * lb_c[i][0] + lb_c[i][1] * lb_c[i][1] + lb_c[i][2] * lb_c[i][2];
  const double rc = r[0] * lb_c[i][0] + r[1] * lb_c[i][1] + r[2] * lb_c[i][2];
  const double rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] - g->radius * g->radius;
  const double q = (-rc - sqrt(fmax(0.0, rc * rc - cc * rr))) / cc;
  return fmin(1.0, fmax(q, 1e-6));
}

/* The links from owned fluid cells into grains, grouped by cell, the cells
 * in index order; each link's grain is the one update_mask marked its cell
 * for (grain_at). The fluid cells beside the grains are marked while listed
 * (a surface cell borders several of a grain's cells) and then found in
 * index order by scanning the mask between the first and the last of them:
 * a scan of bytes costs less than sorting them. */
static int build_links(coupling_t *c) {
  field_t *fd = lbm_field(c->lb);
  /* Each pair of a grain cell and an owned fluid neighbour is one link. */
  size_t nlinks = 0, lo = fd->ncell, hi = 0;
  for (size_t q = 0; q < c->ncells; ++q)
    for (int j = 1; j < LB_Q; ++j) {
      const size_t n = c->cells[q] + fd->off[j];
      if (n >= fd->ncell || (fd->solid[n] != CELL_FLUID && fd->solid[n] != CELL_LISTED))
        continue;
      if (fd->solid[n] == CELL_FLUID) {
        int l[3];
        local_of(fd, n, l);
        if (!owned(fd, l))
          continue;
        fd->solid[n] = CELL_LISTED;
        lo = n < lo ? n : lo;
        hi = n > hi ? n : hi;
      }
      ++nlinks;
    }
  const int rc = grow((void **)&c->links, &c->caplinks, nlinks, sizeof *c->links);
  c->nlinks = 0;
  for (size_t n = lo; n <= hi; ++n) {
    const uint8_t *next = memchr(&fd->solid[n], CELL_LISTED, hi + 1 - n);
    if (!next)
      break;
    n = (size_t)(next - fd->solid);
    fd->solid[n] = CELL_FLUID;
    if (rc)
      continue; /* only the marks to clear */
    int ln[3];
    local_of(fd, n, ln);
    for (int i = 1; i < LB_Q; ++i) {
      const size_t m = n + fd->off[i];
      if (fd->solid[m] != CELL_GRAIN)
        continue;
      assert(c->nlinks < nlinks);
      const int k = c->grain_at[m];
      link_t *lk = &c->links[c->nlinks++];
      *lk = (link_t){.n = n, .i = i, .grain = k};
      arm(c->d, ln, c->g[k].x, lk->r);
      lk->q = surface_fraction(lk->r, i, &c->g[k]);
    }
  }
  assert(rc || c->nlinks == nlinks);
  return rc;
}

/* ---- the bounce-back ---- */

static double equilibrium_1(int i, const double u[3]) {
  const double cu = lb_c[i][0] * u[0] + lb_c[i][1] * u[1] + lb_c[i][2] * u[2];
  const double usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
  return lb_w[i] * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * usq);
}

enum { MAX_CELL_LINKS = LB_Q };

/* The population returning along link k, from the one that left, out, and
 * the moving wall's term: halfway bounce-back, or with the surface at q
 * along the link Bouzidi, Firdaouss and Lallemand's (2001) linear
 * interpolation with the moving-wall term of Lallemand and Luo (2003), which
 * for q < 1/2 needs the cell behind n to be fluid (else halfway). */
static double returning(const coupling_t *c, int odd, const link_t *k, double out, double wall) {
  const field_t *fd = lbm_field(c->lb);
  const double q = k->q;
  if (!c->o.interpolate)
    return out - wall;
  if (q >= 0.5) {
    const double back = fd->f[field_post(fd, odd, k->n, lb_opp[k->i])] + lb_w[k->i];
    return (out - wall) / (2.0 * q) + (1.0 - 1.0 / (2.0 * q)) * back;
  }
  if (fd->solid[k->n - fd->off[k->i]] != CELL_FLUID)
    return out - wall;
  const double behind = fd->f[field_next(fd, odd, k->n, k->i)] + lb_w[k->i];
  return 2.0 * q * out + (1.0 - 2.0 * q) * behind - wall;
}

/* The paper's Eq. 5, after the bounce-back of cell n's links: every
 * population of n becomes f_eq(rho_bar, u_b), rho_bar the cell's density (so
 * its mass stays) and u_b the surface velocity, at n's centre, of the grain
 * most of its links go into; that grain takes the momentum the cell loses. */
static void equilibrate_cell(coupling_t *c, int odd, size_t first, size_t last) {
  field_t *fd = lbm_field(c->lb);
  const size_t n = c->links[first].n;
  int k = c->links[first].grain, most = 0;
  for (size_t q = first; q < last; ++q) {
    int count = 0;
    for (size_t p = first; p < last; ++p)
      count += c->links[p].grain == c->links[q].grain;
    if (count > most || (count == most && c->links[q].grain < k))
      most = count, k = c->links[q].grain;
  }
  double f[LB_Q], rho, j[3], r[3], u[3];
  next_populations(fd, odd, n, f);
  lb_moments(f, &rho, j);
  int l[3];
  local_of(fd, n, l);
  arm(c->d, l, c->g[k].x, r);
  surface_velocity(&c->g[k], r, u);
  lb_equilibrium(rho, u, f);
  for (int e = 0; e < LB_Q; ++e)
    fd->f[field_next(fd, odd, n, e)] = (lb_real_t)(f[e] - lb_w[e]);
  double p[3];
  for (int a = 0; a < 3; ++a)
    p[a] = j[a] - rho * u[a];
  add_momentum(c, c->acc, k, p, r);
}

/* The links of one cell, [first, last): bounce back, then exchange. A run
 * of the cell's links into one grain is summed in double and added to the
 * fixed-point sums once (the conversion was most of a link's cost): the cell
 * is one rank's and its links come in the order of their directions, so the
 * sum is still the same on any number of ranks. */
static void bounce_cell(coupling_t *c, int odd, size_t first, size_t last) {
  field_t *fd = lbm_field(c->lb);
  double out[MAX_CELL_LINKS], in[MAX_CELL_LINKS], u[MAX_CELL_LINKS][3], r[MAX_CELL_LINKS][3];
  double returned = 0.0, weight = 0.0;
  const int diffuse = c->o.bounce == COUPLING_DIFFUSE;
  const size_t count = last - first;
  for (size_t q = 0; q < count; ++q) {
    const link_t *k = &c->links[first + q];
    const grain_t *g = &c->g[k->grain];
    const double at = c->o.interpolate ? k->q : 0.5; /* the wall along the link */
    for (int a = 0; a < 3; ++a)
      r[q][a] = k->r[a] + at * lb_c[k->i][a];
    surface_velocity(g, r[q], u[q]);
    out[q] = fd->f[field_post(fd, odd, k->n, k->i)] + lb_w[k->i];
    const double cu = lb_c[k->i][0] * u[q][0] + lb_c[k->i][1] * u[q][1] + lb_c[k->i][2] * u[q][2];
    in[q] = returning(c, odd, k, out[q], 6.0 * lb_w[k->i] * cu);
    if (diffuse) {
      returned += in[q];
      weight += equilibrium_1(lb_opp[k->i], u[q]);
    }
  }
  const double rho_bar = diffuse ? returned / weight : 0.0;
  double force[3] = {0}, torque[3] = {0};
  for (size_t q = 0; q < count; ++q) {
    const link_t *k = &c->links[first + q];
    if (diffuse)
      in[q] = rho_bar * equilibrium_1(lb_opp[k->i], u[q]);
    fd->f[field_back(fd, odd, k->n, k->i)] = (lb_real_t)(in[q] - lb_w[k->i]);
    double p[3], t[3];
    for (int a = 0; a < 3; ++a) {
      p[a] = (out[q] + in[q] - 2.0 * lb_w[k->i]) * lb_c[k->i][a];
      if (c->o.exchange == EXCHANGE_GALILEAN)
        p[a] -= u[q][a] * (out[q] - in[q]);
    }
    cross(r[q], p, t);
    for (int a = 0; a < 3; ++a) {
      force[a] += p[a];
      torque[a] += t[a];
    }
    if (q + 1 == count || k[1].grain != k->grain) {
      add_exchange(c, c->acc, k->grain, force, torque);
      for (int a = 0; a < 3; ++a)
        force[a] = torque[a] = 0.0;
    }
  }
  if (c->o.bounce == COUPLING_HDBB)
    equilibrate_cell(c, odd, first, last);
}

static void bounce(coupling_t *c, int odd) {
  for (size_t first = 0; first < c->nlinks;) {
    size_t last = first + 1;
    while (last < c->nlinks && c->links[last].n == c->links[first].n)
      ++last;
    bounce_cell(c, odd, first, last);
    first = last;
  }
}

/* ---- motion ---- */

static void log_contact(void *ctx, const grain_contact_t *ct) {
  coupling_t *c = ctx;
  if (c->nlog == c->caplog) {
    const int cap = c->caplog ? 2 * c->caplog : 64;
    coupling_contact_t *p = realloc(c->log, (size_t)cap * sizeof *p);
    if (!p) {
      c->log_lost = 1;
      return;
    }
    c->log = p;
    c->caplog = cap;
  }
  c->log[c->nlog++] = (coupling_contact_t){.step = c->step, .c = *ct};
}

/* Root: grain k's force and torque, the mean over the steps since the last
 * update: the links' sums and a share of the covered and uncovered cells'
 * momentum, whose rest stays in the reservoir (integers: nothing is lost). */
static void grain_force(coupling_t *c, int k) {
  const int64_t *links = &c->sum[ACC * k], *cover = &c->sum[ACC * (c->n + k)];
  int64_t *held = &c->reservoir[ACC * k];
  const int64_t share = c->o.cover_release > 1 ? c->o.cover_release : 1;
  double m[ACC];
  for (int q = 0; q < ACC; ++q) {
    held[q] += cover[q];
    const int64_t released = held[q] / share;
    held[q] -= released;
    m[q] = (double)(links[q] + released) / (c->dt * FIXED_SCALE);
  }
  for (int a = 0; a < 3; ++a) {
    c->g[k].f[a] = m[a];
    c->g[k].t[a] = m[3 + a];
  }
  if (c->changes[k] >= 0)
    for (int a = 0; a < 3; ++a)
      c->ringing[k] += (m[a] - c->last_force[3 * k + a]) * (m[a] - c->last_force[3 * k + a]);
  ++c->changes[k];
  memcpy(&c->last_force[3 * k], m, 3 * sizeof *m);
}

double coupling_ringing(const coupling_t *c, int k) {
  return c->changes[k] > 0 ? 0.5 * sqrt(c->ringing[k] / (double)c->changes[k]) : 0.0;
}

/* ---- ownership ----
 *
 * A grain is owned by the rank whose slab holds its centre (x, wrapped on a
 * periodic x). The owner integrates it and keeps its soft contacts' springs;
 * every rank whose slab, with its ghost planes, the grain's shell (radius
 * plus GHOST_REACH) reaches holds a ghost copy for the mask and the links.
 * An update (LAMMPS's reverse, exchange, borders and forward in one pass):
 *  1. the links' and cells' fixed-point sums are reduced on the root (exact:
 *     integers), which makes each grain's force (grain_force: the reservoir
 *     and the ringing stay on the root) and, from the states it gathered,
 *     the contact clusters (contact_set: who may touch whom in this update;
 *     a search, no integration); each owner gets its grains' forces, their
 *     clusters and the rank that steps each cluster, the owner of its
 *     lowest-id grain;
 *  2. the owners send the grains of clusters another rank steps there, with
 *     their springs; each stepper steps its clusters, one grain_step each,
 *     with the bed, the wall and the sides, and returns states and springs
 *     ("contact clusters" below). A lone grain is a cluster its owner steps;
 *  3. each owner hands a grain whose centre left its slab, with its springs,
 *     to the new owner, and sends its state to the ranks that hold a ghost;
 *  4. the owners' states and the contacts they logged are gathered on the
 *     root, for the trajectory record, the checkpoints and the next forces.
 * Which grains are stepped together, and where, depends only on the
 * states, never on the ranks: the results are bitwise the same on any
 * number. */

/* Beyond its radius, how far a grain's cells and links reach (a cell centre
 * within a cell of its surface, from a ghost plane). */
static const double GHOST_REACH = 2.0;
/* Beyond their paths, how close two grains' reaches come before they are
 * stepped together: what an impact's correction (the velocity a partner
 * gives over the rest of the step) and the projection of an overlap can add
 * to a path, some 0.2 cells a step pair at the lattice's top speeds. */
static const double CONTACT_SKIN = 0.5;

/* The index of the grain of that id (c->all is sorted by id), or -1. */
static int index_of(const coupling_t *c, long id) {
  int lo = 0, hi = c->n - 1;
  while (lo <= hi) {
    const int mid = lo + (hi - lo) / 2;
    const long m = c->all[mid].g.id;
    if (m == id)
      return mid;
    if (m < id)
      lo = mid + 1;
    else
      hi = mid - 1;
  }
  return -1;
}

/* The rank whose slab holds global x (clamped to the box). */
static int slab_of(const coupling_t *c, double x) {
  const int n = c->d->n[0];
  if (c->d->periodic[0])
    x -= n * floor(x / n);
  const int plane = x < 0 ? 0 : x >= n ? n - 1 : (int)floor(x);
  int r = 0;
  while (r + 1 < c->size && c->slab_x0[r + 1] <= plane)
    ++r;
  return r;
}

/* Whether grain g's shell reaches rank r's slab with its ghost planes. */
static int touches(const coupling_t *c, const grain_t *g, int r) {
  const double lo = c->slab_x0[r] - 1.0, hi = c->slab_x0[r] + c->slab_nx[r] + 1.0;
  const double reach = 0.5 * (hi - lo) + g->radius + GHOST_REACH, L = c->d->n[0];
  if (c->d->periodic[0] && 2.0 * reach >= L)
    return 1;
  return fabs(separation(c->d, 0, g->x[0], 0.5 * (lo + hi))) < reach;
}

/* This rank's role for grain k by its centre; the root notes its owner. */
static void claim(coupling_t *c, int k) {
  const int r = slab_of(c, c->g[k].x[0]);
  c->owner[k] = r;
  c->role[k] = r == c->rank                                          ? ROLE_OWNED
               : c->status[k] == GRAIN_MOVING && touches(c, &c->g[k], c->rank) ? ROLE_GHOST
                                                                     : ROLE_NONE;
}

static int owned_moving(const coupling_t *c, int k) {
  return c->role[k] == ROLE_OWNED && c->status[k] == GRAIN_MOVING;
}

/* ---- the bytes the ranks exchange ---- */

typedef struct {
  double f[3], t[3];
  int cluster, stepper; /* its cluster (lowest-id grain) and the rank that steps it */
} kick_t;

typedef struct {
  grain_t g;
  int status;
  int owned; /* the receiver is its new owner (else it holds a ghost) */
} grain_msg_t;

static int spring_order(const void *pa, const void *pb) {
  const grain_spring_t *x = pa, *y = pb;
  if (x->id != y->id)
    return x->id < y->id ? -1 : 1;
  if (x->kind != y->kind)
    return x->kind < y->kind ? -1 : 1;
  return (x->partner > y->partner) - (x->partner < y->partner);
}

/* A total order on doubles, so that no two different entries compare equal:
 * by value, NaNs after every number, then (+0 and -0, two NaNs) by their bits. */
static int double_order(double x, double y) {
  const int nx = isnan(x), ny = isnan(y);
  if (nx != ny)
    return nx - ny;
  if (!nx && x != y)
    return x < y ? -1 : 1;
  uint64_t bx, by;
  memcpy(&bx, &x, sizeof bx);
  memcpy(&by, &y, sizeof by);
  return (bx > by) - (bx < by);
}

static int doubles_order(const double *x, const double *y, int n) {
  int o = 0;
  for (int a = 0; !o && a < n; ++a)
    o = double_order(x[a], y[a]);
  return o;
}

int coupling_contact_order(const void *pa, const void *pb) {
  const coupling_contact_t *x = pa, *y = pb;
  if (x->step != y->step)
    return x->step < y->step ? -1 : 1;
  if (x->c.grain_id != y->c.grain_id)
    return x->c.grain_id < y->c.grain_id ? -1 : 1;
  if (x->c.partner_kind != y->c.partner_kind)
    return x->c.partner_kind < y->c.partner_kind ? -1 : 1;
  if (x->c.partner != y->c.partner)
    return x->c.partner < y->c.partner ? -1 : 1;
  if (x->c.resting != y->c.resting)
    return x->c.resting < y->c.resting ? -1 : 1;
  /* Entries equal in every field are the same bytes in the log, in either order. */
  int o = doubles_order(x->c.normal, y->c.normal, 3);
  if (!o)
    o = doubles_order(x->c.impulse, y->c.impulse, 3);
  if (!o)
    o = doubles_order(x->c.v_before, y->c.v_before, 3);
  if (!o)
    o = doubles_order(x->c.v_after, y->c.v_after, 3);
  if (!o)
    o = doubles_order(x->c.w_before, y->c.w_before, 3);
  if (!o)
    o = doubles_order(x->c.w_after, y->c.w_after, 3);
  return o;
}

static int springs_append(grain_history_t *h, const grain_spring_t *s, int n) {
  if (h->n + n > h->cap) {
    int cap = h->cap ? h->cap : 64;
    while (cap < h->n + n)
      cap *= 2;
    grain_spring_t *p = realloc(h->s, (size_t)cap * sizeof *p);
    if (!p)
      return err_set(SALTO_ERR_SYSTEM, "out of memory for the contact history");
    h->s = p, h->cap = cap;
  }
  if (n > 0)
    memcpy(&h->s[h->n], s, (size_t)n * sizeof *s);
  h->n += n;
  return SALTO_OK;
}

static void springs_sort(grain_history_t *h) {
  if (h->n > 1)
    qsort(h->s, (size_t)h->n, sizeof *h->s, spring_order);
}

/* The springs of grain id in h (sorted): [*first, return). */
static int springs_of(const grain_history_t *h, long id, int *first) {
  int a = 0;
  while (a < h->n && h->s[a].id < id)
    ++a;
  int b = a;
  while (b < h->n && h->s[b].id == id)
    ++b;
  *first = a;
  return b;
}

/* Appends the springs of grain id in from (sorted) to to; *count (may be
 * NULL): how many. */
static int springs_copy(grain_history_t *to, const grain_history_t *from, long id, int *count) {
  int first;
  const int n = springs_of(from, id, &first) - first;
  if (count)
    *count = n;
  return n > 0 ? springs_append(to, from->s + first, n) : SALTO_OK; /* from->s: NULL when empty */
}

/* Collective: every rank's n elements of size bytes to the root, in rank
 * order (*out, root: malloc'd, counts[r] bytes from rank r; elsewhere NULL);
 * SALTO_ERR_SYSTEM where they pass MPI's int count of bytes. */
static int gather_bytes(const coupling_t *c, const void *mine, size_t n, size_t size,
                        unsigned char **out, int *counts) {
  int bytes = 0;
  *out = NULL;
  CHECK(err_agree(c->d->comm, buffer_byte_count(n, size, "the grains' exchange", &bytes)));
  MPI_Gather(&bytes, 1, MPI_INT, counts, 1, MPI_INT, 0, c->d->comm);
  int *displs = NULL;
  long total = 0;
  int rc = SALTO_OK;
  if (c->rank == 0) {
    displs = malloc((size_t)c->size * sizeof *displs);
    for (int r = 0; displs && r < c->size; ++r)
      displs[r] = total <= INT_MAX ? (int)total : 0, total += counts[r];
    if (total > INT_MAX)
      rc = err_set(SALTO_ERR_SYSTEM, "the grains' exchange of %ld bytes: more than MPI's count "
                   "of %d bytes in one message", total, INT_MAX);
    *out = displs && !rc ? malloc(total ? (size_t)total : 1) : NULL;
    if (!rc && !*out)
      rc = err_set(SALTO_ERR_SYSTEM, "out of memory for the grains' exchange");
  }
  rc = err_agree(c->d->comm, rc);
  if (!rc)
    MPI_Gatherv(mine, bytes, MPI_BYTE, *out, counts, displs, MPI_BYTE, 0, c->d->comm);
  free(displs);
  if (rc)
    free(*out), *out = NULL;
  return rc;
}

/* Collective: the root's send (counts[r] bytes for rank r, in rank order)
 * to the ranks; *out malloc'd, *bytes its length. */
static int scatter_bytes(const coupling_t *c, const unsigned char *send, const int *counts,
                         unsigned char **out, int *bytes) {
  MPI_Scatter(counts, 1, MPI_INT, bytes, 1, MPI_INT, 0, c->d->comm);
  int *displs = c->rank == 0 ? malloc((size_t)c->size * sizeof *displs) : NULL;
  for (int r = 0, at = 0; displs && r < c->size; ++r)
    displs[r] = at, at += counts[r];
  *out = malloc(*bytes ? (size_t)*bytes : 1);
  int rc = err_agree(c->d->comm, *out && (c->rank != 0 || displs)
                                     ? SALTO_OK
                                     : err_set(SALTO_ERR_SYSTEM, "out of memory for the grains' "
                                                                 "exchange"));
  if (!rc)
    MPI_Scatterv(send, counts, displs, MPI_BYTE, *out, *bytes, MPI_BYTE, 0, c->d->comm);
  free(displs);
  if (rc)
    free(*out), *out = NULL;
  return rc;
}

/* Collective: counts[r] bytes of send (in rank order) to each rank r; *out
 * malloc'd, *bytes its length. */
static int exchange_bytes(const coupling_t *c, const unsigned char *send, const int *counts,
                          unsigned char **out, int *bytes) {
  const size_t P = (size_t)c->size;
  int *buf = malloc(3 * P * sizeof *buf);
  int rc = err_agree(c->d->comm, buf ? SALTO_OK
                                     : err_set(SALTO_ERR_SYSTEM, "out of memory for the grains' "
                                                                 "exchange"));
  if (rc) {
    free(buf); /* another rank's failure */
    return rc;
  }
  int *sdispl = buf, *rcount = buf + P, *rdispl = buf + 2 * P;
  MPI_Alltoall(counts, 1, MPI_INT, rcount, 1, MPI_INT, c->d->comm);
  *bytes = 0;
  for (size_t r = 0, at = 0; r < P; ++r) {
    sdispl[r] = (int)at, at += (size_t)counts[r];
    rdispl[r] = *bytes, *bytes += rcount[r];
  }
  *out = malloc(*bytes ? (size_t)*bytes : 1);
  rc = err_agree(c->d->comm, *out ? SALTO_OK
                                  : err_set(SALTO_ERR_SYSTEM, "out of memory for the grains' "
                                                              "exchange"));
  if (!rc)
    MPI_Alltoallv(send, counts, sdispl, MPI_BYTE, *out, rcount, rdispl, MPI_BYTE, c->d->comm);
  free(buf);
  return rc;
}

/* ---- contact clusters ----
 *
 * A cluster is a connected component of the graph of the grains that may
 * touch in this update (contact_set), a lone grain a cluster of one. Each is
 * stepped whole by one rank, the owner of its lowest-id grain (the stepper):
 * the members' owners send it their states and springs and it returns the
 * results. The impulse model solves a cluster's contacts coupled (a grain on
 * two others, a pile), the soft ones share its count of sub-steps; a contact
 * across a face or the seam is resolved once, on one rank. Which grains make
 * a cluster and which rank steps it depend on the states alone, and each
 * cluster is one grain_step on its members in the order of id: bitwise the
 * same on any number of ranks. */

/* A grain on its way to the rank that steps its cluster, and back. */
typedef struct {
  grain_t g;
  int cluster; /* index of the cluster's lowest-id grain */
  int owner;   /* the rank the result goes back to */
} member_t;

static int member_order(const void *pa, const void *pb) {
  const member_t *a = pa, *b = pb;
  if (a->cluster != b->cluster)
    return a->cluster < b->cluster ? -1 : 1;
  return (a->g.id > b->g.id) - (a->g.id < b->g.id);
}

/* Union-find with the smaller index as the root, so that a cluster's label
 * is its lowest-id grain (c->all is sorted by id). */
static int cluster_root(int *parent, int k) {
  while (parent[k] != k)
    k = parent[k] = parent[parent[k]];
  return k;
}

static void cluster_join(int *parent, int a, int b) {
  a = cluster_root(parent, a), b = cluster_root(parent, b);
  if (a < b)
    parent[b] = a;
  else
    parent[a] = b;
}

/* ---- the update ---- */

typedef struct {
  double x;
  int k;
} by_x_t;

static int x_order(const void *pa, const void *pb) {
  const by_x_t *a = pa, *b = pb;
  return (a->x > b->x) - (a->x < b->x);
}

/* Root: each moving grain's cluster (c->cluster) and its stepper
 * (c->stepper). Two grains join one cluster where their reaches (path, gap,
 * the lubrication's range and the skin) overlap: a sweep over the grains in
 * the order of x, across the seam where x is periodic. */
static int contact_set(coupling_t *c) {
  for (int k = 0; k < c->n; ++k)
    c->cluster[k] = k;
  by_x_t *s = malloc((size_t)(c->n ? c->n : 1) * sizeof *s);
  double *reach = malloc((size_t)(c->n ? c->n : 1) * sizeof *reach);
  if (!s || !reach) {
    free(s), free(reach);
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the contact search");
  }
  const grain_params_t *p = &c->o.mech;
  const double extra = 0.5 * (c->o.world.gap + CONTACT_SKIN +
                              (p->lubrication != GRAIN_LUBRICATION_NONE ? p->lubrication_range
                                                                        : 0.0));
  const double L = c->o.world.period_x;
  int m = 0;
  double widest = 0.0;
  for (int k = 0; k < c->n; ++k)
    if (c->status[k] == GRAIN_MOVING) {
      reach[k] = grain_reach(&c->g[k], p, c->dt) + extra;
      widest = fmax(widest, reach[k]);
      s[m++] = (by_x_t){.x = c->g[k].x[0], .k = k};
    }
  qsort(s, (size_t)m, sizeof *s, x_order);
  for (int i = 0; i < m; ++i) {
    const int a = s[i].k;
    for (int step = 1; step < m; ++step) {
      const int wraps = i + step >= m;
      if (wraps && !(L > 0))
        break;
      const int b = s[(i + step) % m].k;
      const double ahead = s[(i + step) % m].x - s[i].x + (wraps ? L : 0.0);
      if (ahead >= reach[a] + widest)
        break;
      double d[3], dd = 0.0;
      for (int q = 0; q < 3; ++q)
        d[q] = c->g[a].x[q] - c->g[b].x[q];
      if (L > 0)
        d[0] -= L * round(d[0] / L);
      for (int q = 0; q < 3; ++q)
        dd += d[q] * d[q];
      const double R = reach[a] + reach[b];
      if (dd < R * R)
        cluster_join(c->cluster, a, b);
    }
  }
  for (int k = 0; k < c->n; ++k) {
    c->cluster[k] = cluster_root(c->cluster, k);
    c->stepper[k] = c->owner[c->cluster[k]];
  }
  free(s);
  free(reach);
  return SALTO_OK;
}

/* Collective: the root's forces (and, moving freely, the clusters) to
 * the owners, for their moving grains in the order of id. */
static int send_kicks(coupling_t *c) {
  kick_t *send = NULL;
  unsigned char *got = NULL;
  int *counts = NULL, rc = SALTO_OK;
  if (c->rank == 0) {
    double t = MPI_Wtime();
    for (int k = 0; k < c->n; ++k)
      if (c->status[k] == GRAIN_MOVING)
        grain_force(c, k);
    rc = c->o.motion == MOTION_FREE ? contact_set(c) : SALTO_OK;
    counts = calloc((size_t)c->size, sizeof *counts);
    send = malloc((size_t)(c->n ? c->n : 1) * sizeof *send);
    if (!rc && (!counts || !send))
      rc = err_set(SALTO_ERR_SYSTEM, "out of memory for the grains' forces");
    for (int r = 0, at = 0; !rc && r < c->size; ++r)
      for (int k = 0; k < c->n; ++k) {
        if (c->status[k] != GRAIN_MOVING || c->owner[k] != r)
          continue;
        kick_t *q = &send[at++];
        *q = (kick_t){.cluster = c->cluster[k], .stepper = c->stepper[k]};
        memcpy(q->f, c->g[k].f, sizeof q->f);
        memcpy(q->t, c->g[k].t, sizeof q->t);
        counts[r] += (int)sizeof *q;
      }
    lap_work(c, &t);
  }
  rc = err_agree(c->d->comm, rc);
  int bytes = 0;
  if (!rc)
    rc = scatter_bytes(c, (const unsigned char *)send, counts, &got, &bytes);
  int at = 0;
  for (int k = 0; !rc && k < c->n; ++k) {
    if (!owned_moving(c, k))
      continue;
    if (at + (int)sizeof(kick_t) > bytes) {
      rc = err_set(SALTO_ERR_SYSTEM, "rank %d: the root sent the forces of fewer grains than "
                   "the rank owns", c->rank);
      break;
    }
    kick_t q;
    memcpy(&q, got + at, sizeof q), at += (int)sizeof q;
    memcpy(c->g[k].f, q.f, sizeof q.f);
    memcpy(c->g[k].t, q.t, sizeof q.t);
    c->cluster[k] = q.cluster;
    c->stepper[k] = q.stepper;
  }
  if (!rc && at != bytes)
    rc = err_set(SALTO_ERR_SYSTEM, "rank %d: the root sent the forces of grains the rank does "
                 "not own", c->rank);
  free(send);
  free(counts);
  free(got);
  return err_agree(c->d->comm, rc);
}

/* Collective: members m[0 .. n), grouped by destination rank (dest[q], in
 * rank order), each with its springs from h (sorted), to their
 * destinations; what this rank receives: *in (malloc'd, *nin of them) and
 * their springs appended to springs. */
static int post_members(const coupling_t *c, const member_t *m, const int *dest, int n,
                        const grain_history_t *h, member_t **in, int *nin,
                        grain_history_t *springs) {
  const size_t P = (size_t)c->size;
  int *counts = calloc(2 * P, sizeof *counts);
  grain_history_t out = {0};
  int rc = counts ? SALTO_OK : err_set(SALTO_ERR_SYSTEM, "out of memory for the grains' exchange");
  for (int q = 0; !rc && q < n; ++q) {
    int nsprings = 0;
    rc = springs_copy(&out, h, m[q].g.id, &nsprings);
    counts[dest[q]] += (int)sizeof *m;
    counts[P + (size_t)dest[q]] += nsprings * (int)sizeof *h->s;
  }
  rc = err_agree(c->d->comm, rc);
  unsigned char *got = NULL;
  int bytes = 0;
  *in = NULL;
  *nin = 0;
  if (!rc)
    rc = exchange_bytes(c, (const unsigned char *)m, counts, &got, &bytes);
  if (!rc) {
    *in = (member_t *)(void *)got;
    *nin = bytes / (int)sizeof **in;
    got = NULL;
    rc = exchange_bytes(c, (const unsigned char *)out.s, counts + P, &got, &bytes);
  }
  if (!rc)
    rc = springs_append(springs, (const grain_spring_t *)(void *)got,
                        bytes / (int)sizeof(grain_spring_t));
  free(got);
  free(counts);
  grain_history_free(&out);
  return err_agree(c->d->comm, rc);
}

/* One cluster, m members in the order of id, stepped with their springs
 * from pool (sorted); its states written back into the members, its
 * springs appended to after. */
static int step_cluster(coupling_t *c, member_t *w, int m, const grain_history_t *pool,
                        grain_history_t *after) {
  c->one.n = 0;
  for (int q = 0; q < m; ++q) {
    c->moving[q] = w[q].g;
    CHECK(springs_copy(&c->one, pool, w[q].g.id, NULL));
  }
  CHECK(grain_step(c->moving, m, &c->o.world, &c->o.mech, c->dt, &c->one, log_contact, c));
  for (int q = 0; q < m; ++q)
    w[q].g = c->moving[q];
  c->integrated += m;
  c->clusters += m > 1;
  return springs_append(after, c->one.s, c->one.n);
}

/* The clusters this rank steps, work[0 .. n) sorted by member_order, each
 * with the springs in pool; their springs appended to after (sorted). */
static int step_work(coupling_t *c, member_t *work, int n, grain_history_t *pool,
                     grain_history_t *after) {
  springs_sort(pool);
  if (n > 1)
    qsort(work, (size_t)n, sizeof *work, member_order);
  int rc = SALTO_OK;
  for (int first = 0; first < n && !rc;) {
    int last = first + 1;
    while (last < n && work[last].cluster == work[first].cluster)
      ++last;
    rc = step_cluster(c, work + first, last - first, pool, after);
    first = last;
  }
  springs_sort(after);
  return rc;
}

/* This rank's moving grains by the rank that steps their cluster: those it
 * steps itself into work, the others into send with their destination
 * (dest), in rank order. */
static void to_steppers(const coupling_t *c, member_t *work, int *nwork, member_t *send, int *dest,
                        int *nsend) {
  *nwork = *nsend = 0;
  for (int r = 0; r < c->size; ++r)
    for (int k = 0; k < c->n; ++k) {
      if (!owned_moving(c, k) || c->stepper[k] != r)
        continue;
      const member_t m = {.g = c->g[k], .cluster = c->cluster[k], .owner = c->rank};
      if (r == c->rank)
        work[(*nwork)++] = m;
      else
        dest[*nsend] = r, send[(*nsend)++] = m;
    }
}

/* The clusters stepped here, work[0 .. nwork), back with their owners: this
 * rank's own grains into its states and their springs (from after) into
 * next, the others into send with their destination (dest), in rank order. */
static int to_owners(coupling_t *c, const member_t *work, int nwork, const grain_history_t *after,
                     grain_history_t *next, member_t *send, int *dest, int *nsend) {
  *nsend = 0;
  for (int r = 0; r < c->size; ++r)
    for (int q = 0; q < nwork; ++q) {
      if (work[q].owner != r)
        continue;
      if (r != c->rank) {
        dest[*nsend] = r, send[(*nsend)++] = work[q];
        continue;
      }
      c->g[index_of(c, work[q].g.id)] = work[q].g;
      CHECK(springs_copy(next, after, work[q].g.id, NULL));
    }
  return SALTO_OK;
}

/* The grains another rank stepped, into the states of those this rank owns. */
static int take_results(coupling_t *c, const member_t *in, int nin) {
  for (int q = 0; q < nin; ++q) {
    const int k = index_of(c, in[q].g.id);
    if (k < 0 || !owned_moving(c, k))
      return err_set(SALTO_ERR_SYSTEM, "rank %d: a cluster's grain came back to a rank that "
                     "does not own it", c->rank);
    c->g[k] = in[q].g;
  }
  return SALTO_OK;
}

/* Collective: the members of each cluster to its stepper with their
 * springs, the clusters stepped there, the results back with the owners;
 * the springs of the grains that moved replace the history. */
static int step_clusters(coupling_t *c) {
  const size_t un = (size_t)(c->n ? c->n : 1);
  member_t *send = malloc(un * sizeof *send), *work = malloc(un * sizeof *work), *in = NULL;
  int *dest = malloc(un * sizeof *dest);
  grain_history_t pool = {0}, after = {0}, next = {0};
  int nsend = 0, nwork = 0, nin = 0;
  int rc = err_agree(c->d->comm, send && work && dest
                                     ? SALTO_OK
                                     : err_set(SALTO_ERR_SYSTEM, "out of memory for the grains' "
                                                                 "clusters"));
  if (!rc) {
    to_steppers(c, work, &nwork, send, dest, &nsend);
    rc = post_members(c, send, dest, nsend, &c->history, &in, &nin, &pool);
  }
  if (!rc && nwork + nin > c->n)
    rc = err_set(SALTO_ERR_SYSTEM, "rank %d: more grains to step than there are", c->rank);
  if (!rc && nin > 0)
    memcpy(work + nwork, in, (size_t)nin * sizeof *in), nwork += nin;
  if (!rc)
    rc = springs_append(&pool, c->history.s, c->history.n);
  double t = MPI_Wtime();
  if (!rc)
    rc = step_work(c, work, nwork, &pool, &after);
  lap_work(c, &t);
  if (!rc)
    rc = to_owners(c, work, nwork, &after, &next, send, dest, &nsend);
  free(in), in = NULL;
  rc = err_agree(c->d->comm, rc);
  if (!rc)
    rc = post_members(c, send, dest, nsend, &after, &in, &nin, &next);
  if (!rc)
    rc = take_results(c, in, nin);
  if (!rc) {
    grain_history_free(&c->history);
    c->history = next;
    springs_sort(&c->history);
  } else
    grain_history_free(&next);
  grain_history_free(&pool);
  grain_history_free(&after);
  free(in);
  free(dest);
  free(work);
  free(send);
  return err_agree(c->d->comm, rc);
}

/* The owner's grains wrapped into the box, and who left through an open end. */
static void settle_owned(coupling_t *c) {
  for (int k = 0; k < c->n; ++k) {
    if (!owned_moving(c, k))
      continue;
    grain_wrap(&c->g[k], 1, &c->o.world);
    for (int a = 0; a < 3; ++a) {
      const double x = c->g[k].x[a];
      if (c->o.lo[a] < c->o.hi[a] && (x < c->o.lo[a] || x >= c->o.hi[a]))
        c->status[k] = GRAIN_GONE;
    }
  }
}

/* What this rank sends rank r of grain k, which it owns: 1 the grain (r is
 * its new owner), 0 a ghost's state, -1 nothing. */
static int handing(const coupling_t *c, int k, int r) {
  if (r == c->rank || c->status[k] != GRAIN_MOVING)
    return -1;
  if (slab_of(c, c->g[k].x[0]) == r)
    return 1;
  return touches(c, &c->g[k], r) ? 0 : -1;
}

/* Collective: the grains whose centre left the slab go to their new owners
 * with their springs; every rank's ghosts are refreshed. */
static int hand_over(coupling_t *c) {
  const size_t P = (size_t)c->size;
  int *counts = calloc(2 * P, sizeof *counts), *spring_counts = counts + P;
  size_t cap = (size_t)(c->n ? c->n : 1) * P;
  grain_msg_t *msgs = malloc(cap * sizeof *msgs);
  grain_spring_t *out = malloc((size_t)(c->history.n ? c->history.n : 1) * sizeof *out);
  int rc = err_agree(c->d->comm, counts && msgs && out
                                     ? SALTO_OK
                                     : err_set(SALTO_ERR_SYSTEM, "out of memory for the grains' "
                                                                 "exchange"));
  unsigned char *got = NULL;
  int bytes = 0, nout = 0, nmsg = 0;
  for (int r = 0; !rc && r < c->size; ++r)
    for (int k = 0; k < c->n; ++k) {
      if (!owned_moving(c, k))
        continue;
      const int h = handing(c, k, r);
      if (h < 0)
        continue;
      msgs[nmsg++] = (grain_msg_t){.g = c->g[k], .status = c->status[k], .owned = h};
      counts[r] += (int)sizeof *msgs;
      if (h == 1) {
        int first;
        const int n = springs_of(&c->history, c->g[k].id, &first) - first;
        if (n > 0) /* an empty history's s is NULL */
          memcpy(&out[nout], &c->history.s[first], (size_t)n * sizeof *out);
        nout += n;
        spring_counts[r] += n * (int)sizeof *out;
      }
    }
  if (!rc)
    rc = exchange_bytes(c, (const unsigned char *)msgs, counts, &got, &bytes);
  if (!rc) {
    /* Those it handed on: a ghost here if the shell still reaches the slab. */
    int kept = 0;
    for (int k = 0; k < c->n; ++k) {
      if (c->role[k] == ROLE_GHOST)
        c->role[k] = ROLE_NONE;
      else if (owned_moving(c, k) && slab_of(c, c->g[k].x[0]) != c->rank)
        c->role[k] = touches(c, &c->g[k], c->rank) ? ROLE_GHOST : ROLE_NONE;
    }
    for (int q = 0; q < bytes / (int)sizeof *msgs; ++q) {
      grain_msg_t m;
      memcpy(&m, got + q * (int)sizeof m, sizeof m);
      const int k = index_of(c, m.g.id);
      c->g[k] = m.g;
      c->status[k] = m.status;
      c->role[k] = m.owned ? ROLE_OWNED : ROLE_GHOST;
    }
    for (int q = 0; q < c->history.n; ++q) /* the springs of the grains it keeps */
      if (c->role[index_of(c, c->history.s[q].id)] == ROLE_OWNED)
        c->history.s[kept++] = c->history.s[q];
    c->history.n = kept;
    free(got), got = NULL;
    rc = exchange_bytes(c, (const unsigned char *)out, spring_counts, &got, &bytes);
  }
  if (!rc) {
    rc = springs_append(&c->history, (const grain_spring_t *)(void *)got,
                        bytes / (int)sizeof(grain_spring_t));
    springs_sort(&c->history);
  }
  free(got);
  free(out);
  free(msgs);
  free(counts);
  return err_agree(c->d->comm, rc);
}

/* Collective: the owners' grains and the contacts they logged, to the root
 * (its table, each grain's owner, the log in a rank-free order). */
static int gather_owned(coupling_t *c) {
  grain_msg_t *mine = malloc((size_t)(c->n ? c->n : 1) * sizeof *mine);
  int *counts = malloc((size_t)c->size * sizeof *counts);
  int rc = err_agree(c->d->comm, mine && counts
                                     ? SALTO_OK
                                     : err_set(SALTO_ERR_SYSTEM, "out of memory for the grains' "
                                                                 "exchange"));
  unsigned char *all = NULL;
  int m = 0;
  for (int k = 0; !rc && k < c->n; ++k)
    if (c->role[k] == ROLE_OWNED)
      mine[m++] = (grain_msg_t){.g = c->g[k], .status = c->status[k], .owned = 1};
  if (!rc)
    rc = gather_bytes(c, mine, (size_t)m, sizeof *mine, &all, counts);
  double t = MPI_Wtime();
  for (int r = 0, at = 0; !rc && c->rank == 0 && r < c->size; ++r)
    for (int q = 0; q < counts[r] / (int)sizeof *mine; ++q, at += (int)sizeof *mine) {
      grain_msg_t g;
      memcpy(&g, all + at, sizeof g);
      const int k = index_of(c, g.g.id);
      c->g[k] = g.g;
      c->status[k] = g.status;
      c->owner[k] = r;
    }
  lap_work(c, &t);
  free(all), all = NULL;
  const int mylog = c->rank == 0 ? 0 : c->nlog;
  if (!rc)
    rc = gather_bytes(c, c->log, (size_t)mylog, sizeof *c->log, &all, counts);
  if (!rc && c->rank != 0)
    c->nlog = 0;
  t = MPI_Wtime();
  for (int r = 1, at = 0; !rc && c->rank == 0 && r < c->size; ++r) /* the root's is there */
    for (int q = 0; q < counts[r] / (int)sizeof *c->log; ++q, at += (int)sizeof *c->log) {
      coupling_contact_t ct;
      memcpy(&ct, all + at, sizeof ct);
      log_contact(c, &ct.c);
      c->log[c->nlog - 1].step = ct.step;
    }
  if (!rc && c->rank == 0 && c->nlog > 1)
    qsort(c->log, (size_t)c->nlog, sizeof *c->log, coupling_contact_order);
  lap_work(c, &t);
  free(all);
  free(mine);
  free(counts);
  return err_agree(c->d->comm, rc ? rc : c->log_lost ? err_set(SALTO_ERR_SYSTEM, "out of memory "
                                                                "for the contact log")
                                                     : SALTO_OK);
}

/* Collective: the grains' forces, their step, who leaves, who owns them. */
static int move_grains(coupling_t *c) {
  CHECK(send_kicks(c));
  if (c->o.motion == MOTION_FIXED)
    return SALTO_OK;
  if (c->o.motion == MOTION_CONSTANT)
    for (int k = 0; k < c->n; ++k)
      for (int a = 0; owned_moving(c, k) && a < 3; ++a)
        c->g[k].x[a] += c->dt * c->g[k].v[a];
  else
    CHECK(step_clusters(c));
  settle_owned(c);
  CHECK(hand_over(c));
  return gather_owned(c);
}

/* A waiting grain whose time has come, and one of them that waits for room. */
static int due(const coupling_t *c, int k) {
  return c->status[k] == GRAIN_WAITING && c->all[k].release_step <= c->step;
}

static int due_for_room(const coupling_t *c, int k) { return due(c, k) && c->all[k].wait_for_room; }

/* Where grain k is released now: a source's grain's place moves on each
 * patience_steps after its time (coupling_grain_t), a function of the step
 * alone, so that every rank and a restarted run find the same. */
static const double *release_place(const coupling_t *c, int k) {
  const coupling_grain_t *a = &c->all[k];
  if (!a->wait_for_room || a->patience_steps <= 0 || c->step < a->release_step)
    return a->g.x;
  const long turn = (c->step - a->release_step) / a->patience_steps % COUPLING_PLACES;
  return turn == 0 ? a->g.x : a->next_places[turn - 1];
}

/* Whether grain k's release place is within the contact distance of a grain
 * of radius r centred at x. */
static int place_reaches(const coupling_t *c, int k, const double x[3], double r) {
  const double *p = release_place(c, k);
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double s = separation(c->d, a, p[a], x[a]);
    d2 += s * s;
  }
  const double reach = c->all[k].g.radius + r + c->o.world.gap;
  return d2 < reach * reach;
}

/* Root only: held[k] for each grain due for room, in the order of k: a moving
 * grain takes its place, the due grains before it that enter in this update
 * among them. */
static void find_held(const coupling_t *c, unsigned char *held) {
  for (int k = 0; k < c->n; ++k) {
    if (!due_for_room(c, k))
      continue;
    for (int j = 0; !held[k] && j < c->n; ++j)
      if (c->status[j] == GRAIN_MOVING)
        held[k] = place_reaches(c, k, c->g[j].x, c->g[j].radius);
      else if (j < k && due(c, j) && !held[j])
        held[k] = place_reaches(c, k, release_place(c, j), c->all[j].g.radius);
  }
}

/* Collective: c->held, the due grains held back, decided on the root, which
 * holds every moving grain's state after gather_owned, so that every rank
 * holds back the same grains: one broadcast for all of them, none when none
 * waits for room. A grain held back is tried again at the next update. */
static void hold_back(coupling_t *c) {
  memset(c->held, 0, (size_t)c->n * sizeof *c->held);
  int waiting = 0;
  for (int k = 0; !waiting && k < c->n; ++k)
    waiting = due_for_room(c, k);
  if (!waiting)
    return;
  if (c->rank == 0)
    find_held(c, c->held);
  MPI_Bcast(c->held, c->n, MPI_UNSIGNED_CHAR, 0, c->d->comm);
}

/* Grains whose time has come (and, from a source, whose place is clear) enter the flow, their
 * velocities moved back half a step for the leap-frog; every rank takes its
 * role for them. */
static void release(coupling_t *c) {
  hold_back(c);
  for (int k = 0; k < c->n; ++k)
    if (due(c, k) && !c->held[k]) {
      c->status[k] = GRAIN_MOVING;
      c->entering[k] = 1;
      c->g[k] = c->all[k].g;
      memcpy(c->g[k].x, release_place(c, k), sizeof c->g[k].x);
      memset(c->g[k].f, 0, sizeof c->g[k].f);
      memset(c->g[k].t, 0, sizeof c->g[k].t);
      if (c->o.motion == MOTION_FIXED) {
        memset(c->g[k].v, 0, sizeof c->g[k].v);
        memset(c->g[k].w, 0, sizeof c->g[k].w);
      } else if (c->o.motion == MOTION_FREE)
        grain_start(&c->g[k], 1, &c->o.mech, c->dt);
      claim(c, k);
    }
}

void coupling_source_counts(const coupling_t *c, int *count, int *released, int *waiting) {
  *count = *released = *waiting = 0;
  for (int k = 0; k < c->n; ++k)
    if (c->all[k].wait_for_room) {
      ++*count;
      *released += c->status[k] != GRAIN_WAITING;
      *waiting += due(c, k);
    }
}

int coupling_after_half(coupling_t *c, int odd) {
  double t = MPI_Wtime();
  bounce(c, odd);
  lap_work(c, &t);
  if (!odd && c->dt == 2)
    return SALTO_OK; /* the grains move once per step pair (coupling.h) */
  const int count = 2 * ACC * c->n; /* the links' and the cells' sums */
  MPI_Reduce(c->acc, c->sum, count, MPI_INT64_T, MPI_SUM, 0, c->d->comm);
  memset(c->acc, 0, (size_t)count * sizeof *c->acc);
  CHECK(move_grains(c));
  c->step += c->dt;
  release(c);
  t = MPI_Wtime();
  int rc = update_mask(c, odd, 1);
  if (!rc)
    rc = build_links(c);
  lap_work(c, &t);
  if (!rc && c->diverged)
    rc = err_set(SALTO_ERR_UNSTABLE, "step %ld: the momentum exchanged with a grain is not "
                 "finite or beyond %g lattice units: the flow has diverged", c->step, FIXED_RANGE);
  return err_agree(c->d->comm, rc);
}

/* ---- life cycle ---- */

static int by_id(const void *a, const void *b) {
  const long x = ((const coupling_grain_t *)a)->g.id, y = ((const coupling_grain_t *)b)->g.id;
  return (x > y) - (x < y);
}

int coupling_create(lbm_t *lb, const coupling_options_t *o, const coupling_grain_t *g, int n,
                    long step, coupling_t **out) {
  *out = NULL;
  coupling_t *c = calloc(1, sizeof *c);
  if (!c)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the grains");
  c->lb = lb;
  c->d = lbm_decomp(lb);
  c->o = *o;
  c->n = n;
  c->step = step;
  c->dt = o->update_steps == 1 ? 1 : 2;
  MPI_Comm_rank(c->d->comm, &c->rank);
  MPI_Comm_size(c->d->comm, &c->size);
  const size_t un = n > 0 ? (size_t)n : 1;
  c->slab_x0 = malloc((size_t)c->size * sizeof *c->slab_x0);
  c->slab_nx = malloc((size_t)c->size * sizeof *c->slab_nx);
  for (int r = 0; c->slab_x0 && c->slab_nx && r < c->size; ++r)
    decomp_slab(c->d->n[0], c->size, r, &c->slab_x0[r], &c->slab_nx[r]);
  c->role = calloc(un, sizeof *c->role);
  c->owner = calloc(un, sizeof *c->owner);
  c->cluster = calloc(un, sizeof *c->cluster);
  c->stepper = calloc(un, sizeof *c->stepper);
  c->all = malloc(un * sizeof *c->all);
  c->g = calloc(un, sizeof *c->g);
  c->status = calloc(un, sizeof *c->status);
  c->entering = calloc(un, sizeof *c->entering);
  c->held = calloc(un, sizeof *c->held);
  c->moving = malloc(un * sizeof *c->moving);
  if (n > 0)
    c->grain_at = malloc(lbm_field(lb)->ncell * sizeof *c->grain_at);
  c->acc = calloc(2 * ACC * un, sizeof *c->acc);
  c->cover = c->acc ? c->acc + ACC * un : NULL;
  c->sum = calloc(2 * ACC * un, sizeof *c->sum);
  c->reservoir = calloc(ACC * un, sizeof *c->reservoir);
  c->last_force = calloc(3 * un, sizeof *c->last_force);
  c->ringing = calloc(un, sizeof *c->ringing);
  c->changes = malloc(un * sizeof *c->changes);
  for (int k = 0; c->changes && k < n; ++k)
    c->changes[k] = -1; /* no force yet to compare with */
  int rc = c->all && c->g && c->status && c->entering && c->held && c->moving && c->acc && c->sum &&
                   c->reservoir && c->last_force && c->ringing && c->changes && c->slab_x0 &&
                   c->slab_nx && c->role && c->owner && c->cluster && c->stepper &&
                   (n == 0 || c->grain_at)
               ? SALTO_OK
               : err_set(SALTO_ERR_SYSTEM, "out of memory for %d grains", n);
  if (!rc) {
    rc = grain_bed_build(&c->o.world, &c->bed);
    c->o.world.bed = c->bed;
  }
  rc = err_agree(c->d->comm, rc); /* release below broadcasts: all ranks or none */
  if (!rc) {
    memcpy(c->all, g, (size_t)n * sizeof *g);
    qsort(c->all, (size_t)n, sizeof *c->all, by_id);
    /* A waiting grain's state is the one of its first place, so that a
     * checkpoint taken before its release names it by its id. */
    for (int k = 0; k < n; ++k)
      c->g[k] = c->all[k].g;
    release(c);
    rc = update_mask(c, 1, 0);
  }
  if (!rc)
    rc = build_links(c);
  rc = err_agree(c->d->comm, rc);
  if (rc) {
    coupling_free(&c);
    return rc;
  }
  *out = c;
  return SALTO_OK;
}

void coupling_free(coupling_t **c) {
  if (!c || !*c)
    return;
  coupling_t *p = *c;
  free(p->all);
  free(p->g);
  free(p->status);
  free(p->entering);
  free(p->held);
  free(p->moving);
  grain_bed_free(p->bed);
  free(p->slab_x0);
  free(p->slab_nx);
  free(p->role);
  free(p->owner);
  free(p->cluster);
  free(p->stepper);
  grain_history_free(&p->history);
  grain_history_free(&p->one);
  grain_history_free(&p->gathered);
  free(p->acc);
  free(p->sum);
  free(p->reservoir);
  free(p->last_force);
  free(p->ringing);
  free(p->changes);
  free(p->cells);
  free(p->grain_at);
  free(p->fresh);
  free(p->near);
  free(p->near_start);
  free(p->links);
  free(p->log);
  free(p);
  *c = NULL;
}

int coupling_update_steps(const coupling_t *c) { return c->dt; }

const grain_t *coupling_grains(const coupling_t *c, const int **status, int *n) {
  if (status)
    *status = c->status;
  *n = c->n;
  return c->g;
}

int coupling_owns(const coupling_t *c, int k) { return c->role[k] == ROLE_OWNED; }

const coupling_contact_t *coupling_contacts(const coupling_t *c, int *n) {
  *n = c->nlog;
  return c->log;
}

void coupling_clear_contacts(coupling_t *c) { c->nlog = 0; }

/* Per grain: the links' share, the cells' share, the reservoir (root's). */
int coupling_pending(const coupling_t *c, int64_t *total) {
  const size_t n = (size_t)c->n;
  int64_t *mine = malloc(COUPLING_PENDING * (n ? n : 1) * sizeof *mine);
  const int failed = err_agree(c->d->comm, mine ? SALTO_OK : err_set(SALTO_ERR_SYSTEM, "out of "
                                                                      "memory for a checkpoint"));
  if (failed) {
    free(mine);
    return failed;
  }
  for (size_t k = 0; k < n; ++k)
    for (int q = 0; q < ACC; ++q) {
      int64_t *m = &mine[COUPLING_PENDING * k];
      m[q] = c->acc[ACC * k + q];
      m[ACC + q] = c->cover[ACC * k + q];
      m[2 * ACC + q] = c->reservoir[ACC * k + q];
    }
  MPI_Allreduce(mine, total, COUPLING_PENDING * c->n, MPI_INT64_T, MPI_SUM, c->d->comm);
  free(mine);
  return SALTO_OK;
}

int coupling_soft_contacts(const coupling_t *c) {
  return c->o.mech.contact_model != GRAIN_CONTACT_IMPULSE;
}

int coupling_history(coupling_t *c, const grain_history_t **h) {
  int *counts = malloc((size_t)c->size * sizeof *counts);
  int rc = err_agree(c->d->comm, counts ? SALTO_OK : err_set(SALTO_ERR_SYSTEM, "out of memory"));
  unsigned char *all = NULL;
  if (!rc)
    rc = gather_bytes(c, c->history.s, (size_t)c->history.n, sizeof *c->history.s, &all,
                      counts);
  c->gathered.n = 0;
  long total = 0;
  for (int r = 0; !rc && c->rank == 0 && r < c->size; ++r)
    total += counts[r];
  if (!rc)
    rc = springs_append(&c->gathered, (const grain_spring_t *)(void *)all,
                        (int)(total / (long)sizeof(grain_spring_t)));
  springs_sort(&c->gathered);
  free(all);
  free(counts);
  *h = &c->gathered;
  return err_agree(c->d->comm, rc);
}

int coupling_share_grains(coupling_t *c) {
  buffer_bcast(c->g, (size_t)c->n * sizeof *c->g, BUFFER_BCAST_CHUNK, 0, c->d->comm);
  MPI_Bcast(c->status, c->n, MPI_INT, 0, c->d->comm);
  return SALTO_OK;
}

void coupling_load(const coupling_t *c, int *owned, long *integrated, long *clusters) {
  *owned = 0;
  for (int k = 0; k < c->n; ++k)
    *owned += owned_moving(c, k);
  *integrated = c->integrated;
  *clusters = c->clusters;
}

double coupling_work_seconds(const coupling_t *c) { return c->work_seconds; }

/* The index of the grain of that id moving now, or -1. */
static int moving_of(const coupling_t *c, long id) {
  for (int k = 0; k < c->n; ++k)
    if (c->g[k].id == id)
      return c->status[k] == GRAIN_MOVING ? k : -1;
  return -1;
}

const char *coupling_spring_wrong(const coupling_t *c, const grain_spring_t *s) {
  const grain_world_t *w = &c->o.world;
  for (int a = 0; a < 3; ++a)
    if (!isfinite(s->xi[a]))
      return "its stretch is not finite";
  if (moving_of(c, s->id) < 0)
    return "its grain is not a moving one";
  switch (s->kind) {
  case GRAIN_PARTNER_GRAIN:
    return s->partner != s->id && moving_of(c, s->partner) >= 0 ? NULL
                                                                : "its partner is no other moving grain";
  case GRAIN_PARTNER_SPHERE:
    return s->partner >= 0 && s->partner < w->nspheres ? NULL : "its partner is no sphere of the bed";
  case GRAIN_PARTNER_WALL:
    return s->partner == 0 && w->pipe_radius > 0 ? NULL : "its partner is no pipe wall";
  case GRAIN_PARTNER_SIDE:
    return s->partner >= 0 && s->partner < 6 && w->closed[s->partner / 2][s->partner % 2]
               ? NULL
               : "its partner is no closed side of the box";
  default:
    return "its partner's kind is none of grain, sphere, wall, side";
  }
}

/* Every rank reads the same springs: each keeps those of the grains it owns. */
int coupling_restore_history(coupling_t *c, const grain_spring_t *s, int n) {
  c->history.n = 0;
  for (int q = 0; q < n; ++q) {
    const int k = index_of(c, s[q].id);
    if (k >= 0 && c->role[k] == ROLE_OWNED)
      CHECK(springs_append(&c->history, &s[q], 1));
  }
  return SALTO_OK;
}

int coupling_restore(coupling_t *c, const grain_t *g, const int *status, const int64_t *pending,
                     long step) {
  memcpy(c->g, g, (size_t)c->n * sizeof *g);
  memcpy(c->status, status, (size_t)c->n * sizeof *status);
  for (int k = 0; k < c->n; ++k) {
    c->role[k] = ROLE_NONE;
    if (c->status[k] != GRAIN_WAITING)
      claim(c, k);
  }
  c->history.n = 0;
  for (int k = 0; k < c->n; ++k)
    for (int q = 0; q < ACC; ++q) {
      const int64_t *p = &pending[COUPLING_PENDING * k];
      c->acc[ACC * k + q] = c->rank == 0 ? p[q] : 0;
      c->cover[ACC * k + q] = c->rank == 0 ? p[ACC + q] : 0;
      c->reservoir[ACC * k + q] = c->rank == 0 ? p[2 * ACC + q] : 0;
    }
  c->step = step;
  field_t *fd = lbm_field(c->lb);
  for (size_t q = 0; q < c->ncells; ++q)
    fd->solid[c->cells[q]] = CELL_FLUID;
  c->ncells = 0;
  CHECK(update_mask(c, 1, 0));
  return build_links(c);
}
