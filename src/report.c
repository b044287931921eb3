#include "report.h"

#include <inttypes.h>
#include <math.h>

#include "error.h"
#include "field.h"
#include "version.h"

static void json_number(FILE *out, const char *key, double v, const char *sep) {
  if (isfinite(v))
    fprintf(out, "    \"%s\": %.17g%s\n", key, v, sep);
  else
    fprintf(out, "    \"%s\": null%s\n", key, sep);
}

static void json_string(FILE *out, const char *key, const char *v, const char *sep) {
  fprintf(out, "  \"%s\": \"", key);
  for (const char *c = v; *c; ++c)
    if (*c == '"' || *c == '\\')
      fprintf(out, "\\%c", *c);
    else if ((unsigned char)*c < 0x20)
      fprintf(out, "\\u%04x", *c);
    else
      fputc(*c, out);
  fprintf(out, "\"%s\n", sep);
}

/* The share of the wall time, NaN (null) where none was measured. */
static double share(const report_record_t *r, double seconds) {
  return seconds / (r->wall_seconds > 0 ? r->wall_seconds : NAN);
}

static void saltation_print(const report_saltation_t *s) {
  const trajectory_hops_t *h = &s->hops;
  printf("saltation   %d rebounds (%d bed contacts)", h->hops, h->contacts);
  if (h->hops > 0)
    printf("; the hop after the first rose to %.3g mm above the invert", 1e3 * h->height[0]);
  if (s->measured_height > 0)
    printf(" (measured: %.3g mm)", 1e3 * s->measured_height);
  if (isfinite(h->highest))
    printf("; highest %.3g mm, %.3g mm in the release flight", 1e3 * h->highest,
           1e3 * h->release_height);
  if (isfinite(h->after_contact_height))
    printf(", %.3g mm after the first bed contact", 1e3 * h->after_contact_height);
  printf("\n");
}

static void conduit_print(const report_conduit_t *c) {
  printf("conduit     Q in %.4g L/s, out %.4g L/s", 1e3 * c->q_in, 1e3 * c->q_out);
  if (c->q_profile > 0) /* an inlet profile's own */
    printf(" (profile %.4g L/s)", 1e3 * c->q_profile);
  printf("; mean velocity %.4g m/s, pipe Re = %.4g\n", c->u_mean, c->reynolds_pipe);
  if (c->bed) {
    printf("bed         force (%.4g, %.4g, %.4g) N, shear %.4g Pa, u* = %.4g m/s, grain Re = %.4g, "
           "Shields = %.4g\n", c->bed_force[0], c->bed_force[1], c->bed_force[2], c->shear,
           c->u_star, c->reynolds_grain, c->shields);
    if (isfinite(c->shear_error))
      printf("bed shear   %.4g Pa +- %.2g (standard error of %d batch means of %.3g s; lag-1 "
             "correlation %.2f)\n", c->shear, c->shear_error, c->batches_used, c->batch_seconds,
             c->batch_correlation);
  }
}

/* Each stage's share of the wall time, from the table. */
static void timing_print(const report_record_t *r) {
  printf("timing     ");
  for (int k = 0; k < STAGE_COUNT; ++k)
    printf(" %s %.3f%s", timing_stage_names[k], share(r, r->timing.seconds[k]),
           k + 1 < STAGE_COUNT ? "," : "");
  printf(" of %.4g s\n", r->wall_seconds);
}

void report_print(const report_record_t *r) {
  if (r->conduit.present) {
    conduit_print(&r->conduit);
    fflush(stdout);
  }
  if (r->saltation.present) {
    saltation_print(&r->saltation);
    fflush(stdout);
  }
  if (r->forcing.present) {
    const report_forcing_t *f = &r->forcing;
    printf("forcing     flow rate %.4g L/s (target %.4g L/s), acceleration %.4g m/s2, ", 1e3 * f->flow_rate,
           1e3 * f->target, f->acceleration);
    if (f->settled_from >= 0)
      printf("within 1%% of the target since t = %.3g s\n", f->settled_from);
    else
      printf("not yet within 1%% of the target\n");
  }
  if (r->ringing.present)
    printf("grains      force ringing (half the RMS change between updates) %.3g N, the grain's "
           "weight in water %.3g N\n", r->ringing.ringing, r->ringing.weight);
  if (r->source.present)
    printf("source      %d of %d grains released; %d due and waiting, their places taken\n",
           r->source.released, r->source.count, r->source.waiting);
  timing_print(r);
  fflush(stdout);
}

static void json_perf(FILE *out, const report_record_t *r) {
  fprintf(out, "  \"performance\": {\n");
  for (int k = 0; k < STAGE_COUNT; ++k) {
    char key[64];
    snprintf(key, sizeof key, "%s_share", timing_stage_names[k]);
    json_number(out, key, share(r, r->timing.seconds[k]), ",");
  }
  /* The grain stage's own computing, without its waits (coupling.h). */
  json_number(out, "grains_work_share", share(r, r->grain_work_mean), ",");
  json_number(out, "grains_root_work_share",
              r->grain_work_root / (r->grain_work_mean > 0 ? r->ranks * r->grain_work_mean : NAN),
              ",");
  json_number(out, "peak_rss_bytes", r->peak_rss, ",");
  json_number(out, "bytes_per_cell", r->peak_rss / r->cells, "");
  fprintf(out, "  },\n");
}

static void json_forcing(FILE *out, const report_forcing_t *f) {
  fprintf(out, "  \"forcing\": {\n");
  json_number(out, "flow_rate_target", f->target, ",");
  json_number(out, "flow_rate", f->flow_rate, ",");
  json_number(out, "acceleration_x", f->acceleration, ",");
  json_number(out, "control_time", f->control_time, ",");
  json_number(out, "settled_from", f->settled_from, "");
  fprintf(out, "  },\n");
}

static void json_array(FILE *out, const char *key, const double *v, int n, const char *sep) {
  fprintf(out, "    \"%s\": [", key);
  for (int k = 0; k < n; ++k)
    if (isfinite(v[k]))
      fprintf(out, "%s%.17g", k ? ", " : "", v[k]);
    else
      fprintf(out, "%snull", k ? ", " : "");
  fprintf(out, "]%s\n", sep);
}

static void json_conduit(FILE *out, const report_conduit_t *c) {
  fprintf(out, "  \"conduit\": {\n");
  json_number(out, "flow_rate_in", c->q_in, ",");
  json_number(out, "flow_rate_out", c->q_out, ",");
  json_number(out, "flow_rate_profile", c->q_profile, ",");
  json_number(out, "mean_velocity", c->u_mean, ",");
  json_number(out, "pipe_reynolds", c->reynolds_pipe, ",");
  json_number(out, "mean_density", c->mean_density, ",");
  json_number(out, "mean_density_deviation", c->density_deviation[0], ",");
  json_number(out, "mean_density_deviation_second_half", c->density_deviation[1],
              c->bed ? "," : "");
  if (c->bed) {
    json_number(out, "bed_average_from", c->bed_from, ",");
    json_number(out, "shear_window_from", c->shear_from, ",");
    json_number(out, "shear_window_to", c->shear_to, ",");
    json_number(out, "bed_force_x", c->bed_force[0], ",");
    json_number(out, "bed_force_y", c->bed_force[1], ",");
    json_number(out, "bed_force_z", c->bed_force[2], ",");
    json_number(out, "bed_shear_stress", c->shear, ",");
    json_number(out, "friction_velocity", c->u_star, ",");
    json_number(out, "grain_reynolds", c->reynolds_grain, ",");
    json_number(out, "shields", c->shields, ",");
    json_array(out, "bed_shear_period_x", c->period_x, c->periods, ",");
    json_array(out, "bed_shear_by_period", c->period_shear, c->periods, ",");
    json_array(out, "bed_shear_batches", c->batch_shear, IO_BED_BATCHES, ",");
    fprintf(out, "    \"bed_shear_batches_used\": %d,\n", c->batches_used);
    json_number(out, "bed_shear_batch_seconds", c->batch_seconds, ",");
    json_number(out, "bed_shear_standard_error", c->shear_error, ",");
    json_number(out, "bed_shear_batch_correlation", c->batch_correlation, "");
  }
  fprintf(out, "  },\n");
}

static void json_array_mm(FILE *out, const char *key, const double *v, int n, const char *sep) {
  fprintf(out, "    \"%s\": [", key);
  for (int k = 0; k < n; ++k)
    if (isfinite(v[k]))
      fprintf(out, "%s%.6g", k ? ", " : "", 1e3 * v[k]);
    else
      fprintf(out, "%snull", k ? ", " : "");
  fprintf(out, "]%s\n", sep);
}

static void json_saltation(FILE *out, const report_saltation_t *s) {
  const trajectory_hops_t *h = &s->hops;
  fprintf(out, "  \"saltation\": {\n");
  fprintf(out, "    \"grain\": %ld,\n", s->grain);
  fprintf(out, "    \"rebounds\": %d,\n", h->hops);
  fprintf(out, "    \"bed_contacts\": %d,\n", h->contacts);
  json_number(out, "hop_height_max_mm", h->hops > 0 ? 1e3 * h->height[0] : NAN, ",");
  json_number(out, "table1_mm", s->measured_height > 0 ? 1e3 * s->measured_height : NAN, ",");
  json_array_mm(out, "hop_heights_mm", h->height, h->hops, ",");
  json_array_mm(out, "hop_lengths_mm", h->length, h->hops, ",");
  fprintf(out, "    \"hop_complete\": [");
  for (int k = 0; k < h->hops; ++k)
    fprintf(out, "%s%s", k ? ", " : "", isfinite(h->length[k]) ? "true" : "false");
  fprintf(out, "],\n");
  json_number(out, "release_flight_max_mm", 1e3 * h->release_height, ",");
  json_number(out, "after_first_contact_max_mm", 1e3 * h->after_contact_height, ",");
  json_number(out, "highest_mm", 1e3 * h->highest, ",");
  json_number(out, "final_x_mm", s->final_mm[0], ",");
  json_number(out, "final_y_mm", s->final_mm[1], ",");
  json_number(out, "final_height_mm", s->final_mm[2], ",");
  fprintf(out, "    \"left_domain\": %s\n", s->left_domain ? "true" : "false");
  fprintf(out, "  },\n");
}

/* What the snapshots of this run cost. */
static void json_output(FILE *out, const snapshot_stats_t *st) {
  fprintf(out, "  \"output\": {\n");
  fprintf(out, "    \"snapshots_written\": %ld,\n    \"snapshots_total\": %ld,\n", st->written,
          st->total);
  json_number(out, "snapshot_bytes", st->bytes, ",");
  json_number(out, "snapshot_seconds", st->seconds, ",");
  json_number(out, "snapshot_bandwidth", st->seconds > 0 ? st->bytes / st->seconds : NAN, "");
  fprintf(out, "  },\n");
}

static const char *status_name(int status) {
  return status == SALTO_OK             ? "finished"
         : status == SALTO_STOPPED      ? "checkpointed"
         : status == SALTO_ERR_UNSTABLE ? "unstable"
                                        : "failed";
}

int report_summary(FILE *out, const void *record) {
  const report_record_t *r = record;
  const units_t *u = &r->units;
  const double w = r->wall_seconds > 0 ? r->wall_seconds : NAN;
  fprintf(out, "{\n");
  json_string(out, "git_revision", SALTO_GIT_REV, ",");
  json_string(out, "precision", LB_PRECISION, ",");
  json_string(out, "status", status_name(r->status), ",");
  json_string(out, "message", r->message, ",");
  fprintf(out, "  \"steps\": %ld,\n  \"ranks\": %d,\n", r->step, r->ranks);
  fprintf(out, "  \"run\": {\n");
  json_number(out, "time", r->step * u->dt, ",");
  json_number(out, "cells", r->cells, ",");
  json_number(out, "fluid_cells", r->fluid_cells, ",");
  json_number(out, "wall_seconds", r->wall_seconds, ",");
  const double done = (double)(r->step - r->start_step);
  json_number(out, "mlups", r->fluid_cells * done / w / 1e6, ",");
  json_number(out, "mlups_all_cells", r->cells * done / w / 1e6, "");
  fprintf(out, "  },\n  \"lattice\": {\n");
  json_number(out, "dx", u->dx, ",");
  json_number(out, "dt", u->dt, ",");
  json_number(out, "tau", u->tau, ",");
  json_number(out, "nu", u->nu_lattice, ",");
  json_number(out, "u_ref", u->u_ref_lattice, ",");
  json_number(out, "mach", u->mach, ",");
  json_number(out, "reynolds", u->reynolds, "");
  fprintf(out, "  },\n");
  json_perf(out, r);
  json_output(out, &r->snapshots);
  if (r->forcing.present)
    json_forcing(out, &r->forcing);
  if (r->conduit.present)
    json_conduit(out, &r->conduit);
  if (r->saltation.present)
    json_saltation(out, &r->saltation);
  if (r->source.present)
    fprintf(out, "  \"source\": {\n    \"grains\": %d,\n    \"released\": %d,\n    \"waiting\": %d\n"
            "  },\n", r->source.count, r->source.released, r->source.waiting);
  fprintf(out, "  \"diagnostics\": {\n");
  const diag_totals_t *a = &r->initial, *b = &r->final;
  json_number(out, "mass_initial", a->mass, ",");
  json_number(out, "mass_final", b->mass, ",");
  json_number(out, "mass_drift", (b->mass - a->mass) / a->mass, ",");
  json_number(out, "kinetic_energy_ratio", a->energy > 0 ? b->energy / a->energy : NAN, ",");
  json_number(out, "max_speed", units_velocity_to_physical(u, b->max_speed), ",");
  if (r->reference_key)
    json_number(out, r->reference_key, r->reference_error, ",");
  fprintf(out, "    \"state_hash\": \"%016" PRIx64 "\"\n  }\n}\n", b->hash);
  return ferror(out) ? err_set(SALTO_ERR_SYSTEM, "cannot write summary.json") : SALTO_OK;
}
