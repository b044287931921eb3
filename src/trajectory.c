#include "trajectory.h"

#include <errno.h>
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "buffer.h"
#include "error.h"
#include "io.h"
#include "version.h"

enum { SERIES = 5 }; /* position, velocity, angular velocity, force, torque */

/* A rebound is a lowest point of the centre within REBOUND_REACH radii of
 * resting on the bed top, reached by a fall of at least REBOUND_FALL radii
 * from the highest point since the last rebound (or the release): the dip
 * of a grain released just above the bed, before the flow lifts it, is no
 * rebound, nor is the wobble of one carried along the bed. */
static const double REBOUND_REACH = 1.0, REBOUND_FALL = 0.5;

typedef struct {
  double time, normal[3], impulse[3], before[3], after[3];
  int grain, kind, partner;
  size_t index; /* its place among every collision of the run, in the log's order */
} collision_t;

/* One grain's sample that this rank keeps: ROW values (SERIES x 3). */
typedef struct {
  size_t sample;
  int grain;
} entry_t;

enum { ROW = SERIES * 3 };

typedef struct {
  int contacts, hops, cap;
  double *height, *length;
  double x_hit;            /* where the current hop began, cells, unwrapped */
  double x_last;           /* x at the last call, unwrapped; NaN before the first */
  double vz;               /* vertical velocity at the last call */
  double top;              /* the highest centre since the last rebound, cells above the invert */
  /* The highest centre (cells above the invert): before the first rebound
   * (the release flight), after the first collision with a bed sphere, and
   * over the whole record; -inf until there is one. */
  double release_top, contact_top, overall_top;
} hops_t;

struct trajectory_s {
  MPI_Comm comm;           /* borrowed */
  int rank, size;
  units_t u;
  grain_params_t mech;     /* the mechanics, for the synchronised velocities */
  double kick_step;        /* of the leap-frog; 0: velocities as they are */
  double invert, bed_top;  /* cells; the bed top above the invert */
  double period;           /* of a periodic x, cells; 0: none */
  int n;                   /* grains */
  long *id;
  double *radius, *density;
  size_t nsample;          /* taken (every rank counts them) */
  double *time;            /* root: each sample's */
  long *step;
  size_t captime;
  entry_t *entry;          /* the samples this rank keeps, by sample then grain */
  double *series;          /* ROW values per entry */
  size_t nentry, capentry;
  size_t ncol;             /* collisions logged (every rank counts them) */
  collision_t *col;        /* those this rank keeps, by index */
  size_t nkept, capcol;
  hops_t *hops;            /* root: every grain's */
  /* Per grain, 6: the change of v and w the resting contacts of the last step
   * pair made (the force of the bed under a grain lying on it, which the
   * synchronised velocity spreads over the step like the other forces). */
  double *rest_dv;
  int *held;               /* per grain: this rank keeps its records now */
  coupling_contact_t *log; /* off the root: the root's contact log, received */
  size_t caplog;
};

static int grow(void **p, size_t *cap, size_t need, size_t size) {
  return buffer_grow(p, cap, need, size, "the trajectories");
}

int trajectory_create(MPI_Comm comm, const units_t *u, double invert, double bed_top, double period,
                      const grain_params_t *mech, double step, const grain_t *g, int n,
                      trajectory_t **out) {
  *out = NULL;
  trajectory_t *t = calloc(1, sizeof *t);
  if (!t)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the trajectories");
  t->comm = comm;
  MPI_Comm_rank(comm, &t->rank);
  MPI_Comm_size(comm, &t->size);
  t->u = *u;
  t->mech = *mech;
  t->kick_step = step;
  t->invert = invert;
  t->bed_top = bed_top;
  t->period = period;
  t->n = n;
  t->id = calloc((size_t)n, sizeof *t->id);
  t->radius = calloc((size_t)n, sizeof *t->radius);
  t->density = calloc((size_t)n, sizeof *t->density);
  t->hops = calloc((size_t)n, sizeof *t->hops);
  t->rest_dv = calloc(6 * (size_t)n, sizeof *t->rest_dv);
  t->held = calloc((size_t)n, sizeof *t->held);
  if (!t->id || !t->radius || !t->density || !t->hops || !t->rest_dv || !t->held) {
    trajectory_free(&t);
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the trajectories");
  }
  for (int k = 0; k < n; ++k) {
    t->hops[k].top = t->hops[k].release_top = t->hops[k].contact_top = t->hops[k].overall_top =
        -INFINITY;
    t->hops[k].x_last = NAN;
    t->id[k] = g[k].id;
    t->radius[k] = g[k].radius * u->dx;
    t->density[k] = g[k].density * u->density;
  }
  *out = t;
  return SALTO_OK;
}

void trajectory_set_fluid_acceleration(trajectory_t *t, const double g[3]) {
  for (int a = 0; a < 3; ++a)
    t->mech.fluid_acceleration[a] = g[a];
}

void trajectory_free(trajectory_t **t) {
  if (!t || !*t)
    return;
  trajectory_t *p = *t;
  for (int k = 0; k < p->n && p->hops; ++k) {
    free(p->hops[k].height);
    free(p->hops[k].length);
  }
  free(p->hops);
  free(p->rest_dv);
  free(p->held);
  free(p->log);
  free(p->id);
  free(p->radius);
  free(p->density);
  free(p->time);
  free(p->step);
  free(p->entry);
  free(p->series);
  free(p->col);
  free(p);
  *t = NULL;
}

int trajectory_sample(trajectory_t *t, long step, const grain_t *g, const int *status,
                      const int *held) {
  size_t m = 0;
  for (int k = 0; k < t->n; ++k)
    m += held[k] != 0;
  size_t cap = t->capentry;
  CHECK(grow((void **)&t->entry, &cap, t->nentry + m, sizeof *t->entry));
  cap = t->capentry;
  CHECK(grow((void **)&t->series, &cap, t->nentry + m, ROW * sizeof *t->series));
  t->capentry = cap;
  const units_t *u = &t->u;
  const double dx = u->dx, dt = u->dt;
  if (t->rank == 0) {
    cap = t->captime;
    CHECK(grow((void **)&t->time, &cap, t->nsample + 1, sizeof *t->time));
    cap = t->captime;
    CHECK(grow((void **)&t->step, &cap, t->nsample + 1, sizeof *t->step));
    t->captime = cap;
    t->time[t->nsample] = step * dt;
    t->step[t->nsample] = step;
  }
  const double to_force = u->density * pow(dx, 4) / (dt * dt);
  /* x, v, omega, F, T of grain k in SI units; NaN before its release. */
  const double scale[SERIES] = {dx, dx / dt, 1.0 / dt, to_force, to_force * dx};
  for (int k = 0; k < t->n; ++k) {
    if (!held[k])
      continue;
    double vs[3], ws[3];
    grain_synchronised(&g[k], &t->mech, t->kick_step, vs, ws);
    for (int a = 0; a < 3 && t->kick_step > 0; ++a) {
      vs[a] += 0.5 * t->rest_dv[6 * k + a];
      ws[a] += 0.5 * t->rest_dv[6 * k + 3 + a];
    }
    const double *v[SERIES] = {g[k].x, vs, ws, g[k].f, g[k].t};
    double *row = &t->series[t->nentry * ROW];
    for (int s = 0; s < SERIES; ++s)
      for (int a = 0; a < 3; ++a)
        row[3 * s + a] = status[k] == GRAIN_WAITING ? NAN : v[s][a] * scale[s];
    t->entry[t->nentry++] = (entry_t){.sample = t->nsample, .grain = k};
  }
  ++t->nsample;
  return SALTO_OK;
}

static int index_of(const trajectory_t *t, long id) {
  for (int k = 0; k < t->n; ++k)
    if (t->id[k] == id)
      return k;
  return -1;
}

static int add_hop(hops_t *h) {
  size_t cap = (size_t)h->cap;
  CHECK(grow((void **)&h->height, &cap, (size_t)h->hops + 1, sizeof *h->height));
  cap = (size_t)h->cap;
  CHECK(grow((void **)&h->length, &cap, (size_t)h->hops + 1, sizeof *h->length));
  h->cap = (int)cap;
  h->height[h->hops] = -INFINITY;
  h->length[h->hops] = NAN;
  ++h->hops;
  return SALTO_OK;
}

int trajectory_contacts(trajectory_t *t, const coupling_contact_t *c, int n, const grain_t *g,
                        const int *status, const int *held) {
  const double dx = t->u.dx, dt = t->u.dt;
  memset(t->rest_dv, 0, 6 * (size_t)t->n * sizeof *t->rest_dv);
  for (int q = 0; q < n; ++q) {
    const grain_contact_t *ct = &c[q].c;
    const int k = index_of(t, ct->grain_id);
    if (k >= 0 && ct->resting) /* the change of all its contacts of the step */
      for (int a = 0; a < 3; ++a) {
        t->rest_dv[6 * k + a] = ct->v_after[a] - ct->v_before[a];
        t->rest_dv[6 * k + 3 + a] = ct->w_after[a] - ct->w_before[a];
      }
    if (k < 0 || ct->resting)
      continue;
    if (ct->partner_kind == GRAIN_PARTNER_SPHERE)
      ++t->hops[k].contacts;
    const size_t index = t->ncol++;
    if (!held[k])
      continue;
    CHECK(grow((void **)&t->col, &t->capcol, t->nkept + 1, sizeof *t->col));
    collision_t *e = &t->col[t->nkept++];
    *e = (collision_t){.time = c[q].step * dt, .grain = (int)ct->grain_id,
                       .kind = ct->partner_kind,
                       .partner = ct->partner_kind == GRAIN_PARTNER_WALL ? -1 : (int)ct->partner,
                       .index = index};
    const double to_impulse = t->u.density * pow(dx, 4) / dt;
    for (int a = 0; a < 3; ++a) {
      e->normal[a] = ct->normal[a];
      e->impulse[a] = ct->impulse[a] * to_impulse;
      e->before[a] = ct->v_before[a] * dx / dt;
      e->after[a] = ct->v_after[a] * dx / dt;
    }
  }
  for (int k = 0; k < t->n && t->rank == 0; ++k) {
    hops_t *h = &t->hops[k];
    if (status[k] != GRAIN_MOVING)
      continue;
    const double height = g[k].x[2] - t->invert; /* cells */
    double x = g[k].x[0]; /* unwrapped: the image nearest the last call's */
    if (t->period > 0 && isfinite(h->x_last))
      x += t->period * round((h->x_last - x) / t->period);
    h->x_last = x;
    h->top = fmax(h->top, height);
    h->overall_top = fmax(h->overall_top, height);
    if (h->hops == 0)
      h->release_top = fmax(h->release_top, height);
    if (h->contacts > 0)
      h->contact_top = fmax(h->contact_top, height);
    const int rebound = h->vz < 0 && g[k].v[2] >= 0 &&
                        height < t->bed_top + (1.0 + REBOUND_REACH) * g[k].radius &&
                        h->top - height >= REBOUND_FALL * g[k].radius;
    h->vz = g[k].v[2];
    if (rebound) {
      h->top = height;
      if (h->hops > 0)
        h->length[h->hops - 1] = (x - h->x_hit) * dx;
      h->x_hit = x;
      CHECK(add_hop(h));
    }
    if (h->hops > 0)
      h->height[h->hops - 1] = fmax(h->height[h->hops - 1], height * dx);
  }
  return SALTO_OK;
}

/* Whether this rank keeps grain k's records now: its owner's, or the
 * root's while the grain waits for its release. */
static int holds(const trajectory_t *t, const coupling_t *c, int k, const int *status) {
  return coupling_owns(c, k) || (t->rank == 0 && status[k] == GRAIN_WAITING);
}

int trajectory_record(trajectory_t *t, coupling_t *c, long step, int sample) {
  int n, nc = 0;
  const int *status;
  const grain_t *g = coupling_grains(c, &status, &n);
  const coupling_contact_t *contacts = t->rank == 0 ? coupling_contacts(c, &nc) : t->log;
  MPI_Bcast(&nc, 1, MPI_INT, 0, t->comm);
  if (nc > 0) { /* every rank has nc: all of them or none are here */
    CHECK(err_agree(t->comm, t->rank == 0 ? SALTO_OK
                                          : grow((void **)&t->log, &t->caplog, (size_t)nc,
                                                 sizeof *t->log)));
    if (t->rank != 0)
      contacts = t->log;
    /* The root's log is only sent from. */
    buffer_bcast((void *)contacts, (size_t)nc * sizeof *contacts, BUFFER_BCAST_CHUNK, 0, t->comm);
  }
  for (int k = 0; k < t->n; ++k)
    t->held[k] = holds(t, c, k, status);
  int rc = trajectory_contacts(t, contacts, nc, g, status, t->held);
  if (t->rank == 0)
    coupling_clear_contacts(c);
  if (!rc && sample)
    rc = trajectory_sample(t, step, g, status, t->held);
  return rc;
}

size_t trajectory_bytes(const trajectory_t *t) {
  size_t b = t->capentry * (sizeof *t->entry + ROW * sizeof *t->series) +
             t->capcol * sizeof *t->col + t->captime * (sizeof *t->time + sizeof *t->step);
  for (int k = 0; k < t->n && t->rank == 0; ++k)
    b += 2 * (size_t)t->hops[k].cap * sizeof(double);
  return b;
}

trajectory_hops_t trajectory_hops(const trajectory_t *t, int k) {
  const hops_t *h = &t->hops[k];
  const double dx = t->u.dx;
  return (trajectory_hops_t){.contacts = h->contacts, .hops = h->hops, .height = h->height,
                             .length = h->length,
                             .release_height = isfinite(h->release_top) ? h->release_top * dx : NAN,
                             .after_contact_height =
                                 isfinite(h->contact_top) ? h->contact_top * dx : NAN,
                             .highest = isfinite(h->overall_top) ? h->overall_top * dx : NAN};
}


/* ---- the file ----
 *
 * Every rank writes the records it keeps into their places, as hyperslabs:
 * a block per run of consecutive rows of one grain (its samples while this
 * rank held it) or of collisions; the root writes the grains' table and the
 * samples' times. */

/* Rows [row, row + len) of column col (the grain, of the series). */
typedef struct {
  hsize_t row, len;
  int col;
} block_t;

typedef struct {
  block_t *b;
  size_t n, cap;
} blocks_t;

static int add_block(blocks_t *bs, hsize_t row, hsize_t len, int col) {
  CHECK(grow((void **)&bs->b, &bs->cap, bs->n + 1, sizeof *bs->b));
  bs->b[bs->n++] = (block_t){.row = row, .len = len, .col = col};
  return SALTO_OK;
}

/* Row row of column col, after those of smaller rows: the block of the
 * column's last row (open[col], with one per column; NULL: a single column)
 * grows if row follows it. */
static int add_row(blocks_t *bs, size_t *open, hsize_t row, int col) {
  const size_t last = open ? open[col] : bs->n - 1; /* SIZE_MAX: none */
  if (last < bs->n && bs->b[last].row + bs->b[last].len == row) {
    ++bs->b[last].len;
    return SALTO_OK;
  }
  if (open)
    open[col] = bs->n;
  return add_block(bs, row, 1, col);
}

/* The blocks of the samples this rank keeps (entries by sample, then grain). */
static int entry_blocks(const trajectory_t *t, blocks_t *bs) {
  size_t *open = malloc(((size_t)t->n + 1) * sizeof *open); /* each grain's last block */
  if (!open)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the trajectories");
  for (int k = 0; k < t->n; ++k)
    open[k] = SIZE_MAX;
  int rc = SALTO_OK;
  for (size_t e = 0; e < t->nentry && !rc; ++e)
    rc = add_row(bs, open, t->entry[e].sample, t->entry[e].grain);
  free(open);
  return rc;
}

/* The blocks of the collisions it keeps (by their place). */
static int collision_blocks(const trajectory_t *t, blocks_t *bs) {
  for (size_t q = 0; q < t->nkept; ++q)
    CHECK(add_row(bs, NULL, t->col[q].index, 0));
  return SALTO_OK;
}

/* Selects the blocks in space, of rank 1 (rows), 2 (rows x 3) or 3 (rows x
 * grains x 3); none without blocks. */
static herr_t select_blocks(hid_t space, int rank, const blocks_t *bs) {
  if (bs->n == 0)
    return H5Sselect_none(space);
  for (size_t q = 0; q < bs->n; ++q) {
    const block_t *b = &bs->b[q];
    const hsize_t start[3] = {b->row, rank == 3 ? (hsize_t)b->col : 0, 0};
    const hsize_t count[3] = {b->len, rank == 3 ? 1 : 3, 3};
    if (H5Sselect_hyperslab(space, q == 0 ? H5S_SELECT_SET : H5S_SELECT_OR, start, NULL, count,
                            NULL) < 0)
      return -1;
  }
  return 0;
}

/* Collective: dataset name of dims (rank 1 to 3, the same on every rank),
 * this rank's part the blocks, data their values in the file's order. */
static herr_t write_part(hid_t loc, const char *name, hid_t type, int rank, const hsize_t *dims,
                         const blocks_t *bs, const void *data, hid_t xfer) {
  const hid_t fs = H5Screate_simple(rank, dims, NULL);
  const hid_t d = fs < 0 ? -1 : H5Dcreate2(loc, name, type, fs, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  herr_t e = d < 0 ? -1 : 0;
  if (!e && dims[0] > 0) { /* an empty dataset has nothing to select */
    hsize_t values = 0;
    for (size_t q = 0; q < bs->n; ++q)
      values += bs->b[q].len * (rank == 1 ? 1 : 3);
    const hsize_t m = values ? values : 1;
    const hid_t ms = H5Screate_simple(1, &m, NULL);
    e = ms < 0 || select_blocks(fs, rank, bs) < 0 || (!values && H5Sselect_none(ms) < 0) ? -1 : 0;
    if (!e)
      e = H5Dwrite(d, type, ms, fs, xfer, data);
    if (ms >= 0) H5Sclose(ms);
  }
  if (d >= 0) H5Dclose(d);
  if (fs >= 0) H5Sclose(fs);
  return e;
}

static herr_t text_attribute(hid_t loc, const char *name, const char *v) {
  const hid_t ty = H5Tcopy(H5T_C_S1);
  H5Tset_size(ty, strlen(v) + 1);
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(loc, name, ty, sp, H5P_DEFAULT, H5P_DEFAULT);
  const herr_t e = a < 0 ? -1 : H5Awrite(a, ty, v);
  if (a >= 0) H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(ty);
  return e;
}

/* What a rank writes: its blocks, the root's (the whole of a dataset of
 * the grains or of the samples), and room for one dataset's values. */
typedef struct {
  blocks_t entries, collisions, grains, samples;
  double *vec;
  int *ints;
} parts_t;

static void parts_free(parts_t *p) {
  free(p->entries.b);
  free(p->collisions.b);
  free(p->grains.b);
  free(p->samples.b);
  free(p->vec);
  free(p->ints);
}

/* One block of rows [0, n), or none for n = 0. */
static int root_block(blocks_t *bs, size_t n) { return n ? add_block(bs, 0, n, 0) : SALTO_OK; }

static int parts_of(const trajectory_t *t, parts_t *p) {
  const size_t most = (t->nentry > t->nkept ? t->nentry : t->nkept) + (size_t)t->n + 1;
  p->vec = malloc(3 * most * sizeof *p->vec);
  p->ints = malloc(most * sizeof *p->ints);
  if (!p->vec || !p->ints)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the trajectories");
  CHECK(entry_blocks(t, &p->entries));
  CHECK(collision_blocks(t, &p->collisions));
  if (t->rank == 0)
    CHECK(root_block(&p->grains, (size_t)t->n));
  if (t->rank == 0)
    CHECK(root_block(&p->samples, t->nsample));
  return SALTO_OK;
}

/* Collective: every rank keeps its records in one place (trajectory_record
 * hands each out once), so that together they fill the file. */
static int check_complete(const trajectory_t *t) {
  const unsigned long long mine[2] = {t->nentry, t->nkept};
  unsigned long long all[2];
  MPI_Allreduce(mine, all, 2, MPI_UNSIGNED_LONG_LONG, MPI_SUM, t->comm);
  if (all[0] != (unsigned long long)t->nsample * (unsigned long long)t->n || all[1] != t->ncol)
    return err_set(SALTO_ERR_SYSTEM, "the ranks keep %llu grain samples and %llu collisions, "
                   "not the record's %zu x %d and %zu", all[0], all[1], t->nsample, t->n, t->ncol);
  return SALTO_OK;
}

#define H5_ALL(call)                                                                      \
  do {                                                                                    \
    if ((rc = err_agree(t->comm, (call) < 0 ? err_set(SALTO_ERR_SYSTEM, "%s",             \
                                                      io_h5_reason(#call))                \
                                            : SALTO_OK)) != 0)                            \
      goto done;                                                                          \
  } while (0)

static int write_series(const trajectory_t *t, hid_t file, const parts_t *p, hid_t xfer) {
  static const char *names[SERIES] = {"position", "velocity", "angular_velocity", "force",
                                      "torque"};
  int rc = SALTO_OK;
  const hsize_t dims[3] = {t->nsample, (hsize_t)t->n, 3};
  for (int s = 0; s < SERIES; ++s) {
    for (size_t e = 0; e < t->nentry; ++e)
      memcpy(&p->vec[3 * e], &t->series[e * ROW + 3 * s], 3 * sizeof *p->vec);
    H5_ALL(write_part(file, names[s], H5T_NATIVE_DOUBLE, 3, dims, &p->entries, p->vec, xfer));
  }
done:
  return rc;
}

static int write_collisions(const trajectory_t *t, hid_t file, const parts_t *p, hid_t xfer) {
  int rc = SALTO_OK;
  hid_t grp = -1;
  H5_ALL(grp = H5Gcreate2(file, "collisions", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  const hsize_t d1[1] = {t->ncol}, d2[2] = {t->ncol, 3};
  for (size_t q = 0; q < t->nkept; ++q)
    p->vec[q] = t->col[q].time;
  H5_ALL(write_part(grp, "time", H5T_NATIVE_DOUBLE, 1, d1, &p->collisions, p->vec, xfer));
  static const char *int_names[3] = {"grain", "partner_kind", "partner"};
  for (int f = 0; f < 3; ++f) {
    for (size_t q = 0; q < t->nkept; ++q)
      p->ints[q] = f == 0 ? t->col[q].grain : f == 1 ? t->col[q].kind : t->col[q].partner;
    H5_ALL(write_part(grp, int_names[f], H5T_NATIVE_INT, 1, d1, &p->collisions, p->ints, xfer));
  }
  static const char *vec_names[4] = {"normal", "impulse", "velocity_before", "velocity_after"};
  for (int f = 0; f < 4; ++f) {
    for (size_t q = 0; q < t->nkept; ++q) {
      const collision_t *c = &t->col[q];
      const double *v = f == 0 ? c->normal : f == 1 ? c->impulse : f == 2 ? c->before : c->after;
      memcpy(&p->vec[3 * q], v, 3 * sizeof *v);
    }
    H5_ALL(write_part(grp, vec_names[f], H5T_NATIVE_DOUBLE, 2, d2, &p->collisions, p->vec, xfer));
  }
done:
  if (grp >= 0) H5Gclose(grp);
  return rc;
}

/* Collective: the file at tmp. */
static int write_file(const trajectory_t *t, const char *tmp, const char *scene_text,
                      const parts_t *p) {
  hid_t file = io_h5_create_collective(tmp, t->comm), grp = -1, xfer = -1;
  int rc = err_agree(t->comm, file < 0 ? err_set(SALTO_ERR_SYSTEM, "%s", io_h5_reason("H5Fcreate"))
                                       : SALTO_OK);
  if (rc)
    goto done;
  H5_ALL(xfer = H5Pcreate(H5P_DATASET_XFER));
  H5_ALL(H5Pset_dxpl_mpio(xfer, H5FD_MPIO_COLLECTIVE));
  H5_ALL(text_attribute(file, "scene", scene_text));
  H5_ALL(text_attribute(file, "git_revision", SALTO_GIT_REV));
  H5_ALL(text_attribute(file, "time_unit", "s"));
  H5_ALL(text_attribute(file, "length_unit", "m"));
  H5_ALL(grp = H5Gcreate2(file, "grains", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  const hsize_t g1[1] = {(hsize_t)t->n}, n1[1] = {t->nsample};
  for (int k = 0; k < t->n; ++k)
    p->ints[k] = (int)t->id[k];
  H5_ALL(write_part(grp, "id", H5T_NATIVE_INT, 1, g1, &p->grains, p->ints, xfer));
  H5_ALL(write_part(grp, "radius", H5T_NATIVE_DOUBLE, 1, g1, &p->grains, t->radius, xfer));
  H5_ALL(write_part(grp, "density", H5T_NATIVE_DOUBLE, 1, g1, &p->grains, t->density, xfer));
  H5_ALL(write_part(file, "time", H5T_NATIVE_DOUBLE, 1, n1, &p->samples,
                    t->time ? (const void *)t->time : p->vec, xfer));
  H5_ALL(write_part(file, "step", H5T_NATIVE_LONG, 1, n1, &p->samples,
                    t->step ? (const void *)t->step : p->vec, xfer));
  if (!(rc = write_series(t, file, p, xfer)))
    rc = write_collisions(t, file, p, xfer);
done:
  if (grp >= 0) H5Gclose(grp);
  if (xfer >= 0) H5Pclose(xfer);
  return io_h5_close_collective(file, t->comm, rc);
}

int trajectory_write(const trajectory_t *t, const char *path, const char *scene_text) {
  char tmp[4200];
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  parts_t p = {0};
  int rc = check_complete(t);
  if (!rc)
    rc = err_agree(t->comm, parts_of(t, &p));
  if (!rc)
    rc = write_file(t, tmp, scene_text, &p);
  parts_free(&p);
  return io_commit_tmp(path, tmp, t->comm, rc);
}

/* ---- checkpoints ---- */

typedef struct {
  unsigned char *p;
  size_t len, cap, at;
  int bad;
} bytes_t;

static void put(bytes_t *b, const void *v, size_t n) {
  if (b->bad || n == 0) /* v may be NULL then: memcpy must not see it */
    return;
  if (b->len + n > b->cap) {
    size_t cap = b->cap ? 2 * b->cap : 4096;
    while (cap < b->len + n)
      cap *= 2;
    unsigned char *q = realloc(b->p, cap);
    if (!q) {
      b->bad = 1;
      return;
    }
    b->p = q;
    b->cap = cap;
  }
  memcpy(b->p + b->len, v, n);
  b->len += n;
}

static void get(bytes_t *b, void *v, size_t n) {
  if (n == 0)
    return;
  if (b->bad || b->at + n > b->len) {
    b->bad = 1;
    return;
  }
  memcpy(v, b->p + b->at, n);
  b->at += n;
}

int trajectory_pack(const trajectory_t *t, unsigned char **buf, size_t *len) {
  *buf = NULL;
  *len = 0;
  if (t->rank != 0)
    return SALTO_OK;
  bytes_t b = {0};
  put(&b, &t->n, sizeof t->n);
  put(&b, &t->nsample, sizeof t->nsample);
  put(&b, &t->ncol, sizeof t->ncol);
  for (int k = 0; k < t->n; ++k) {
    const hops_t *h = &t->hops[k];
    put(&b, &h->contacts, sizeof h->contacts);
    put(&b, &h->hops, sizeof h->hops);
    put(&b, &h->x_hit, sizeof h->x_hit);
    put(&b, &h->x_last, sizeof h->x_last);
    put(&b, &h->vz, sizeof h->vz);
    put(&b, &h->top, sizeof h->top);
    put(&b, &h->release_top, sizeof h->release_top);
    put(&b, &h->contact_top, sizeof h->contact_top);
    put(&b, &h->overall_top, sizeof h->overall_top);
    put(&b, h->height, (size_t)h->hops * sizeof *h->height);
    put(&b, h->length, (size_t)h->hops * sizeof *h->length);
  }
  if (b.bad) {
    free(b.p);
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the trajectories' checkpoint");
  }
  *buf = b.p;
  *len = b.len;
  return SALTO_OK;
}

/* The hops of the record's state (every rank reads them; the root's are the
 * ones it goes on with). */
static int unpack_hops(trajectory_t *t, bytes_t *b) {
  for (int k = 0; k < t->n && !b->bad; ++k) {
    hops_t *h = &t->hops[k];
    get(b, &h->contacts, sizeof h->contacts);
    get(b, &h->hops, sizeof h->hops);
    get(b, &h->x_hit, sizeof h->x_hit);
    get(b, &h->x_last, sizeof h->x_last);
    get(b, &h->vz, sizeof h->vz);
    get(b, &h->top, sizeof h->top);
    get(b, &h->release_top, sizeof h->release_top);
    get(b, &h->contact_top, sizeof h->contact_top);
    get(b, &h->overall_top, sizeof h->overall_top);
    if (!b->bad && (h->hops < 0 || (size_t)h->hops > (b->len - b->at) / (2 * sizeof(double))))
      b->bad = 1;
    const int hops = b->bad ? 0 : h->hops;
    h->hops = 0;
    for (int q = 0; q < hops; ++q)
      CHECK(add_hop(h));
    get(b, h->height, (size_t)hops * sizeof *h->height);
    get(b, h->length, (size_t)hops * sizeof *h->length);
  }
  return SALTO_OK;
}

/* Reads this rank's blocks of dataset name (rank 1 to 3) into data. */
static herr_t read_part(hid_t loc, const char *name, hid_t type, int rank, const blocks_t *bs,
                        void *data) {
  const hid_t d = H5Dopen2(loc, name, H5P_DEFAULT);
  const hid_t fs = d < 0 ? -1 : H5Dget_space(d);
  hsize_t values = 0;
  for (size_t q = 0; q < bs->n; ++q)
    values += bs->b[q].len * (rank == 1 ? 1 : 3);
  const hsize_t m = values ? values : 1;
  const hid_t ms = H5Screate_simple(1, &m, NULL);
  herr_t e = fs < 0 || ms < 0 ? -1 : 0;
  if (!e && values > 0)
    e = select_blocks(fs, rank, bs) < 0 ? -1 : H5Dread(d, type, ms, fs, H5P_DEFAULT, data);
  if (ms >= 0) H5Sclose(ms);
  if (fs >= 0) H5Sclose(fs);
  if (d >= 0) H5Dclose(d);
  return e;
}

/* The length of dataset name along its first axis, if it is of rank
 * dimensions and the rest of its shape is rest[] (grains, 3); -1 else. */
static long long rows_of(hid_t loc, const char *name, int rank, const hsize_t *rest) {
  const hid_t d = H5Dopen2(loc, name, H5P_DEFAULT);
  const hid_t fs = d < 0 ? -1 : H5Dget_space(d);
  hsize_t dims[3] = {0};
  long long rows = fs >= 0 && H5Sget_simple_extent_ndims(fs) == rank &&
                           H5Sget_simple_extent_dims(fs, dims, NULL) == rank
                       ? (long long)dims[0]
                       : -1;
  for (int a = 1; a < rank && rows >= 0; ++a)
    if (dims[a] != rest[a - 1])
      rows = -1;
  if (fs >= 0) H5Sclose(fs);
  if (d >= 0) H5Dclose(d);
  return rows;
}

/* Whether the file holds the record of ns samples and nc collisions of
 * these grains up to the checkpoint's step: NULL if it does (*last: the step
 * of sample ns - 1), else what is wrong. */
static const char *file_wrong(const trajectory_t *t, hid_t f, size_t ns, size_t nc, long step,
                              long *last, char *why, size_t size) {
  static const char *series[SERIES] = {"position", "velocity", "angular_velocity", "force",
                                       "torque"};
  static const char *col[8] = {"collisions/time", "collisions/grain", "collisions/partner_kind",
                               "collisions/partner", "collisions/normal", "collisions/impulse",
                               "collisions/velocity_before", "collisions/velocity_after"};
  const hsize_t grain3[2] = {(hsize_t)t->n, 3}, three[1] = {3};
  const long long samples = rows_of(f, "step", 1, NULL);
  if (rows_of(f, "grains/id", 1, NULL) != t->n || rows_of(f, "time", 1, NULL) != samples)
    return "its grains or samples are not a record of this scene's grains";
  for (int s = 0; s < SERIES; ++s)
    if (rows_of(f, series[s], 3, grain3) != samples)
      return "its time series are not one per sample of this scene's grains";
  const long long collisions = rows_of(f, col[0], 1, NULL);
  for (int q = 1; q < 8; ++q)
    if (rows_of(f, col[q], q < 4 ? 1 : 2, three) != collisions)
      return "its collisions are not one table";
  if (samples < (long long)ns || collisions < (long long)nc) {
    snprintf(why, size, "it holds %lld samples and %lld collisions, fewer than the %zu and %zu "
             "of the checkpoint's record", samples, collisions, ns, nc);
    return why;
  }
  int *id = malloc(((size_t)t->n + 1) * sizeof *id);
  blocks_t all = {0};
  long steps[2] = {-1, -1};
  const char *wrong = id && !root_block(&all, (size_t)t->n) ? NULL : "out of memory";
  if (!wrong && read_part(f, "grains/id", H5T_NATIVE_INT, 1, &all, id) < 0)
    wrong = "its grains cannot be read";
  for (int k = 0; k < t->n && !wrong; ++k)
    if (id[k] != t->id[k])
      wrong = "its grains are not this scene's";
  /* The checkpoint's last sample, and the next one a later write holds. */
  block_t next = {.row = ns ? ns - 1 : 0, .len = ns < (size_t)samples ? 2 : 1};
  const blocks_t tail = {.b = &next, .n = ns > 0};
  if (!wrong && read_part(f, "step", H5T_NATIVE_LONG, 1, &tail, steps) < 0)
    wrong = "its steps cannot be read";
  if (!wrong && ns > 0 && (steps[0] > step || (next.len == 2 && steps[1] <= step))) {
    snprintf(why, size, "its sample %zu is at step %ld, not the checkpoint's last up to step %ld",
             ns, steps[0], step);
    wrong = why;
  }
  *last = steps[0];
  free(id);
  free(all.b);
  return wrong;
}

/* The samples [0, ns) of the grains this rank holds (t->held), in the order
 * of sample then grain. */
static int read_samples(trajectory_t *t, hid_t f, size_t ns) {
  static const char *names[SERIES] = {"position", "velocity", "angular_velocity", "force",
                                      "torque"};
  blocks_t bs = {0};
  size_t held = 0;
  for (int k = 0; k < t->n; ++k)
    if (t->held[k]) {
      CHECK(add_block(&bs, 0, ns, k));
      ++held;
    }
  size_t cap = t->capentry;
  int rc = grow((void **)&t->entry, &cap, ns * held, sizeof *t->entry);
  cap = t->capentry;
  if (!rc)
    rc = grow((void **)&t->series, &cap, ns * held, ROW * sizeof *t->series);
  t->capentry = cap;
  double *buf = rc ? NULL : malloc((ns * held + 1) * 3 * sizeof *buf);
  if (!rc && !buf)
    rc = err_set(SALTO_ERR_SYSTEM, "out of memory for the trajectories");
  for (int s = 0; s < SERIES && !rc && ns > 0; ++s) {
    if (read_part(f, names[s], H5T_NATIVE_DOUBLE, 3, &bs, buf) < 0) {
      rc = err_set(SALTO_ERR_INPUT, "dataset %s: %s", names[s], io_h5_reason("H5Dread"));
      break;
    }
    for (size_t e = 0; e < ns * held; ++e)
      memcpy(&t->series[e * ROW + 3 * s], &buf[3 * e], 3 * sizeof *buf);
  }
  for (size_t q = 0, e = 0; q < ns && !rc; ++q)
    for (int k = 0; k < t->n; ++k)
      if (t->held[k])
        t->entry[e++] = (entry_t){.sample = q, .grain = k};
  t->nentry = rc ? 0 : ns * held;
  free(buf);
  free(bs.b);
  return rc;
}

/* The root: the samples' times and steps [0, ns). */
static int read_times(trajectory_t *t, hid_t f, size_t ns) {
  if (t->rank != 0 || ns == 0)
    return SALTO_OK;
  size_t cap = t->captime;
  CHECK(grow((void **)&t->time, &cap, ns, sizeof *t->time));
  cap = t->captime;
  CHECK(grow((void **)&t->step, &cap, ns, sizeof *t->step));
  t->captime = cap;
  blocks_t bs = {0};
  CHECK(root_block(&bs, ns));
  const int bad = read_part(f, "time", H5T_NATIVE_DOUBLE, 1, &bs, t->time) < 0 ||
                  read_part(f, "step", H5T_NATIVE_LONG, 1, &bs, t->step) < 0;
  free(bs.b);
  return bad ? err_set(SALTO_ERR_INPUT, "dataset time or step: %s", io_h5_reason("H5Dread"))
             : SALTO_OK;
}

/* This rank's share of the collisions [0, nc): an even split by place. */
static int read_collisions(trajectory_t *t, hid_t f, size_t nc) {
  const size_t lo = nc * (size_t)t->rank / (size_t)t->size;
  const size_t hi = nc * ((size_t)t->rank + 1) / (size_t)t->size, m = hi - lo;
  CHECK(grow((void **)&t->col, &t->capcol, m, sizeof *t->col));
  blocks_t bs = {0};
  if (m > 0)
    CHECK(add_block(&bs, lo, m, 0));
  double *vec = calloc(3 * m + 1, sizeof *vec); /* zeroed: H5Dread fills it unseen */
  int *ints = calloc(m + 1, sizeof *ints);
  int rc = vec && ints ? SALTO_OK : err_set(SALTO_ERR_SYSTEM, "out of memory for the trajectories");
  static const char *names[8] = {"collisions/time", "collisions/grain",
                                 "collisions/partner_kind", "collisions/partner",
                                 "collisions/normal", "collisions/impulse",
                                 "collisions/velocity_before", "collisions/velocity_after"};
  for (int f8 = 0; f8 < 8 && !rc && m > 0; ++f8) {
    const int vector = f8 >= 4;
    if (read_part(f, names[f8], f8 >= 1 && f8 < 4 ? H5T_NATIVE_INT : H5T_NATIVE_DOUBLE,
                  vector ? 2 : 1, &bs, f8 >= 1 && f8 < 4 ? (void *)ints : (void *)vec) < 0) {
      rc = err_set(SALTO_ERR_INPUT, "dataset %s: %s", names[f8], io_h5_reason("H5Dread"));
      break;
    }
    for (size_t q = 0; q < m; ++q) {
      collision_t *c = &t->col[q];
      c->index = lo + q;
      if (f8 == 0)
        c->time = vec[q];
      else if (f8 < 4)
        *(f8 == 1 ? &c->grain : f8 == 2 ? &c->kind : &c->partner) = ints[q];
      else
        memcpy(f8 == 4 ? c->normal : f8 == 5 ? c->impulse : f8 == 6 ? c->before : c->after,
               &vec[3 * q], 3 * sizeof *vec);
    }
  }
  t->nkept = rc ? 0 : m;
  free(vec);
  free(ints);
  free(bs.b);
  return rc;
}

/* The records up to the checkpoint at step from path, each rank its part:
 * ns samples, less the stopped run's last at its end if it is off the
 * cadence every and the run goes on to end (an uninterrupted run has no
 * sample there), and nc collisions. */
static int read_records(trajectory_t *t, const char *path, size_t ns, size_t nc, long step,
                        long every, long end) {
  const hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0)
    return err_set(SALTO_ERR_INPUT, "%s: cannot open: %s; a restart reads the trajectories up "
                   "to its checkpoint there", path, io_h5_reason("H5Fopen"));
  char why[256];
  long last = -1;
  const char *wrong = file_wrong(t, f, ns, nc, step, &last, why, sizeof why);
  int rc = wrong ? err_set(SALTO_ERR_INPUT, "%s: %s", path, wrong) : SALTO_OK;
  if (!rc && ns > 0 && last == step && step % every != 0 && end > step)
    --ns;
  t->nsample = ns;
  if (!rc)
    rc = read_samples(t, f, ns);
  if (!rc)
    rc = read_times(t, f, ns);
  if (!rc)
    rc = read_collisions(t, f, nc);
  H5Fclose(f);
  if (rc && !wrong) {
    char reason[1024];
    snprintf(reason, sizeof reason, "%s", err_message());
    rc = err_set(rc, "%s: %s", path, reason);
  }
  return rc;
}

int trajectory_unpack(trajectory_t *t, const unsigned char *buf, size_t len) {
  bytes_t b = {.p = (unsigned char *)buf, .len = len};
  int n = -1;
  get(&b, &n, sizeof n);
  get(&b, &t->nsample, sizeof t->nsample);
  get(&b, &t->ncol, sizeof t->ncol);
  if (b.bad || n != t->n)
    return err_set(SALTO_ERR_INPUT, "the checkpoint's trajectories are of %d grains, not %d", n, t->n);
  CHECK(unpack_hops(t, &b));
  if (b.bad || b.at != len)
    return err_set(SALTO_ERR_INPUT, "the checkpoint's trajectories are damaged");
  return SALTO_OK;
}

int trajectory_read(trajectory_t *t, const coupling_t *c, const char *path, long step, long every,
                    long end) {
  int count;
  const int *status;
  coupling_grains(c, &status, &count);
  for (int k = 0; k < t->n; ++k)
    t->held[k] = holds(t, c, k, status);
  return err_agree(t->comm, read_records(t, path, t->nsample, t->ncol, step, every, end));
}
