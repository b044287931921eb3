/* buffer: growable arrays, and byte counts for MPI's int counts. */
#ifndef SALTO_BUFFER_H
#define SALTO_BUFFER_H

#include <mpi.h>
#include <stddef.h>

/* Makes *p (with room for *cap elements of size bytes) hold at least need,
 * doubling; SALTO_ERR_SYSTEM naming what on failure or overflow, *p kept. */
int buffer_grow(void **p, size_t *cap, size_t need, size_t size, const char *what);

/* *bytes = n elements of size bytes, as MPI's int count of bytes;
 * SALTO_ERR_SYSTEM naming what where that is above INT_MAX (or overflows
 * size_t), *bytes left as it was. */
int buffer_byte_count(size_t n, size_t size, const char *what, int *bytes);

/* The most bytes buffer_bcast sends at once: MPI's counts are int. */
#define BUFFER_BCAST_CHUNK ((size_t)1 << 30)

/* Collective: MPI_Bcast of bytes bytes at p from root, in pieces of at most
 * chunk bytes (BUFFER_BCAST_CHUNK; 1 to INT_MAX), so that any size_t length goes. */
void buffer_bcast(void *p, size_t bytes, size_t chunk, int root, MPI_Comm comm);

#endif
