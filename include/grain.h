/* grain: the mechanics of the moving grains (glass spheres), without the fluid.
 *
 * Newton's equations of each grain are integrated with the leap-frog scheme
 * the paper chooses (Dolansky et al., "Particle motion"; Allen and Tildesley
 * 1987): second order, time reversible, exact for a constant force. Contacts
 * with other grains, the fixed spheres of the bed and the pipe wall are
 * instantaneous impulses, m (v - v') = J (the paper's Eq. 9), from the
 * standard rigid-sphere model with restitution and Coulomb friction (Crowe,
 * Sommerfeld and Tsuji 1998, ch. 5; Lukerchenko et al. 2009), or, for dense
 * beds, soft spheres' spring-dashpots in sub-steps (grain_contact_model_t).
 *
 * Units: any consistent set (the caller uses lattice units). No MPI here: a
 * rank steps the grains it owns with the obstacles it knows.
 *
 * Time levels (leap-frog, step dt, t_n = n dt). Between calls:
 *   x        = x(t_n)            position of the centre
 *   v, w     = v(t_n - dt/2)     velocity, angular velocity (half steps)
 *   f, t     = F(t_n), T(t_n)    hydrodynamic force and torque about the centre,
 *                                 evaluated by the caller with the grain at x(t_n)
 * grain_step() leaves x = x(t_n+1), v, w = at t_n + dt/2, collisions included;
 * it reads f and t and leaves them as they were. */
#ifndef SALTO_GRAIN_H
#define SALTO_GRAIN_H

#include "geometry.h"

/* Plain data, no pointers: sent over MPI and written to HDF5 as it is. */
typedef struct {
  long id;                /* unique: fixes the order of the contacts */
  double radius, density;
  double x[3], v[3], w[3]; /* position, velocity, angular velocity (see the time levels) */
  double f[3], t[3];      /* hydrodynamic force and torque of the step, set by the caller */
} grain_t;

/* The normal restitution of a collision: the same at every speed, or lowered
 * by the film of fluid the grain pushes out (grain_restitution). */
typedef enum { GRAIN_RESTITUTION_CONSTANT = 0, GRAIN_RESTITUTION_STOKES = 1 } grain_restitution_t;

/* The force of the film between two surfaces closer than the lattice resolves:
 * none, or the correction of Nguyen and Ladd 2002 (grain_lubrication). */
typedef enum { GRAIN_LUBRICATION_NONE = 0, GRAIN_LUBRICATION_NGUYEN_LADD = 1 } grain_lubrication_t;

/* How contacts act: instantaneous impulses (the paper's Eq. 9), or a soft
 * sphere's spring-dashpot, linear or Hertzian, with a tangential spring
 * held to the Coulomb limit, integrated in sub-steps of the grain step
 * (grain_substeps). */
typedef enum { GRAIN_CONTACT_IMPULSE = 0, GRAIN_CONTACT_LINEAR = 1,
               GRAIN_CONTACT_HERTZ = 2 } grain_contact_model_t;

typedef struct {
  double restitution;     /* e, normal: 1 elastic (the paper: about 1); e_dry with stokes */
  double friction;        /* mu, Coulomb (the paper: 0.8 for glass) */
  double gravity[3];      /* acceleration */
  double fluid_density;   /* buoyancy: the body force is (density - fluid_density) V g */
  /* The fluid's body acceleration, where a body force stands for a mean
   * pressure gradient (-grad p = fluid_density fluid_acceleration): the
   * lattice's pressure is uniform then, so the momentum exchange misses the
   * force fluid_density V fluid_acceleration that the gradient puts on a grain. */
  double fluid_acceleration[3];
  double viscosity;       /* dynamic, of the fluid: the Stokes number and the lubrication */
  grain_restitution_t restitution_model;
  double stokes_scale;    /* St_e of e = e_dry exp(-St_e / St) (Legendre et al. 2006: 35) */
  grain_lubrication_t lubrication;
  double lubrication_range; /* h_c: the lattice resolves the film wider than this */
  double roughness;       /* h_min: the force is that of this gap at any narrower one */
  grain_contact_model_t contact_model;
  /* linear: a binary collision lasts contact_time, k_n and the damping set
   * per pair from it and the restitution (grain_step). */
  double contact_time;
  double youngs_modulus, poisson_ratio; /* hertz: of the grains, the bed and the walls alike */
} grain_params_t;

/* The soft models' memory between steps: the tangential spring of every
 * contact that lasts, by (grain id, partner kind, partner); the caller keeps
 * it from step to step (zero-initialised; grain_history_free). */
typedef struct {
  long id, partner;
  int kind;
  double xi[3];           /* the spring's stretch, in the contact plane */
} grain_spring_t;

typedef struct {
  grain_spring_t *s;
  int n, cap;
} grain_history_t;

void grain_history_free(grain_history_t *h);

/* The bed spheres sorted into a grid for the contact search (grain.c). */
typedef struct grain_bed_s grain_bed_t;

/* What a grain can hit besides other grains; every pointer is borrowed. */
typedef struct {
  const geometry_sphere_t *spheres; /* fixed (the bed), immovable */
  int nspheres;
  const grain_bed_t *bed; /* the spheres' grid (grain_bed_build); NULL: each grain_step
                             builds its own, O(nspheres) */
  double pipe_radius;     /* inner cylinder along x; <= 0: no pipe */
  double pipe_axis[2];    /* (y, z) of its axis */
  double period_x;        /* periodic length along x (nearest image); 0: not periodic */
  double gap;             /* surfaces are in contact this far apart (0: touching) */
  double box[3];          /* the box's size: its sides are the planes x_a = 0 and x_a = box[a] */
  int closed[3][2];       /* 1: the side at 0 ([a][0]) or at box[a] ([a][1]) is a plane the
                             grains collide with (as with the bed) */
} grain_world_t;

/* The world of a geometry box: the pipe of diameter box->pipe_diameter centred
 * in the y-z box (as geometry.c places it), x periodic if the box is; its
 * sides are open (the caller closes those that are walls). */
grain_world_t grain_world_from_box(const geometry_box_t *box, const geometry_sphere_t *spheres,
                                   int nspheres);

/* The grid of world's spheres, for a world whose spheres stay put and that
 * many steps share (set it as world->bed); grain_bed_free. Fails with
 * SALTO_ERR_SYSTEM (out of memory). */
int grain_bed_build(const grain_world_t *world, grain_bed_t **bed);
void grain_bed_free(grain_bed_t *bed);

enum { GRAIN_PARTNER_GRAIN = 0, GRAIN_PARTNER_SPHERE = 1, GRAIN_PARTNER_WALL = 2,
       GRAIN_PARTNER_SIDE = 3 /* a closed side of the box */ };

/* One contact that carried an impulse, seen from grain grain_id (a contact
 * between two grains is reported twice, once from each). */
typedef struct {
  long grain_id;
  int partner_kind;       /* GRAIN_PARTNER_* */
  int resting;            /* 1: slower than the step's forces, made inelastic (grain_step) */
  long partner;           /* grain: its id; sphere: index in world->spheres; wall: 0;
                             side: 2 a + (0 at x_a = 0, 1 at x_a = box[a]) */
  double normal[3];       /* unit, from the partner into this grain, at the time of impact */
  double impulse[3];      /* J on this grain: normal and friction */
  /* This grain's velocities before and after all the contacts of the step
   * (after the kick; with several contacts they share the change). */
  double v_before[3], v_after[3], w_before[3], w_after[3];
} grain_contact_t;

typedef void (*grain_contact_log_fn)(void *ctx, const grain_contact_t *c);

double grain_mass(const grain_t *g);     /* density 4/3 pi r^3 */
double grain_inertia(const grain_t *g);  /* 2/5 m r^2, solid sphere */

/* Translational and rotational kinetic energy plus the potential of the net
 * body force, -(density - fluid_density) V g.x, summed over the grains. With
 * the stored half-step velocities (a diagnostic, exact only without forces). */
double grain_energy(const grain_t *g, int n, const grain_params_t *p);

/* The terminal Reynolds number of a sphere of Archimedes number
 * Ar = g d^3 |rho_p/rho_f - 1| / nu^2 on the standard drag curve: where its
 * weight in the fluid balances the drag. */
double grain_terminal_reynolds(double archimedes);

/* The Stokes number of an approach at normal speed vn of the effective mass m
 * and radius a (a1 a2 / (a1 + a2) for two spheres, a for a sphere on a wall):
 * St = m vn / (6 pi mu a^2), = (rho_p / rho_f) Re / 9 on a wall. */
double grain_stokes_number(double m, double a, double vn, double mu);

/* The normal restitution at Stokes number st: p->restitution for constant;
 * for stokes, e_dry exp(-St_e / St) (Legendre et al. 2006, the fit of the
 * measurements of Gondret et al. 2002 and Joseph et al. 2001: no rebound
 * below St of about 10, e_dry as St grows). */
double grain_restitution(const grain_params_t *p, double st);

/* The lubrication correction at gap h between surfaces of effective radius a:
 * the force on a grain is -k v_n n, v_n the normal velocity of its surface
 * relative to the partner's (negative approaching) and n from the partner,
 * with k = 6 pi mu a^2 (1/max(h, h_min) - 1/h_c) for h < h_c, 0 beyond (Nguyen
 * and Ladd 2002; Brandle de Motta et al. 2013): the part of the film's force
 * the lattice misses below a cell. 0 without lubrication. */
double grain_lubrication(const grain_params_t *p, double a, double h);

/* Starts the leap-frog: takes v, w as the velocities at t_0 and moves them
 * back half a kick, v(-dt/2) = v(0) - a(0) dt/2, with a(0) from f, t and the
 * body force (contact forces ignored: start a resting grain with v = w = 0). */
void grain_start(grain_t *g, int n, const grain_params_t *p, double dt);

/* The velocities at the time level of x, v(t_n) = v(t_n - dt/2) + a dt/2,
 * with the force f the grain holds (the last step's) and the body force: the
 * release velocity right after grain_start, to second order after a step. */
void grain_synchronised(const grain_t *g, const grain_params_t *p, double dt, double v[3],
                        double w[3]);

/* The soft models' sub-steps in a step of dt: the duration of a binary
 * collision over 20 (linear: contact_time; hertz: that of the fastest
 * approach the step can hold, grain_step), at least 1; 1 for impulses. */
int grain_substeps(const grain_t *g, int n, const grain_params_t *p, double dt);

/* How far from its centre grain g can reach in a step of dt: its radius plus
 * the drift of its kicked velocity (the contacts' own corrections aside). */
double grain_reach(const grain_t *g, const grain_params_t *p, double dt);

/* One leap-frog step of all the grains (time levels above):
 *  1. kick: v += (f + body force)/m dt, w += t/I dt; with lubrication, then
 *     each pair closer than h_c (at x(t)) gets the impulse of its force
 *     over dt, implicit in the normal velocity (g_n -> g_n / (1 + k dt / m_n)),
 *     so that it slows an approach and never reverses it;
 *  2. drift: x += v dt;
 *  3. contacts: every pair whose straight drift brought it into contact
 *     (grain-grain, grain-sphere, grain-wall, grain-side) gets an impulse at the
 *     time of impact, solved for all contacts together (see grain.c), with
 *     the restitution of grain_restitution at the approach; a contact slower
 *     than twice the velocity the step's forces give is resting and inelastic;
 *  4. each grain's position is corrected for the time it moved after the
 *     impact with the new velocity, then any overlap left is projected out
 *     along the normal (between two grains split by mass, so that their centre
 *     of mass stays), so no overlap survives the step.
 * With a soft model, 2 to 4 are instead grain_substeps sub-steps of the
 * contact forces (symplectic Euler: v += F/m h, then x += v h), the
 * springs kept in history (not NULL) across steps; no overlap is projected
 * out (the overlap is the force).
 * Deterministic: contacts in the order of grain id, partner kind, partner
 * index; the result per id does not depend on the order of the array.
 * log (may be NULL) receives every contact that carried an impulse (soft:
 * once per contact, in the step it begins, with the impulse of its force
 * over the rest of that step, not over its duration; the springs carried in
 * history are of contacts already logged; a contact that ends and begins
 * again within one step is logged once in it).
 * Fails with SALTO_ERR_SYSTEM (out of memory) or SALTO_ERR_INPUT (ids not
 * unique; a soft model without a history, with e = 0, or without its
 * contact time or modulus), leaving the grains as they were. */
int grain_step(grain_t *g, int n, const grain_world_t *world, const grain_params_t *p, double dt,
               grain_history_t *history, grain_contact_log_fn log, void *log_ctx);

/* Puts x[0] into [0, period_x) when x is periodic (the step itself only
 * needs nearest images; the owner of a grain may want it wrapped). */
void grain_wrap(grain_t *g, int n, const grain_world_t *world);

#endif
