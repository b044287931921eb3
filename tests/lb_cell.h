/* One cell's populations in the tests: they think in full populations, the
 * operators take the stored ones, f_i - w_i (field.h). */
#ifndef SALTO_TEST_LB_CELL_H
#define SALTO_TEST_LB_CELL_H

#include "lattice.h"

static inline void lb_cell_shift(double f[LB_Q], double sign) {
  for (int i = 0; i < LB_Q; ++i)
    f[i] += sign * lb_w[i];
}

/* Runs `call`, an operator on the populations f, with f full before and after. */
#define ON_FULL(f, call)   \
  do {                     \
    lb_cell_shift(f, -1.0); \
    call;                  \
    lb_cell_shift(f, 1.0); \
  } while (0)

#endif
