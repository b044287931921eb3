#include "decomp.h"

#include "error.h"

void decomp_slab(int nx_global, int size, int r, int *x0, int *nx) {
  const int base = nx_global / size, extra = nx_global % size;
  *nx = base + (r < extra ? 1 : 0);
  *x0 = r * base + (r < extra ? r : extra);
}

int decomp_init(decomp_t *d, MPI_Comm comm, const int n[3], const int periodic[3]) {
  d->comm = comm;
  MPI_Comm_rank(comm, &d->rank);
  MPI_Comm_size(comm, &d->size);
  for (int a = 0; a < 3; ++a) {
    d->n[a] = n[a];
    d->periodic[a] = periodic[a];
  }
  if (n[0] < d->size)
    return err_set(SALTO_ERR_INPUT, "%d planes along x cannot be split over %d ranks: "
                   "use at most %d ranks", n[0], d->size, n[0]);
  decomp_slab(n[0], d->size, d->rank, &d->x0, &d->nx);
  const int last = d->size - 1;
  d->left = d->rank > 0 ? d->rank - 1 : (periodic[0] ? last : MPI_PROC_NULL);
  d->right = d->rank < last ? d->rank + 1 : (periodic[0] ? 0 : MPI_PROC_NULL);
  return SALTO_OK;
}
