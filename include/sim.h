/* sim: owns every object of a run, builds them from the options, runs the
 * time loop, reports progress, and writes the run's outputs.
 *
 * The options are plain data; sim_options_from_scene() (sim_scene.c) is the
 * only code that reads the scene, through the key table sim_keys. */
#ifndef SALTO_SIM_H
#define SALTO_SIM_H

#include <mpi.h>

#include "boundary.h"
#include "coupling.h"
#include "geometry.h"
#include "scene.h"
#include "snapshot.h"
#include "units.h"

typedef enum { INIT_REST, INIT_UNIFORM, INIT_TAYLOR_GREEN } sim_init_t;
typedef enum { REF_NONE, REF_PLANE_POISEUILLE, REF_TAYLOR_GREEN, REF_HAGEN_POISEUILLE } sim_reference_t;

typedef struct {
  int n[3];
  int periodic[3];
  units_t units;
  int collide_kind;           /* collide_kind_t */
  double smagorinsky;         /* Smagorinsky constant; 0: no subgrid model */
  double magic;               /* TRT/MRT Lambda */
  double g_lattice[3];        /* body acceleration */
  long steps;                 /* even: the AA pattern works in step pairs */
  long progress_interval;     /* steps between progress lines, even */
  long check_interval;        /* steps between stability checks, even */
  sim_init_t init;
  double init_velocity[3];    /* lattice units */
  double init_amplitude;      /* lattice units */
  double init_density;        /* lattice: 1 plus the initial pressure's share */
  double pipe_diameter;       /* cells; 0: no pipe */
  geometry_sphere_t *spheres; /* owned: the fixed spheres (bed, obstacle) */
  int nspheres;
  double bed_top;             /* cells above the invert; 0: no bed */
  double bed_period;          /* cells along x after which a packed bed repeats; 0: none */
  boundary_wall_t wall;
  boundary_inlet_t inlet_kind;
  double *inlet_u;            /* owned: x-velocity of the inlet, ny x nz, lattice; NULL: none */
  double inlet_flow_rate;     /* m3/s that the inlet profile carries at full strength */
  long inlet_ramp_steps;      /* steps of the cosine ramp from rest */
  int open_outlet;
  boundary_outlet_t outlet;
  long density_hold_interval; /* steps between the shifts that hold the mean density; 0: none */
  double grain_density;       /* kg/m3 */
  double grain_diameter;      /* m */
  coupling_grain_t *grains;   /* owned: the moving grains, lattice units; NULL: none */
  int *grain_lines;           /* owned: each grain's line of grains.file; 0: the scene's grain */
  int ngrains;
  coupling_options_t coupling; /* its world is filled by sim_create */
  long trajectory_interval;   /* steps between trajectory samples, even */
  double contact_gap;         /* cells: grains touch this far apart */
  double measured_hop_height; /* m; 0: none */
  double grid_reynolds;       /* U dx / nu of the reference velocity */
  double stability_limit;     /* the measured map's largest stable grid_reynolds; NaN: none */
  double stability_map_c;     /* the map's Smagorinsky constant it applies */
  const char *stability_case; /* the map's case that set the limit (static text) */
  int stability_map_missing;  /* the default map was not found: not checked */
  sim_reference_t reference;
  char output_dir[4096];
  int write_fields;
  int overwrite;              /* a new run may empty a folder of another run's outputs */
  snapshot_options_t snapshots; /* interval 0: none */
  long checkpoint_interval;   /* steps, a multiple of check_interval; 0: none */
  char *fingerprint;          /* owned: the scene's physics, for checkpoints */
  char *scene_text;           /* owned: the resolved scene, recorded in the HDF5 outputs */
} sim_options_t;

extern const scene_key_t sim_keys[];
extern const int sim_nkeys;

/* Reads a validated scene into options, loading the files it names (bed,
 * inlet profile); derived quantities out of range are reported against the key
 * that sets them. Returns SALTO_ERR_INPUT on them. */
int sim_options_from_scene(const scene_t *s, sim_options_t *o);
void sim_options_free(sim_options_t *o);

/* The scene's grains into o (sim_grains.c; called by sim_options_from_scene). */
int sim_read_grains(const scene_t *s, sim_options_t *o);

/* The scene against the measured stability map (sim_guard.c): refuses,
 * against time.dt, a grid Reynolds number above the measured limit unless
 * flow.force_unstable. */
int sim_check_stability(const scene_t *s, sim_options_t *o);

/* Prints the derived lattice quantities (root only). */
void sim_options_print(const sim_options_t *o, MPI_Comm comm);

typedef struct sim_s sim_t;

/* Collective. o is borrowed and must outlive the simulation. */
int sim_create(MPI_Comm comm, const sim_options_t *o, sim_t **out);
void sim_free(sim_t **sim);

/* Collective: runs the remaining steps; SALTO_ERR_UNSTABLE with a diagnosis if
 * the flow diverges (sim_write_outputs then writes the failed state under its
 * own names); SALTO_STOPPED after writing a checkpoint when SIGTERM, SIGINT or
 * SIGUSR1 arrived; SALTO_ERR_SYSTEM naming the file a write failed on. */
int sim_run(sim_t *sim);

/* Makes SIGTERM, SIGINT and SIGUSR1 (what Slurm sends before the time limit)
 * ask the run to checkpoint and stop at its next stability check. */
void sim_catch_signals(void);

/* Collective: continues from output_dir/checkpoint.h5. */
int sim_restore(sim_t *sim);

/* Collective: summary.json and, if asked for, fields.h5 (and trajectories.h5
 * with grains) in the output folder, for a run that ended with status (sim_run's
 * return): a diverged run's as summary_unstable.json, fields_unstable.h5 and
 * trajectories_unstable.h5, a run that failed (1, 2) only summary.json. Returns
 * status with its message if it is not SALTO_OK, else how the writing went. */
int sim_write_outputs(sim_t *sim, int status);

#endif
