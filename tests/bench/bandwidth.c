/* Memory bandwidth of the access patterns a lattice Boltzmann step uses, on
 * arrays far beyond the last-level cache, every rank at once: read, copy, a
 * 19-stream copy and two forms of the 19-stream in-place update that the AA
 * pattern's sweeps make (every population read and written once per step):
 *   update19    all 19 streams at the same index in one loop, as a cell
 *               update does, the streams one array of the sweeps' layout;
 *   update1x19  one stream at a time, 19 loops: the STREAM-like pass with the
 *               fewest concurrent streams, which the prefetchers like best.
 * (19 separate allocations instead of one array run at a tenth of either:
 * every stream then starts at the same page offset.)
 * The roofline of the sweeps is the better of the two: no kernel that reads
 * and writes 19 populations in place can move its bytes faster than the
 * fastest loop that does nothing else. Prints one JSON object: GB/s summed
 * over the ranks, best of five. */
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>

enum { Q = 19, REPEAT = 5, LINE = 64 };

typedef struct {
  double *block;    /* the 19 streams of update19, one after the other */
  double *s[Q];     /* into block */
  double *src[Q], *dst[Q];
  size_t n;
} arrays_t;

static double best_of(double (*pass)(arrays_t *a), arrays_t *a, double bytes, MPI_Comm comm) {
  double best = 0.0;
  for (int r = 0; r < REPEAT; ++r) {
    MPI_Barrier(comm);
    const double t0 = MPI_Wtime();
    volatile double sink = pass(a);
    (void)sink;
    MPI_Barrier(comm);
    const double gbs = bytes / (MPI_Wtime() - t0) / 1e9;
    best = gbs > best ? gbs : best;
  }
  return best;
}

static double read_pass(arrays_t *a) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  const double *restrict x = a->src[0];
  const size_t n = a->n / 4 * 4;
  for (size_t i = 0; i < n; i += 4) {
    s0 += x[i];
    s1 += x[i + 1];
    s2 += x[i + 2];
    s3 += x[i + 3];
  }
  return s0 + s1 + s2 + s3;
}

static double copy_pass(arrays_t *a) {
  double *restrict d = a->dst[0];
  const double *restrict s = a->src[0];
  for (size_t i = 0; i < a->n; ++i)
    d[i] = s[i];
  return d[a->n / 2];
}

static double copy19_pass(arrays_t *a) {
  for (int q = 0; q < Q; ++q) {
    double *restrict d = a->dst[q];
    const double *restrict s = a->src[q];
    for (size_t i = 0; i < a->n; ++i)
      d[i] = s[i];
  }
  return a->dst[0][a->n / 2];
}

/* Named pointers, so that the loop vectorises like the sweeps. */
#define STREAMS(X)                                                                   \
  X(0) X(1) X(2) X(3) X(4) X(5) X(6) X(7) X(8) X(9) X(10) X(11) X(12) X(13) X(14) X(15) \
  X(16) X(17) X(18)
#define POINTER(q) double *restrict p##q = s[q];
#define UPDATE(q) p##q[i] = 0.999 * p##q[i] + 1e-3;

static double update19_pass(arrays_t *a) {
  double *const *s = a->s;
  const size_t n = a->n;
  STREAMS(POINTER)
#pragma omp simd
  for (size_t i = 0; i < n; ++i) {
    STREAMS(UPDATE)
  }
  return s[0][n / 2];
}


static double update1x19_pass(arrays_t *a) {
  for (int q = 0; q < Q; ++q) {
    double *restrict p = a->s[q];
#pragma omp simd
    for (size_t i = 0; i < a->n; ++i)
      p[i] = 0.999 * p[i] + 1e-3;
  }
  return a->s[0][a->n / 2];
}

static double *filled(size_t n, double v) {
  double *p = aligned_alloc(LINE, (n * sizeof(double) + LINE - 1) / LINE * LINE);
  if (!p) {
    fprintf(stderr, "bandwidth: out of memory\n");
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  for (size_t i = 0; i < n; ++i)
    p[i] = v;
  return p;
}

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const double gib = argc > 1 ? atof(argv[1]) : 4.0; /* GiB per rank, of each group of arrays */
  arrays_t a;
  /* Streams padded to whole cache lines, as the sweeps' population arrays. */
  a.n = (size_t)(gib * 1073741824.0 / (Q * sizeof(double))) / (LINE / sizeof(double)) *
        (LINE / sizeof(double));
  a.block = filled(Q * a.n, 1.0);
  double *copies = filled(Q * a.n, 2.0);
  for (int q = 0; q < Q; ++q) {
    a.s[q] = a.src[q] = a.block + (size_t)q * a.n;
    a.dst[q] = copies + (size_t)q * a.n;
  }
  const double b = (double)a.n * sizeof(double) * size;
  const double read = best_of(read_pass, &a, b, MPI_COMM_WORLD);
  const double copy = best_of(copy_pass, &a, 2 * b, MPI_COMM_WORLD);
  const double copy19 = best_of(copy19_pass, &a, 2 * Q * b, MPI_COMM_WORLD);
  const double update19 = best_of(update19_pass, &a, 2 * Q * b, MPI_COMM_WORLD);
  const double update1x19 = best_of(update1x19_pass, &a, 2 * Q * b, MPI_COMM_WORLD);
  const double roof = update1x19 > update19 ? update1x19 : update19;
  if (rank == 0)
    printf("{\"ranks\": %d, \"gib_per_rank\": %.2f, \"read\": %.3f, \"copy\": %.3f, "
           "\"copy19\": %.3f, \"update19\": %.3f, \"update1x19\": %.3f, "
           "\"inplace_roofline\": %.3f}\n",
           size, 2 * Q * a.n * sizeof(double) / 1073741824.0, read, copy, copy19, update19,
           update1x19, roof);
  free(a.block);
  free(copies);
  MPI_Finalize();
  return 0;
}
