/* sim_guard: where a scene lies against the measured stability map, checked
 * before anything runs.
 *
 * The map (input/stability_map.csv, made by jobs/stability_map.sh: see
 * input/stability.md) gives, per case, collision operator, Smagorinsky
 * constant and Mach number, the largest grid Reynolds number U dx / nu that
 * stayed stable. The cases: taylor_green (the 3D vortex at Re 1600; it holds
 * for every scene) and pipe (the coarse paper scene with its grain; it holds
 * for scenes with a pipe). In each case a scene is held to the rows of its
 * operator with the largest measured constant not above its own (a subgrid
 * model only stabilises, so that limit is safe), at the lower of the two
 * measured Mach numbers around its own (the pipe's limits can change by
 * orders of magnitude from one to the next, so a line between them would
 * not be safe) and held constant beyond them; its limit is the lowest of the
 * cases that hold for it. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "error.h"
#include "sim.h"

enum { MAP_MAX_ROWS = 256 };

typedef enum { CASE_TAYLOR_GREEN, CASE_PIPE, NCASES } map_case_t;
static const char *const case_names[NCASES] = {"taylor_green", "pipe"};
static const char *const case_titles[NCASES] = {"Taylor-Green at Re 1600",
                                                "the coarse paper pipe with a grain"};

typedef struct {
  map_case_t kind;
  double c, mach, reynolds;
} map_row_t;

/* The case named by the CSV's eighth column, from the text after the fifth
 * (",steps,cells,case"); a map without it is Taylor-Green. */
static int parse_case(const char *rest, map_case_t *kind) {
  int commas = 0;
  while (*rest && commas < 3)
    if (*rest++ == ',')
      ++commas;
  char name[32] = "";
  if (commas == 3 && sscanf(rest, "%31[^,\r\n]", name) != 1)
    name[0] = '\0';
  if (!name[0]) {
    *kind = CASE_TAYLOR_GREEN;
    return 1;
  }
  for (int k = 0; k < NCASES; ++k)
    if (strcmp(name, case_names[k]) == 0) {
      *kind = (map_case_t)k;
      return 1;
    }
  return 0;
}

/* The rows of operator op; *n of them. Messages name the file and line. A
 * missing map is an error where the scene names it; the default one may be
 * missing (salto run from another folder): *missing is set. */
static int read_map(const scene_t *s, const char *path, const char *op, map_row_t *rows, int *n,
                    int *missing) {
  *n = 0;
  FILE *in = fopen(path, "r");
  *missing = !in && scene_is_default(s, "flow.stability_map");
  if (*missing)
    return SALTO_OK;
  if (!in)
    return scene_error(s, "flow.stability_map", "cannot read %s: %s (none skips the check)", path,
                       strerror(errno));
  char line[512];
  int lineno = 0, rc = SALTO_OK;
  while (!rc && fgets(line, sizeof line, in)) {
    ++lineno;
    if (lineno == 1 || line[0] == '#' || line[0] == '\n')
      continue;
    char name[64];
    double c, mach, tau, re;
    int used = 0;
    map_case_t kind = CASE_TAYLOR_GREEN;
    if (sscanf(line, "%63[^,],%lf,%lf,%lf,%lf%n", name, &c, &mach, &tau, &re, &used) != 5)
      rc = err_set(SALTO_ERR_INPUT, "%s:%d: expected operator,smagorinsky,mach,tau_min,"
                   "grid_reynolds_max,...", path, lineno);
    else if (!parse_case(line + used, &kind))
      rc = err_set(SALTO_ERR_INPUT, "%s:%d: the case (column 8) is not taylor_green or pipe",
                   path, lineno);
    else if (strcmp(name, op) == 0 && isfinite(re) && *n == MAP_MAX_ROWS)
      rc = err_set(SALTO_ERR_INPUT, "%s:%d: more than %d rows for %s", path, lineno, MAP_MAX_ROWS, op);
    else if (strcmp(name, op) == 0 && isfinite(re))
      rows[(*n)++] = (map_row_t){.kind = kind, .c = c, .mach = mach, .reynolds = re};
  }
  fclose(in);
  return rc;
}

static int by_mach(const void *a, const void *b) {
  const double x = ((const map_row_t *)a)->mach, y = ((const map_row_t *)b)->mach;
  return (x > y) - (x < y);
}

/* The limit at mach among the rows of case kind and constant c (sorted by
 * Mach): the lower of the two around it; there is at least one row. */
static double limit_at(const map_row_t *rows, int n, map_case_t kind, double c, double mach) {
  map_row_t pick[MAP_MAX_ROWS];
  int m = 0;
  for (int k = 0; k < n; ++k)
    if (rows[k].kind == kind && rows[k].c == c)
      pick[m++] = rows[k];
  qsort(pick, (size_t)m, sizeof *pick, by_mach);
  if (mach <= pick[0].mach)
    return pick[0].reynolds;
  for (int k = 1; k < m; ++k)
    if (mach <= pick[k].mach)
      return fmin(pick[k - 1].reynolds, pick[k].reynolds);
  return pick[m - 1].reynolds;
}

int sim_check_stability(const scene_t *s, sim_options_t *o) {
  static const char *names[] = {"bgk", "trt", "mrt", "regularized"};
  const char *path = scene_string(s, "flow.stability_map");
  o->grid_reynolds = o->units.u_ref_lattice / o->units.nu_lattice;
  o->stability_limit = NAN;
  if (strcmp(path, "none") == 0)
    return SALTO_OK;
  map_row_t *rows = malloc(MAP_MAX_ROWS * sizeof *rows);
  if (!rows)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the stability map");
  int n = 0;
  int rc = read_map(s, path, names[o->collide_kind], rows, &n, &o->stability_map_missing);
  map_case_t which = CASE_TAYLOR_GREEN;
  for (int kind = 0; kind < NCASES && !rc; ++kind) {
    if (kind == CASE_PIPE && o->pipe_diameter <= 0)
      continue;
    double c = -1.0; /* the largest measured constant not above the scene's */
    for (int k = 0; k < n; ++k)
      if (rows[k].kind == (map_case_t)kind && rows[k].c <= o->smagorinsky * (1.0 + 1e-12) &&
          rows[k].c > c)
        c = rows[k].c;
    if (c < 0.0)
      continue;
    const double limit = limit_at(rows, n, (map_case_t)kind, c, o->units.mach);
    if (!(limit >= o->stability_limit)) { /* the first, or a lower one */
      o->stability_limit = limit;
      o->stability_map_c = c;
      which = (map_case_t)kind;
    }
  }
  o->stability_case = case_titles[which];
  free(rows);
  if (rc || !(o->grid_reynolds > o->stability_limit) || scene_bool(s, "flow.force_unstable"))
    return rc;
  return scene_error(s, "time.dt",
                     "the grid Reynolds number U dx / nu = %.4g (tau - 1/2 = %.3g, Mach %.3g) is "
                     "above %.4g, the largest measured stable for %s with Smagorinsky C = %g (%s: "
                     "%s); raise tau (dt, dx or the viscosity), use the "
                     "subgrid model (collision.smagorinsky) or another operator, or set "
                     "flow.force_unstable = true",
                     o->grid_reynolds, o->units.tau - 0.5, o->units.mach, o->stability_limit,
                     names[o->collide_kind], o->stability_map_c, path, o->stability_case);
}
