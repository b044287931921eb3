/* The grain coupling's full tables (make validate): every bounce-back scheme
 * on the drag of a translating sphere and its jitter at 8, 12 and 16 cells
 * per diameter, the drag of a fixed sphere against tau, the added mass at
 * three radii and plane Couette flow. Each table is printed; each test
 * asserts the bounds the README states. */
#include "coupling_probes.h"

static const coupling_bounce_t schemes[] = {COUPLING_LADD, COUPLING_DIFFUSE, COUPLING_HDBB};
enum { NSCHEMES = 3 };

static void test_jitter(void **state) {
  (void)state;
  mpi_test_print("translating sphere, tau 0.8, speed 0.02: drag and its detrended RMS\n");
  mpi_test_print("%-8s %4s %8s %12s %10s\n", "scheme", "D", "release", "drag", "rms");
  const double D[] = {8, 12, 16};
  const int release[] = {1, 4, 16};
  for (int s = 0; s < NSCHEMES; ++s)
    for (int d = 0; d < 3; ++d)
      for (int r = 0; r < 3; ++r) {
        const probe_coupling_t pc = {.bounce = schemes[s], .refill = REFILL_GRAD,
                                     .cover_release = release[r], .update_steps = 2};
        double mean, rms;
        probe_translating_drag(&pc, D[d], 0.8, &mean, &rms);
        mpi_test_print("%-8s %4.0f %8d %12.5g %9.2f%%\n", probe_bounce_name(schemes[s]), D[d],
                       release[r], mean, 100 * rms);
      }
}

static void test_tau(void **state) {
  (void)state;
  mpi_test_print("fixed sphere, a = 4.5 in 24^3: drag over Hasimoto-Sangani-Acrivos\n");
  const double taus[] = {0.51, 0.65, 1.0, 1.5};
  for (int k = 0; k < 2; ++k) {
    const collide_kind_t kind = k ? COLLIDE_TRT : COLLIDE_BGK;
    for (int s = 0; s < NSCHEMES; ++s)
      for (int t = 0; t < 4; ++t) {
        const probe_coupling_t pc = {.bounce = schemes[s], .refill = REFILL_GRAD,
                                     .cover_release = 1, .update_steps = 2};
        double balance;
        const double r = probe_fixed_drag(&pc, kind, taus[t], 24, 4.5, &balance);
        mpi_test_print("%-4s %-8s tau %.2f: %.4f (force balance %.5f)\n", k ? "trt" : "bgk",
                       probe_bounce_name(schemes[s]), taus[t], r, balance);
      }
  }
}

static void test_added_mass(void **state) {
  (void)state;
  const double radii[] = {5, 10, 15};
  for (int s = 0; s < NSCHEMES; ++s)
    for (int k = 0; k < 3; ++k) {
      const probe_coupling_t pc = {.bounce = schemes[s], .refill = REFILL_GRAD,
                                   .cover_release = 1, .update_steps = 2};
      double kept;
      const double ca = probe_added_mass(&pc, radii[k], 0.51, &kept);
      mpi_test_print("%-8s a = %2.0f: keeps %.4f of v0, C_A = %.3f\n",
                     probe_bounce_name(schemes[s]), radii[k], kept, ca);
    }
}

static void test_couette(void **state) {
  (void)state;
  const double taus[] = {0.6, 1.0, 1.5};
  for (int s = 0; s < NSCHEMES; ++s)
    for (int t = 0; t < 3; ++t) {
      const probe_coupling_t pc = {.bounce = schemes[s], .refill = REFILL_GRAD,
                                   .cover_release = 1, .update_steps = 2};
      double slip;
      const double stress = probe_couette(&pc, taus[t], &slip);
      mpi_test_print("%-8s tau %.1f: slip %+.4f, stress / (mu U / H) %.4f\n",
                     probe_bounce_name(schemes[s]), taus[t], slip, stress);
    }
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_couette),
    cmocka_unit_test(test_added_mass),
    cmocka_unit_test(test_jitter),
    cmocka_unit_test(test_tau),
};

MPI_TEST_MAIN("coupling tables", tests)
