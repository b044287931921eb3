/* The release of a grain source's grains: every rank holds back the same
 * grains whose places are taken, decided by the root in one broadcast per
 * grain update for all of them, and none while no grain waits for room. The
 * broadcasts are counted through MPI's profiling interface. */
#include <stdlib.h>

#include "coupling_probes.h"

static long bcasts; /* MPI_Bcast calls on this rank */

int MPI_Bcast(void *buffer, int count, MPI_Datatype datatype, int root, MPI_Comm comm) {
  ++bcasts;
  return PMPI_Bcast(buffer, count, datatype, root, comm);
}

enum { UPDATES = 3 };

/* The broadcasts of UPDATES grain updates with one fixed grain in the
 * middle of a periodic box and waiting source grains due at step 0 at its
 * centre, so held back at every update. */
static long bcasts_with(int waiting) {
  const int periodic[3] = {1, 1, 1};
  const collide_params_t cp = {.kind = COLLIDE_BGK, .omega = 1.0};
  box_t b;
  box_open(&b, 16, 16, 16, periodic, &cp, NULL, NULL);
  coupling_grain_t g[8] = {{.g = {.id = 1, .radius = 3.0, .density = 2.5, .x = {8.2, 8.1, 8.3}}}};
  for (int k = 1; k <= waiting; ++k) {
    g[k] = g[0];
    g[k].g.id = k + 1;
    g[k].wait_for_room = 1;
  }
  const probe_coupling_t pc = {.bounce = COUPLING_LADD, .update_steps = 2};
  const coupling_options_t o = probe_options(&pc, MOTION_FIXED, 1.0);
  coupling_t *c = NULL;
  assert_int_equal(coupling_create(b.lb, &o, g, 1 + waiting, 0, &c), SALTO_OK);
  const long before = bcasts;
  for (int u = 0; u < UPDATES; ++u)
    assert_int_equal(coupled_step_pair(b.lb, c), SALTO_OK);
  const long made = bcasts - before;
  const int *status;
  int n;
  coupling_grains(c, &status, &n);
  for (int k = 1; k < n; ++k)
    assert_int_equal(status[k], GRAIN_WAITING);
  coupling_free(&c);
  box_close(&b);
  return made;
}

static void test_one_broadcast_per_update(void **state) {
  (void)state;
  const long none = bcasts_with(0), one = bcasts_with(1), six = bcasts_with(6);
  mpi_test_print("broadcasts over %d updates: %ld without a waiting grain, %ld with one, %ld "
                 "with six\n", UPDATES, none, one, six);
  assert_all_true(one - none == UPDATES);
  assert_all_true(six == one);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_one_broadcast_per_update),
};

MPI_TEST_MAIN("release", tests)
