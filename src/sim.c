#include "sim.h"

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "checkpoint.h"
#include "diag.h"
#include "error.h"
#include "flow_control.h"
#include "initial.h"
#include "io.h"
#include "lbm.h"
#include "mean.h"
#include "report.h"
#include "snapshot.h"
#include "trajectory.h"

struct sim_s {
  MPI_Comm comm;          /* borrowed */
  int rank, size;
  const sim_options_t *o; /* borrowed */
  decomp_t d;
  geometry_t *geo;        /* owned; NULL without pipe and spheres */
  lbm_t *lb;              /* owned */
  coupling_options_t grain_options; /* the coupling's, with the world filled in */
  coupling_t *grains;     /* owned; NULL without grains */
  trajectory_t *trajectory; /* owned: this rank's part of the record */
  long step, start_step; /* now, and where this run began (a restart) */
  int restarted;
  snapshot_series_t *snaps; /* owned; NULL without snapshots */
  mean_t *mean;           /* owned; NULL without a time average */
  double started;         /* MPI_Wtime() at the start of sim_run */
  double wall_seconds;
  timing_t timing;        /* this rank's */
  long tallied;           /* the step the bed's tally has reached */
  diag_totals_t initial;
  double *bed_momentum;   /* owned: per local plane, over the averaging window */
  long bed_steps;         /* steps in that window */
  /* The window's shear in up to IO_BED_BATCHES batches of the averaging window
   * (streamwise momentum, then steps), whose spread gives its standard
   * error; bed_window: the shear window's streamwise momentum in
   * bed_momentum at the last tally. */
  double bed_batches[2 * IO_BED_BATCHES];
  double bed_window;
  int bed_batches_mixed; /* continued with another length past its window's opening: the
                            batches mix the two legs' splits, and give no error */
  double *bed_rest;       /* owned: per local plane, boundary_bed_rest */
  double mean_density;    /* of the fluid, at the last check */
  double density_deviation; /* the largest |mean density - 1| over the checks */
  double late_deviation;  /* the same over the second half of the run */
  flow_control_t flow;    /* with forcing.flow_rate */
  double flow_rate;       /* the flux it measured last, lattice units */
  long flow_unsettled;    /* the last step it measured one more than 1% off the target */
  char failure[1024];
};

/* The scene's initial flow (initial.kind) at global cell g. */
static void initial_flow(void *ctx, const int g[3], double *rho, double u[3], double du[3][3]) {
  const sim_options_t *o = ctx;
  *rho = o->init_density;
  for (int a = 0; a < 3 && o->init != INIT_REST; ++a)
    u[a] = o->init_velocity[a];
  if (o->init == INIT_TAYLOR_GREEN)
    initial_taylor_green(o->n[0], o->init_amplitude, g, rho, u, du);
}

static int init_flow(sim_t *s) {
  const sim_options_t *o = s->o;
  if (o->init == INIT_FIELD) {
    initial_field_target_t t = {.units = &o->units};
    for (int a = 0; a < 3; ++a) {
      t.n[a] = o->n[a];
      t.periodic[a] = o->periodic[a];
      t.g[a] = o->g_lattice[a];
    }
    return initial_field_set(&o->init_source, &t, lbm_field(s->lb), s->d.x0);
  }
  if (o->init != INIT_REST || o->init_density != 1.0)
    initial_set(lbm_field(s->lb), s->d.x0, o->units.tau, initial_flow, (void *)o);
  return SALTO_OK;
}

static void inlet_velocity(void *ctx, int y, int z, double u[3]) {
  const sim_options_t *o = ctx;
  u[0] = o->inlet_u[(size_t)y * o->n[2] + z];
  u[1] = u[2] = 0.0;
}

static int create_geometry(sim_t *s) {
  const sim_options_t *o = s->o;
  if (o->pipe_diameter <= 0 && o->nspheres == 0)
    return SALTO_OK;
  geometry_box_t box = {.pipe_diameter = o->pipe_diameter, .open_outlet = o->open_outlet};
  for (int a = 0; a < 3; ++a) {
    box.n[a] = o->n[a];
    box.periodic[a] = o->periodic[a];
  }
  return geometry_create(&box, o->spheres, o->nspheres, &s->geo);
}

static int create_solver(sim_t *s) {
  const sim_options_t *o = s->o;
  lbm_options_t lo = {
      .collide = {.kind = (collide_kind_t)o->collide_kind, .omega = 1.0 / o->units.tau,
                  .smagorinsky = o->smagorinsky, .trt_magic = o->magic,
                  .g = {o->g_lattice[0], o->g_lattice[1], o->g_lattice[2]}},
      .solid = s->geo ? geometry_cell : NULL, .solid_ctx = s->geo,
      .boundary = {.wall = o->wall, .q = s->geo ? geometry_q : NULL, .q_ctx = s->geo,
                   .inlet = o->inlet_u ? inlet_velocity : NULL, .inlet_ctx = (void *)o,
                   .inlet_kind = o->inlet_kind,
                   .outlet = o->outlet},
      .open_outlet = o->open_outlet};
  return lbm_create_with(&s->d, &lo, &s->lb);
}

/* The invert of the pipe, cells above the box's floor (0 without a pipe). */
static double invert_of(const sim_options_t *o) {
  return o->pipe_diameter > 0 ? 0.5 * (o->n[2] - o->pipe_diameter) : 0.0;
}

static int grain_by_id(const void *a, const void *b) {
  const long x = ((const grain_t *)a)->id, y = ((const grain_t *)b)->id;
  return (x > y) - (x < y);
}

static int create_grains(sim_t *s) {
  const sim_options_t *o = s->o;
  if (o->ngrains == 0)
    return SALTO_OK;
  geometry_box_t box = {.pipe_diameter = o->pipe_diameter};
  for (int a = 0; a < 3; ++a) {
    box.n[a] = o->n[a];
    box.periodic[a] = o->periodic[a];
  }
  s->grain_options = o->coupling;
  grain_world_t *w = &s->grain_options.world;
  *w = grain_world_from_box(&box, o->spheres, o->nspheres);
  w->gap = o->contact_gap;
  memcpy(w->closed, o->coupling.world.closed, sizeof w->closed); /* sim_grains.c's */
  CHECK(coupling_create(s->lb, &s->grain_options, o->grains, o->ngrains, s->step, &s->grains));
  /* The grains as the scene gives them, in the coupling's order (by id): one
   * released later is not yet moving among coupling_grains(), and the record
   * takes its id, radius and density now. */
  grain_t *g = malloc((size_t)o->ngrains * sizeof *g);
  if (!g)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the trajectories");
  for (int k = 0; k < o->ngrains; ++k)
    g[k] = o->grains[k].g;
  qsort(g, (size_t)o->ngrains, sizeof *g, grain_by_id);
  const double step = o->coupling.motion == MOTION_FREE ? coupling_update_steps(s->grains) : 0.0;
  const int rc = trajectory_create(s->comm, &o->units, invert_of(o), o->bed_top,
                                   o->periodic[0] ? (double)o->n[0] : 0.0, &o->coupling.mech,
                                   step, g, o->ngrains, &s->trajectory);
  free(g);
  return rc;
}

/* Collective: the contacts of the last step pair and, at its cadence, a sample. */
static int record_grains(sim_t *s) {
  return trajectory_record(s->trajectory, s->grains, s->step,
                           s->step % s->o->trajectory_interval == 0 || s->step == s->o->steps);
}

int sim_create(MPI_Comm comm, const sim_options_t *o, sim_t **out) {
  *out = NULL;
  sim_t *s = calloc(1, sizeof *s);
  if (!s)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the simulation");
  s->comm = comm;
  s->o = o;
  MPI_Comm_rank(comm, &s->rank);
  MPI_Comm_size(comm, &s->size);
  int rc = decomp_init(&s->d, comm, o->n, o->periodic);
  if (!rc)
    rc = create_geometry(s);
  if (!rc && !(s->bed_momentum = calloc(3 * (size_t)s->d.nx, sizeof *s->bed_momentum)))
    rc = err_set(SALTO_ERR_SYSTEM, "out of memory");
  rc = err_agree(comm, rc);
  if (!rc && !(s->bed_rest = calloc(3 * (size_t)s->d.nx, sizeof *s->bed_rest)))
    rc = err_set(SALTO_ERR_SYSTEM, "out of memory");
  rc = err_agree(comm, rc);
  if (!rc)
    rc = create_solver(s);
  if (!rc) {
    boundary_bed_rest(lbm_boundary(s->lb), s->bed_rest);
    rc = err_agree(comm, init_flow(s));
    if (!rc)
      rc = err_agree(comm, create_grains(s));
  }
  if (!rc && o->mean.from >= 0)
    rc = mean_create(s->lb, &o->mean, &s->mean);
  if (!rc)
    rc = diag_totals(s->lb, &s->initial);
  if (rc) {
    sim_free(&s);
    return rc;
  }
  if (o->flow_rate_lattice > 0)
    flow_control_init(&s->flow, o->flow_rate_lattice, s->initial.fluid_cells / o->n[0],
                      o->control_steps, o->g_lattice[0]);
  *out = s;
  return SALTO_OK;
}

void sim_free(sim_t **sim) {
  if (!sim || !*sim)
    return;
  snapshot_series_free(&(*sim)->snaps);
  mean_free(&(*sim)->mean);
  trajectory_free(&(*sim)->trajectory);
  coupling_free(&(*sim)->grains);
  lbm_free(&(*sim)->lb);
  geometry_free(&(*sim)->geo);
  free((*sim)->bed_momentum);
  free((*sim)->bed_rest);
  free(*sim);
  *sim = NULL;
}

static double total_cells(const sim_options_t *o) { return (double)o->n[0] * o->n[1] * o->n[2]; }

static report_forcing_t forcing_of(const sim_t *s) {
  const sim_options_t *o = s->o;
  if (!(o->flow_rate_lattice > 0))
    return (report_forcing_t){0};
  const units_t *u = &o->units;
  const double q = u->dx * u->dx * u->dx / u->dt; /* lattice flux to m3/s */
  const long last = s->step - s->step % o->control_interval; /* the last measurement */
  const int settled = s->flow_unsettled + o->control_interval <= last;
  return (report_forcing_t){.present = 1, .target = o->flow_rate_lattice * q,
                            .flow_rate = s->flow_rate * q,
                            .acceleration = s->flow.g * u->dx / (u->dt * u->dt),
                            .control_time = o->control_steps * u->dt,
                            .settled_from = settled ? (s->flow_unsettled + o->control_interval) * u->dt
                                                    : -1.0};
}

static void progress_line(const sim_t *s, double elapsed) {
  if (s->rank != 0)
    return;
  const long done = s->step - s->start_step;
  const double mlups = s->initial.fluid_cells * done / elapsed / 1e6;
  const double left = elapsed / done * (s->o->steps - s->step);
  printf("step %*ld/%ld  t = %.6e s  %8.2f MLUPS  left %02d:%02d:%02d  mean density %.6f",
         (int)log10((double)s->o->steps) + 1, s->step, s->o->steps, s->step * s->o->units.dt, mlups,
         (int)(left / 3600), (int)fmod(left / 60, 60), (int)fmod(left, 60), s->mean_density);
  const report_forcing_t f = forcing_of(s); /* how the controller's flow rate settles */
  if (f.present)
    printf("  Q %.5g L/s  g %.4g m/s2", 1e3 * f.flow_rate, f.acceleration);
  printf("\n");
  fflush(stdout);
}

/* Flow speeds at or above the lattice sound speed mean the run has diverged. */
static const double RUNAWAY_SPEED = 0.57735026918962573;

/* The inlet's cosine ramp from rest, at the start of the coming step pair. */
static void ramp_inlet(sim_t *s) {
  if (!s->o->inlet_u)
    return;
  const long T = s->o->inlet_ramp_steps;
  const double scale = s->step >= T ? 1.0 : 0.5 * (1.0 - cos(M_PI * (double)s->step / (double)T));
  boundary_set_inlet_scale(lbm_boundary(s->lb), scale);
}

/* Adds drho to the density of every fluid cell, at rest in its frame (w_i
 * drho to each population; the momentum stays), and to the convective
 * outlet's memory of what it sent. The pressure level of the flow, which a
 * velocity inlet and a convective outlet leave free, is a gauge for an
 * incompressible flow: a uniform shift moves it and drives nothing. */
static void shift_density(sim_t *s, double drho) {
  field_t *fd = lbm_field(s->lb);
  for (int x = 0; x < fd->nx; ++x)
    for (int y = 0; y < fd->ny; ++y)
      for (int z = 0; z < fd->nz; ++z) {
        const size_t n = field_index(fd, x, y, z);
        for (int i = 0; i < LB_Q && fd->solid[n] == CELL_FLUID; ++i)
          fd->f[(size_t)i * fd->ncell + n] += (lb_real_t)(drho * lb_w[i]);
      }
  boundary_shift_outlet_state(lbm_boundary(s->lb), drho);
}

/* The check at which the bed's averaging window opens: the last at or
 * before the run's half way. */
static long bed_opened(const sim_options_t *o) {
  const long half = o->steps / 2;
  return half / o->check_interval * o->check_interval;
}

/* The steps of one batch of the bed's averaging window: the window in up
 * to IO_BED_BATCHES parts of equal length in whole check intervals (a tally
 * books to one batch; the last may be shorter). */
static long bed_batch_steps(const sim_options_t *o) {
  const long ci = o->check_interval, checks = (o->steps - bed_opened(o) + ci - 1) / ci;
  return (checks + IO_BED_BATCHES - 1) / IO_BED_BATCHES * ci;
}

/* The batch a tally ending at step books to. */
static int bed_batch(const sim_options_t *o, long step) {
  const long len = bed_batch_steps(o), b = len > 0 ? (step - 1 - bed_opened(o)) / len : 0;
  return (int)(b < 0 ? 0 : b >= IO_BED_BATCHES ? IO_BED_BATCHES - 1 : b);
}

/* Collective: the streamwise momentum of the shear window in the tally. */
static int bed_window_momentum(const sim_t *s, double *px) {
  double m[3];
  CHECK(diag_sum_planes(&s->d, s->bed_momentum, 3, s->o->shear_lo, s->o->shear_hi, m));
  *px = m[0];
  return SALTO_OK;
}

/* The bed's momentum is averaged over the second half of the run, when the
 * flow has developed; rho is the fluid's mean density now. The bed is an open
 * surface, on which the lattice's uniform pressure level does not cancel:
 * the force is taken against the fluid's mean density (the gauge pressure),
 * which keeps the form drag of the local pressure. Between two checks the
 * mean density is taken as the mean of its values at both. Collective. */
static int tally_bed(sim_t *s, double rho) {
  const long since = s->step - s->tallied;
  s->tallied = s->step;
  const int averaging = s->step > s->o->steps / 2;
  boundary_take_bed_momentum(lbm_boundary(s->lb), averaging ? s->bed_momentum : NULL);
  int rc = SALTO_OK;
  if (averaging) {
    const double excess = 0.5 * (s->mean_density + rho) - 1.0;
    for (int k = 0; k < 3 * s->d.nx; ++k)
      s->bed_momentum[k] -= s->bed_rest[k] * excess * (double)since;
    s->bed_steps += since;
    s->late_deviation = fmax(s->late_deviation, fabs(rho - 1.0));
    double window = 0.0;
    if (s->o->nspheres > 0 && !(rc = bed_window_momentum(s, &window))) {
      const int b = bed_batch(s->o, s->step);
      s->bed_batches[b] += window - s->bed_window;
      s->bed_batches[IO_BED_BATCHES + b] += (double)since;
      s->bed_window = window;
    }
  }
  s->mean_density = rho;
  s->density_deviation = fmax(s->density_deviation, fabs(rho - 1.0));
  return rc;
}

static volatile sig_atomic_t stop_requested;

static void request_stop(int sig) {
  (void)sig;
  stop_requested = 1;
}

void sim_catch_signals(void) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = request_stop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, NULL);
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGUSR1, &sa, NULL);
}

/* The body acceleration from now on: along x a flow-rate controller's; the
 * grains feel the pressure gradient it stands for. */
static void set_acceleration(sim_t *s, double gx) {
  const double g[3] = {gx, s->o->g_lattice[1], s->o->g_lattice[2]};
  lbm_set_acceleration(s->lb, g);
  if (s->grains)
    coupling_set_fluid_acceleration(s->grains, g);
  if (s->trajectory)
    trajectory_set_fluid_acceleration(s->trajectory, g);
}

/* The run as its checkpoints see it. */
static checkpoint_run_t checkpoint_run(const sim_t *s) {
  return (checkpoint_run_t){.lb = s->lb, .grains = s->grains, .trajectory = s->trajectory,
                            .scene_grains = s->o->grains, .nscene_grains = s->o->ngrains,
                            .dir = s->o->output_dir, .fingerprint = s->o->fingerprint,
                            .mean = s->mean, .dt = s->o->units.dt,
                            .sample_every = s->o->trajectory_interval, .end_step = s->o->steps};
}

static int write_checkpoint(const sim_t *s) {
  const checkpoint_run_t r = checkpoint_run(s);
  const checkpoint_state_t st = {.step = s->step, .bed_steps = s->bed_steps,
                                 .density_deviation = s->density_deviation,
                                 .late_deviation = s->late_deviation, .initial = s->initial,
                                 .bed_momentum = s->bed_momentum,
                                 .bed_batches = (double *)s->bed_batches,
                                 .flow_controlled = s->o->flow_rate_lattice > 0,
                                 .flow_integral = s->flow.integral, .flow_acceleration = s->flow.g,
                                 .flow_rate = s->flow_rate, .flow_unsettled = s->flow_unsettled};
  return checkpoint_write(&r, &st);
}

int sim_restore(sim_t *s) {
  const checkpoint_run_t r = checkpoint_run(s);
  checkpoint_state_t c = {.bed_momentum = s->bed_momentum, .bed_batches = s->bed_batches,
                          .flow_controlled = s->o->flow_rate_lattice > 0};
  CHECK(checkpoint_read(&r, &c));
  if (c.step > s->o->steps)
    return err_set(SALTO_ERR_INPUT, "%s/checkpoint.h5: the checkpoint is at step %ld, past the "
                   "scene's %ld steps (raise time.duration)", s->o->output_dir, c.step, s->o->steps);
  s->step = s->start_step = c.step;
  s->restarted = 1;
  s->bed_steps = c.bed_steps;
  s->density_deviation = c.density_deviation;
  s->late_deviation = c.late_deviation;
  s->initial = c.initial;
  if (c.flow_controlled) {
    s->flow.integral = c.flow_integral;
    s->flow.g = c.flow_acceleration;
    s->flow_rate = c.flow_rate;
    s->flow_unsettled = c.flow_unsettled;
    set_acceleration(s, s->flow.g);
  }
  /* A run continued with a longer time.duration averages the bed (and
   * watches the mean density) over the second half of the new length: what
   * the first leg gathered is dropped while the new half has not begun. Past
   * it, the window the checkpoint holds goes on, and summary.json says where
   * it began. */
  const long half = s->o->steps / 2, opened = bed_opened(s->o);
  if (c.step <= half) {
    s->bed_steps = 0;
    s->late_deviation = 0.0;
    memset(s->bed_momentum, 0, 3 * (size_t)s->d.nx * sizeof *s->bed_momentum);
    memset(s->bed_batches, 0, sizeof s->bed_batches);
  } else if (c.step - c.bed_steps != opened) {
    s->bed_batches_mixed = 1;
    if (s->rank == 0)
      printf("restart     the bed's average began at %.6g s in the first leg, not at %.6g s as "
             "this run's would: its bed force is not an uninterrupted run's, and its shear has "
             "no batch error\n",
             (double)(c.step - c.bed_steps) * s->o->units.dt, (double)opened * s->o->units.dt);
  }
  if (s->rank == 0)
    printf("restart     from step %ld of %s/checkpoint.h5\n", c.step, s->o->output_dir),
        fflush(stdout);
  return SALTO_OK;
}

/* Collective: whether a signal asked any rank to stop. */
static int stop_now(const sim_t *s) {
  int mine = stop_requested, any = 0;
  MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_MAX, s->comm);
  return any;
}

/* io_grain_id_fn over the run's grains. */
static int32_t grain_id_at(const void *ctx, int x, int y, int z) {
  const sim_t *s = ctx;
  int n;
  const grain_t *g = coupling_grains(s->grains, NULL, &n);
  const int k = coupling_grain_at(s->grains, x, y, z);
  return k >= 0 ? (int32_t)g[k].id : -1;
}

static io_snapshot_source_t snapshot_source(const sim_t *s) {
  return (io_snapshot_source_t){.units = &s->o->units, .scene = s->o->scene_text,
                                .grain_id = s->grains ? grain_id_at : NULL, .grain_ctx = s};
}

/* Collective: the snapshot of this step, if one is due. A snapshot goes before
 * a checkpoint of the same step, so that a restart never lacks it. */
static int snapshot_if_due(sim_t *s) {
  if (!s->snaps || s->step != snapshot_series_next(s->snaps))
    return SALTO_OK;
  const io_snapshot_source_t src = snapshot_source(s);
  return snapshot_series_write(s->snaps, s->lb, s->step, &src);
}

static int fluid_half(sim_t *s, int odd) { return lbm_half_step(s->lb, odd, &s->timing); }

/* The grains' part of the half step just done. */
static int grains_after_half(sim_t *s, int odd) {
  if (!s->grains)
    return SALTO_OK;
  double t = MPI_Wtime();
  const int rc = coupling_after_half(s->grains, odd);
  timing_lap(&s->timing, STAGE_GRAINS, &t);
  return rc;
}

/* The time average's sample of this step, if one is due. */
static void average_if_due(sim_t *s) {
  if (s->mean && mean_due(s->mean, s->step))
    mean_sample(s->mean, s->lb, s->step);
}

/* Collective: mean.h5 (with suffix) of the samples so far, if there are any. */
static int write_mean(const sim_t *s, const char *suffix) {
  if (!s->mean || mean_samples(s->mean) == 0)
    return SALTO_OK;
  char path[4200];
  snprintf(path, sizeof path, "%s/mean%s.h5", s->o->output_dir, suffix);
  const io_snapshot_source_t src = snapshot_source(s);
  return mean_write(path, s->mean, s->lb, &src);
}

/* The record of the state the pair left, before a density hold shifts it:
 * the grains' contacts and trajectory sample, the snapshot and the time
 * average's sample if due. */
static int record_pair(sim_t *s) {
  double t = MPI_Wtime();
  int rc = s->grains ? err_agree(s->comm, record_grains(s)) : SALTO_OK;
  if (!rc)
    rc = snapshot_if_due(s);
  if (!rc)
    average_if_due(s);
  timing_lap(&s->timing, STAGE_OUTPUT, &t);
  return rc;
}

static int check_due(const sim_t *s) {
  return s->step % s->o->check_interval == 0 || s->step == s->o->steps;
}

static int hold_due(const sim_t *s) {
  const long held = s->o->density_hold_interval;
  return held > 0 && s->step % held == 0;
}

/* The stability guard; rho: the fluid's mean density. */
static int guard(const sim_t *s, double *rho) {
  return diag_check(s->lb, s->step, RUNAWAY_SPEED, rho);
}

/* Brings the fluid's mean density rho back to 1 and checks the result. */
static int hold_density(sim_t *s, double rho) {
  shift_density(s, 1.0 - rho);
  return guard(s, &s->mean_density);
}

/* At a check or a density hold: the guard, the bed's tally (also after a
 * failed guard: the summary reports the state it failed in), the hold. */
static int diagnostics(sim_t *s) {
  const int hold = hold_due(s);
  if (!check_due(s) && !hold)
    return SALTO_OK;
  double t = MPI_Wtime(), rho = 1.0;
  int rc = guard(s, &rho);
  const int tallied = tally_bed(s, rho);
  rc = rc ? rc : tallied;
  if (!rc && hold)
    rc = hold_density(s, rho);
  timing_lap(&s->timing, STAGE_CHECKS, &t);
  return rc;
}

/* At a check: a checkpoint when one is due or a signal asked for it, which
 * then stops the run. */
static int checkpoint_if_due(sim_t *s) {
  if (!check_due(s))
    return SALTO_OK;
  double t = MPI_Wtime();
  const long every = s->o->checkpoint_interval;
  const int due = every > 0 && (s->step % every == 0 || s->step == s->o->steps);
  const int stop = stop_now(s);
  int rc = due || stop ? write_checkpoint(s) : SALTO_OK;
  if (!rc && (due || stop))
    rc = write_mean(s, "");
  timing_lap(&s->timing, STAGE_OUTPUT, &t);
  if (!rc && stop)
    return err_set(SALTO_STOPPED, "stopped on a signal at step %ld after writing a checkpoint; "
                   "continue with: salto --restart %s", s->step, s->o->output_dir);
  return rc;
}

static void progress_if_due(sim_t *s) {
  double t = MPI_Wtime();
  if (s->step % s->o->progress_interval == 0 || s->step == s->o->steps)
    progress_line(s, t - s->started);
  timing_lap(&s->timing, STAGE_CHECKS, &t);
}

/* Two time steps and what follows them, in the order they run. */
/* With forcing.flow_rate: every control_interval steps the flow rate
 * measured and the acceleration that holds it set (flow_control.h). */
static int control_flow(sim_t *s) {
  const sim_options_t *o = s->o;
  if (!(o->flow_rate_lattice > 0) || s->step % o->control_interval != 0)
    return SALTO_OK;
  double t = MPI_Wtime();
  CHECK(diag_mean_flux(s->lb, &s->flow_rate));
  set_acceleration(s, flow_control_update(&s->flow, s->flow_rate, (double)o->control_interval));
  if (fabs(s->flow_rate - o->flow_rate_lattice) > 0.01 * o->flow_rate_lattice)
    s->flow_unsettled = s->step;
  timing_lap(&s->timing, STAGE_CHECKS, &t);
  return SALTO_OK;
}

static int step_pair(sim_t *s) {
  ramp_inlet(s);
  int rc = fluid_half(s, 0);
  if (!rc) rc = grains_after_half(s, 0);
  if (!rc) rc = fluid_half(s, 1);
  if (!rc) rc = grains_after_half(s, 1);
  s->step += 2; /* a pair that fails is reported at its end, as a failed guard is */
  if (!rc) rc = record_pair(s);
  if (!rc) rc = diagnostics(s);
  if (!rc) rc = control_flow(s);
  if (!rc) rc = checkpoint_if_due(s);
  if (!rc) progress_if_due(s);
  return rc;
}

/* Collective: the record of the starting state (a restart's, and its
 * average's sample, are in its checkpoint) and the snapshot series, with its
 * first snapshot if due. */
static int start_output(sim_t *s) {
  double t = MPI_Wtime();
  int rc = err_agree(s->comm, s->trajectory && s->step == 0 ? record_grains(s) : SALTO_OK);
  if (!s->restarted)
    average_if_due(s);
  if (!rc && s->o->snapshots.interval > 0) {
    rc = snapshot_series_create(s->comm, s->o->output_dir, &s->o->snapshots,
                                s->restarted ? s->step : -1, &s->snaps);
    if (!rc)
      rc = snapshot_if_due(s);
  }
  timing_lap(&s->timing, STAGE_OUTPUT, &t);
  return rc;
}

/* Collective: the root prints each rank's share of the grains, owned at
 * the end and integrated over the run (the owners step their own), the
 * contact clusters each stepped, the seconds each spent computing for them
 * and the trajectory record each keeps (the owners keep their grains'). */
static void print_grain_load(const sim_t *s) {
  enum { LOADS = 5 }; /* owned, integrated, clusters, trajectory bytes, work seconds */
  int owned;
  long integrated, clusters;
  /* Doubles for all: the counts are exact in them. */
  double *all = s->rank == 0 ? malloc(LOADS * (size_t)s->size * sizeof *all) : NULL;
  int ready = s->rank != 0 || all; /* the root gathers only into a buffer it has */
  MPI_Bcast(&ready, 1, MPI_INT, 0, s->comm);
  if (!ready) {
    free(all);
    return;
  }
  coupling_load(s->grains, &owned, &integrated, &clusters);
  const double mine[LOADS] = {owned, (double)integrated, (double)clusters,
                              (double)trajectory_bytes(s->trajectory),
                              coupling_work_seconds(s->grains)};
  MPI_Gather(mine, LOADS, MPI_DOUBLE, all, LOADS, MPI_DOUBLE, 0, s->comm);
  if (s->rank != 0)
    return;
  printf("grains      owned per rank at the end:");
  for (int r = 0; r < s->size; ++r)
    printf(" %.0f", all[LOADS * r]);
  printf("; grain steps integrated per rank:");
  for (int r = 0; r < s->size; ++r)
    printf(" %.0f", all[LOADS * r + 1]);
  printf("; contact clusters stepped per rank:");
  for (int r = 0; r < s->size; ++r)
    printf(" %.0f", all[LOADS * r + 2]);
  printf("\ngrains      work per rank, its exchanges and their waits apart (s):");
  for (int r = 0; r < s->size; ++r)
    printf(" %.3g", all[LOADS * r + 4]);
  printf("\ntrajectory  record kept per rank at the end (kB):");
  for (int r = 0; r < s->size; ++r)
    printf(" %.1f", 1e-3 * all[LOADS * r + 3]);
  printf("\n");
  free(all);
}

int sim_run(sim_t *s) {
  s->started = MPI_Wtime();
  s->tallied = s->step;
  int rc = start_output(s);
  /* The shear window's momentum the next tally adds to (after a restart,
   * the checkpoint's). */
  if (!rc && s->o->nspheres > 0)
    rc = bed_window_momentum(s, &s->bed_window);
  /* The mean density the first tally starts from (after a restart, the one
   * the checkpoint's step had). */
  if (!rc)
    rc = guard(s, &s->mean_density);
  s->density_deviation = fmax(s->density_deviation, fabs(s->mean_density - 1.0));
  while (s->step < s->o->steps && !rc)
    rc = step_pair(s);
  s->wall_seconds = MPI_Wtime() - s->started;
  if (s->grains)
    print_grain_load(s);
  if (rc)
    snprintf(s->failure, sizeof s->failure, "%s", err_message());
  return rc;
}

/* ---- the run's record, which report.c prints and writes ---- */

/* This process's peak resident set size in bytes (0 where unknown). */
static double peak_rss(void) {
  FILE *in = fopen("/proc/self/status", "r");
  double kb = 0.0;
  char line[256];
  while (in && fgets(line, sizeof line, in))
    if (sscanf(line, "VmHWM: %lf kB", &kb) == 1)
      break;
  if (in)
    fclose(in);
  return kb * 1024.0;
}

/* Where the time went (the mean over the ranks) and the memory. */
static void gather_perf(const sim_t *s, report_record_t *r) {
  MPI_Allreduce(s->timing.seconds, r->timing.seconds, STAGE_COUNT, MPI_DOUBLE, MPI_SUM, s->comm);
  for (int k = 0; k < STAGE_COUNT; ++k)
    r->timing.seconds[k] /= s->size;
  const double work = s->grains ? coupling_work_seconds(s->grains) : 0.0;
  MPI_Allreduce(&work, &r->grain_work_mean, 1, MPI_DOUBLE, MPI_SUM, s->comm);
  r->grain_work_mean /= s->size;
  r->grain_work_root = work; /* the record is the root's */
  const double mine = peak_rss();
  MPI_Allreduce(&mine, &r->peak_rss, 1, MPI_DOUBLE, MPI_SUM, s->comm);
}

/* Area of the circle of radius R below height h above its lowest point. */
static double segment_area(double R, double h) {
  if (h <= 0)
    return 0.0;
  return R * R * acos((R - h) / R) - (R - h) * sqrt(fmax(0.0, 2 * R * h - h * h));
}

/* The shear over each whole bed period along the conduit, from x = 0. */
static int bed_shear_by_period(const sim_t *s, double to_newton, double width,
                               report_conduit_t *c) {
  const double P = s->o->bed_period, dx = s->o->units.dx;
  c->periods = 0;
  if (P <= 0)
    return SALTO_OK;
  const int n = (int)fmin(floor(s->o->n[0] / P + 1e-9), REPORT_MAX_PERIODS);
  int edges[REPORT_MAX_PERIODS + 1];
  for (int k = 0; k <= n; ++k)
    edges[k] = (int)lround(k * P);
  double m[3 * REPORT_MAX_PERIODS];
  CHECK(diag_sum_plane_ranges(&s->d, s->bed_momentum, 3, n, edges, m));
  for (int k = 0; k < n; ++k) {
    c->period_x[k] = 0.5 * (edges[k] + edges[k + 1]) * dx;
    c->period_shear[k] =
        m[3 * k] / s->bed_steps * to_newton / ((edges[k + 1] - edges[k]) * dx * width);
  }
  c->periods = n;
  return SALTO_OK;
}

/* The window's shear per batch and the standard error of its mean (to_pa:
 * lattice momentum per step to Pa). The batches are weighted by their steps,
 * the last being shorter where the checks do not split evenly; for equal
 * batches it is the plain batch-means error. */
static void bed_shear_batches(const sim_t *s, double to_pa, report_conduit_t *c) {
  const double *px = s->bed_batches, *n = s->bed_batches + IO_BED_BATCHES;
  double steps = 0.0;
  int used = 0;
  for (int b = 0; b < IO_BED_BATCHES; ++b) {
    c->batch_shear[b] = n[b] > 0 && !s->bed_batches_mixed ? px[b] / n[b] * to_pa : NAN;
    steps += n[b];
    used += isfinite(c->batch_shear[b]);
  }
  c->batches_used = used;
  double var = 0.0, lagged = 0.0, spread = 0.0, last = NAN;
  for (int b = 0; b < IO_BED_BATCHES; ++b) {
    if (!isfinite(c->batch_shear[b]))
      continue;
    const double d = c->batch_shear[b] - c->shear, w = n[b] / steps;
    var += w * w * d * d;
    spread += d * d;
    if (isfinite(last))
      lagged += last * d;
    last = d;
  }
  c->shear_error = used > 1 ? sqrt(var * used / (used - 1)) : NAN;
  c->batch_correlation = used > 2 && spread > 0 ? lagged / spread : NAN;
  c->batch_seconds = (double)bed_batch_steps(s->o) * s->o->units.dt;
}

static int conduit_numbers(const sim_t *s, report_conduit_t *c) {
  const sim_options_t *o = s->o;
  const units_t *u = &o->units;
  memset(c, 0, sizeof *c);
  if (o->pipe_diameter <= 0)
    return SALTO_OK;
  c->present = 1;
  const double dx = u->dx, dt = u->dt, R = 0.5 * o->pipe_diameter * dx, hb = o->bed_top * dx;
  double q0, q1;
  CHECK(diag_flow_rates(s->lb, &q0, &q1));
  c->q_in = q0 * dx * dx * dx / dt;
  c->q_out = q1 * dx * dx * dx / dt;
  c->q_profile = o->inlet_flow_rate;
  c->u_mean = c->q_in / (M_PI * R * R - segment_area(R, hb));
  c->reynolds_pipe = c->u_mean * 2.0 * R / u->viscosity;
  c->mean_density = s->mean_density;
  c->density_deviation[0] = s->density_deviation;
  c->density_deviation[1] = s->late_deviation;
  if (o->nspheres == 0 || s->bed_steps == 0)
    return SALTO_OK;
  c->bed = 1;
  c->bed_from = (double)(s->step - s->bed_steps) * dt;
  /* The shear over the scene's window (sim_scene.c): whole bed periods away
   * from the cut ends, on which a pressure that varies along x only slowly
   * gives no streamwise force. */
  const int N = o->n[0], lo = o->shear_lo, hi = o->shear_hi;
  c->shear_from = lo * dx;
  c->shear_to = hi * dx;
  double m[3], mw[3];
  CHECK(diag_sum_planes(&s->d, s->bed_momentum, 3, 0, N, m));
  CHECK(diag_sum_planes(&s->d, s->bed_momentum, 3, lo, hi, mw));
  const double to_newton = u->density * pow(dx, 4) / (dt * dt);
  for (int a = 0; a < 3; ++a)
    c->bed_force[a] = m[a] / s->bed_steps * to_newton;
  const double chord = 2.0 * sqrt(fmax(0.0, R * R - (R - hb) * (R - hb)));
  const double width = hb > 0 ? chord : 2.0 * R;
  const double area = (hi - lo) * dx * width;
  c->shear = mw[0] / s->bed_steps * to_newton / area;
  c->u_star = sqrt(fabs(c->shear) / u->density);
  c->reynolds_grain = c->u_star * o->grain_diameter / u->viscosity;
  c->shields = c->shear / ((o->grain_density - u->density) * 9.81 * o->grain_diameter);
  bed_shear_batches(s, to_newton / area, c);
  return bed_shear_by_period(s, to_newton, width, c);
}

/* Root: the first grain's hops; only over a bed, which they need to hop on. */
static report_saltation_t saltation_of(const sim_t *s) {
  if (!s->trajectory || s->o->bed_top <= 0)
    return (report_saltation_t){.present = 0};
  int n;
  const int *status;
  const grain_t *g = coupling_grains(s->grains, &status, &n);
  const double dx = s->o->units.dx;
  return (report_saltation_t){
      .present = 1, .hops = trajectory_hops(s->trajectory, 0), .grain = g[0].id,
      .measured_height = s->o->measured_hop_height,
      .final_mm = {1e3 * g[0].x[0] * dx, 1e3 * g[0].x[1] * dx,
                   1e3 * (g[0].x[2] - invert_of(s->o)) * dx},
      .left_domain = status[0] == GRAIN_GONE};
}

/* Root: the first grain's force ringing and its weight in water, in N. */
static report_ringing_t ringing_of(const sim_t *s) {
  if (!s->grains)
    return (report_ringing_t){.present = 0};
  int n;
  const grain_t *g = coupling_grains(s->grains, NULL, &n);
  const units_t *u = &s->o->units;
  const double to_newton = u->density * pow(u->dx, 4) / (u->dt * u->dt);
  const double weight = grain_mass(&g[0]) * (1.0 - 1.0 / g[0].density) *
                        fabs(s->grain_options.mech.gravity[2]);
  return (report_ringing_t){.present = 1, .ringing = coupling_ringing(s->grains, 0) * to_newton,
                            .weight = weight * to_newton};
}

/* Root: the grain source's releases at the end. */
static report_source_t source_of(const sim_t *s) {
  report_source_t r = {0};
  if (s->grains)
    coupling_source_counts(s->grains, &r.count, &r.released, &r.waiting);
  r.present = r.count > 0;
  return r;
}

static const char *reference_name(sim_reference_t r) {
  return r == REF_PLANE_POISEUILLE   ? "plane_poiseuille_l2_error"
         : r == REF_TAYLOR_GREEN     ? "taylor_green_energy_error"
         : r == REF_HAGEN_POISEUILLE ? "hagen_poiseuille_l2_error"
                                     : NULL;
}

static int reference_error(const sim_t *s, const diag_totals_t *final, double *err) {
  *err = NAN;
  if (s->o->reference == REF_PLANE_POISEUILLE) {
    int wall = 0, flow = 0;
    for (int a = 0; a < 3; ++a) {
      if (!s->o->periodic[a]) wall = a;
      if (s->o->g_lattice[a] != 0.0) flow = a;
    }
    return diag_poiseuille_error(s->lb, wall, flow, s->o->g_lattice[flow], s->o->units.nu_lattice, err);
  }
  if (s->o->reference == REF_HAGEN_POISEUILLE)
    return diag_pipe_poiseuille_error(s->lb, 0.5 * s->o->pipe_diameter, 0.5 * s->o->n[1],
                                      0.5 * s->o->n[2], s->o->g_lattice[0],
                                      s->o->units.nu_lattice, err);
  if (s->o->reference == REF_TAYLOR_GREEN) {
    const double k2 = 3.0 * pow(2.0 * M_PI / s->o->n[0], 2);
    const double expect = exp(-2.0 * s->o->units.nu_lattice * k2 * s->step);
    *err = fabs(final->energy / s->initial.energy - expect) / expect;
  }
  return SALTO_OK;
}

/* Collective: the numbers of the run that ended with status. */
static int fill_record(const sim_t *s, int status, report_record_t *r) {
  *r = (report_record_t){.status = status, .message = s->failure, .step = s->step,
                         .start_step = s->start_step, .ranks = s->size, .units = s->o->units,
                         .cells = total_cells(s->o), .fluid_cells = s->initial.fluid_cells,
                         .wall_seconds = s->wall_seconds, .initial = s->initial,
                         .reference_key = reference_name(s->o->reference)};
  if (s->snaps)
    r->snapshots = *snapshot_series_stats(s->snaps);
  CHECK(diag_totals(s->lb, &r->final));
  CHECK(reference_error(s, &r->final, &r->reference_error));
  CHECK(conduit_numbers(s, &r->conduit));
  gather_perf(s, r);
  r->forcing = forcing_of(s);
  if (s->rank == 0) {
    r->saltation = saltation_of(s);
    r->ringing = ringing_of(s);
    r->source = source_of(s);
  }
  return SALTO_OK;
}

/* Collective: fields.h5 and trajectories.h5 (each name with suffix). */
static int write_state(sim_t *s, const char *suffix) {
  char path[4200];
  if (s->o->write_fields) {
    snprintf(path, sizeof path, "%s/fields%s.h5", s->o->output_dir, suffix);
    io_snapshot_info_t info = {.box = {.n = {s->o->n[0], s->o->n[1], s->o->n[2]}},
                               .region = "domain",
                               .fields = IO_DENSITY | IO_VELOCITY | IO_SOLID |
                                         (s->grains ? IO_GRAIN_ID : 0),
                               .float64 = 1, .step = s->step,
                               .time = s->step * s->o->units.dt};
    const io_snapshot_source_t src = snapshot_source(s);
    CHECK(snapshot_write_one(path, s->lb, &info, &src));
  }
  CHECK(write_mean(s, suffix));
  int rc = SALTO_OK;
  if (s->trajectory) {
    snprintf(path, sizeof path, "%s/trajectories%s.h5", s->o->output_dir, suffix);
    rc = trajectory_write(s->trajectory, path, s->o->fingerprint);
  }
  return err_agree(s->comm, rc);
}

/* A run that failed to write (a full disk) writes only summary.json, which
 * says so; a diverged one writes its state under names of its own, beside the
 * good state a restart began from (fields.h5, summary.json) and the last
 * checkpoint, which it leaves as they are. Returns the first failure. */
int sim_write_outputs(sim_t *s, int status) {
  report_record_t r;
  CHECK(fill_record(s, status, &r));
  if (s->rank == 0)
    report_print(&r);
  const char *suffix = status == SALTO_ERR_UNSTABLE ? "_unstable" : "";
  if (status == SALTO_OK || status == SALTO_STOPPED || status == SALTO_ERR_UNSTABLE) {
    const int rc = write_state(s, suffix);
    if (rc) {
      r.status = rc;
      snprintf(s->failure, sizeof s->failure, "%s", err_message());
    }
  }
  char path[4200];
  snprintf(path, sizeof path, "%s/summary%s.json", s->o->output_dir, suffix);
  const int written = err_agree(s->comm, s->rank == 0 ? io_write_atomic(path, report_summary, &r)
                                                      : SALTO_OK);
  return r.status != SALTO_OK ? err_set(r.status, "%s", s->failure) : written;
}
