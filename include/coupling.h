/* coupling: moving grains in the fluid, both in one lattice Boltzmann frame.
 *
 * Depends on the fluid (lbm) and on the grains' mechanics (grain); neither
 * depends on it. Every step, once the fluid's links are complete, bounce-back
 * on the links from fluid cells to cells inside a grain, with the moving-wall
 * term, and the momentum exchange each link carries. After every step pair:
 *  1. the root rank sums the contributions per grain, exactly (fixed point,
 *     so the sum does not depend on how the links fall on the ranks) and
 *     returns each grain's force to its owner, the rank whose slab holds
 *     its centre; the owners move their grains with the pair's mean force
 *     and their contacts (grain_step: leap-frog with a step of 2, the
 *     paper's Eq. 9; the grains that may touch one another form a cluster,
 *     stepped whole by the owner of its lowest-id grain), hand a grain
 *     whose centre crossed a slab face
 *     to the next rank and send its state to the ranks its shell reaches
 *     (ghosts; coupling.c, "ownership");
 *  2. the solid mask follows the grains: a cell a grain leaves is refilled,
 *     the momentum of a cell it covers or uncovers goes to or comes from it.
 * Every step pair by default (update_steps 2); every step is a choice. Why
 * pairs: near the bed at tau close to 1/2, the thin film of fluid under a
 * grain answers a change of the grain's velocity within one step, pushing
 * back the next; a grain moved every step rang at the period of two steps
 * (in the paper's coarse scene the force alternated by 0.1 N, 60 times the
 * grain's weight; coupling_ringing() measures it, jobs/coupling_update.sh for
 * each operator). The pair's mean force has no such component. Timing: the
 * update at step t moves the grain to x(t + dt) and its velocity to
 * v(t + dt/2), collisions included; the mask is placed at x(t + dt) and the
 * links move at v(t + dt/2) for the steps to t + dt, so the force summed
 * there is the one at the position of the next kick, and a collision's new
 * velocity reaches the fluid in the very next step.
 *
 * The cells inside a grain are swept like fluid, so the fast path has no
 * branch for them; what they send out is replaced at the links and a cell
 * leaving a grain is refilled. (A fixed wall's interpolated link whose cell
 * behind a grain covers still reads it: only within a cell of a contact.)
 * Lattice units. */
#ifndef SALTO_COUPLING_H
#define SALTO_COUPLING_H

#include <stdint.h>

#include "grain.h"
#include "lbm.h"

typedef enum {
  COUPLING_LADD,    /* link bounce-back with the moving-wall term (Ladd 1994; Aidun et al. 1998) */
  COUPLING_DIFFUSE, /* Ladd's returning mass, sent back as the equilibrium at the wall's
                       velocity: a diffuse reflection per cell */
  COUPLING_HDBB     /* the paper's Eq. 5 as written (Krithivasan et al. 2014): bounce-back,
                       then every population of a boundary cell set to f_eq(rho_bar, v) */
} coupling_bounce_t;

typedef enum {
  REFILL_EQUILIBRIUM, /* f_eq(rho, u_b) */
  REFILL_GRAD         /* Grad's approximation with the neighbours' stress (the paper's Eq. 6) */
} coupling_refill_t;

typedef enum {
  EXCHANGE_STANDARD, /* momentum exchange (the paper's Eq. 8) */
  EXCHANGE_GALILEAN  /* in the frame of the wall (Wen et al. 2014) */
} coupling_exchange_t;

typedef enum {
  MOTION_FREE,     /* Newton's equations with the fluid's force and the contacts */
  MOTION_FIXED,    /* held in place (drag on a fixed sphere) */
  MOTION_CONSTANT  /* moved at its release velocity (drag on a translating sphere) */
} coupling_motion_t;

typedef struct {
  coupling_bounce_t bounce;
  int interpolate;       /* the surface where it crosses each link (Bouzidi et al. 2001),
                            not half-way: no staircase */
  coupling_refill_t refill;
  coupling_exchange_t exchange;
  grain_params_t mech;   /* lattice units; fluid_density 1 */
  grain_world_t world;   /* borrowed spheres */
  coupling_motion_t motion;
  int update_steps;      /* the grains move every step (1) or every step pair (2, with
                            the pair's mean force); 0 means 2 */
  int cover_release;     /* the momentum of covered and uncovered cells reaches the grain
                            over this many updates (an exponential release, exact in total);
                            0 or 1: in the update where it happens */
  double lo[3], hi[3];   /* a grain whose centre leaves [lo, hi) on an axis with lo < hi
                            leaves the run (it reached an open end of the box) */
} coupling_options_t;

/* The places a grain source's grain is tried at in turn: g.x, then the next ones. */
enum { COUPLING_PLACES = 8 };

/* A grain and when it enters the flow. */
typedef struct {
  grain_t g;        /* v, w at the release */
  long release_step;
  int wait_for_room; /* a grain source's: its release waits while a moving grain takes its
                        place (a scene's listed grain enters when its time comes) */
  /* wait_for_room: every patience_steps after release_step (0: never) the place it waits
   * for moves on to the next of next_places, and after the last back to g.x. */
  long patience_steps;
  double next_places[COUPLING_PLACES - 1][3];
} coupling_grain_t;

enum { GRAIN_WAITING = 0, GRAIN_MOVING = 1, GRAIN_GONE = 2 };

/* One contact with the step it happened in. */
typedef struct {
  long step;
  grain_contact_t c;
} coupling_contact_t;

typedef struct coupling_s coupling_t;

/* Collective. lb and o's spheres are borrowed; the grains are copied and
 * sorted by id; step is the current one. */
int coupling_create(lbm_t *lb, const coupling_options_t *o, const coupling_grain_t *g, int n,
                    long step, coupling_t **out);
void coupling_free(coupling_t **c);

/* Collective: the grains' part of a step, called after each fluid half step
 * (odd: the second of the pair), once its links are complete and before the
 * next sweep: the links' bounce-back and, at an update, the grains moved and
 * the mask following them. SALTO_ERR_UNSTABLE if the exchange diverged. */
int coupling_after_half(coupling_t *c, int odd);

/* The steps between the grains' updates: their leap-frog step (1 or 2). */
int coupling_update_steps(const coupling_t *c);

/* The fluid's body acceleration from the next grain update on: the mean
 * pressure gradient it stands for pushes the grains (grain_params_t). */
void coupling_set_fluid_acceleration(coupling_t *c, const double g[3]);

/* The grains, their status (GRAIN_*), their count: on the root every
 * grain as of the last update; elsewhere only those the rank owns or holds a
 * ghost of are current. */
const grain_t *coupling_grains(const coupling_t *c, const int **status, int *n);

/* A grain source's grains (those that wait for room): how many, how many
 * have been released and how many are due but still wait, their places taken. */
void coupling_source_counts(const coupling_t *c, int *count, int *released, int *waiting);

/* Whether this rank owns grain k (its index in coupling_grains()): the one
 * rank whose slab held its centre at the last update, also once it has gone;
 * a grain still waiting has no owner. */
int coupling_owns(const coupling_t *c, int k);

/* Collective: every rank's coupling_grains() made the root's (for checks
 * and tests; the run itself never needs it). */
int coupling_share_grains(coupling_t *c);

/* The moving grains this rank owns, the grain steps it has integrated
 * since coupling_create (of the clusters it steps: its lone grains and the
 * contact clusters whose lowest-id grain it owns) and the contact clusters
 * of more than one grain among them. */
void coupling_load(const coupling_t *c, int *owned, long *integrated, long *clusters);

/* The seconds this rank has spent computing for the grains since
 * coupling_create: the bounce-back, the mask and the links, the clusters it
 * integrated and, on the root, the forces, the clusters' search and the
 * gathered table. Not the exchanges nor the waits in them, which take up
 * the slack of the busiest rank and would hide it (summary.json's
 * grains_work_share and grains_root_work_share). */
double coupling_work_seconds(const coupling_t *c);

/* Root only: the amplitude of grain k's force at the period of two updates,
 * half the RMS change of its force from one update to the next, since the
 * start (or restart) of the run; a force that rings shows here. */
double coupling_ringing(const coupling_t *c, int k);

/* Root only: the contacts since the log was last cleared (other ranks: none). */
const coupling_contact_t *coupling_contacts(const coupling_t *c, int *n);
void coupling_clear_contacts(coupling_t *c);

/* qsort's order of the contact log, total: by step, grain, partner, then
 * every other field, so that the log's order never depends on the order the
 * ranks' entries arrive in. */
int coupling_contact_order(const void *a, const void *b);

/* Collective: the momentum of the grains (m v, at the half step) plus what
 * the fluid has handed them that their next kick will add. With the fluid's
 * momentum it is conserved exactly where no other force acts (with the
 * standard exchange: the Galilean one gives the grain what the fluid does not
 * lose, 1% of the grain's momentum over 100 pairs in test_coupling's case). */
int coupling_momentum(const coupling_t *c, double p[3]);

/* The grain containing the centre of global cell (x, y, z): its index in
 * coupling_grains(), or -1. */
int coupling_grain_at(const coupling_t *c, int x, int y, int z);

/* Checkpoints. Collective: the exchange that the grains' next kicks will add
 * (COUPLING_PENDING fixed-point values per grain, summed over the ranks: the
 * links' share, the covered and uncovered cells' share, and what of the
 * latter is still to be released). */
enum { COUPLING_PENDING = 18 };
int coupling_pending(const coupling_t *c, int64_t *total);

/* Collective: sets the grains' states, status and pending exchange (from a
 * checkpoint at step) and rebuilds the mask. */
int coupling_restore(coupling_t *c, const grain_t *g, const int *status, const int64_t *pending,
                     long step);

/* Checkpoints of soft contacts: whether the grains' contacts are soft (their
 * springs last from step to step); collective, every owner's springs
 * gathered on the root, in the history's order (other ranks: none). */
int coupling_soft_contacts(const coupling_t *c);
int coupling_history(coupling_t *c, const grain_history_t **h);

/* Why spring s cannot be one of this run's, NULL if it can: its grain is not
 * a moving one, its partner is none this world holds (another moving
 * grain, a sphere, the pipe's wall, a closed side), or its stretch is not
 * finite. Call after coupling_restore. */
const char *coupling_spring_wrong(const coupling_t *c, const grain_spring_t *s);

/* Sets the springs (n of them, in the history's order, the same on every
 * rank): each rank keeps those of the grains it owns. */
int coupling_restore_history(coupling_t *c, const grain_spring_t *s, int n);

#endif
