/* report: the closing lines of a run on stdout and its summary.json, from a
 * plain record of the numbers they report (filled by sim). */
#ifndef SALTO_REPORT_H
#define SALTO_REPORT_H

#include <stdio.h>

#include "diag.h"
#include "io.h"
#include "snapshot.h"
#include "timing.h"
#include "trajectory.h"
#include "units.h"

enum { REPORT_MAX_PERIODS = 512 };

/* The conduit's numbers, physical units: flow rates through the first and
 * last planes, the bed's mean force over the second half of the run, and what
 * follows from them. */
typedef struct {
  int present, bed;
  double q_in, q_out, q_profile;     /* m3/s */
  double u_mean, reynolds_pipe;      /* over the free cross-section */
  double mean_density;               /* lattice, at the end */
  double density_deviation[2];       /* the largest |mean density - 1|: whole run, second half */
  double bed_force[3];               /* N */
  double bed_from;                   /* s: where the averaging window began */
  double shear_from, shear_to;       /* m: the window along x of the shear */
  double shear, u_star, reynolds_grain, shields;
  /* The shear over each whole bed period from the inlet (x of its middle):
   * how it develops along the conduit, and where the window's mean comes from. */
  int periods;
  double period_x[REPORT_MAX_PERIODS], period_shear[REPORT_MAX_PERIODS];
  /* The window's shear in up to IO_BED_BATCHES batches of the averaging
   * window (Pa; NaN: a batch no check ended in), their nominal length, the standard error of the
   * mean they give and the lag-1 correlation of consecutive batches (near
   * 0: independent, the error holds; near 1: batches shorter than the
   * flow's memory, the error is too small). */
  double batch_shear[IO_BED_BATCHES], batch_seconds, shear_error, batch_correlation;
  int batches_used;                  /* the batches that hold a check (none: see sim.c) */
} report_conduit_t;

/* The first grain's hops over a bed (the paper's Table 1 compares the
 * highest point of the hop after the first collision with the bed) and where
 * it ended. */
typedef struct {
  int present;
  trajectory_hops_t hops;
  long grain;
  double measured_height;            /* m; 0: none */
  double final_mm[3];                /* where it ended: x, y, height above the invert */
  int left_domain;
} report_saltation_t;

/* How much the first grain's force rings from update to update (half the
 * RMS change), beside its weight in water: the coupling's period-2 mode. */
typedef struct {
  int present;
  double ringing, weight;            /* N */
} report_ringing_t;

/* A periodic conduit's flow-rate controller: the target, the flux it
 * measured last, the acceleration it ended at, and since when the flux has
 * stayed within 1% of the target (-1: it has not). */
typedef struct {
  int present;
  double target, flow_rate;          /* m3/s */
  double acceleration;               /* m/s2, along x */
  double control_time;               /* s: its time constant */
  double settled_from;               /* s */
} report_forcing_t;

/* A grain source's grains at the end: released, and due but still waiting
 * (their places taken), of count. */
typedef struct {
  int present;
  int count, released, waiting;
} report_source_t;

typedef struct {
  int status;                        /* sim_run's return */
  const char *message;               /* its failure; "" when none */
  long step, start_step;             /* where the run ended and began */
  int ranks;
  units_t units;
  double cells, fluid_cells;
  double wall_seconds;
  timing_t timing;                   /* the mean over the ranks */
  double grain_work_mean, grain_work_root; /* s: coupling_work_seconds, mean over the ranks; root's */
  double peak_rss;                   /* bytes, summed over the ranks */
  snapshot_stats_t snapshots;
  report_conduit_t conduit;
  report_saltation_t saltation;
  report_ringing_t ringing;
  report_source_t source;
  report_forcing_t forcing;
  diag_totals_t initial, final;
  const char *reference_key;         /* the analytic error's key; NULL: none */
  double reference_error;
} report_record_t;

/* The closing lines (the root's job): conduit, saltation, ringing, timing. */
void report_print(const report_record_t *r);

/* summary.json's text for io_write_atomic; record is a report_record_t. */
int report_summary(FILE *out, const void *record);

#endif
