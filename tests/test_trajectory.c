/* The hop record: rebounds and hop heights read off a trajectory. */
#include <math.h>

#include "error.h"
#include "mpi_test.h"
#include "trajectory.h"

/* The record of grain g (radius 1.5 cells) over a bed whose top is 10 cells
 * above the invert, in units of 1 mm and 1 ms. */
static trajectory_t *record_of(const grain_t *g) {
  const units_t u = {.dx = 1e-3, .dt = 1e-3, .density = 1000};
  trajectory_t *t = NULL;
  assert_int_equal(trajectory_create(&u, 0.0, 10.0, g, 1, &t), SALTO_OK);
  return t;
}

/* A grain bouncing along x on a bed whose top is 10 cells above the invert:
 * parabolic arcs of apex 16 cells, rebounding at height 12 (centre, r = 1.5)
 * every 20 samples; a final arc cut short. Two full hops then one open. */
static void test_hops(void **state) {
  (void)state;
  grain_t g = {.id = 1, .radius = 1.5, .density = 2.5};
  trajectory_t *t = record_of(&g);
  const int status = GRAIN_MOVING;
  for (int q = 0; q <= 70; ++q) {
    const double s = (q % 20) / 20.0 + 0.025; /* phase in the arc, never at a rebound */
    g.x[0] = 0.5 * q;
    g.x[2] = 12.0 + 16.0 * s * (1.0 - s);
    g.v[2] = 16.0 * (1.0 - 2.0 * s);
    assert_int_equal(trajectory_contacts(t, NULL, 0, &g, &status), SALTO_OK);
  }
  const trajectory_hops_t h = trajectory_hops(t, 0);
  mpi_test_print("hops: %d, heights %.4f %.4f %.4f mm, lengths %.4f %.4f mm\n", h.hops,
                 1e3 * h.height[0], 1e3 * h.height[1], 1e3 * h.height[2], 1e3 * h.length[0],
                 1e3 * h.length[1]);
  assert_int_equal(h.hops, 3);
  for (int k = 0; k < 2; ++k) {
    assert_true(fabs(h.height[k] - 16.0e-3) < 0.01e-3); /* apex 12 + 4 cells, sampled near it */
    assert_true(fabs(h.length[k] - 10.0e-3) < 1e-12); /* 20 samples of 0.5 cells */
  }
  assert_true(isnan(h.length[2]));
  trajectory_free(&t);
  assert_null(t);
}

/* A grain released just above the bed (centre 12.5, resting at 11.5) dips
 * 0.2 cells before the flow lifts it, rises to 16, falls back to 12 and
 * rises again: the dip is no rebound (a fall of 0.2 cells, under half a
 * radius), the landing is. One hop, the one after the landing. */
static void test_release_dip_is_no_rebound(void **state) {
  (void)state;
  grain_t g = {.id = 1, .radius = 1.5, .density = 2.5};
  trajectory_t *t = record_of(&g);
  const int status = GRAIN_MOVING;
  const double z[] = {12.5, 12.4, 12.3, 12.4, 13.5, 15.0, 16.0, 15.0, 13.5, 12.0, 12.5, 14.0, 14.5};
  const int n = (int)(sizeof z / sizeof z[0]);
  for (int q = 0; q < n; ++q) {
    g.x[0] = q;
    g.x[2] = z[q];
    g.v[2] = q + 1 < n ? z[q + 1] - z[q] : 0.5; /* the slope to the next sample */
    assert_int_equal(trajectory_contacts(t, NULL, 0, &g, &status), SALTO_OK);
  }
  const trajectory_hops_t h = trajectory_hops(t, 0);
  mpi_test_print("release dip, then a landing: %d hop(s), the first to %.2f mm\n", h.hops,
                 h.hops ? 1e3 * h.height[0] : NAN);
  assert_int_equal(h.hops, 1);
  assert_true(fabs(h.height[0] - 14.5e-3) < 1e-12); /* the hop after the landing at 12 */
  trajectory_free(&t);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_hops),
    cmocka_unit_test(test_release_dip_is_no_rebound),
};

MPI_TEST_MAIN("trajectory", tests)
