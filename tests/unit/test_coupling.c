/* The fluid-grain coupling: momentum conservation of fluid plus a moving
 * grain for every scheme, and the reduced forms of the probes of
 * coupling_probes.h (make validate runs their full tables): plane Couette
 * flow on a grain's surface, the drag of a fixed sphere against tau, the
 * jitter of a translating sphere's drag, the added mass at three radii. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "coupling_probes.h"

static double fluid_momentum(lbm_t *lb, int a) {
  diag_totals_t t;
  assert_int_equal(diag_totals(lb, &t), SALTO_OK);
  return t.momentum[a];
}

static coupling_grain_t moving_grain(void) {
  coupling_grain_t g = {.release_step = 0};
  g.g = (grain_t){.id = 7, .radius = 4.3, .density = 2.5, .x = {9.3, 12.1, 11.7},
                  .v = {0.03, 0.01, -0.004}, .w = {0.0, 0.001, 0.002}};
  return g;
}

/* A grain moving through a fully periodic box without gravity: the momentum
 * of the fluid plus the grain's (with what the fluid has handed it and it has
 * yet to take) stays what it was, whatever the grain covers and uncovers on
 * its way (three cells per hundred steps). */
static void check_momentum(const probe_coupling_t *pc) {
  const int periodic[3] = {1, 1, 1};
  const collide_params_t cp = {.kind = COLLIDE_BGK, .omega = 1.0 / 0.7};
  box_t b;
  box_open(&b, 24, 24, 24, periodic, &cp, NULL, NULL);
  const coupling_grain_t g = moving_grain();
  const coupling_options_t o = probe_options(pc, MOTION_FREE, 1.0);
  coupling_t *c = NULL;
  assert_int_equal(coupling_create(b.lb, &o, &g, 1, 0, &c), SALTO_OK);
  double p0[3], p[3], worst = 0.0;
  assert_int_equal(coupling_momentum(c, p0), SALTO_OK);
  for (int a = 0; a < 3; ++a)
    p0[a] += fluid_momentum(b.lb, a);
  const double scale = grain_mass(&g.g) * 0.03;
  for (int pair = 0; pair < 100; ++pair) {
    assert_int_equal(coupled_step_pair(b.lb, c), SALTO_OK);
    assert_int_equal(coupling_momentum(c, p), SALTO_OK);
    for (int a = 0; a < 3; ++a)
      worst = fmax(worst, fabs(p[a] + fluid_momentum(b.lb, a) - p0[a]) / scale);
  }
  int n;
  const grain_t *now = coupling_grains(c, NULL, &n);
  mpi_test_print("%s%s, %s refill, %s exchange, release over %d, moved every %d steps: grain "
                 "moved %.2f cells, momentum drift %.2e of its initial momentum\n",
                 probe_bounce_name(pc->bounce), pc->interpolate ? " interpolated" : "",
                 pc->refill == REFILL_GRAD ? "Grad" : "equilibrium",
                 pc->exchange == EXCHANGE_GALILEAN ? "Galilean" : "standard", pc->cover_release,
                 pc->update_steps, now[0].x[0] - g.g.x[0], worst);
  assert_all_true(now[0].x[0] - g.g.x[0] > 0.5); /* drag slows it: some 100 cells covered and uncovered */
  assert_all_true(worst < 1e-9);
  coupling_free(&c);
  box_close(&b);
}

static void test_momentum(void **state) {
  (void)state;
  const probe_coupling_t cases[] = {
      {COUPLING_LADD, REFILL_EQUILIBRIUM, 1, 2, EXCHANGE_STANDARD, 0},
      {COUPLING_DIFFUSE, REFILL_GRAD, 1, 2, EXCHANGE_STANDARD, 0},
      {COUPLING_HDBB, REFILL_GRAD, 1, 2, EXCHANGE_STANDARD, 0},
      {COUPLING_LADD, REFILL_GRAD, 8, 2, EXCHANGE_STANDARD, 1},
      {COUPLING_LADD, REFILL_GRAD, 8, 1, EXCHANGE_STANDARD, 0},
  }; /* not the Galilean exchange: it gives the grain what the fluid does not lose */
  for (size_t k = 0; k < sizeof cases / sizeof *cases; ++k)
    check_momentum(&cases[k]);
}

/* Many grains colliding in a fully periodic box without gravity (issue 18):
 * a pair head-on across the slab face x = 30 of 2 ranks, a pair across the
 * periodic seam, a chain of three and an oblique pair (friction turns
 * them). Every contact, with impulses or with linear springs, gives the two
 * grains opposite impulses, and the fluid's exchange is exact, so the
 * momentum of the fluid plus the grains stays what it was. */
static void check_momentum_many(grain_contact_model_t model) {
  const int periodic[3] = {1, 1, 1};
  const collide_params_t cp = {.kind = COLLIDE_BGK, .omega = 1.0 / 0.7};
  box_t b;
  box_open(&b, 60, 20, 20, periodic, &cp, NULL, NULL);
  const double at[][6] = {/* x, y, z, vx, vy, vz */
                          {26.0, 10, 10, 0.05, 0, 0},    {33.6, 10, 10, -0.05, 0, 0},
                          {56.2, 10, 10, 0.04, 0, 0},    {3.8, 10, 10, -0.04, 0.01, 0},
                          {10.0, 5, 15, 0.06, 0, 0},     {17.0, 5, 15, 0, 0, 0},
                          {24.0, 5, 15, -0.02, 0, 0.01}, {40.0, 15, 5, 0.05, 0, 0},
                          {47.0, 13.5, 5, -0.03, 0, 0}};
  enum { N = sizeof at / sizeof *at };
  coupling_grain_t g[N];
  for (int k = 0; k < N; ++k)
    g[k] = (coupling_grain_t){.g = {.id = k, .radius = 3.2, .density = 2.5,
                                    .x = {at[k][0], at[k][1], at[k][2]},
                                    .v = {at[k][3], at[k][4], at[k][5]}}};
  const probe_coupling_t pc = {COUPLING_LADD, REFILL_GRAD, 1, 2, EXCHANGE_STANDARD, 0};
  coupling_options_t o = probe_options(&pc, MOTION_FREE, 1.0);
  o.mech.contact_model = model;
  o.mech.contact_time = 8.0;
  o.world.period_x = 60.0;
  coupling_t *c = NULL;
  assert_int_equal(coupling_create(b.lb, &o, g, N, 0, &c), SALTO_OK);
  double p0[3], p[3], worst = 0.0;
  assert_int_equal(coupling_momentum(c, p0), SALTO_OK);
  for (int a = 0; a < 3; ++a)
    p0[a] += fluid_momentum(b.lb, a);
  const double scale = grain_mass(&g[0].g) * 0.05;
  int partners = 0; /* grain-grain contacts logged, each once from either grain */
  for (int pair = 0; pair < 150; ++pair) {
    assert_int_equal(coupled_step_pair(b.lb, c), SALTO_OK);
    assert_int_equal(coupling_momentum(c, p), SALTO_OK);
    for (int a = 0; a < 3; ++a)
      worst = fmax(worst, fabs(p[a] + fluid_momentum(b.lb, a) - p0[a]) / scale);
    int nc;
    const coupling_contact_t *log = coupling_contacts(c, &nc);
    for (int k = 0; k < nc; ++k)
      partners += log[k].c.partner_kind == GRAIN_PARTNER_GRAIN;
    coupling_clear_contacts(c);
  }
  MPI_Bcast(&partners, 1, MPI_INT, 0, MPI_COMM_WORLD);
  mpi_test_print("%d grains in a periodic box, %s contacts: %d grain-grain contact records, "
                 "momentum drift %.2e of one grain's\n", N,
                 model == GRAIN_CONTACT_IMPULSE ? "impulse" : "linear spring", partners, worst);
  assert_all_true(partners >= 8); /* the pairs, the seam's and the chain's at least */
  assert_all_true(worst < 1e-9);
  coupling_free(&c);
  box_close(&b);
}

static void test_momentum_many(void **state) {
  (void)state;
  check_momentum_many(GRAIN_CONTACT_IMPULSE);
  check_momentum_many(GRAIN_CONTACT_LINEAR);
}

static probe_coupling_t scheme(coupling_bounce_t bounce) {
  return (probe_coupling_t){bounce, REFILL_GRAD, 1, 2, EXCHANGE_STANDARD, 0};
}

/* Plane Couette flow on a grain's surface: Ladd's bounce-back is exact
 * (linear profile, no slip, the stress mu U / H); the diffuse reflection
 * slips, more as tau grows; Eq. 5's equilibrium cell moves the wall into the
 * fluid, raising the stress. */
static void test_couette(void **state) {
  (void)state;
  double slip[3][2], stress[3][2];
  const double taus[2] = {0.8, 1.5};
  for (int s = 0; s < 3; ++s)
    for (int t = 0; t < 2; ++t) {
      const probe_coupling_t pc = scheme((coupling_bounce_t)s);
      stress[s][t] = probe_couette(&pc, taus[t], &slip[s][t]);
      mpi_test_print("Couette, %-7s tau %.1f: slip %+.2e, stress / (mu U / H) %.4f\n",
                     probe_bounce_name((coupling_bounce_t)s), taus[t], slip[s][t], stress[s][t]);
    }
  for (int t = 0; t < 2; ++t)
    assert_all_true(fabs(slip[COUPLING_LADD][t]) < 1e-4 && fabs(stress[COUPLING_LADD][t] - 1) < 1e-3);
  assert_all_true(slip[COUPLING_DIFFUSE][1] < slip[COUPLING_DIFFUSE][0] &&
                  slip[COUPLING_DIFFUSE][0] < 0);
  assert_all_true(stress[COUPLING_HDBB][0] > 1.02);
}

/* The drag of a sphere of 8 cells translating at constant speed jumps as
 * its mask moves from cell to cell; releasing the covered and uncovered
 * cells' momentum over 8 updates takes most of that jitter off without
 * changing the mean drag. */
static void test_drag_jitter(void **state) {
  (void)state;
  double mean[2], jitter[2];
  const int release[2] = {1, 8};
  for (int k = 0; k < 2; ++k) {
    probe_coupling_t pc = scheme(COUPLING_LADD);
    pc.cover_release = release[k];
    probe_translating_drag(&pc, 8, 0.8, &mean[k], &jitter[k]);
    mpi_test_print("translating sphere, D = 8, release over %d: drag %.5g, jitter %.2f%%\n",
                   release[k], mean[k], 100 * jitter[k]);
  }
  assert_all_true(mean[0] < 0 && fabs(mean[1] / mean[0] - 1) < 5e-3);
  assert_all_true(jitter[1] < jitter[0] / 3);
}

/* A sphere started impulsively keeps m / (m + m_A) of its speed; the added
 * mass C_A fitted to the unsteady Stokes motion, at radii 5, 7.5 and 10: the
 * staircase's excess over 1/2 falls as 1/a (the fluid trapped in its steps),
 * and Bouzidi's surface takes part of it. */
static void test_added_mass(void **state) {
  (void)state;
  const double radii[3] = {5, 7.5, 10};
  double ca[3], kept;
  for (int k = 0; k < 3; ++k) {
    const probe_coupling_t pc = scheme(COUPLING_LADD);
    ca[k] = probe_added_mass(&pc, radii[k], 0.51, &kept);
    mpi_test_print("added mass, Ladd, a = %4.1f: keeps %.4f of v0 at 3 a/c_s, C_A = %.3f\n",
                   radii[k], kept, ca[k]);
  }
  probe_coupling_t pc = scheme(COUPLING_LADD);
  pc.interpolate = 1;
  const double smooth = probe_added_mass(&pc, radii[0], 0.51, &kept);
  mpi_test_print("added mass, Ladd interpolated, a = %4.1f: C_A = %.3f\n", radii[0], smooth);
  for (int k = 0; k < 3; ++k) /* first order: (C_A - 1/2) a about constant */
    assert_all_true(fabs((ca[k] - 0.5) * radii[k] / ((ca[0] - 0.5) * radii[0]) - 1) < 0.2);
  assert_all_true(ca[2] > 0.5 && ca[2] < 0.65);
  assert_all_true(smooth - 0.5 < 0.85 * (ca[0] - 0.5));
}

/* The drag of a fixed sphere (nominal a = 3.2 in a 16^3 periodic array) at
 * tau 0.55, 1 and 1.5: with TRT (Lambda = 3/16) Ladd's bounce-back gives the
 * same drag to round-off (its steady state depends on Lambda alone); the
 * diffuse reflection does not (its wall slips more as tau grows, as in
 * Couette). Printed: Bouzidi's linear interpolation, which is not tied to
 * Lambda, and BGK, whose halfway wall itself moves with tau. */
static void test_drag_tau(void **state) {
  (void)state;
  const double taus[3] = {0.55, 1.0, 1.5};
  const struct {
    collide_kind_t kind;
    coupling_bounce_t bounce;
    int interpolate;
  } cases[4] = {{COLLIDE_TRT, COUPLING_LADD, 0}, {COLLIDE_TRT, COUPLING_LADD, 1},
                {COLLIDE_TRT, COUPLING_DIFFUSE, 0}, {COLLIDE_BGK, COUPLING_LADD, 0}};
  double spread[4];
  for (int k = 0; k < 4; ++k) {
    probe_coupling_t pc = scheme(cases[k].bounce);
    pc.interpolate = cases[k].interpolate;
    double lo = INFINITY, hi = -INFINITY, r[3], balance;
    for (int t = 0; t < 3; ++t) {
      r[t] = probe_fixed_drag(&pc, cases[k].kind, taus[t], 16, 3.2, &balance);
      lo = fmin(lo, r[t]), hi = fmax(hi, r[t]);
    }
    spread[k] = hi / lo - 1;
    mpi_test_print("fixed sphere, %s, %s%s: drag over Hasimoto-Sangani-Acrivos %.4f, %.4f, %.4f at "
                   "tau 0.55, 1, 1.5 (spread %.2f%%)\n", cases[k].kind == COLLIDE_TRT ? "TRT" : "BGK",
                   probe_bounce_name(cases[k].bounce), cases[k].interpolate ? " interpolated" : "",
                   r[0], r[1], r[2], 100 * spread[k]);
  }
  assert_all_true(spread[0] < 1e-3);
  assert_all_true(spread[2] > 0.05);
}

/* Stokes drag on a fixed sphere in a periodic array (probe_fixed_drag): TRT
 * at tau 1, within 5% of Hasimoto-Sangani-Acrivos, the force balancing the
 * body force on the fluid. */
static void test_stokes_drag(void **state) {
  (void)state;
  const probe_coupling_t pc = scheme(COUPLING_LADD);
  double balance;
  const double ratio = probe_fixed_drag(&pc, COLLIDE_TRT, 1.0, 24, 4.5, &balance);
  mpi_test_print("Stokes drag, nominal a = 4.5 in a 24^3 periodic box: F/(6 pi mu a U) over "
                 "Hasimoto-Sangani-Acrivos %.4f, force over the body force %.6f\n", ratio, balance);
  assert_all_true(fabs(balance - 1) < 1e-3);
  assert_all_true(fabs(ratio - 1) < 0.05);
}

static int sign(int v) { return (v > 0) - (v < 0); }

/* The contact log's order is total: entries of one step, grain and partner
 * that differ elsewhere (resting, the impulse, -0 and +0, NaN and numbers in
 * the normal) never tie, the order is antisymmetric and transitive, and they
 * sort the same from any order of arrival, so the log is the same on any
 * number of ranks. */
static void test_contact_order(void **state) {
  (void)state;
  enum { N = 8 };
  coupling_contact_t e[N];
  memset(e, 0, sizeof e); /* the bytes compared below, padding too */
  for (int k = 0; k < N; ++k) {
    e[k].step = 40;
    e[k].c.grain_id = 3;
    e[k].c.partner_kind = GRAIN_PARTNER_GRAIN;
    e[k].c.partner = 5;
  }
  e[1].c.resting = 1;
  e[2].c.impulse[2] = 1e-3;
  e[3].c.impulse[2] = 2e-3;
  e[4].c.normal[0] = -0.0;
  e[5].c.normal[0] = NAN;
  e[6].c.normal[0] = -1.0;
  e[7].c.normal[0] = 1.0;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) {
      const int ij = sign(coupling_contact_order(&e[i], &e[j]));
      assert_int_equal(ij == 0, i == j);
      assert_int_equal(ij, -sign(coupling_contact_order(&e[j], &e[i])));
      for (int k = 0; k < N; ++k)
        if (ij < 0 && coupling_contact_order(&e[j], &e[k]) < 0)
          assert_true(coupling_contact_order(&e[i], &e[k]) < 0);
    }
  coupling_contact_t fwd[N], back[N];
  for (int k = 0; k < N; ++k)
    fwd[k] = e[k], back[k] = e[N - 1 - k];
  qsort(fwd, N, sizeof *fwd, coupling_contact_order);
  qsort(back, N, sizeof *back, coupling_contact_order);
  assert_memory_equal(fwd, back, sizeof fwd);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_momentum),
    cmocka_unit_test(test_momentum_many),
    cmocka_unit_test(test_couette),
    cmocka_unit_test(test_drag_jitter),
    cmocka_unit_test(test_added_mass),
    cmocka_unit_test(test_stokes_drag),
    cmocka_unit_test(test_drag_tau),
    cmocka_unit_test(test_contact_order),
};

MPI_TEST_MAIN("coupling", tests)
