/* grain: leap-frog motion of the grains and their impulsive contacts.
 *
 * The step (grain.h gives the time levels) works on a copy of the grains, so a
 * failure leaves them untouched:
 *
 * Kick and drift. v(t+dt/2) = v(t-dt/2) + a(t) dt, x(t+dt) = x(t) + v(t+dt/2) dt
 * (leap-frog, Allen and Tildesley 1987, sec. 3.2), with a = f/m + (1 -
 * rho_f/rho) g + (rho_f/rho) g_f: the net body force (rho - rho_f) V g of gravity
 * and buoyancy, and the force rho_f V g_f of a mean pressure gradient that the
 * fluid's body acceleration g_f stands for.
 * Likewise w(t+dt/2) = w(t-dt/2) + T(t)/I dt. Exact for a constant force.
 *
 * Contacts. Over the drift each grain moves on a straight line. A pair is in
 * contact in the step when that motion brings the centres to the sum of the
 * radii (the pipe: the centre to R - r from the axis) at some s in [0, dt):
 * the time of impact s is the first root of the quadratic |d0 + u s| = R
 * (so a fast grain cannot pass through a sphere between two positions). The
 * normal n is taken at s, from the partner into the grain.
 *
 * Impulse (the paper's Eq. 9: the change of momentum is the impulse J; the
 * hard-sphere model of Crowe, Sommerfeld and Tsuji 1998 and Lukerchenko et
 * al. 2009, external forces neglected during the impact). With the
 * relative velocity of the contact points
 *     g_c = (v_a - v_b) - (r_a w_a + r_b w_b) x n,   g_n = g_c . n,
 *     g_t = g_c - g_n n,
 * the effective masses m_n = 1/(1/m_a + 1/m_b) and
 * m_t = 1/(1/m_a + 1/m_b + r_a^2/I_a + r_b^2/I_b) (= 2/7 m_n for solid
 * spheres, I = 2/5 m r^2), and an approaching contact (g_n < 0):
 *     J_n = -(1 + e) m_n g_n                               (normal)
 *     J_t = -m_t g_t              if m_t |g_t| <= mu J_n   (sticking: g_t -> 0)
 *     J_t = -mu J_n g_t / |g_t|   otherwise                (sliding, Coulomb)
 * The sliding test is |g_t| > (7/2)(1 + e) mu |g_n| for spheres. Grain a gets
 * J, dv = J/m_a, dw = (-r_a n) x J / I_a (the contact point is x_a - r_a n);
 * grain b gets -J at x_b + r_b n. A fixed sphere, the wall or a side has infinite mass
 * (1/m = 1/I = 0). For a lone contact this is the formula above, exactly; the
 * contacts of a step are solved together by projected Gauss-Seidel on the
 * accumulated impulses (Moreau 1988; Jean 1999): each contact in turn gets the
 * increment that brings its normal velocity to the target -e g_n(before),
 * with the accumulated normal impulse kept >= 0 and the friction inside the
 * cone |J_t| <= mu J_n, sweeping until nothing changes. One contact converges
 * in one sweep (the normal and tangential impulses do not couple for spheres).
 *
 * Restitution in water. A grain that pushes the fluid out of the gap loses
 * energy to it; the rebound falls with the Stokes number of the approach,
 * St = m_n |g_n| / (6 pi mu a_eff^2), as e = e_dry exp(-St_e / St) with
 * St_e = 35 (Legendre et al. 2006; Gondret et al. 2002 measured no rebound
 * below St of about 10). With restitution_model = stokes the target of an
 * approaching contact is -e(St) g_n.
 *
 * Lubrication. The lattice resolves the film under a grain down to a cell or
 * so; below it the force of the film, 6 pi mu a^2 v_n / h for h << a, is
 * missed. The correction of Nguyen and Ladd 2002 (also Brandle de Motta et
 * al. 2013) adds the difference, F = -6 pi mu a_eff^2 (1/h - 1/h_c) v_n, for
 * gaps h < h_c, with h held at h_min or above (the roughness: the force would
 * otherwise stop the grain before it touches). It is stiff (k dt / m grows
 * as 1/h), so the step takes it implicitly on the relative normal velocity
 * after the kick: g_n' = g_n / (1 + k dt / m_n), the impulse m_n (g_n' - g_n)
 * along n, equal and opposite on the two bodies. Pairs in the order of the
 * contacts, each from the velocities the previous ones left.
 *
 * Resting contact. A grain lying on the bed gains v = a dt towards it in every
 * kick; bouncing that back with e > 0 would make it jitter at the scale a dt^2
 * and creep. A contact whose approach speed is below twice the speed the
 * step's forces give its bodies, -g_n < 2 (|a_a| + |a_b|) dt, is therefore
 * resting: inelastic (target normal velocity 0) with the same friction, so
 * the impulse cancels the kick exactly and the grain keeps v = 0. A real bounce
 * that slow would rise at most 2 |a| dt^2 and be back within four steps: the
 * time step cannot resolve it. (Guendelman, Bridson and Fedkiw 2003 likewise
 * treat resting contacts, as opposed to collisions, as inelastic.)
 *
 * Positions. After the impulses a grain has moved on with the old velocity
 * for the time dt - s since the impact; it is moved by dv (dt - s), the path
 * the new velocity would have made (exact for a plane and one contact: a grain
 * in resting contact, s = 0, ends at x(t) + v' dt). What overlap remains
 * (curved surfaces, several contacts) is projected out along the normal of the
 * final positions: against a fixed sphere or the wall the grain moves by the
 * whole overlap, between two grains each takes the share of the other's mass,
 * so that their centre of mass does not move. Sweeps repeat until no overlap
 * is left (bounded; fixed obstacles come after grains within each sweep).
 *
 * Order. Everything runs over the grains sorted by id, and for each grain its
 * partners by kind (grains of larger id, fixed spheres by index, the wall,
 * the closed sides of the box by axis, lower first):
 * the floating-point sums do not depend on the order of the array. */
#include "grain.h"

#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"

enum {
  PGS_MAX_SWEEPS = 10000,  /* of the impulse solve */
  GUARD_MAX_SWEEPS = 64   /* of the overlap projection */
};
/* The impulse solve stops when no sweep changes an accumulated impulse by
 * more than this fraction of the largest one (round-off is some 1e-16). */
static const double PGS_TOL = 1e-14;
/* An overlap below this fraction of the sum of the radii is round-off, left alone. */
static const double GUARD_TOL = 4.0 * DBL_EPSILON;
/* Resting when the approach is slower than this many times the step's kick. */
static const double REST_FACTOR = 2.0;

/* ---- small vector helpers ---- */

static double dot3(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(const double a[3], const double b[3], double out[3]) {
  const double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                       a[0] * b[1] - a[1] * b[0]};
  memcpy(out, c, sizeof c);
}

/* y += s x */
static void axpy3(double s, const double x[3], double y[3]) {
  for (int k = 0; k < 3; ++k)
    y[k] += s * x[k];
}

/* ---- public utilities ---- */

double grain_mass(const grain_t *g) {
  return g->density * 4.0 / 3.0 * M_PI * g->radius * g->radius * g->radius;
}

double grain_inertia(const grain_t *g) { return 0.4 * grain_mass(g) * g->radius * g->radius; }

/* Acceleration of the net body force (rho - rho_f) V g + rho_f V g_f on mass rho V. */
static void body_acceleration(const grain_t *g, const grain_params_t *p, double a[3]) {
  const double s = (g->density - p->fluid_density) / g->density;
  const double f = p->fluid_density / g->density;
  for (int k = 0; k < 3; ++k)
    a[k] = s * p->gravity[k] + f * p->fluid_acceleration[k];
}

double grain_energy(const grain_t *g, int n, const grain_params_t *p) {
  double e = 0.0;
  for (int i = 0; i < n; ++i) {
    const double m = grain_mass(&g[i]);
    double a[3];
    body_acceleration(&g[i], p, a);
    e += 0.5 * m * dot3(g[i].v, g[i].v) + 0.5 * grain_inertia(&g[i]) * dot3(g[i].w, g[i].w);
    e -= m * dot3(a, g[i].x); /* potential of the net body force m a */
  }
  return e;
}

void grain_start(grain_t *g, int n, const grain_params_t *p, double dt) {
  for (int i = 0; i < n; ++i) {
    double a[3];
    body_acceleration(&g[i], p, a);
    const double m = grain_mass(&g[i]), I = grain_inertia(&g[i]);
    for (int k = 0; k < 3; ++k) {
      g[i].v[k] -= 0.5 * dt * (g[i].f[k] / m + a[k]);
      g[i].w[k] -= 0.5 * dt * g[i].t[k] / I;
    }
  }
}

double grain_stokes_number(double m, double a, double vn, double mu) {
  return m * vn / (6.0 * M_PI * mu * a * a);
}

double grain_restitution(const grain_params_t *p, double st) {
  if (p->restitution_model == GRAIN_RESTITUTION_CONSTANT)
    return p->restitution;
  return p->restitution * exp(-p->stokes_scale / st);
}

double grain_lubrication(const grain_params_t *p, double a, double h) {
  if (p->lubrication == GRAIN_LUBRICATION_NONE || h >= p->lubrication_range)
    return 0.0;
  return 6.0 * M_PI * p->viscosity * a * a * (1.0 / fmax(h, p->roughness) -
                                              1.0 / p->lubrication_range);
}

void grain_synchronised(const grain_t *g, const grain_params_t *p, double dt, double v[3],
                        double w[3]) {
  double a[3];
  body_acceleration(g, p, a);
  const double m = grain_mass(g), I = grain_inertia(g);
  for (int k = 0; k < 3; ++k) {
    v[k] = g->v[k] + 0.5 * dt * (g->f[k] / m + a[k]);
    w[k] = g->w[k] + 0.5 * dt * g->t[k] / I;
  }
}

grain_world_t grain_world_from_box(const geometry_box_t *box, const geometry_sphere_t *spheres,
                                   int nspheres) {
  return (grain_world_t){.spheres = spheres, .nspheres = nspheres,
                         .pipe_radius = 0.5 * box->pipe_diameter,
                         .pipe_axis = {0.5 * box->n[1], 0.5 * box->n[2]},
                         .period_x = box->periodic[0] ? (double)box->n[0] : 0.0,
                         .box = {box->n[0], box->n[1], box->n[2]}};
}

void grain_wrap(grain_t *g, int n, const grain_world_t *world) {
  const double L = world->period_x;
  if (L <= 0)
    return;
  for (int i = 0; i < n; ++i) {
    g[i].x[0] -= L * floor(g[i].x[0] / L);
    if (g[i].x[0] >= L) /* floor's round-off just below a multiple of L */
      g[i].x[0] = 0.0;
  }
}

/* ---- the step's working state ---- */

typedef struct {
  double x0[3];            /* x(t) */
  double vk[3], wk[3];     /* after the kick: the drift's velocity, before the contacts */
  double x[3], v[3], w[3]; /* being updated */
  double r, im, iI;        /* radius, 1/m, 1/I */
  double kick;             /* |a| dt of the step */
} body_t;

/* The sides of the box: distance of centre x from side (a, s), along its
 * inward normal (+1 at x_a = 0, -1 at x_a = box[a]). */
static double side_distance(const grain_world_t *world, int a, int s, const double x[3]) {
  return s ? world->box[a] - x[a] : x[a];
}

static double side_normal(int s) { return s ? -1.0 : 1.0; }

typedef struct {
  int a, b;                /* bodies (b < 0: immovable partner) */
  int kind;                /* GRAIN_PARTNER_* */
  long partner;
  double n[3];             /* from b into a, at the time of impact */
  double tau;              /* dt - s: time after the impact */
  double mn, mt;           /* effective masses, normal and tangential */
  double target;           /* normal velocity sought: -e g_n(before), or 0 */
  int resting;
  double jn, jt[3];        /* accumulated impulses on a */
} contact_t;

typedef struct {
  contact_t *c;
  int n, cap;
} contact_list_t;

typedef struct {
  long id;
  int index;
} order_t;

static int order_cmp(const void *pa, const void *pb) {
  const order_t *a = pa, *b = pb;
  return (a->id > b->id) - (a->id < b->id);
}

/* order[k] is the index of the grain with the k-th smallest id. */
static int sort_by_id(const grain_t *g, int n, int *order) {
  order_t *o = malloc((size_t)n * sizeof *o);
  if (!o)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the grain order");
  for (int i = 0; i < n; ++i)
    o[i] = (order_t){g[i].id, i};
  qsort(o, (size_t)n, sizeof *o, order_cmp);
  int rc = SALTO_OK;
  for (int k = 0; k < n; ++k) {
    order[k] = o[k].index;
    if (k > 0 && o[k].id == o[k - 1].id && rc == SALTO_OK)
      rc = err_set(SALTO_ERR_INPUT, "two grains have the id %ld", o[k].id);
  }
  free(o);
  return rc;
}

/* Signed x distance to the nearest periodic image. */
static double image_x(const grain_world_t *world, double d) {
  if (world->period_x > 0)
    d -= world->period_x * round(d / world->period_x);
  return d;
}

/* Unit vector along v; a fixed direction (+z) when v vanishes (coincident centres). */
static void normalise(const double v[3], double n[3]) {
  const double len = sqrt(dot3(v, v));
  if (len > 0)
    for (int k = 0; k < 3; ++k)
      n[k] = v[k] / len;
  else
    n[0] = n[1] = 0.0, n[2] = 1.0;
}

/* Kick (leap-frog half-step velocities) of one grain into its body. */
static void kick(const grain_t *g, const grain_params_t *p, double dt, body_t *b) {
  double a[3];
  body_acceleration(g, p, a);
  b->r = g->radius;
  b->im = 1.0 / grain_mass(g);
  b->iI = 1.0 / grain_inertia(g);
  for (int k = 0; k < 3; ++k) {
    a[k] += g->f[k] * b->im;
    b->x0[k] = g->x[k];
    b->vk[k] = g->v[k] + a[k] * dt;
    b->wk[k] = g->w[k] + g->t[k] * b->iI * dt;
  }
  b->kick = sqrt(dot3(a, a)) * dt;
}

double grain_reach(const grain_t *g, const grain_params_t *p, double dt) {
  body_t b;
  kick(g, p, dt, &b);
  return g->radius + sqrt(dot3(b.vk, b.vk)) * dt;
}

/* The drift with the kicked velocities, which the contacts then start from. */
static void drift(body_t *b, double dt) {
  for (int k = 0; k < 3; ++k)
    b->x[k] = b->x0[k] + b->vk[k] * dt;
  memcpy(b->v, b->vk, sizeof b->v);
  memcpy(b->w, b->wk, sizeof b->w);
}

/* ---- the contact search: a uniform grid of boxes ----
 *
 * Every pass over pairs (lubrication, contacts, overlaps) asks the grid for
 * the partners of one grain whose boxes overlap its own, instead of scanning
 * every grain and bed sphere: O(1) per grain where the direct scan was
 * O(n + nspheres). A box holds everything the pass can reach: a grain's
 * straight path over the step, or its position, inflated by its radius and
 * half the pass's reach; two bodies can interact only if their boxes
 * overlap (the midpoint of the gap lies in both). A grid, not a sorted
 * sweep along one axis: the bed spheres and the grains are all about one
 * size and fill the pipe evenly, where a sweep along x would put every bed
 * sphere of a cross-section beside each grain. The partners come back
 * sorted by object index (grains in id order, then spheres by index), the
 * order of the direct scan, so the results are bitwise those of the scan.
 * Objects: 0..n-1 the grains in id order, n.. the bed spheres. x periodic:
 * the grid spans the period, its cells wrap. The grains' grid is built for
 * each pass; the spheres never move and have a grid of their own, built
 * once for the world (grain_bed_t), so a pass costs what its grains reach
 * and not the whole bed (most clusters are one grain). */
typedef struct {
  double c[3], w[3]; /* centre and half-widths */
} box_t;

typedef struct {
  int nc[3];                /* cells per axis */
  double origin[3], h[3];   /* lower corner and cell size per axis */
  double period;            /* x: the period the cells wrap over; 0: none */
  int nobj;
  const box_t *box;         /* borrowed: the objects' boxes */
  int *start, *item;        /* cell c holds item[start[c] .. start[c + 1]) */
  size_t ncells, nitems_cap;
  int *stamp, stamp_now;    /* an object's last query, to list it once */
} grid_t;

/* Not more cells than a few per object: a sparse scene keeps a small grid. */
enum { GRID_CELLS_PER_OBJECT = 4 };

static void grid_free(grid_t *gr) {
  free(gr->start);
  free(gr->item);
  free(gr->stamp);
  *gr = (grid_t){0};
}

/* The cells of box b along axis a: first, count (count == nc: all of them). */
static void grid_span(const grid_t *gr, const box_t *b, int a, int *first, int *count) {
  const double lo = (b->c[a] - b->w[a] - gr->origin[a]) / gr->h[a];
  const double hi = (b->c[a] + b->w[a] - gr->origin[a]) / gr->h[a];
  if (a == 0 && gr->period > 0) {
    const double span = floor(hi) - floor(lo) + 1.0;
    if (span >= gr->nc[0]) {
      *first = 0, *count = gr->nc[0];
      return;
    }
    const double f = floor(lo) - gr->nc[0] * floor(floor(lo) / gr->nc[0]);
    *first = (int)f, *count = (int)span;
    return;
  }
  const int i0 = (int)fmax(0.0, fmin(floor(lo), gr->nc[a] - 1.0));
  const int i1 = (int)fmax(0.0, fmin(floor(hi), gr->nc[a] - 1.0));
  *first = i0, *count = i1 - i0 + 1;
}

/* Calls visit(gr, cell, k, ctx) for each cell of box b once. */
typedef void (*grid_visit_fn)(const grid_t *gr, size_t cell, int k, void *ctx);

static void grid_cells_of(const grid_t *gr, const box_t *b, int k, grid_visit_fn visit,
                          void *ctx) {
  int first[3], count[3];
  for (int a = 0; a < 3; ++a)
    grid_span(gr, b, a, &first[a], &count[a]);
  for (int i = 0; i < count[0]; ++i)
    for (int j = 0; j < count[1]; ++j)
      for (int l = 0; l < count[2]; ++l) {
        const size_t ix = (size_t)((first[0] + i) % gr->nc[0]);
        visit(gr, (ix * (size_t)gr->nc[1] + (size_t)(first[1] + j)) * (size_t)gr->nc[2] +
                      (size_t)(first[2] + l), k, ctx);
      }
}

/* The same for each cell of object k's box. */
static void grid_cells(const grid_t *gr, int k, grid_visit_fn visit, void *ctx) {
  grid_cells_of(gr, &gr->box[k], k, visit, ctx);
}

static void visit_count(const grid_t *gr, size_t cell, int k, void *ctx) {
  (void)k, (void)ctx;
  gr->start[cell + 1]++;
}

static void visit_fill(const grid_t *gr, size_t cell, int k, void *ctx) {
  int *next = ctx;
  gr->item[next[cell]++] = k;
}

/* The grid of nobj boxes (borrowed until the next build), cells about size
 * wide (the largest body with its reach: a long path spans several cells). */
static int grid_build(grid_t *gr, const box_t *box, int nobj, double size,
                      const grain_world_t *world) {
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a)
    lo[a] = INFINITY, hi[a] = -INFINITY;
  for (int k = 0; k < nobj; ++k)
    for (int a = 0; a < 3; ++a) {
      lo[a] = fmin(lo[a], box[k].c[a] - box[k].w[a]);
      hi[a] = fmax(hi[a], box[k].c[a] + box[k].w[a]);
    }
  gr->period = world->period_x;
  if (gr->period > 0)
    lo[0] = 0.0, hi[0] = gr->period;
  double h = size > 0 ? size : 1.0;
  for (;;) {
    double cells = 1.0;
    for (int a = 0; a < 3; ++a)
      cells *= fmax(1.0, floor((hi[a] - lo[a]) / h));
    if (cells <= (double)GRID_CELLS_PER_OBJECT * nobj + 64.0)
      break;
    h *= 2.0;
  }
  gr->ncells = 1;
  for (int a = 0; a < 3; ++a) {
    gr->nc[a] = (int)fmax(1.0, floor((hi[a] - lo[a]) / h));
    gr->origin[a] = lo[a];
    gr->h[a] = hi[a] > lo[a] ? (hi[a] - lo[a]) / gr->nc[a] : 1.0;
    gr->ncells *= (size_t)gr->nc[a];
  }
  gr->box = box;
  free(gr->start);
  gr->start = calloc(gr->ncells + 1, sizeof *gr->start);
  if (gr->nobj < nobj) {
    free(gr->stamp);
    gr->stamp = calloc((size_t)nobj, sizeof *gr->stamp);
    gr->stamp_now = 0;
  }
  gr->nobj = nobj;
  if (!gr->start || !gr->stamp)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the contact grid");
  for (int k = 0; k < nobj; ++k)
    grid_cells(gr, k, visit_count, NULL);
  for (size_t c = 0; c < gr->ncells; ++c)
    gr->start[c + 1] += gr->start[c];
  const size_t nitems = (size_t)gr->start[gr->ncells];
  if (nitems > gr->nitems_cap) {
    free(gr->item);
    gr->item = malloc(nitems * sizeof *gr->item);
    gr->nitems_cap = nitems;
    if (!gr->item)
      return err_set(SALTO_ERR_SYSTEM, "out of memory for the contact grid");
  }
  int *next = malloc(gr->ncells * sizeof *next); // NOLINT(clang-analyzer-optin.portability.UnixAPI): ncells >= 1: every nc[a] is >= 1
  if (!next)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the contact grid");
  memcpy(next, gr->start, gr->ncells * sizeof *next);
  for (int k = 0; k < nobj; ++k) /* in index order: each cell's list is sorted */
    grid_cells(gr, k, visit_fill, next);
  free(next);
  return SALTO_OK;
}

static int boxes_overlap(const grid_t *gr, const box_t *a, const box_t *b) {
  for (int k = 0; k < 3; ++k) {
    double d = a->c[k] - b->c[k];
    if (k == 0 && gr->period > 0)
      d -= gr->period * round(d / gr->period);
    if (fabs(d) > a->w[k] + b->w[k])
      return 0;
  }
  return 1;
}

/* A query's partners: cand[0 .. n), sorted. */
typedef struct {
  int *cand, n;
} cand_list_t;

static void visit_query(const grid_t *gr, size_t cell, int k, void *ctx) {
  cand_list_t *out = ctx;
  for (int q = gr->start[cell]; q < gr->start[cell + 1]; ++q) {
    const int j = gr->item[q];
    if (j > k && gr->stamp[j] != gr->stamp_now && boxes_overlap(gr, &gr->box[k], &gr->box[j])) {
      gr->stamp[j] = gr->stamp_now;
      out->cand[out->n++] = j;
    }
  }
}

static int int_cmp(const void *pa, const void *pb) {
  const int a = *(const int *)pa, b = *(const int *)pb;
  return (a > b) - (a < b);
}

/* The objects after k whose boxes overlap k's, sorted, in out (emptied). */
static void grid_query(grid_t *gr, int k, cand_list_t *out) {
  out->n = 0;
  if (++gr->stamp_now == INT_MAX) { /* wrapped: start the stamps afresh */
    memset(gr->stamp, 0, (size_t)gr->nobj * sizeof *gr->stamp);
    gr->stamp_now = 1;
  }
  grid_cells(gr, k, visit_query, out);
  qsort(out->cand, (size_t)out->n, sizeof *out->cand, int_cmp);
}

/* A box from x over the straight path x + u t, t in [0, dt], widened by w. */
static void path_box(box_t *b, const double x[3], const double u[3], double dt, double w) {
  for (int k = 0; k < 3; ++k) {
    b->c[k] = x[k] + 0.5 * dt * u[k];
    b->w[k] = 0.5 * dt * fabs(u[k]) + w;
  }
}

/* A box around x, w wide each side. */
static void ball_box(box_t *b, const double x[3], double w) {
  for (int k = 0; k < 3; ++k)
    b->c[k] = x[k], b->w[k] = w;
}

/* The bed's grid lists each sphere once, in the cell of its centre (a box of
 * no width), so a query needs no stamps and leaves the shared grid as it
 * was; it looks in the cells of its box widened by the largest radius. */
struct grain_bed_s {
  box_t *centre;
  grid_t grid;
  double rmax;
};

int grain_bed_build(const grain_world_t *world, grain_bed_t **out) {
  *out = NULL;
  grain_bed_t *bed = calloc(1, sizeof *bed);
  if (!bed)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the bed's grid");
  for (int s = 0; s < world->nspheres; ++s)
    bed->rmax = fmax(bed->rmax, world->spheres[s].r);
  int rc = SALTO_OK;
  if (world->nspheres > 0) {
    bed->centre = malloc((size_t)world->nspheres * sizeof *bed->centre);
    if (!bed->centre)
      rc = err_set(SALTO_ERR_SYSTEM, "out of memory for the bed's grid");
    for (int s = 0; s < world->nspheres && !rc; ++s)
      ball_box(&bed->centre[s], world->spheres[s].c, 0.0);
    if (!rc)
      rc = grid_build(&bed->grid, bed->centre, world->nspheres, 2.0 * bed->rmax, world);
  }
  if (rc) {
    grain_bed_free(bed);
    return rc;
  }
  *out = bed;
  return SALTO_OK;
}

void grain_bed_free(grain_bed_t *bed) {
  if (!bed)
    return;
  grid_free(&bed->grid);
  free(bed->centre);
  free(bed);
}

/* What a bed query compares each sphere with: the box of the pass (query),
 * the spheres' widening and the partners so far. */
typedef struct {
  const box_t *query;
  const grain_world_t *world;
  double reach, margin;
  int n;
  cand_list_t *out;
} bed_visit_t;

static void visit_bed(const grid_t *gr, size_t cell, int k, void *ctx) {
  (void)k;
  const bed_visit_t *v = ctx;
  for (int q = gr->start[cell]; q < gr->start[cell + 1]; ++q) {
    const int s = gr->item[q];
    const geometry_sphere_t *sp = &v->world->spheres[s];
    box_t b;
    ball_box(&b, sp->c, sp->r + 0.5 * v->reach + v->margin);
    if (boxes_overlap(gr, v->query, &b))
      v->out->cand[v->out->n++] = v->n + s;
  }
}

/* Appends the spheres whose boxes (radius, half the reach and the margin
 * wide) overlap box b, as n + index, sorted. The cells looked in are those
 * of b widened by the largest radius, half the reach and twice the margin:
 * the second margin keeps a sphere at the edge of its cell from being
 * missed by round-off in the cell's index. */
static void bed_query(const grain_bed_t *bed, const grain_world_t *world, const box_t *b,
                      double reach, double margin, int n, cand_list_t *out) {
  if (world->nspheres == 0)
    return;
  box_t wide = *b;
  for (int a = 0; a < 3; ++a)
    wide.w[a] += bed->rmax + 0.5 * reach + 2.0 * margin;
  const int first = out->n;
  bed_visit_t v = {.query = b, .world = world, .reach = reach, .margin = margin, .n = n,
                   .out = out};
  grid_cells_of(&bed->grid, &wide, -1, visit_bed, &v);
  qsort(out->cand + first, (size_t)(out->n - first), sizeof *out->cand, int_cmp);
}

/* What the passes share: the boxes of the grains (in id order), the grid
 * over them, the bed's grid and the last query's partners. */
typedef struct {
  box_t *box;
  grid_t grid;
  const grain_bed_t *bed;
  double reach; /* the pass's: the spheres' boxes are widened by half of it */
  double size;  /* the largest body's diameter */
  double margin; /* boxes are this much wider, so round-off cannot drop a pair */
  cand_list_t cand; /* grains j < n, then spheres n + index, as the grid had them */
} search_t;

/* The partners after grain i (grains, then spheres) in sr->cand. */
static void search_query(search_t *sr, int i, int n, const grain_world_t *world) {
  grid_query(&sr->grid, i, &sr->cand);
  bed_query(sr->bed, world, &sr->box[i], sr->reach, sr->margin, n, &sr->cand);
}

/* The grains' grid for a pass of this reach (the spheres' boxes widened by
 * half of it). */
static int search_build(search_t *sr, int n, const grain_world_t *world, double reach) {
  sr->reach = reach;
  return grid_build(&sr->grid, sr->box, n, sr->size + reach, world);
}

/* ---- lubrication (after the kick, on the velocities the drift uses) ---- */

/* The implicit impulse of coefficient k on the normal velocity of a and its
 * partner b (b < 0: immovable), n from b into a. */
static void lubricate_pair(body_t *bd, int a, int b, const double n[3], double k, double dt) {
  if (k <= 0)
    return;
  const double imb = b >= 0 ? bd[b].im : 0.0, mn = 1.0 / (bd[a].im + imb);
  double gn = dot3(bd[a].vk, n);
  if (b >= 0)
    gn -= dot3(bd[b].vk, n);
  const double j = -k * dt * gn / (1.0 + k * dt / mn); /* = m_n (g_n' - g_n) */
  axpy3(j * bd[a].im, n, bd[a].vk);
  if (b >= 0)
    axpy3(-j * imb, n, bd[b].vk);
}

/* Gap and normal (from the partner) at x(t) of a and a sphere of radius rb at
 * centre cb; returns the gap. */
static double sphere_gap(const grain_world_t *world, const body_t *A, const double cb[3],
                         double rb, double n[3]) {
  double d[3];
  for (int k = 0; k < 3; ++k)
    d[k] = A->x0[k] - cb[k];
  d[0] = image_x(world, d[0]);
  normalise(d, n);
  return sqrt(dot3(d, d)) - A->r - rb;
}

/* The grains and spheres of the last query, in its order. */
static void lubricate_grain(body_t *bd, int a, const int *order, int n, const cand_list_t *cl,
                            const grain_world_t *world, const grain_params_t *p, double dt) {
  body_t *A = &bd[a];
  double nv[3];
  for (int q = 0; q < cl->n; ++q) {
    const int j = cl->cand[q];
    if (j < n) {
      const body_t *B = &bd[order[j]];
      const double h = sphere_gap(world, A, B->x0, B->r, nv);
      lubricate_pair(bd, a, order[j], nv, grain_lubrication(p, A->r * B->r / (A->r + B->r), h),
                     dt);
    } else {
      const geometry_sphere_t *sp = &world->spheres[j - n];
      const double h = sphere_gap(world, A, sp->c, sp->r, nv);
      lubricate_pair(bd, a, -1, nv, grain_lubrication(p, A->r * sp->r / (A->r + sp->r), h), dt);
    }
  }
  if (world->pipe_radius > 0) {
    const double py = A->x0[1] - world->pipe_axis[0], pz = A->x0[2] - world->pipe_axis[1];
    const double inward[3] = {0.0, -py, -pz};
    normalise(inward, nv);
    const double h = world->pipe_radius - A->r - hypot(py, pz);
    lubricate_pair(bd, a, -1, nv, grain_lubrication(p, A->r, h), dt);
  }
  for (int ax = 0; ax < 3; ++ax)
    for (int s = 0; s < 2; ++s)
      if (world->closed[ax][s]) {
        double side[3] = {0.0, 0.0, 0.0};
        side[ax] = side_normal(s);
        const double h = side_distance(world, ax, s, A->x0) - A->r;
        lubricate_pair(bd, a, -1, side, grain_lubrication(p, A->r, h), dt);
      }
}

/* Every pair within the range, in the order of the contacts: the boxes are
 * the positions x(t) widened by the radius and half the range. */
static int lubricate(body_t *bd, const int *order, int n, search_t *sr,
                     const grain_world_t *world, const grain_params_t *p, double dt) {
  const double reach = p->lubrication_range;
  for (int i = 0; i < n; ++i) {
    const body_t *A = &bd[order[i]];
    ball_box(&sr->box[i], A->x0, A->r + 0.5 * reach + sr->margin); // NOLINT(clang-analyzer-core.UndefinedBinaryOperatorResult): order is a permutation of the kicked bd
  }
  CHECK(search_build(sr, n, world, reach));
  for (int i = 0; i < n; ++i) {
    search_query(sr, i, n, world);
    lubricate_grain(bd, order[i], order, n, &sr->cand, world, p, dt);
  }
  return SALTO_OK;
}

/* Touching: a pair apart by less than TOUCH of its contact distance is in
 * contact from the start of the step (s = 0), closing or not. The drift
 * moves bodies that fall together in step (a grain on two others: all three
 * get the same kick), so it sees no approach between them, and the
 * impulses that then stop the lower ones let the upper one fall into them:
 * left to the overlap projection, which moves positions and no velocity, the
 * pile crept apart. And a pair a round-off gap apart that closes at a
 * round-off speed would be hit late in the step (s of order dt), its path
 * corrected for only dt - s of the load it carries. As a contact at s = 0
 * the pair gets the impulse that keeps it from closing over the whole step,
 * and none if it opens (J_n >= 0). TOUCH is far above the positions'
 * round-off (1e-16 of the coordinates) and holds a pair at most that far
 * apart: 3 pm for the paper's 6 mm grain. */
static const double TOUCH = 1e-9;

/* Time of impact of two spheres with relative position d0 and velocity u at
 * the sum of the radii R: 1 and *s in [0, dt) if they touch in the step
 * (s = 0 if touching). The root is written without cancellation
 * (c / (-b + sqrt(b^2 - a c))). */
static int impact_outside(const double d0[3], const double u[3], double R, double dt, double *s) {
  const double c = dot3(d0, d0) - R * R;
  if (c <= 2.0 * TOUCH * R * R) { /* (R (1 + TOUCH))^2 - R^2 */
    *s = 0.0;
    return 1;
  }
  const double a = dot3(u, u), b = dot3(d0, u);
  if (a == 0 || b >= 0)
    return 0;
  const double disc = b * b - a * c;
  if (disc < 0)
    return 0;
  *s = c / (sqrt(disc) - b);
  return *s < dt;
}

/* Time of impact of a centre at p0 (y, z from the axis) moving with u inside a
 * circle of radius Rw: 1 and *s in [0, dt) if it reaches the circle in the
 * step (s = 0 if touching). */
static int impact_inside(const double p0[2], const double u[2], double Rw, double dt, double *s) {
  const double c = p0[0] * p0[0] + p0[1] * p0[1] - Rw * Rw;
  if (c >= -2.0 * TOUCH * Rw * Rw) {
    *s = 0.0;
    return 1;
  }
  const double a = u[0] * u[0] + u[1] * u[1], b = p0[0] * u[0] + p0[1] * u[1];
  if (a == 0)
    return 0;
  const double q = sqrt(b * b - a * c); /* > |b|, since c < 0 */
  *s = b > 0 ? -c / (b + q) : (q - b) / a;
  return *s < dt;
}

static int contact_push(contact_list_t *l, const contact_t *c) {
  if (l->n == l->cap) {
    const int cap = l->cap ? 2 * l->cap : 16;
    contact_t *p = realloc(l->c, (size_t)cap * sizeof *p);
    if (!p)
      return err_set(SALTO_ERR_SYSTEM, "out of memory for the grain contacts");
    l->c = p, l->cap = cap;
  }
  l->c[l->n++] = *c;
  return SALTO_OK;
}

/* Fills what a contact needs once its bodies, normal and impact time are set;
 * a: the effective radius (the Stokes number's). */
static void contact_setup(const body_t *bd, const grain_params_t *p, double dt, double s,
                          double a, contact_t *c) {
  const body_t *A = &bd[c->a], *B = c->b >= 0 ? &bd[c->b] : NULL;
  const double imb = B ? B->im : 0.0, rb2iI = B ? B->r * B->r * B->iI : 0.0;
  c->tau = dt - s;
  c->mn = 1.0 / (A->im + imb);
  c->mt = 1.0 / (A->im + imb + A->r * A->r * A->iI + rb2iI);
  double u[3];
  for (int k = 0; k < 3; ++k)
    u[k] = A->vk[k] - (B ? B->vk[k] : 0.0);
  const double gn = dot3(u, c->n); /* rotation has no normal component */
  const double rest = REST_FACTOR * (A->kick + (B ? B->kick : 0.0));
  c->resting = -gn < rest;
  const double e = c->resting || gn >= 0
                       ? 0.0
                       : grain_restitution(p, grain_stokes_number(c->mn, a, -gn, p->viscosity));
  c->target = -e * gn;
  c->jn = 0.0;
  c->jt[0] = c->jt[1] = c->jt[2] = 0.0;
}

static int detect_grain(const body_t *bd, int a, int b, long idb, const grain_world_t *world,
                        const grain_params_t *p, double dt, contact_list_t *l) {
  double d0[3], u[3], s;
  for (int k = 0; k < 3; ++k) {
    d0[k] = bd[a].x0[k] - bd[b].x0[k];
    u[k] = bd[a].vk[k] - bd[b].vk[k];
  }
  d0[0] = image_x(world, d0[0]);
  if (!impact_outside(d0, u, bd[a].r + bd[b].r + world->gap, dt, &s))
    return SALTO_OK;
  contact_t c = {.a = a, .b = b, .kind = GRAIN_PARTNER_GRAIN, .partner = idb};
  double d[3] = {d0[0], d0[1], d0[2]};
  axpy3(s, u, d);
  normalise(d, c.n);
  contact_setup(bd, p, dt, s, bd[a].r * bd[b].r / (bd[a].r + bd[b].r), &c);
  return contact_push(l, &c);
}

static int detect_sphere(const body_t *bd, int a, int i, const grain_world_t *world,
                         const grain_params_t *p, double dt, contact_list_t *l) {
  const geometry_sphere_t *sp = &world->spheres[i];
  double d0[3], s;
  for (int k = 0; k < 3; ++k)
    d0[k] = bd[a].x0[k] - sp->c[k];
  d0[0] = image_x(world, d0[0]);
  if (!impact_outside(d0, bd[a].vk, bd[a].r + sp->r + world->gap, dt, &s))
    return SALTO_OK;
  contact_t c = {.a = a, .b = -1, .kind = GRAIN_PARTNER_SPHERE, .partner = i};
  double d[3] = {d0[0], d0[1], d0[2]};
  axpy3(s, bd[a].vk, d);
  normalise(d, c.n);
  contact_setup(bd, p, dt, s, bd[a].r * sp->r / (bd[a].r + sp->r), &c);
  return contact_push(l, &c);
}

static int detect_wall(const body_t *bd, int a, const grain_world_t *world, const grain_params_t *p,
                       double dt, contact_list_t *l) {
  const double Rw = world->pipe_radius - bd[a].r - world->gap;
  if (world->pipe_radius <= 0 || Rw <= 0)
    return SALTO_OK;
  const double p0[2] = {bd[a].x0[1] - world->pipe_axis[0], bd[a].x0[2] - world->pipe_axis[1]};
  const double u[2] = {bd[a].vk[1], bd[a].vk[2]};
  double s;
  if (!impact_inside(p0, u, Rw, dt, &s))
    return SALTO_OK;
  contact_t c = {.a = a, .b = -1, .kind = GRAIN_PARTNER_WALL, .partner = 0};
  const double inward[3] = {0.0, -(p0[0] + u[0] * s), -(p0[1] + u[1] * s)};
  normalise(inward, c.n);
  contact_setup(bd, p, dt, s, bd[a].r, &c);
  return contact_push(l, &c);
}

/* The closed sides of the box: planes, reached at s = (d0 - R) / (-u). */
static int detect_sides(const body_t *bd, int a, const grain_world_t *world,
                        const grain_params_t *p, double dt, contact_list_t *l) {
  const double R = bd[a].r + world->gap;
  for (int ax = 0; ax < 3; ++ax)
    for (int side = 0; side < 2; ++side) {
      if (!world->closed[ax][side])
        continue;
      const double d0 = side_distance(world, ax, side, bd[a].x0);
      const double u = side_normal(side) * bd[a].vk[ax]; /* the rate d grows */
      double s = 0.0; /* touching (impact_outside) */
      if (d0 > R * (1.0 + TOUCH) && (u >= 0 || (s = (d0 - R) / -u) >= dt))
        continue;
      contact_t c = {.a = a, .b = -1, .kind = GRAIN_PARTNER_SIDE, .partner = 2 * ax + side};
      c.n[ax] = side_normal(side);
      contact_setup(bd, p, dt, s, bd[a].r, &c);
      CHECK(contact_push(l, &c));
    }
  return SALTO_OK;
}

/* Every contact of the step, in the order of grain id, partner kind, partner
 * index: the boxes are the paths of the drift widened by the radius and half
 * the contact gap. */
static int detect_contacts(const body_t *bd, const grain_t *g, const int *order, int n,
                           search_t *sr, const grain_world_t *world, const grain_params_t *p,
                           double dt, contact_list_t *l) {
  for (int i = 0; i < n; ++i) {
    const body_t *A = &bd[order[i]];
    path_box(&sr->box[i], A->x0, A->vk, dt, A->r + 0.5 * world->gap + sr->margin); // NOLINT(clang-analyzer-core.UndefinedBinaryOperatorResult): order is a permutation of the kicked bd
  }
  CHECK(search_build(sr, n, world, world->gap));
  for (int i = 0; i < n; ++i) {
    const int a = order[i];
    search_query(sr, i, n, world);
    for (int q = 0; q < sr->cand.n; ++q) {
      const int j = sr->cand.cand[q];
      if (j < n)
        CHECK(detect_grain(bd, a, order[j], g[order[j]].id, world, p, dt, l));
      else
        CHECK(detect_sphere(bd, a, j - n, world, p, dt, l));
    }
    CHECK(detect_wall(bd, a, world, p, dt, l));
    CHECK(detect_sides(bd, a, world, p, dt, l));
  }
  return SALTO_OK;
}

/* g_c: relative velocity of the contact points, a's minus b's. */
static void contact_velocity(const body_t *bd, const contact_t *c, double gc[3]) {
  const body_t *A = &bd[c->a];
  double rw[3];
  for (int k = 0; k < 3; ++k) {
    gc[k] = A->v[k];
    rw[k] = A->r * A->w[k];
  }
  if (c->b >= 0) {
    const body_t *B = &bd[c->b];
    for (int k = 0; k < 3; ++k) {
      gc[k] -= B->v[k];
      rw[k] += B->r * B->w[k];
    }
  }
  double rwn[3];
  cross3(rw, c->n, rwn);
  axpy3(-1.0, rwn, gc);
}

/* J on a at x_a - r_a n, -J on b at x_b + r_b n: both turn by -r/I n x J. */
static void apply_impulse(body_t *bd, const contact_t *c, const double J[3]) {
  double nJ[3];
  cross3(c->n, J, nJ);
  body_t *A = &bd[c->a];
  axpy3(A->im, J, A->v);
  axpy3(-A->r * A->iI, nJ, A->w);
  if (c->b >= 0) {
    body_t *B = &bd[c->b];
    axpy3(-B->im, J, B->v);
    axpy3(-B->r * B->iI, nJ, B->w);
  }
}

/* One Gauss-Seidel update of a contact; returns the size of the change. */
static double contact_relax(body_t *bd, contact_t *c, double mu) {
  double gc[3];
  contact_velocity(bd, c, gc);
  const double gn = dot3(gc, c->n);
  /* Normal: towards the target velocity, the accumulated impulse kept >= 0. */
  const double jn = fmax(0.0, c->jn + c->mn * (c->target - gn));
  const double djn = jn - c->jn;
  c->jn = jn;
  double J[3] = {djn * c->n[0], djn * c->n[1], djn * c->n[2]};
  /* Tangential (unchanged by the normal impulse): cancel g_t, inside the cone. */
  double jt[3];
  for (int k = 0; k < 3; ++k)
    jt[k] = c->jt[k] - c->mt * (gc[k] - gn * c->n[k]);
  const double len = sqrt(dot3(jt, jt)), cone = mu * c->jn;
  if (len > cone)
    for (int k = 0; k < 3; ++k)
      jt[k] *= cone / len;
  double djt[3];
  for (int k = 0; k < 3; ++k) {
    djt[k] = jt[k] - c->jt[k];
    J[k] += djt[k];
  }
  memcpy(c->jt, jt, sizeof jt);
  apply_impulse(bd, c, J);
  return fmax(fabs(djn), sqrt(dot3(djt, djt)));
}

/* Projected Gauss-Seidel over the contacts, in their order, until settled. */
static void solve_contacts(body_t *bd, contact_list_t *l, double mu) {
  for (int sweep = 0; sweep < PGS_MAX_SWEEPS; ++sweep) {
    double change = 0.0, size = 0.0;
    for (int i = 0; i < l->n; ++i) {
      change = fmax(change, contact_relax(bd, &l->c[i], mu));
      size = fmax(size, l->c[i].jn + sqrt(dot3(l->c[i].jt, l->c[i].jt)));
    }
    if (change <= PGS_TOL * size)
      break;
  }
}

static void contact_impulse(const contact_t *c, double J[3]) {
  for (int k = 0; k < 3; ++k)
    J[k] = c->jn * c->n[k] + c->jt[k];
}

/* The path after the impact with the new velocity: x += (J/m) (dt - s). */
static void correct_positions(body_t *bd, const contact_list_t *l) {
  for (int i = 0; i < l->n; ++i) {
    const contact_t *c = &l->c[i];
    double J[3];
    contact_impulse(c, J);
    axpy3(bd[c->a].im * c->tau, J, bd[c->a].x);
    if (c->b >= 0)
      axpy3(-bd[c->b].im * c->tau, J, bd[c->b].x);
  }
}

/* Moves the grains apart along d (partner to a) to distance R; 1 if it did. */
static int separate(body_t *bd, int a, int b, double d[3], double R) {
  const double dist = sqrt(dot3(d, d)), overlap = R - dist;
  if (overlap <= GUARD_TOL * R)
    return 0;
  double n[3];
  normalise(d, n);
  /* Shares that keep the centre of mass: a moves m_b/(m_a+m_b) of the overlap. */
  const double share_a = b >= 0 ? bd[b].im / (bd[a].im + bd[b].im) : 1.0;
  axpy3(share_a * overlap, n, bd[a].x);
  if (b >= 0)
    axpy3(-(1.0 - share_a) * overlap, n, bd[b].x);
  return 1;
}

static int project_grain(body_t *bd, int a, int b, const grain_world_t *world) {
  double d[3];
  for (int k = 0; k < 3; ++k)
    d[k] = bd[a].x[k] - bd[b].x[k];
  d[0] = image_x(world, d[0]);
  return separate(bd, a, b, d, bd[a].r + bd[b].r + world->gap);
}

static int project_sphere(body_t *bd, int a, const geometry_sphere_t *sp,
                          const grain_world_t *world) {
  double d[3];
  for (int k = 0; k < 3; ++k)
    d[k] = bd[a].x[k] - sp->c[k];
  d[0] = image_x(world, d[0]);
  return separate(bd, a, -1, d, bd[a].r + sp->r + world->gap);
}

static int project_wall(body_t *bd, int a, const grain_world_t *world) {
  const double Rw = world->pipe_radius - bd[a].r - world->gap;
  if (world->pipe_radius <= 0 || Rw <= 0)
    return 0;
  const double py = bd[a].x[1] - world->pipe_axis[0], pz = bd[a].x[2] - world->pipe_axis[1];
  const double rho = sqrt(py * py + pz * pz), overlap = rho - Rw;
  if (overlap <= GUARD_TOL * world->pipe_radius)
    return 0;
  bd[a].x[1] -= overlap * py / rho;
  bd[a].x[2] -= overlap * pz / rho;
  return 1;
}

static int project_sides(body_t *bd, int a, const grain_world_t *world) {
  const double R = bd[a].r + world->gap;
  int moved = 0;
  for (int ax = 0; ax < 3; ++ax)
    for (int side = 0; side < 2; ++side) {
      const double overlap = R - side_distance(world, ax, side, bd[a].x);
      if (world->closed[ax][side] && overlap > GUARD_TOL * R) {
        bd[a].x[ax] += side_normal(side) * overlap;
        moved = 1;
      }
    }
  return moved;
}

/* The boxes of the projection: the positions when built (xb), widened by the
 * radius, half the gap and the skin. While no grain has moved more than the
 * skin from xb, every pair that overlaps is among the grid's partners. */
static int overlap_search(const body_t *bd, const int *order, int n, search_t *sr, double *xb,
                          double skin, const grain_world_t *world) {
  for (int i = 0; i < n; ++i) {
    const body_t *A = &bd[order[i]];
    memcpy(&xb[3 * i], A->x, 3 * sizeof *xb);
    ball_box(&sr->box[i], A->x, A->r + 0.5 * world->gap + skin + sr->margin);
  }
  return search_build(sr, n, world, world->gap);
}

static int beyond_skin(const body_t *B, const double *xb, double skin) {
  const double d[3] = {B->x[0] - xb[0], B->x[1] - xb[1], B->x[2] - xb[2]};
  return dot3(d, d) > skin * skin;
}

/* Sweeps of projections until no overlap is left (or the sweeps run out).
 * When a grain leaves its skin the grid is rebuilt and the grain's partners
 * asked again, from the one after the last projected: the order stays. */
static int project_overlaps(body_t *bd, const int *order, int n, search_t *sr, double *xb,
                            const grain_world_t *world) {
  const double skin = 0.05 * sr->size; /* a tenth of a radius */
  CHECK(overlap_search(bd, order, n, sr, xb, skin, world));
  for (int sweep = 0; sweep < GUARD_MAX_SWEEPS; ++sweep) {
    int moved = 0;
    for (int i = 0; i < n; ++i) {
      const int a = order[i];
      if (beyond_skin(&bd[a], &xb[3 * i], skin))
        CHECK(overlap_search(bd, order, n, sr, xb, skin, world));
      search_query(sr, i, n, world);
      for (int q = 0; q < sr->cand.n; ++q) {
        const int j = sr->cand.cand[q];
        const int m = j < n ? project_grain(bd, a, order[j], world)
                            : project_sphere(bd, a, &world->spheres[j - n], world);
        moved |= m;
        if (m && (beyond_skin(&bd[a], &xb[3 * i], skin) ||
                  (j < n && beyond_skin(&bd[order[j]], &xb[3 * j], skin)))) {
          CHECK(overlap_search(bd, order, n, sr, xb, skin, world));
          search_query(sr, i, n, world);
          int next = 0;
          while (next < sr->cand.n && sr->cand.cand[next] <= j)
            ++next;
          q = next - 1;
        }
      }
      moved |= project_wall(bd, a, world);
      moved |= project_sides(bd, a, world);
    }
    if (!moved)
      break;
  }
  return SALTO_OK;
}

static void log_one(const body_t *B, long id, int kind, long partner, int resting, double sign,
                    const double n[3], const double J[3], grain_contact_log_fn log, void *ctx) {
  grain_contact_t e = {
      .grain_id = id, .partner_kind = kind, .partner = partner, .resting = resting};
  for (int k = 0; k < 3; ++k) {
    e.normal[k] = sign * n[k];
    e.impulse[k] = sign * J[k];
    e.v_before[k] = B->vk[k], e.v_after[k] = B->v[k];
    e.w_before[k] = B->wk[k], e.w_after[k] = B->w[k];
  }
  log(ctx, &e);
}

/* Every contact that carried an impulse, from each grain in it. */
static void log_contacts(const body_t *bd, const grain_t *g, const contact_list_t *l,
                         grain_contact_log_fn log, void *ctx) {
  for (int i = 0; i < l->n; ++i) {
    const contact_t *c = &l->c[i];
    double J[3];
    contact_impulse(c, J);
    if (dot3(J, J) == 0)
      continue;
    log_one(&bd[c->a], g[c->a].id, c->kind, c->partner, c->resting, 1.0, c->n, J, log, ctx);
    if (c->b >= 0)
      log_one(&bd[c->b], g[c->b].id, c->kind, g[c->a].id, c->resting, -1.0, c->n, J, log, ctx);
  }
}

/* ---- soft spheres: spring-dashpot contacts in sub-steps ----
 *
 * The overlap delta of two surfaces (their gap less the contact gap) pushes
 * them apart along n with F_n = k_n delta - eta_n g_n (linear) or
 * 4/3 E* sqrt(R*) delta^(3/2) - eta_n g_n (Hertz), never pulling (F_n >= 0).
 * Linear (Cundall and Strack 1979; the calibration of Costa et al. 2015 for
 * resolved particles): a pair of effective mass m_n is given
 * k_n = m_n (pi^2 + ln^2 e) / t_c^2 and eta_n = -2 m_n ln e / t_c, so that
 * a binary collision lasts t_c and rebounds with e whatever its speed (the
 * dashpot's pull at the end, clipped, makes it a little more elastic).
 * Hertz (Tsuji et al. 1992, in the form of LIGGGHTS's hertz model): with
 * E* = E / (2 (1 - nu^2)), G* = E / (4 (2 - nu)(1 + nu)) of like materials,
 * R* = r_a r_b / (r_a + r_b) (r_a on a wall or a side),
 * S_n = 2 E* sqrt(R* delta), eta_n = -2 sqrt(5/6) beta sqrt(S_n m_n),
 * beta = ln e / sqrt(ln^2 e + pi^2): a speed-independent restitution near e.
 * Tangential: a spring xi that follows the contact point's slip (g_t h each
 * sub-step, turned into the contact plane), F_t = -k_t xi - eta_t g_t held
 * to the Coulomb limit mu F_n (when it slides, xi is reset to the limit,
 * Luding 2008). Linear: k_t = (m_t/m_n) k_n, eta_t = (m_t/m_n) eta_n, the
 * normal's period and damping ratio (m_t = 2/7 m_n for solid spheres);
 * Hertz: k_t = S_t = 8 G* sqrt(R* delta), eta_t from S_t and m_t as eta_n.
 * Forces act at the contact points as the impulses do (apply_impulse).
 * The sub-steps (grain_substeps) resolve a collision in 20; the springs of
 * the contacts that last carry over to the next step in the history. */

enum { SUBSTEPS_PER_CONTACT = 20, SUBSTEPS_MAX = 100000 };

/* Hertz's collision time of an approach at speed v (Johnson 1985):
 * 2.87 (m*^2 / (R* E*^2 v))^(1/5). */
static double hertz_time(double m, double R, double estar, double v) {
  return 2.87 * pow(m * m / (R * estar * estar * v), 0.2);
}

static double hertz_estar(const grain_params_t *p) {
  return p->youngs_modulus / (2.0 * (1.0 - p->poisson_ratio * p->poisson_ratio));
}

int grain_substeps(const grain_t *g, int n, const grain_params_t *p, double dt) {
  if (p->contact_model == GRAIN_CONTACT_IMPULSE || n <= 0)
    return 1;
  double tc = p->contact_time;
  if (p->contact_model == GRAIN_CONTACT_HERTZ) {
    /* The fastest approach: two grains head-on at the step's largest speed,
     * or a fall through a diameter under its largest acceleration (which
     * presses a resting contact less than that fall's impact does); the
     * shortest time is that of the two smallest grains (t_c grows as r). */
    double vmax = 0.0, amax = 0.0, r = INFINITY, m = 0.0, d = 0.0;
    for (int i = 0; i < n; ++i) {
      double a[3];
      body_acceleration(&g[i], p, a);
      const double im = 1.0 / grain_mass(&g[i]);
      for (int k = 0; k < 3; ++k)
        a[k] += g[i].f[k] * im;
      double v[3];
      for (int k = 0; k < 3; ++k)
        v[k] = g[i].v[k] + a[k] * dt;
      vmax = fmax(vmax, sqrt(dot3(v, v)));
      amax = fmax(amax, sqrt(dot3(a, a)));
      if (g[i].radius < r)
        r = g[i].radius, m = grain_mass(&g[i]);
      d = fmax(d, 2.0 * g[i].radius);
    }
    const double v = fmax(2.0 * vmax, sqrt(2.0 * amax * d));
    if (v <= 0)
      return 1;
    tc = hertz_time(0.5 * m, 0.5 * r, hertz_estar(p), v);
  }
  const double k = ceil(SUBSTEPS_PER_CONTACT * dt / tc);
  return k < 1 ? 1 : k > SUBSTEPS_MAX ? SUBSTEPS_MAX : (int)k;
}

void grain_history_free(grain_history_t *h) {
  free(h->s);
  *h = (grain_history_t){0};
}

/* A pair the sub-steps look at: a grain and a partner the grid offered (or
 * the wall, a side), in the order of the contacts. */
typedef struct {
  int ia, a, b;            /* a's place in the id order, a's body, b's (< 0: immovable) */
  int kind;
  long partner;            /* as logged: grain id, sphere index, 0, side */
  long key;                /* the order among a's pairs: b's place, sphere index, 0, side */
  int touching, touched;   /* in contact at the last sub-step; at any */
  int started;             /* began in this step (not carried over in the history): logged */
  double xi[3];            /* the tangential spring */
  double J[3];             /* the force on a over the step */
  double n[3];             /* the last normal, partner to a */
} soft_pair_t;

typedef struct {
  soft_pair_t *p;
  int n, cap;
} soft_list_t;

static int pair_cmp(const soft_pair_t *x, const soft_pair_t *y) {
  if (x->ia != y->ia)
    return x->ia < y->ia ? -1 : 1;
  if (x->kind != y->kind)
    return x->kind < y->kind ? -1 : 1;
  return (x->key > y->key) - (x->key < y->key);
}

static int soft_push(soft_list_t *l, const soft_pair_t *q) {
  if (l->n == l->cap) {
    const int cap = l->cap ? 2 * l->cap : 64;
    soft_pair_t *p = realloc(l->p, (size_t)cap * sizeof *p);
    if (!p)
      return err_set(SALTO_ERR_SYSTEM, "out of memory for the grain contacts");
    l->p = p, l->cap = cap;
  }
  l->p[l->n++] = *q;
  return SALTO_OK;
}

/* The pairs of grain i (body a) that the last query and the walls give, in
 * order. */
static int soft_pairs_of(const body_t *bd, const grain_t *g, const int *order, int n, int i,
                         const cand_list_t *cl, const grain_world_t *world, soft_list_t *l) {
  const int a = order[i];
  for (int q = 0; q < cl->n; ++q) {
    const int j = cl->cand[q];
    const soft_pair_t p = j < n ? (soft_pair_t){.ia = i, .a = a, .b = order[j],
                                                .kind = GRAIN_PARTNER_GRAIN,
                                                .partner = g[order[j]].id, .key = j}
                                : (soft_pair_t){.ia = i, .a = a, .b = -1,
                                                .kind = GRAIN_PARTNER_SPHERE,
                                                .partner = j - n, .key = j - n};
    CHECK(soft_push(l, &p));
  }
  if (world->pipe_radius > 0 && world->pipe_radius - bd[a].r - world->gap > 0)
    CHECK(soft_push(l, &(soft_pair_t){.ia = i, .a = a, .b = -1, .kind = GRAIN_PARTNER_WALL}));
  for (int ax = 0; ax < 3; ++ax)
    for (int side = 0; side < 2; ++side)
      if (world->closed[ax][side])
        CHECK(soft_push(l, &(soft_pair_t){.ia = i, .a = a, .b = -1, .kind = GRAIN_PARTNER_SIDE,
                                          .partner = 2 * ax + side, .key = 2 * ax + side}));
  return SALTO_OK;
}

/* Overlap, normal (partner to a) and R* of a pair at the bodies' positions. */
static double soft_geometry(const body_t *bd, const soft_pair_t *q, const grain_world_t *world,
                            double n[3], double *reff) {
  const body_t *A = &bd[q->a];
  double d[3] = {0.0, 0.0, 0.0}, R = A->r + world->gap;
  *reff = A->r;
  switch (q->kind) {
  case GRAIN_PARTNER_GRAIN:
  case GRAIN_PARTNER_SPHERE: {
    const double *c = q->b >= 0 ? bd[q->b].x : world->spheres[q->partner].c;
    const double rb = q->b >= 0 ? bd[q->b].r : world->spheres[q->partner].r;
    for (int k = 0; k < 3; ++k)
      d[k] = A->x[k] - c[k];
    d[0] = image_x(world, d[0]);
    R += rb;
    *reff = A->r * rb / (A->r + rb);
    normalise(d, n);
    return R - sqrt(dot3(d, d));
  }
  case GRAIN_PARTNER_WALL: {
    const double py = A->x[1] - world->pipe_axis[0], pz = A->x[2] - world->pipe_axis[1];
    const double inward[3] = {0.0, -py, -pz};
    normalise(inward, n);
    return hypot(py, pz) - (world->pipe_radius - R);
  }
  default: {
    const int ax = (int)q->partner / 2, side = (int)q->partner % 2;
    n[0] = n[1] = n[2] = 0.0;
    n[ax] = side_normal(side);
    return R - side_distance(world, ax, side, A->x);
  }
  }
}

/* The force of a pair on a (and -F on b) over a sub-step of h; 1 if touching. */
static int soft_force(body_t *bd, soft_pair_t *q, const grain_world_t *world,
                      const grain_params_t *p, double h, double *F, double *T) {
  double n[3], reff;
  const double delta = soft_geometry(bd, q, world, n, &reff);
  if (delta <= 0) {
    q->touching = 0;
    q->xi[0] = q->xi[1] = q->xi[2] = 0.0; /* the contact ended: its spring goes */
    return 0;
  }
  const body_t *A = &bd[q->a], *B = q->b >= 0 ? &bd[q->b] : NULL;
  const double imb = B ? B->im : 0.0, rb2iI = B ? B->r * B->r * B->iI : 0.0;
  const double mn = 1.0 / (A->im + imb), mt = 1.0 / (A->im + imb + A->r * A->r * A->iI + rb2iI);
  const contact_t c = {.a = q->a, .b = q->b, .n = {n[0], n[1], n[2]}};
  double gc[3];
  contact_velocity(bd, &c, gc);
  const double gn = dot3(gc, n), le = log(p->restitution);
  double fel, kt, etan, etat;
  if (p->contact_model == GRAIN_CONTACT_LINEAR) {
    const double tc = p->contact_time, kn = mn * (M_PI * M_PI + le * le) / (tc * tc);
    etan = -2.0 * mn * le / tc;
    fel = kn * delta;
    kt = mt / mn * kn, etat = mt / mn * etan;
  } else {
    const double estar = hertz_estar(p), nu = p->poisson_ratio;
    const double gstar = p->youngs_modulus / (4.0 * (2.0 - nu) * (1.0 + nu));
    const double beta = le / sqrt(le * le + M_PI * M_PI), root = sqrt(reff * delta);
    const double sn = 2.0 * estar * root, st = 8.0 * gstar * root;
    fel = 4.0 / 3.0 * estar * root * delta;
    etan = -2.0 * sqrt(5.0 / 6.0) * beta * sqrt(sn * mn);
    etat = -2.0 * sqrt(5.0 / 6.0) * beta * sqrt(st * mt);
    kt = st;
  }
  const double fn = fmax(0.0, fel - etan * gn);
  /* The spring turned into the contact plane (its length kept), then stretched by the slip. */
  const double xin = dot3(q->xi, n), len0 = sqrt(dot3(q->xi, q->xi));
  axpy3(-xin, n, q->xi);
  const double len1 = sqrt(dot3(q->xi, q->xi));
  if (len1 > 0)
    for (int k = 0; k < 3; ++k)
      q->xi[k] *= len0 / len1;
  double gt[3], ft[3];
  for (int k = 0; k < 3; ++k) {
    gt[k] = gc[k] - gn * n[k];
    q->xi[k] += gt[k] * h;
    ft[k] = -kt * q->xi[k] - etat * gt[k];
  }
  const double ftl = sqrt(dot3(ft, ft)), limit = p->friction * fn;
  if (ftl > limit) { /* sliding: the spring held at the Coulomb limit */
    for (int k = 0; k < 3; ++k) {
      ft[k] *= limit / ftl;
      q->xi[k] = -(ft[k] + etat * gt[k]) / kt;
    }
  }
  double f[3], nf[3];
  for (int k = 0; k < 3; ++k)
    f[k] = fn * n[k] + ft[k];
  cross3(n, f, nf);
  axpy3(1.0, f, &F[3 * q->a]);
  axpy3(-A->r, nf, &T[3 * q->a]);
  if (B) {
    axpy3(-1.0, f, &F[3 * q->b]);
    axpy3(-B->r, nf, &T[3 * q->b]);
  }
  axpy3(h, f, q->J);
  memcpy(q->n, n, sizeof q->n);
  q->started |= !q->touching;
  q->touching = q->touched = 1;
  return 1;
}

static int spring_cmp(const void *pa, const void *pb) {
  const grain_spring_t *x = pa, *y = pb;
  if (x->id != y->id)
    return x->id < y->id ? -1 : 1;
  if (x->kind != y->kind)
    return x->kind < y->kind ? -1 : 1;
  return (x->partner > y->partner) - (x->partner < y->partner);
}

/* The pairs' springs from the history (none for a new contact). */
static void springs_in(soft_list_t *l, const grain_t *g, const grain_history_t *h) {
  for (int k = 0; k < l->n; ++k) {
    soft_pair_t *q = &l->p[k];
    const grain_spring_t key = {.id = g[q->a].id, .kind = q->kind, .partner = q->partner};
    const grain_spring_t *s = h->n ? bsearch(&key, h->s, (size_t)h->n, sizeof *h->s, spring_cmp)
                                   : NULL;
    if (s) {
      memcpy(q->xi, s->xi, sizeof q->xi);
      q->touching = 1;
    }
  }
}

/* The springs of the contacts that last, into the history (sorted: the
 * pairs' order is that of grain id, kind, partner). */
static int springs_out(const soft_list_t *l, const grain_t *g, grain_history_t *h) {
  h->n = 0;
  for (int k = 0; k < l->n; ++k) {
    const soft_pair_t *q = &l->p[k];
    if (!q->touching)
      continue;
    if (h->n == h->cap) {
      const int cap = h->cap ? 2 * h->cap : 64;
      grain_spring_t *s = realloc(h->s, (size_t)cap * sizeof *s);
      if (!s)
        return err_set(SALTO_ERR_SYSTEM, "out of memory for the contact history");
      h->s = s, h->cap = cap;
    }
    grain_spring_t *s = &h->s[h->n++];
    *s = (grain_spring_t){.id = g[q->a].id, .kind = q->kind, .partner = q->partner};
    memcpy(s->xi, q->xi, sizeof s->xi);
  }
  return SALTO_OK;
}

/* The pairs for the rest of the step from time t: every grain's path from
 * where it is with its velocity over dt - t, widened by its radius, half
 * the gap and the skin; the pairs already in the list (their springs and
 * forces) are kept, merged in order. xr, ur: each grain's path, against
 * which the sub-steps check that it stays within the skin. */
static int soft_search(const body_t *bd, const grain_t *g, const int *order, int n,
                       search_t *sr, double skin, double rest, const grain_world_t *world,
                       soft_list_t *l, soft_list_t *scratch) {
  for (int i = 0; i < n; ++i) {
    const body_t *A = &bd[order[i]];
    path_box(&sr->box[i], A->x, A->v, rest, A->r + 0.5 * world->gap + skin + sr->margin); // NOLINT(clang-analyzer-core.UndefinedBinaryOperatorResult): order is a permutation of the kicked bd
  }
  CHECK(search_build(sr, n, world, world->gap));
  scratch->n = 0;
  for (int i = 0; i < n; ++i) {
    search_query(sr, i, n, world);
    CHECK(soft_pairs_of(bd, g, order, n, i, &sr->cand, world, scratch));
  }
  /* Merge: the old pairs that touched stay, with what they carry. */
  soft_list_t old = *l;
  *l = (soft_list_t){0};
  int k = 0;
  for (int q = 0; q < scratch->n || k < old.n;) {
    const int c = q >= scratch->n ? 1 : k >= old.n ? -1 : pair_cmp(&scratch->p[q], &old.p[k]);
    int rc = SALTO_OK;
    if (c < 0)
      rc = soft_push(l, &scratch->p[q++]);
    else if (c > 0) {
      if (old.p[k].touched || old.p[k].touching)
        rc = soft_push(l, &old.p[k]);
      ++k;
    } else
      rc = soft_push(l, &old.p[k++]), ++q;
    if (rc) {
      free(old.p);
      return rc;
    }
  }
  free(old.p);
  return SALTO_OK;
}

/* Steps 2-4 of grain_step with soft contacts: the drift in sub-steps with
 * the contacts' forces. */
static int soft_contacts(body_t *bd, const grain_t *g, const int *order, int n, search_t *sr,
                         const grain_world_t *world, const grain_params_t *p, double dt,
                         grain_history_t *history, grain_contact_log_fn log, void *log_ctx) {
  const int steps = grain_substeps(g, n, p, dt);
  const double h = dt / steps, skin = 0.05 * sr->size;
  double *F = malloc((size_t)n * 6 * sizeof *F), *xr = malloc((size_t)n * 6 * sizeof *xr);
  soft_list_t l = {0}, scratch = {0};
  int rc = F && xr ? SALTO_OK : err_set(SALTO_ERR_SYSTEM, "out of memory for the grain forces");
  for (int i = 0; i < n; ++i) {
    memcpy(bd[i].x, bd[i].x0, sizeof bd[i].x);
    memcpy(bd[i].v, bd[i].vk, sizeof bd[i].v);
    memcpy(bd[i].w, bd[i].wk, sizeof bd[i].w);
  }
  double t0 = 0.0; /* when the paths xr + ur (t - t0) were set */
  if (!rc)
    rc = soft_search(bd, g, order, n, sr, skin, dt, world, &l, &scratch);
  if (!rc)
    springs_in(&l, g, history);
  for (int i = 0; i < n && !rc; ++i) {
    memcpy(&xr[6 * i], bd[i].x, 3 * sizeof *xr);
    memcpy(&xr[6 * i + 3], bd[i].v, 3 * sizeof *xr);
  }
  for (int s = 0; s < steps && !rc; ++s) {
    double *T = F + 3 * n;
    memset(F, 0, (size_t)n * 6 * sizeof *F);
    for (int k = 0; k < l.n; ++k)
      soft_force(bd, &l.p[k], world, p, h, F, T);
    int stale = 0;
    for (int i = 0; i < n; ++i) {
      axpy3(h * bd[i].im, &F[3 * i], bd[i].v);
      axpy3(h * bd[i].iI, &T[3 * i], bd[i].w);
      axpy3(h, bd[i].v, bd[i].x);
      double e[3];
      for (int k = 0; k < 3; ++k)
        e[k] = bd[i].x[k] - xr[6 * i + k] - xr[6 * i + 3 + k] * ((s + 1) * h - t0);
      stale |= dot3(e, e) > skin * skin;
    }
    if (stale && s + 1 < steps) {
      t0 = (s + 1) * h;
      rc = soft_search(bd, g, order, n, sr, skin, dt - t0, world, &l, &scratch);
      for (int i = 0; i < n; ++i) {
        memcpy(&xr[6 * i], bd[i].x, 3 * sizeof *xr);
        memcpy(&xr[6 * i + 3], bd[i].v, 3 * sizeof *xr);
      }
    }
  }
  if (!rc)
    rc = springs_out(&l, g, history);
  for (int k = 0; k < l.n && log && !rc; ++k) {
    const soft_pair_t *q = &l.p[k];
    /* Once per contact: in the step it begins, not in each step it lasts. */
    if (!q->started || dot3(q->J, q->J) == 0)
      continue;
    log_one(&bd[q->a], g[q->a].id, q->kind, q->partner, 0, 1.0, q->n, q->J, log, log_ctx);
    if (q->b >= 0)
      log_one(&bd[q->b], g[q->b].id, q->kind, g[q->a].id, 0, -1.0, q->n, q->J, log, log_ctx);
  }
  free(scratch.p);
  free(l.p);
  free(xr);
  free(F);
  return rc;
}

/* The step on the working copies bd, written back to g at the end. */
static int step_bodies(grain_t *g, int n, int *order, body_t *bd, contact_list_t *l,
                       search_t *sr, double *xb, const grain_world_t *world,
                       const grain_params_t *p, double dt, grain_history_t *history,
                       grain_contact_log_fn log, void *log_ctx) {
  CHECK(sort_by_id(g, n, order));
  sr->size = 2.0 * sr->bed->rmax;
  for (int i = 0; i < n; ++i) {
    kick(&g[i], p, dt, &bd[i]);
    sr->size = fmax(sr->size, 2.0 * g[i].radius);
  }
  sr->margin = 1e3 * TOUCH * (sr->size + world->gap); /* wider than the touching pairs */
  if (p->lubrication != GRAIN_LUBRICATION_NONE)
    CHECK(lubricate(bd, order, n, sr, world, p, dt));
  if (p->contact_model != GRAIN_CONTACT_IMPULSE) {
    CHECK(soft_contacts(bd, g, order, n, sr, world, p, dt, history, log, log_ctx));
  } else {
    for (int i = 0; i < n; ++i)
      drift(&bd[i], dt);
    CHECK(detect_contacts(bd, g, order, n, sr, world, p, dt, l));
    solve_contacts(bd, l, p->friction);
    correct_positions(bd, l);
    CHECK(project_overlaps(bd, order, n, sr, xb, world));
    if (log)
      log_contacts(bd, g, l, log, log_ctx);
  }
  for (int i = 0; i < n; ++i) {
    memcpy(g[i].x, bd[i].x, sizeof g[i].x);
    memcpy(g[i].v, bd[i].v, sizeof g[i].v);
    memcpy(g[i].w, bd[i].w, sizeof g[i].w);
  }
  return SALTO_OK;
}

int grain_step(grain_t *g, int n, const grain_world_t *world, const grain_params_t *p, double dt,
               grain_history_t *history, grain_contact_log_fn log, void *log_ctx) {
  if (n <= 0)
    return SALTO_OK;
  if (p->contact_model != GRAIN_CONTACT_IMPULSE &&
      (!history || !(p->restitution > 0) ||
       (p->contact_model == GRAIN_CONTACT_LINEAR && !(p->contact_time > 0)) ||
       (p->contact_model == GRAIN_CONTACT_HERTZ && !(p->youngs_modulus > 0))))
    return err_set(SALTO_ERR_INPUT, "soft contacts need a history of their springs, a "
                   "restitution above 0 and a contact time (linear) or modulus (hertz) above 0");
  int *order = malloc((size_t)n * sizeof *order);
  body_t *bd = malloc((size_t)n * sizeof *bd);
  double *xb = malloc((size_t)n * 3 * sizeof *xb);
  search_t sr = {.box = malloc((size_t)n * sizeof *sr.box),
                .cand = {.cand = malloc((size_t)(n + world->nspheres) * sizeof *sr.cand.cand)}};
  grain_bed_t *own_bed = NULL; /* a world without its bed's grid: one for this step */
  contact_list_t l = {0};
  int rc;
  if (!order || !bd || !xb || !sr.box || !sr.cand.cand)
    rc = err_set(SALTO_ERR_SYSTEM, "out of memory for %d grains", n);
  else
    rc = world->bed ? SALTO_OK : grain_bed_build(world, &own_bed);
  sr.bed = world->bed ? world->bed : own_bed;
  if (!rc)
    rc = step_bodies(g, n, order, bd, &l, &sr, xb, world, p, dt, history, log, log_ctx);
  grain_bed_free(own_bed);
  grid_free(&sr.grid);
  free(sr.cand.cand);
  free(sr.box);
  free(l.c);
  free(xb);
  free(bd);
  free(order);
  return rc;
}

/* The standard drag curve of a sphere (Clift, Grace and Weber 1978, Table
 * 5.2): Schiller and Naumann's Cd = 24/Re (1 + 0.15 Re^0.687) up to Re 1000,
 * Newton's 0.44 beyond (to the drag crisis near 2e5); Stokes' 24/Re as Re -> 0. */
static const double SN_RE_MAX = 1000.0, CD_NEWTON = 0.44;
enum { TERMINAL_BISECTIONS = 200 };

/* Cd Re^2 of the standard drag curve: it grows with Re (the drag with the speed). */
static double drag_re2(double re) {
  return re < SN_RE_MAX ? 24.0 * re * (1.0 + 0.15 * pow(re, 0.687)) : CD_NEWTON * re * re;
}

/* Cd Re^2 = 4/3 Ar, found by bisection (drag_re2 is increasing). */
double grain_terminal_reynolds(double archimedes) {
  const double target = 4.0 / 3.0 * archimedes;
  double lo = 0.0, hi = 1.0;
  while (drag_re2(hi) < target)
    hi *= 2.0;
  for (int k = 0; k < TERMINAL_BISECTIONS && hi - lo > 1e-12 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (drag_re2(mid) < target)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}
