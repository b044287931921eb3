/* The byte counts handed to MPI, whose counts are int: a count above
 * INT_MAX is refused, not wrapped, and a broadcast longer than one piece
 * goes in several. */
#include <limits.h>
#include <stdint.h>
#include <string.h>

#include "buffer.h"
#include "error.h"
#include "mpi_test.h"

static void test_byte_count(void **state) {
  (void)state;
  int bytes = -1;
  assert_int_equal(buffer_byte_count(0, 176, "a test", &bytes), SALTO_OK);
  assert_int_equal(bytes, 0);
  assert_int_equal(buffer_byte_count((size_t)INT_MAX, 1, "a test", &bytes), SALTO_OK);
  assert_int_equal(bytes, INT_MAX);
  /* 12.2 million contacts of 176 bytes: 2^31 bytes and more, which n * (int)size wraps. */
  bytes = 7;
  assert_int_equal(buffer_byte_count(12201612, 176, "a test", &bytes), SALTO_ERR_SYSTEM);
  assert_int_equal(bytes, 7);
  assert_int_equal(buffer_byte_count((size_t)INT_MAX + 1, 1, "a test", &bytes), SALTO_ERR_SYSTEM);
  assert_int_equal(buffer_byte_count(SIZE_MAX / 2 + 2, 2, "a test", &bytes), SALTO_ERR_SYSTEM);
  assert_int_equal(bytes, 7);
}

/* 100 bytes in pieces of 7 (the last of 2), of 1, in one: every rank gets
 * the root's bytes, each once. */
static void test_bcast_pieces(void **state) {
  (void)state;
  const size_t chunks[] = {7, 1, 100, BUFFER_BCAST_CHUNK};
  for (size_t q = 0; q < sizeof chunks / sizeof *chunks; ++q) {
    unsigned char b[101], want[101];
    for (int k = 0; k < 101; ++k)
      want[k] = (unsigned char)(k < 100 ? 3 * k + 1 : 0xEE);
    memset(b, mpi_rank() == 0 ? 0 : 0xEE, sizeof b);
    if (mpi_rank() == 0)
      memcpy(b, want, 100);
    b[100] = 0xEE;
    buffer_bcast(b, 100, chunks[q], 0, MPI_COMM_WORLD);
    assert_all_true(memcmp(b, want, sizeof b) == 0);
  }
  unsigned char none = 5;
  buffer_bcast(&none, 0, 7, 0, MPI_COMM_WORLD);
  assert_int_equal(none, 5);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_byte_count),
    cmocka_unit_test(test_bcast_pieces),
};

MPI_TEST_MAIN("buffer", tests)
