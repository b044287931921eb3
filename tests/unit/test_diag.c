/* The flow-rate controller's flux and the stability guard against the cell by
 * cell moments, bit for bit, on the ranks the job was started with. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "diag.h"
#include "lb_box.h"

static void wavy_init(const int g[3], const int n[3], double *rho, double u[3], double du[3][3]) {
  (void)du;
  const double k = 2.0 * M_PI;
  const double x = (double)g[0] / n[0], y = (double)g[1] / n[1], z = (double)g[2] / n[2];
  *rho = 1.0 + 0.01 * sin(k * x) * cos(2 * k * z);
  u[0] = 0.05 + 0.02 * sin(k * y);
  u[1] = 0.03 * cos(k * z + 0.4);
  u[2] = 0.02 * sin(k * x + 1.1);
}

/* A box of flow past a sphere, run a few steps; runs of more than 64 cells
 * along z (diag takes them in pieces of 64). */
static void open_flow(box_t *b, double *sphere) {
  const int periodic[3] = {1, 1, 1};
  const collide_params_t cp = {.kind = COLLIDE_BGK, .omega = 1.0 / 0.56, .g = {2e-5, 1e-6, 0}};
  box_open(b, 7, 5, 150, periodic, &cp, box_sphere_solid, sphere);
  box_init(b, wavy_init);
  box_run(b, 4);
}

/* Index of global cell g on this rank, or (size_t)-1 where another holds it. */
static size_t local_cell(const box_t *b, int gx, int gy, int gz) {
  const field_t *fd = lbm_field(b->lb);
  const int x = gx - b->d.x0;
  return x >= 0 && x < fd->nx ? field_index(fd, x, gy, gz) : (size_t)-1;
}

static void test_flux_and_density_are_the_cells(void **state) {
  (void)state;
  double sphere[4] = {3.5, 2.5, 70.0, 2.0};
  box_t b;
  open_flow(&b, sphere);
  field_t *fd = lbm_field(b.lb);
  /* Cells a moving grain covers are swept but are not part of the flow. */
  const int covered[2][3] = {{1, 2, 30}, {5, 0, 100}};
  for (int c = 0; c < 2; ++c) {
    const size_t n = local_cell(&b, covered[c][0], covered[c][1], covered[c][2]);
    if (n != (size_t)-1)
      fd->solid[n] = CELL_GRAIN;
  }
  double *flux = calloc((size_t)fd->nx, sizeof *flux);
  double *mass = calloc(2 * (size_t)fd->nx, sizeof *mass);
  assert_non_null(flux);
  assert_non_null(mass);
  for (int x = 0; x < fd->nx; ++x)
    for (int y = 0; y < fd->ny; ++y)
      for (int z = 0; z < fd->nz; ++z) {
        const size_t n = field_index(fd, x, y, z);
        if (fd->solid[n])
          continue;
        double rho, u[3];
        lbm_cell_moments(b.lb, n, &rho, u);
        flux[x] += rho * u[0];
        mass[2 * x] += rho - 1.0;
        mass[2 * x + 1] += 1.0;
      }
  double flux_sum, mass_sums[2];
  assert_int_equal(diag_sum_planes(&b.d, flux, 1, 0, b.d.n[0], &flux_sum), SALTO_OK);
  assert_int_equal(diag_sum_planes(&b.d, mass, 2, 0, b.d.n[0], mass_sums), SALTO_OK);
  double mean_flux, mean_density;
  assert_int_equal(diag_mean_flux(b.lb, &mean_flux), SALTO_OK);
  assert_int_equal(diag_check(b.lb, 4, 0.5, &mean_density), SALTO_OK);
  mpi_test_print("mean flux %.17g, mean density %.17g\n", mean_flux, mean_density);
  assert_all_true(mean_flux > 0.0);
  assert_all_true(mean_flux == flux_sum / b.d.n[0]);
  assert_all_true(mean_density == 1.0 + mass_sums[0] / mass_sums[1]);
  free(flux);
  free(mass);
  box_close(&b);
}

static void test_check_names_the_first_bad_cell(void **state) {
  (void)state;
  double sphere[4] = {3.5, 2.5, 70.0, 2.0};
  box_t b;
  open_flow(&b, sphere);
  field_t *fd = lbm_field(b.lb);
  /* In global order: a runaway speed, then a NaN density. */
  const size_t fast = local_cell(&b, 2, 3, 90), bad = local_cell(&b, 4, 1, 7);
  if (fast != (size_t)-1)
    fd->f[1 * fd->ncell + fast] += 0.5; /* c_1 = (1, 0, 0): u_x near 0.4 */
  if (bad != (size_t)-1)
    fd->f[2 * fd->ncell + bad] = (lb_real_t)NAN;
  double mean_density = 0.0;
  const int rc = diag_check(b.lb, 4, 0.2, &mean_density);
  mpi_test_print("%s\n", err_message());
  assert_all_true(rc == SALTO_ERR_UNSTABLE);
  assert_all_true(strstr(err_message(), "cell (2, 3, 90)") != NULL);
  err_clear();
  box_close(&b);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_flux_and_density_are_the_cells),
    cmocka_unit_test(test_check_names_the_first_bad_cell),
};

MPI_TEST_MAIN("diag", tests)
