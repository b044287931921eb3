/* grain_source: the grains a scene's source releases at a rate (the
 * grains.source_* keys), drawn into the options before anything runs.
 *
 * Grain k of the source (from 0) is due at source_start + k / source_rate.
 * Its place is drawn from one generator seeded by grains.source_seed, in the
 * order of k, and drawn again until it is clear of the bed, the pipe's wall
 * and the box's closed sides: every rank draws the same places, whatever
 * their number. Where the other grains will be at its time is not known
 * here; the coupling holds back a release whose place a moving grain takes
 * (coupling.c, release) until it is clear, and every grains.source_patience
 * moves it on to the next of its COUPLING_PLACES places: those after the
 * first are drawn from the same generator once every grain has its first
 * (so a run in which no grain waits that long is the one before there were
 * more places). */
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>

#include "error.h"
#include "options.h"

/* Draws of one grain's place before the region is called too full of bed
 * and wall to hold a grain: a region with a tenth of its volume clear fails
 * this many draws with a chance of 0.9^200, about 1e-9. */
enum { PLACE_DRAWS = 200 };

typedef struct {
  double rate;            /* grains per second */
  double start;           /* s: the first release */
  int count;
  double lo[3], hi[3];    /* cells: the region of the centres */
  int velocity;           /* 0 rest, 1 given, 2 spread */
  double speed;           /* lattice: source_velocity_x */
  double radius;          /* cells */
  long patience;          /* steps a grain waits at a place before it moves on */
} source_t;

int sim_grain_source_on(const scene_t *s) { return scene_real(s, "grains.source_rate") > 0; }

/* Height of the bed's top, in cells from the box's floor: where source
 * heights are measured from. */
static double base_height(const sim_options_t *o) {
  const double invert = o->pipe_diameter > 0 ? 0.5 * (o->n[2] - o->pipe_diameter) : 0.0;
  return invert + o->bed_top;
}

/* The region along y: source_width about the box's middle, or what the box
 * or the pipe (at the region's height nearest the axis) leaves clear; a
 * place the pipe does not leave clear is drawn again. */
static int region_y(const scene_t *s, const sim_options_t *o, source_t *src) {
  const double dx = o->units.dx, width = scene_real(s, "grains.source_width") / dx;
  const double yc = 0.5 * o->n[1], r = src->radius + o->contact_gap;
  double half = o->periodic[1] ? 0.5 * o->n[1] : 0.5 * o->n[1] - r;
  if (o->pipe_diameter > 0) {
    const double zc = 0.5 * o->n[2];
    const double off = src->lo[2] <= zc && zc <= src->hi[2]
                           ? 0.0 /* the region holds the axis, where the pipe is widest */
                           : fmin(fabs(src->lo[2] - zc), fabs(src->hi[2] - zc));
    const double reach = 0.5 * o->pipe_diameter - r;
    half = fmin(half, reach > off ? sqrt(reach * reach - off * off) : 0.0);
  }
  if (width > 0 && 0.5 * width > half + 1e-9)
    return scene_error(s, "grains.source_width", "%g mm is wider than the %.4g mm the %s leaves "
                       "the grains' centres", width * dx * 1e3, 2 * half * dx * 1e3,
                       o->pipe_diameter > 0 ? "pipe" : "box");
  if (!(half > 0))
    return scene_error(s, "grains.source_height_min", "the release region leaves no room across "
                       "the %s for a grain of %g mm", o->pipe_diameter > 0 ? "pipe" : "box",
                       2 * src->radius * dx * 1e3);
  if (width > 0)
    half = 0.5 * width;
  src->lo[1] = yc - half;
  src->hi[1] = yc + half;
  return SALTO_OK;
}

static int read_region(const scene_t *s, const sim_options_t *o, source_t *src) {
  const double dx = o->units.dx, r = src->radius + o->contact_gap;
  src->lo[0] = scene_real(s, "grains.source_x_min") / dx;
  src->hi[0] = scene_real(s, "grains.source_x_max") / dx;
  if (!(src->hi[0] > src->lo[0]))
    return scene_error(s, "grains.source_x_max", "%g mm is not above grains.source_x_min = %g mm",
                       src->hi[0] * dx * 1e3, src->lo[0] * dx * 1e3);
  const double x_lo = o->periodic[0] ? 0.0 : r, x_hi = o->periodic[0] ? o->n[0] : o->n[0] - r;
  if (src->lo[0] < x_lo - 1e-9 || src->hi[0] > x_hi + 1e-9)
    return scene_error(s, src->hi[0] > x_hi + 1e-9 ? "grains.source_x_max" : "grains.source_x_min",
                       "the region [%g, %g] mm along x reaches beyond the %.4g to %.4g mm the box "
                       "leaves the grains' centres", src->lo[0] * dx * 1e3, src->hi[0] * dx * 1e3,
                       x_lo * dx * 1e3, x_hi * dx * 1e3);
  const double base = base_height(o);
  if (!o->periodic[2] && o->pipe_diameter <= 0 && o->nspheres == 0 &&
      base + scene_real(s, "grains.source_height_min") / dx < r - 1e-9)
    return scene_error(s, "grains.source_height_min", "%g mm puts a grain's centre within a "
                       "radius and the contact gap of the box's floor",
                       scene_real(s, "grains.source_height_min") * 1e3);
  src->lo[2] = base + scene_real(s, "grains.source_height_min") / dx;
  src->hi[2] = base + scene_real(s, "grains.source_height_max") / dx;
  if (src->hi[2] < src->lo[2])
    return scene_error(s, "grains.source_height_max", "%g mm is below grains.source_height_min = "
                       "%g mm", (src->hi[2] - base) * dx * 1e3, (src->lo[2] - base) * dx * 1e3);
  const double top = o->pipe_diameter > 0 ? 0.5 * (o->n[2] + o->pipe_diameter) : o->n[2];
  if (src->hi[2] > top - r + 1e-9)
    return scene_error(s, "grains.source_height_max", "%g mm above the bed puts a grain's centre "
                       "within a radius and the contact gap of the %s's top", (src->hi[2] - base) *
                       dx * 1e3, o->pipe_diameter > 0 ? "pipe" : "box");
  return region_y(s, o, src);
}

static int read_source(const scene_t *s, const sim_options_t *o, source_t *src) {
  const units_t *u = &o->units;
  src->rate = scene_real(s, "grains.source_rate");
  src->start = scene_real(s, "grains.source_start");
  src->count = (int)scene_int(s, "grains.source_count");
  src->radius = 0.5 * scene_real(s, "grains.diameter") / u->dx;
  const double patience = scene_real(s, "grains.source_patience");
  /* At least a step; a patience meant as "never" is held at 2^61 steps, below
   * where lround overflows and a step count plus it would. */
  const double steps = (patience > 0 ? patience : 1 / src->rate) / u->dt;
  src->patience = steps < 1 ? 1 : lround(fmin(steps, 0x1p61));
  src->velocity = scene_choice(s, "grains.source_velocity");
  const double v = scene_real(s, "grains.source_velocity_x");
  src->speed = units_velocity_to_lattice(u, v);
  const double mach = fabs(src->speed) / sqrt(LB_CS2), limit = scene_real(s, "flow.max_mach");
  if (src->velocity > 0 && mach > limit)
    return scene_error(s, "grains.source_velocity_x", "%g m/s is Mach %.3g at this time step, "
                       "above flow.max_mach = %g", v, mach, limit);
  return read_region(s, o, src);
}

/* A centre at x is clear of the pipe's wall and of every bed sphere. */
static int place_clear(const sim_options_t *o, const source_t *src, const double x[3]) {
  const double r = src->radius + o->contact_gap;
  if (o->pipe_diameter > 0 && hypot(x[1] - 0.5 * o->n[1], x[2] - 0.5 * o->n[2]) >
                                  0.5 * o->pipe_diameter - r)
    return 0;
  for (int b = 0; b < o->nspheres; ++b)
    if (sim_distance(x, o->spheres[b].c, o) < r + o->spheres[b].r)
      return 0;
  return 1;
}

static int append(sim_options_t *o, const coupling_grain_t *g) {
  coupling_grain_t *p = realloc(o->grains, ((size_t)o->ngrains + 1) * sizeof *p);
  if (p)
    o->grains = p;
  int *l = p ? realloc(o->grain_lines, ((size_t)o->ngrains + 1) * sizeof *l) : NULL;
  if (!l)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the source's grains");
  o->grain_lines = l;
  o->grain_lines[o->ngrains] = 0;
  o->grains[o->ngrains++] = *g;
  return SALTO_OK;
}

/* A place for grain k (from 0) of the source, drawn until clear. */
static int draw_place(const scene_t *s, const sim_options_t *o, const source_t *src,
                      gsl_rng *rng, int k, double x[3]) {
  int draws = 0;
  do {
    if (++draws > PLACE_DRAWS)
      return scene_error(s, "grains.source_height_min", "no place clear of the bed and the %s "
                         "in %d draws for the source's grain %d: the release region lies in "
                         "them", o->pipe_diameter > 0 ? "pipe's wall" : "box", PLACE_DRAWS, k + 1);
    for (int a = 0; a < 3; ++a)
      x[a] = src->lo[a] + (src->hi[a] - src->lo[a]) * gsl_rng_uniform(rng);
  } while (!place_clear(o, src, x));
  return SALTO_OK;
}

/* Grain k of the source: its first place, its velocity, its time. */
static int draw_grain(const scene_t *s, sim_options_t *o, const source_t *src, gsl_rng *rng,
                      int k) {
  coupling_grain_t g = {.release_step = lround((src->start + k / src->rate) / o->units.dt),
                        .wait_for_room = 1, .patience_steps = src->patience};
  g.g.id = o->ngrains + 1;
  g.g.radius = src->radius;
  g.g.density = scene_real(s, "grains.density") / o->units.density;
  CHECK(draw_place(s, o, src, rng, k, g.g.x));
  if (src->velocity == 1)
    g.g.v[0] = src->speed;
  else if (src->velocity == 2)
    g.g.v[0] = src->speed * (0.5 + 0.5 * gsl_rng_uniform(rng));
  return append(o, &g);
}

int sim_read_grain_source(const scene_t *s, sim_options_t *o) {
  if (!sim_grain_source_on(s))
    return SALTO_OK;
  source_t src = {0};
  CHECK(read_source(s, o, &src));
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  if (!rng)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the grain source");
  gsl_rng_set(rng, (unsigned long)scene_int(s, "grains.source_seed"));
  int rc = SALTO_OK;
  const int first = o->ngrains;
  for (int k = 0; !rc && k < src.count; ++k)
    rc = draw_grain(s, o, &src, rng, k);
  for (int k = 0; !rc && k < src.count; ++k)
    for (int q = 0; !rc && q < COUPLING_PLACES - 1; ++q)
      rc = draw_place(s, o, &src, rng, k, o->grains[first + k].next_places[q]);
  gsl_rng_free(rng);
  return rc;
}
