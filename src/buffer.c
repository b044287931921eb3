#include "buffer.h"

#include <limits.h>
#include <stdint.h>
#include <stdlib.h>

#include "error.h"

int buffer_grow(void **p, size_t *cap, size_t need, size_t size, const char *what) {
  if (need <= *cap)
    return SALTO_OK;
  size_t c = *cap ? *cap : 64;
  while (c < need && c <= SIZE_MAX / 2)
    c *= 2;
  void *q = c >= need && c <= SIZE_MAX / size ? realloc(*p, c * size) : NULL;
  if (!q)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for %s", what);
  *p = q;
  *cap = c;
  return SALTO_OK;
}

int buffer_byte_count(size_t n, size_t size, const char *what, int *bytes) {
  if (size > 0 && n > (size_t)INT_MAX / size)
    return err_set(SALTO_ERR_SYSTEM, "%zu elements of %zu bytes for %s: more than MPI's count "
                   "of %d bytes in one message", n, size, what, INT_MAX);
  *bytes = (int)(n * size);
  return SALTO_OK;
}

void buffer_bcast(void *p, size_t bytes, size_t chunk, int root, MPI_Comm comm) {
  unsigned char *at = p;
  for (size_t done = 0; done < bytes; done += chunk) {
    const size_t piece = bytes - done < chunk ? bytes - done : chunk;
    MPI_Bcast(at + done, (int)piece, MPI_BYTE, root, comm);
  }
}
