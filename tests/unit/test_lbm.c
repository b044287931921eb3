/* The fluid core against conservation laws and analytic solutions, on the
 * ranks the job was started with (make test: 2). */
#include <math.h>
#include <stdlib.h>

#include "lb_box.h"

static double box_mass(box_t *b) {
  field_t *fd = lbm_field(b->lb);
  double m = 0.0;
  for (int x = 0; x < fd->nx; ++x)
    for (int y = 0; y < fd->ny; ++y)
      for (int z = 0; z < fd->nz; ++z) {
        const size_t n = field_index(fd, x, y, z);
        if (fd->solid[n])
          continue;
        double rho, u[3];
        lbm_cell_moments(b->lb, n, &rho, u);
        m += rho;
      }
  return sum_all(m);
}

/* ---- mass in a periodic box with an obstacle ---- */

static void wavy_init(const int g[3], const int n[3], double *rho, double u[3], double du[3][3]) {
  (void)du;
  const double k = 2.0 * M_PI;
  const double x = (double)g[0] / n[0], y = (double)g[1] / n[1], z = (double)g[2] / n[2];
  *rho = 1.0 + 0.01 * sin(k * x) * cos(2 * k * z);
  u[0] = 0.05 * sin(k * y);
  u[1] = 0.03 * cos(k * z + 0.4);
  u[2] = 0.02 * sin(k * x + 1.1);
}

static void test_mass_conserved_periodic_box(void **state) {
  (void)state;
  const int periodic[3] = {1, 1, 1};
  const double g[3] = {1e-6, 0, 0};
  double sphere[4] = {8.0, 7.0, 9.0, 3.5};
  box_t b;
  const collide_params_t cp = {.kind = COLLIDE_BGK, .omega = 1.0 / 0.56, .g = {g[0], g[1], g[2]}};
  box_open(&b, 16, 14, 18, periodic, &cp, box_sphere_solid, sphere);
  box_init(&b, wavy_init);
  const double m0 = box_mass(&b);
  box_run(&b, 1000);
  const double m1 = box_mass(&b);
  mpi_test_print("mass drift over 1000 steps: %.3e (relative)\n", fabs(m1 - m0) / m0);
#ifdef SALTO_FLOAT32
  /* Float storage rounds every population at each step (2^-24 of its
   * deviation from the rest state): the mass drifts by that rounding's random
   * walk, 4.5e-9 here, where double keeps it to 1e-13. */
  assert_all_true(fabs(m1 - m0) / m0 < 1e-7);
#else
  assert_all_true(fabs(m1 - m0) / m0 < 1e-12);
#endif
  box_close(&b);
}

/* ---- the sweeps against the cell operators ---- */

/* A step of the reference: every cell collided by the operator of collide.h,
 * then pushed along c_i, with the periodic wrap done here. */
static void reference_step(const collide_params_t *cp, int les, int force, const int n[3],
                           lb_real_t *f) {
  const size_t N = (size_t)n[0] * n[1] * n[2];
  lb_real_t *next = malloc(LB_Q * N * sizeof *next);
  assert_non_null(next);
  for (int x = 0; x < n[0]; ++x)
    for (int y = 0; y < n[1]; ++y)
      for (int z = 0; z < n[2]; ++z) {
        const size_t k = ((size_t)x * n[1] + y) * n[2] + z;
        lb_real_t c[LB_Q];
        for (int i = 0; i < LB_Q; ++i)
          c[i] = f[i * N + k];
        switch (cp->kind) {
        case COLLIDE_BGK: COLLIDE_REAL(collide_bgk)(c, cp, les, force); break;
        case COLLIDE_TRT: COLLIDE_REAL(collide_trt)(c, cp, les, force); break;
        case COLLIDE_MRT: COLLIDE_REAL(collide_mrt)(c, cp, les, force); break;
        default: COLLIDE_REAL(collide_regularized)(c, cp, les, force); break;
        }
        for (int i = 0; i < LB_Q; ++i) {
          const int t[3] = {(x + lb_c[i][0] + n[0]) % n[0], (y + lb_c[i][1] + n[1]) % n[1],
                            (z + lb_c[i][2] + n[2]) % n[2]};
          next[i * N + ((size_t)t[0] * n[1] + t[1]) * n[2] + t[2]] = c[i];
        }
      }
  for (size_t m = 0; m < LB_Q * N; ++m)
    f[m] = next[m];
  free(next);
}

/* The sweeps run the operators in place (AA pattern) and, with the
 * Smagorinsky model, in runs of cells whose rates come first: a step pair on
 * one rank must give the reference's populations bit for bit, for every
 * operator with and without the model and the force, on runs along z longer
 * than one LES run and not a multiple of it. */
static void test_sweeps_are_the_operators(void **state) {
  (void)state;
  const int n[3] = {3, 4, 150}, periodic[3] = {1, 1, 1};
  const size_t N = (size_t)n[0] * n[1] * n[2];
  lb_real_t *ref = malloc(LB_Q * N * sizeof *ref);
  assert_non_null(ref);
  int mismatches = 0;
  for (int kind = 0; kind < COLLIDE_NKINDS; ++kind)
    for (int les = 0; les < 2; ++les)
      for (int force = 0; force < 2; ++force) {
        const collide_params_t cp = {.kind = kind, .omega = 1.0 / 0.52, .smagorinsky = les ? 0.3 : 0.0,
                                     .g = {force ? 2e-5 : 0.0, 0.0, force ? -1e-5 : 0.0},
                                     .trt_magic = 3.0 / 16.0};
        decomp_t d;
        lbm_t *lb;
        assert_int_equal(decomp_init(&d, MPI_COMM_SELF, n, periodic), SALTO_OK);
        assert_int_equal(lbm_create(&d, &cp, NULL, NULL, &lb), SALTO_OK);
        box_t b = {.d = d, .lb = lb};
        box_init(&b, wavy_init);
        field_t *fd = lbm_field(lb);
        for (int x = 0; x < n[0]; ++x)
          for (int y = 0; y < n[1]; ++y)
            for (int z = 0; z < n[2]; ++z)
              for (int i = 0; i < LB_Q; ++i)
                ref[i * N + ((size_t)x * n[1] + y) * n[2] + z] =
                    fd->f[(size_t)i * fd->ncell + field_index(fd, x, y, z)];
        for (int pair = 0; pair < 3; ++pair) {
          assert_int_equal(fluid_step_pair(lb), SALTO_OK);
          reference_step(&cp, les, force, n, ref);
          reference_step(&cp, les, force, n, ref);
        }
        int differ = 0;
        for (int x = 0; x < n[0]; ++x)
          for (int y = 0; y < n[1]; ++y)
            for (int z = 0; z < n[2]; ++z)
              for (int i = 0; i < LB_Q; ++i)
                differ += ref[i * N + ((size_t)x * n[1] + y) * n[2] + z] !=
                          fd->f[(size_t)i * fd->ncell + field_index(fd, x, y, z)];
        if (differ)
          mpi_test_print("kind %d les %d force %d: %d populations differ\n", kind, les, force, differ);
        mismatches += differ;
        lbm_free(&lb);
      }
  free(ref);
  assert_int_equal(mismatches, 0);
}

/* ---- plane Poiseuille between two walls ---- */

/* Relative L2 error of u_x against g/(2 nu) s (H - s), s = z + 1/2 the
 * distance from the halfway wall, after the flow has settled. */
static double poiseuille_error(int H) {
  const int periodic[3] = {1, 1, 0};
  const double tau = 0.8, nu = (tau - 0.5) / 3.0;
  const double umax = 0.02, gx = 8.0 * nu * umax / ((double)H * H);
  const double g[3] = {gx, 0, 0};
  box_t b;
  const collide_params_t cp = {.kind = COLLIDE_BGK, .omega = 1.0 / tau, .g = {g[0], g[1], g[2]}};
  box_open(&b, 4, 2, H, periodic, &cp, NULL, NULL);
  box_init(&b, rest_init);
  box_run(&b, 2 * (int)(1.5 * H * H / nu));
  field_t *fd = lbm_field(b.lb);
  double err2 = 0.0, ref2 = 0.0;
  for (int x = 0; x < fd->nx; ++x)
    for (int y = 0; y < fd->ny; ++y)
      for (int z = 0; z < fd->nz; ++z) {
        double rho, u[3];
        lbm_cell_moments(b.lb, field_index(fd, x, y, z), &rho, u);
        const double s = z + 0.5, ua = gx / (2.0 * nu) * s * (H - s);
        err2 += (u[0] - ua) * (u[0] - ua);
        ref2 += ua * ua;
      }
  box_close(&b);
  return sqrt(sum_all(err2) / sum_all(ref2));
}

static void test_plane_poiseuille_converges(void **state) {
  (void)state;
  const int H[3] = {8, 16, 32};
  double e[3];
  for (int k = 0; k < 3; ++k)
    e[k] = poiseuille_error(H[k]);
  const double order = log(e[1] / e[2]) / log(2.0), order0 = log(e[0] / e[1]) / log(2.0);
  mpi_test_print("plane Poiseuille L2 error: H=8 %.3e, H=16 %.3e, H=32 %.3e; order %.2f, %.2f\n",
                 e[0], e[1], e[2], order0, order);
  assert_all_true(e[2] < 1e-3);
  assert_all_true(order >= 1.8 && order0 >= 1.8);
}

/* ---- Taylor-Green vortex ---- */

/* E(t)/E(0) of an N^3 vortex after its energy e-folding time, and that time. */
static double taylor_green_ratio(int N, double tau, int *steps) {
  const int periodic[3] = {1, 1, 1};
  const double g[3] = {0, 0, 0}, nu = (tau - 0.5) / 3.0;
  const double k2 = 3.0 * pow(2.0 * M_PI / N, 2);
  *steps = 2 * (int)lround(0.5 / (2.0 * nu * k2));
  box_t b;
  const collide_params_t cp = {.kind = COLLIDE_BGK, .omega = 1.0 / tau, .g = {g[0], g[1], g[2]}};
  box_open(&b, N, N, N, periodic, &cp, NULL, NULL);
  box_init(&b, taylor_green_init);
  const double e0 = box_energy(&b);
  box_run(&b, *steps);
  const double e1 = box_energy(&b);
  box_close(&b);
  return e1 / e0;
}

/* Kinetic energy decays as exp(-2 nu k^2 t), |k|^2 = 3 (2 pi / N)^2: within 1%
 * at 32^3 over its e-folding time, the decay rate converging at second order. */
static void test_taylor_green_decay(void **state) {
  (void)state;
  const double tau = 0.65, nu = (tau - 0.5) / 3.0;
  const int N[2] = {16, 32};
  double rate_err[2], energy_err = 0.0;
  for (int k = 0; k < 2; ++k) {
    int steps;
    const double ratio = taylor_green_ratio(N[k], tau, &steps);
    const double k2 = 3.0 * pow(2.0 * M_PI / N[k], 2), expect = exp(-2.0 * nu * k2 * steps);
    rate_err[k] = fabs(log(ratio) / log(expect) - 1.0);
    energy_err = fabs(ratio - expect) / expect;
    mpi_test_print("Taylor-Green %d^3 after %d steps: E/E0 = %.6f, exp(-2 nu k^2 t) = %.6f, "
                   "error %.3e, decay-rate error %.3e\n",
                   N[k], steps, ratio, expect, energy_err, rate_err[k]);
  }
  const double order = log(rate_err[0] / rate_err[1]) / log(2.0);
  mpi_test_print("Taylor-Green decay-rate order of convergence: %.2f\n", order);
  assert_all_true(energy_err < 0.01);
  assert_all_true(order >= 1.8);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_mass_conserved_periodic_box),
    cmocka_unit_test(test_sweeps_are_the_operators),
    cmocka_unit_test(test_plane_poiseuille_converges),
    cmocka_unit_test(test_taylor_green_decay),
};

MPI_TEST_MAIN("fluid", tests)
