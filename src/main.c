/* salto: lattice Boltzmann flow in conduits. See README.md. */
#include <errno.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "error.h"
#include "field.h"
#include "version.h"
#include "io.h"
#include "profile.h"
#include "scene.h"
#include "sim.h"

static const char usage[] =
    "usage: salto SCENE.ini [section.key=value ...]   run a scene, keys overridden\n"
    "       salto --restart DIR [section.key=value ...]  continue the run in DIR from its\n"
    "                                                 checkpoint (on any number of ranks)\n"
    "       salto --check SCENE.ini [section.key=value ...]  check the scene as a run would,\n"
    "                                                 print the resolved scene, write nothing\n"
    "       salto --list-keys[=markdown]              every scene key: unit, default, range\n"
    "       salto --make-profile flow_rate=Q [diameter=D bed_top=B roughness=K h_max=H rows=N]\n"
    "                                                 the model inflow profile as CSV (SI units;\n"
    "                                                 defaults: the paper's pipe and bed)\n"
    "       salto --version\n"
    "Exit status: 0 done, 1 system error, 2 bad input, 3 the run went unstable,\n"
    "4 stopped on SIGTERM/SIGUSR1 after writing a checkpoint.\n";

/* Root reads the file; every rank gets its text (collective). */
static int read_scene_text(const char *path, char **text, long *len) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  int rc = SALTO_OK;
  *text = NULL;
  *len = 0;
  struct stat st;
  if (rank == 0 && stat(path, &st) == 0 && !S_ISREG(st.st_mode)) /* a folder reads as ENOMEM */
    rc = err_set(SALTO_ERR_INPUT, "%s: cannot read: %s", path,
                 S_ISDIR(st.st_mode) ? strerror(EISDIR) : "not a regular file (a FIFO, device or socket)");
  else if (rank == 0) {
    FILE *in = fopen(path, "rb");
    if (!in)
      rc = err_set(SALTO_ERR_INPUT, "%s: cannot read: %s", path, strerror(errno));
    else {
      if (fseek(in, 0, SEEK_END) == 0)
        *len = ftell(in);
      rewind(in);
      *text = malloc((size_t)*len + 1);
      if (*len < 0 || !*text || fread(*text, 1, (size_t)*len, in) != (size_t)*len)
        rc = err_set(SALTO_ERR_INPUT, "%s: cannot read: %s", path, strerror(errno));
      fclose(in);
    }
  }
  CHECK(err_agree(MPI_COMM_WORLD, rc));
  MPI_Bcast(len, 1, MPI_LONG, 0, MPI_COMM_WORLD);
  if (rank != 0 && !(*text = malloc((size_t)*len + 1)))
    rc = err_set(SALTO_ERR_SYSTEM, "out of memory for the scene text");
  CHECK(err_agree(MPI_COMM_WORLD, rc));
  MPI_Bcast(*text, (int)*len, MPI_CHAR, 0, MPI_COMM_WORLD);
  (*text)[*len] = '\0';
  return SALTO_OK;
}

/* Parses, overrides, validates and translates; every rank gets the same result. */
static int load_scene(const char *path, int noverride, char **overrides, scene_t **scene,
                      sim_options_t *o) {
  char *text = NULL;
  long len = 0;
  CHECK(read_scene_text(path, &text, &len));
  int rc = scene_parse(path, text, (size_t)len, sim_keys, sim_nkeys, scene);
  free(text);
  for (int k = 0; k < noverride && !rc; ++k)
    rc = scene_override(*scene, overrides[k]);
  if (!rc)
    rc = scene_validate(*scene);
  if (!rc)
    rc = sim_options_from_scene(*scene, o);
  return err_agree(MPI_COMM_WORLD, rc);
}

static int write_scene(FILE *out, const void *scene) { return scene_write(scene, out); }

/* The output folder and the resolved scene in it (root writes, all agree). */
static int prepare_output(const scene_t *scene, const sim_options_t *o) {
  int rank = 0, rc = SALTO_OK;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank == 0) {
    rc = io_mkdir(o->output_dir);
    if (rc)
      rc = scene_error(scene, "output.dir", "%s", err_message());
    char path[4200];
    snprintf(path, sizeof path, "%s/scene.ini", o->output_dir);
    if (!rc)
      rc = io_write_atomic(path, write_scene, scene);
  }
  return err_agree(MPI_COMM_WORLD, rc);
}

/* restart: the folder of a run to continue (its scene.ini and checkpoint.h5),
 * or NULL for a new run of the scene at path. */
static int run_scene(const char *path, const char *restart, int noverride, char **overrides) {
  scene_t *scene = NULL;
  sim_options_t o = {0};
  sim_t *sim = NULL;
  char restart_scene[4200];
  if (restart)
    snprintf(restart_scene, sizeof restart_scene, "%s/scene.ini", restart), path = restart_scene;
  int rc = load_scene(path, noverride, overrides, &scene, &o);
  if (!rc && restart)
    snprintf(o.output_dir, sizeof o.output_dir, "%s", restart);
  /* A restart writes nothing before its checkpoint has been accepted. */
  if (!rc && !restart)
    rc = prepare_output(scene, &o);
  if (!rc) {
    sim_options_print(&o, MPI_COMM_WORLD);
    rc = sim_create(MPI_COMM_WORLD, &o, &sim);
  }
  if (!rc && restart)
    rc = sim_restore(sim);
  if (!rc && restart)
    rc = prepare_output(scene, &o);
  if (!rc) {
    const int run_rc = sim_run(sim);
    rc = sim_write_outputs(sim, run_rc);
    if (!rc)
      rc = run_rc; /* its message is still the one stored */
  }
  sim_free(&sim);
  sim_options_free(&o);
  scene_free(&scene);
  return rc;
}

/* --check: the scene loaded as a run would load it, its resolved form on stdout. */
static int check_scene(const char *path, int noverride, char **overrides) {
  scene_t *scene = NULL;
  sim_options_t o = {0};
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  int rc = load_scene(path, noverride, overrides, &scene, &o);
  if (!rc && rank == 0)
    rc = scene_write(scene, stdout);
  sim_options_free(&o);
  scene_free(&scene);
  return rc;
}

/* Writes the model profile of input/profiles/README.md to stdout. */
static int make_profile(int argc, char **argv) {
  profile_model_t m = {.diameter = 0.04, .bed_top = 6e-3 + 2 * 3e-3 * 0.81649658092772603,
                       .roughness = 3e-3, .h_max = 0.023, .flow_rate = 0};
  long rows = 200;
  struct { const char *name; double *v; } keys[] = {
      {"flow_rate", &m.flow_rate}, {"diameter", &m.diameter}, {"bed_top", &m.bed_top},
      {"roughness", &m.roughness}, {"h_max", &m.h_max}};
  for (int k = 0; k < argc; ++k) {
    const char *eq = strchr(argv[k], '=');
    char *end = NULL;
    const double v = eq ? strtod(eq + 1, &end) : 0.0;
    int known = 0;
    if (eq && end != eq + 1 && *end == '\0') {
      for (size_t j = 0; j < sizeof keys / sizeof keys[0]; ++j)
        if (strncmp(argv[k], keys[j].name, (size_t)(eq - argv[k])) == 0 &&
            strlen(keys[j].name) == (size_t)(eq - argv[k]))
          *keys[j].v = v, known = 1;
      if (strncmp(argv[k], "rows=", 5) == 0 && v >= 2 && v == (long)v)
        rows = (long)v, known = 1;
    }
    if (!known)
      return err_set(SALTO_ERR_INPUT, "command line: '%s': expected flow_rate=, diameter=, "
                     "bed_top=, roughness=, h_max= (SI) or rows=", argv[k]);
  }
  CHECK(profile_model_check(&m));
  return profile_model_write(&m, (int)rows, stdout);
}

/* Handles the informational options; returns 1 if one was given. */
static int info_option(int argc, char **argv, int rank, int *rc) {
  if (argc < 2)
    return 0;
  const char *a = argv[1];
  FILE *out = rank == 0 ? stdout : NULL;
  if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
    if (out) fputs(usage, out);
  } else if (strcmp(a, "--version") == 0) {
    if (out) printf("salto %s (%s precision populations)\n", SALTO_GIT_REV, LB_PRECISION);
  } else if (strcmp(a, "--list-keys") == 0 || strcmp(a, "--list-keys=markdown") == 0) {
    if (out) scene_list_keys(sim_keys, sim_nkeys, out, strchr(a, '=') != NULL);
  } else if (strcmp(a, "--make-profile") == 0) {
    *rc = out ? make_profile(argc - 2, argv + 2) : SALTO_OK;
  } else
    return 0;
  return 1;
}

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  err_mpi_fatal();
  io_quiet_hdf5();
  int rank = 0, rc = SALTO_OK;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (info_option(argc, argv, rank, &rc)) {
    if (rc && rank == 0)
      fprintf(stderr, "%s\n", err_message());
  } else {
    sim_catch_signals();
    if (argc >= 3 && strcmp(argv[1], "--restart") == 0)
      rc = run_scene(NULL, argv[2], argc - 3, argv + 3);
    else if (argc >= 3 && strcmp(argv[1], "--check") == 0)
      rc = check_scene(argv[2], argc - 3, argv + 3);
    else if (argc < 2 || argv[1][0] == '-') {
      if (rank == 0)
        fprintf(stderr, "%s", usage);
      rc = SALTO_ERR_INPUT;
    } else
      rc = run_scene(argv[1], NULL, argc - 2, argv + 2);
    if (rc && rank == 0)
      fprintf(stderr, "%s\n", err_message());
  }
  MPI_Finalize();
  return rc;
}
