#include "io.h"

#include <errno.h>
#include <fcntl.h>
#include <hdf5.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include "error.h"
#include "lattice.h"
#include "version.h"

int io_mkdir(const char *dir) {
  char path[4096];
  if (snprintf(path, sizeof path, "%s", dir) >= (int)sizeof path)
    return err_set(SALTO_ERR_INPUT, "output folder name too long: %s", dir);
  for (char *p = path + 1;; ++p) {
    const int end = *p == '\0';
    if (*p == '/' || end) {
      *p = '\0';
      struct stat st;
      if (mkdir(path, 0777) != 0 && errno != EEXIST)
        return err_set(SALTO_ERR_INPUT, "cannot create '%s': %s", path, strerror(errno));
      if (stat(path, &st) != 0 || !S_ISDIR(st.st_mode))
        return err_set(SALTO_ERR_INPUT, "'%s' is not a folder", path);
      if (end)
        break;
      *p = '/';
    }
  }
  if (access(path, W_OK) != 0)
    return err_set(SALTO_ERR_INPUT, "cannot write into '%s': %s", path, strerror(errno));
  return SALTO_OK;
}

int io_write_atomic(const char *path, int (*write)(FILE *out, const void *ctx), const void *ctx) {
  char tmp[4200];
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  FILE *out = fopen(tmp, "w");
  if (!out)
    return err_set(SALTO_ERR_SYSTEM, "%s: cannot write: %s", path, strerror(errno));
  errno = 0;
  int rc = write(out, ctx);
  /* A full disk shows in the writes or, for what the stream still buffers,
   * in the flush: the first system error is the reason. */
  int err = ferror(out) ? (errno ? errno : EIO) : 0;
  if (!err && (fflush(out) != 0 || fsync(fileno(out)) != 0))
    err = errno;
  if (fclose(out) != 0 && !err)
    err = errno;
  if (err)
    rc = err_set(SALTO_ERR_SYSTEM, "%s: cannot write: %s", path, strerror(err));
  if (!rc && rename(tmp, path) != 0)
    rc = err_set(SALTO_ERR_SYSTEM, "cannot rename '%s' to '%s': %s", tmp, path, strerror(errno));
  if (rc)
    unlink(tmp);
  return rc;
}

/* ---- HDF5 ---- */

#define GO(call)              \
  do {                        \
    if ((rc = (call)) != 0)   \
      goto done;              \
  } while (0)

#define H5_CHECK(call)                                   \
  do {                                                   \
    if ((call) < 0) {                                    \
      rc = err_set(SALTO_ERR_SYSTEM, "%s", io_h5_reason(#call)); \
      goto done;                                         \
    }                                                    \
  } while (0)

/* Collective: the ranks agree on rc after a step that only some of them may
 * fail (a write that fills the disk), so that none goes on alone into the
 * next collective call and waits there for ever. */
#define GO_ALL(comm, call)                        \
  do {                                            \
    if ((rc = err_agree((comm), (call))) != 0)    \
      goto done;                                  \
  } while (0)

/* The last MPI-IO error a file call returned on this rank: HDF5 drops the
 * MPI error string, and with it the reason ("No space left on device"). */
static char mpi_io_error[MPI_MAX_ERROR_STRING];

static void record_file_error(MPI_File *file, int *code, ...) {
  (void)file;
  int len = 0;
  if (MPI_Error_string(*code, mpi_io_error, &len) != MPI_SUCCESS)
    snprintf(mpi_io_error, sizeof mpi_io_error, "MPI-IO error %d", *code);
}

void io_quiet(void) {
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  MPI_Errhandler h;
  if (MPI_File_create_errhandler(record_file_error, &h) == MPI_SUCCESS)
    MPI_File_set_errhandler(MPI_FILE_NULL, h); /* the default of every file opened later */
}

typedef struct {
  char os[256];       /* the operating system's reason, where HDF5 quotes it */
  char innermost[256]; /* the message of the deepest failure */
} h5_why_t;

/* Walking up from the deepest failure: its message, and the system's reason
 * in a failed system call's ("..., error message = 'No space left on
 * device', ..."). */
static herr_t find_reason(unsigned n, const H5E_error2_t *e, void *ctx) {
  h5_why_t *w = ctx;
  const char *desc = e->desc ? e->desc : "";
  const char *m = strstr(desc, "error message = '");
  if (n == 0)
    snprintf(w->innermost, sizeof w->innermost, "%s", desc);
  if (m && w->os[0] == '\0')
    snprintf(w->os, sizeof w->os, "%.*s", (int)strcspn(m + 17, "'"), m + 17);
  return 0;
}

const char *io_h5_reason(const char *call) {
  static char reason[600];
  h5_why_t w = {"", ""};
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, find_reason, &w);
  const char *why = w.os[0]           ? w.os
                    : mpi_io_error[0] ? mpi_io_error
                    : w.innermost[0]  ? w.innermost
                                      : "HDF5 error";
  snprintf(reason, sizeof reason, "%s (%.*s)", why, (int)strcspn(call, "("), call);
  mpi_io_error[0] = '\0';
  return reason;
}

/* A scalar attribute of the given native type. */
static herr_t attr_scalar(hid_t loc, const char *name, hid_t type, const void *v) {
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(loc, name, type, sp, H5P_DEFAULT, H5P_DEFAULT);
  herr_t e = (sp < 0 || a < 0) ? -1 : H5Awrite(a, type, v);
  H5Aclose(a);
  H5Sclose(sp);
  return e;
}

static herr_t attr_double(hid_t loc, const char *name, double v) {
  return attr_scalar(loc, name, H5T_NATIVE_DOUBLE, &v);
}

static herr_t attr_long(hid_t loc, const char *name, long v) {
  return attr_scalar(loc, name, H5T_NATIVE_LONG, &v);
}

static herr_t attr_string(hid_t loc, const char *name, const char *v) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, strlen(v) + 1);
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(loc, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  herr_t e = (sp < 0 || a < 0) ? -1 : H5Awrite(a, t, v);
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
  return e;
}

/* A one-dimensional attribute of n values of the given native type. */
static herr_t attr_array(hid_t loc, const char *name, hid_t type, hsize_t n, const void *v) {
  hid_t sp = H5Screate_simple(1, &n, NULL);
  hid_t a = H5Acreate2(loc, name, type, sp, H5P_DEFAULT, H5P_DEFAULT);
  herr_t e = (sp < 0 || a < 0) ? -1 : H5Awrite(a, type, v);
  H5Aclose(a);
  H5Sclose(sp);
  return e;
}

static herr_t read_attr(hid_t loc, const char *name, hid_t type, void *v) {
  if (H5Aexists(loc, name) <= 0)
    return -1;
  hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  herr_t e = a < 0 ? -1 : H5Aread(a, type, v);
  H5Aclose(a);
  return e;
}

/* A string attribute into a malloc'ed buffer (NULL if absent). */
static char *read_string_attr(hid_t loc, const char *name) {
  if (H5Aexists(loc, name) <= 0)
    return NULL;
  hid_t a = H5Aopen(loc, name, H5P_DEFAULT), t = H5Aget_type(a);
  const size_t len = H5Tget_size(t);
  char *s = calloc(len + 1, 1);
  hid_t mt = H5Tcopy(H5T_C_S1);
  H5Tset_size(mt, len);
  if (s && H5Aread(a, mt, s) < 0) {
    free(s);
    s = NULL;
  }
  H5Tclose(mt);
  H5Tclose(t);
  H5Aclose(a);
  return s;
}

/* ---- snapshots ---- */

static const struct {
  unsigned bit;
  const char *name, *unit;
  int ncomp;
} snapshot_fields[] = {
    {IO_DENSITY, "density", "kg/m3", 1}, {IO_PRESSURE, "pressure", "Pa", 1},
    {IO_VELOCITY, "velocity", "m/s", 3}, {IO_SOLID, "solid", "", 1},
    {IO_GRAIN_ID, "grain_id", "", 1},
};
enum { NFIELDS = sizeof snapshot_fields / sizeof snapshot_fields[0] };

/* Bytes per value of field k. */
static size_t field_size(int k, int float64) {
  const unsigned bit = snapshot_fields[k].bit;
  return bit == IO_SOLID ? 1 : bit == IO_GRAIN_ID ? 4 : float64 ? 8 : 4;
}

double io_snapshot_bytes(const io_snapshot_info_t *info) {
  const double cells = (double)info->box.n[0] * info->box.n[1] * info->box.n[2];
  double b = 0.0;
  for (int k = 0; k < NFIELDS; ++k)
    if (info->fields & snapshot_fields[k].bit)
      b += cells * snapshot_fields[k].ncomp * (double)field_size(k, info->float64);
  return b;
}

/* This rank's planes [xa, xb) of the box; xa == xb where it holds none. */
typedef struct {
  int xa, xb;
  size_t cells; /* of the box in those planes */
  void *buf[NFIELDS];
} box_part_t;

static void box_part_free(box_part_t *p) {
  for (int k = 0; k < NFIELDS; ++k)
    free(p->buf[k]);
}

static void store_real(void *buf, int float64, size_t k, double v) {
  if (float64)
    ((double *)buf)[k] = v;
  else
    ((float *)buf)[k] = (float)v;
}

/* Bytes of one cell of field k. */
static size_t cell_size(int k, int float64) {
  return (size_t)snapshot_fields[k].ncomp * field_size(k, float64);
}

/* The asked-for fields of the planes [x0, x0 + w) of the box, in the field's
 * own order [x][y][z] (read in runs along z), into tile[k]. */
static void fill_tile(const lbm_t *lb, const io_snapshot_info_t *info,
                      const io_snapshot_source_t *src, int x0, int w, void *tile[NFIELDS]) {
  const decomp_t *d = lbm_decomp(lb);
  const field_t *fd = lbm_field((lbm_t *)lb);
  const io_box_t *b = &info->box;
  const units_t *u = src->units;
  const double c_v = u->dx / u->dt, p_scale = LB_CS2 * u->density * c_v * c_v;
  const int moments = (info->fields & (IO_DENSITY | IO_PRESSURE | IO_VELOCITY)) != 0;
  const int f64 = info->float64;
  /* In the order of snapshot_fields; NULL where not asked for. */
  void *rho_b = tile[0], *p_b = tile[1], *u_b = tile[2];
  uint8_t *solid_b = tile[3];
  int32_t *grain_b = tile[4];
  enum { ZRUN = 64 };
  double rho[ZRUN], ux[ZRUN], uy[ZRUN], uz[ZRUN], *v[3] = {ux, uy, uz};
  size_t t = 0;
  for (int x = x0; x < x0 + w; ++x)
    for (int y = b->lo[1]; y < b->lo[1] + b->n[1]; ++y)
      for (int z0 = b->lo[2]; z0 < b->lo[2] + b->n[2]; z0 += ZRUN) {
        const int left = b->lo[2] + b->n[2] - z0, len = left < ZRUN ? left : ZRUN;
        const size_t n0 = field_index(fd, x - d->x0, y, z0);
        if (moments)
          lbm_run_moments(lb, n0, len, rho, v);
        for (int j = 0; j < len; ++j, ++t) {
          const size_t n = n0 + (size_t)j;
          const int fluid = !fd->solid[n];
          if (solid_b)
            solid_b[t] = fd->solid[n];
          if (grain_b)
            grain_b[t] = src->grain_id(src->grain_ctx, x, y, z0 + j);
          if (rho_b)
            store_real(rho_b, f64, t, (fluid ? rho[j] : 1.0) * u->density);
          if (p_b)
            store_real(p_b, f64, t, fluid ? (rho[j] - 1.0) * p_scale : 0.0);
          for (int a = 0; u_b && a < 3; ++a)
            store_real(u_b, f64, 3 * t + a, fluid ? v[a][j] * c_v : 0.0);
        }
      }
}

/* Moves a tile [w][ny][nz] of cells of the given size into planes [xoff, xoff + w)
 * of a part [nz][ny][nl]: each run of w cells along x is written whole. */
static void tile_to_part(const char *tile, char *part, size_t cell, int w, int ny, int nz, int nl,
                         int xoff) {
#define TILE_COPY(SIZE)                                                                   \
  for (int z = 0; z < nz; ++z)                                                            \
    for (int y = 0; y < ny; ++y) {                                                        \
      char *dst = part + (((size_t)z * ny + y) * nl + xoff) * (SIZE);                     \
      for (int x = 0; x < w; ++x)                                                         \
        memcpy(dst + (size_t)x * (SIZE), tile + (((size_t)x * ny + y) * nz + z) * (SIZE), \
               (SIZE));                                                                   \
    }
  switch (cell) {
  case 1: TILE_COPY(1) break;
  case 4: TILE_COPY(4) break;
  case 8: TILE_COPY(8) break;
  case 12: TILE_COPY(12) break;
  case 24: TILE_COPY(24) break;
  default: TILE_COPY(cell) break;
  }
#undef TILE_COPY
}

/* Computes the asked-for fields of this rank's part of the box in the file's
 * order [z][y][x] (x fastest): tiles of planes are computed in the field's
 * order, then turned. */
static int box_part_fill(const lbm_t *lb, const io_snapshot_info_t *info,
                         const io_snapshot_source_t *src, box_part_t *p) {
  const decomp_t *d = lbm_decomp(lb);
  const io_box_t *b = &info->box;
  p->xa = b->lo[0] > d->x0 ? b->lo[0] : d->x0;
  p->xb = b->lo[0] + b->n[0] < d->x0 + d->nx ? b->lo[0] + b->n[0] : d->x0 + d->nx;
  if (p->xb < p->xa)
    p->xb = p->xa;
  const int nl = p->xb - p->xa;
  p->cells = (size_t)nl * b->n[1] * b->n[2];
  if (p->cells == 0)
    return SALTO_OK;
  enum { XTILE = 16 };
  const size_t plane = (size_t)b->n[1] * b->n[2];
  void *tile[NFIELDS] = {NULL};
  int rc = SALTO_OK;
  for (int k = 0; k < NFIELDS && !rc; ++k)
    if ((info->fields & snapshot_fields[k].bit) &&
        (!(p->buf[k] = malloc(p->cells * cell_size(k, info->float64))) ||
         !(tile[k] = malloc(XTILE * plane * cell_size(k, info->float64)))))
      rc = err_set(SALTO_ERR_SYSTEM, "out of memory for the snapshot");
  for (int x0 = p->xa; x0 < p->xb && !rc; x0 += XTILE) {
    const int w = p->xb - x0 < XTILE ? p->xb - x0 : XTILE;
    fill_tile(lb, info, src, x0, w, tile);
    for (int k = 0; k < NFIELDS; ++k)
      if (tile[k])
        tile_to_part(tile[k], p->buf[k], cell_size(k, info->float64), w, b->n[1], b->n[2], nl,
                     x0 - p->xa);
  }
  for (int k = 0; k < NFIELDS; ++k)
    free(tile[k]);
  return rc;
}

/* One field of the box, collectively: each rank writes its planes, and MPI-IO
 * gathers them into the file's runs along x. */
static int write_box_field(hid_t file, int k, const io_snapshot_info_t *info, const box_part_t *p) {
  int rc = SALTO_OK;
  const io_box_t *b = &info->box;
  const int ncomp = snapshot_fields[k].ncomp, rank = ncomp > 1 ? 4 : 3;
  const unsigned bit = snapshot_fields[k].bit;
  const hid_t type = bit == IO_SOLID      ? H5T_NATIVE_UINT8
                     : bit == IO_GRAIN_ID ? H5T_NATIVE_INT32
                     : info->float64      ? H5T_NATIVE_DOUBLE
                                          : H5T_NATIVE_FLOAT;
  hsize_t dims[4] = {(hsize_t)b->n[2], (hsize_t)b->n[1], (hsize_t)b->n[0], 3};
  hsize_t start[4] = {0, 0, (hsize_t)(p->xa - b->lo[0]), 0};
  hsize_t count[4] = {dims[0], dims[1], (hsize_t)(p->xb - p->xa), 3};
  hsize_t one[1] = {1};
  hid_t fspace = -1, mspace = -1, dset = -1, xfer = -1;
  H5_CHECK(fspace = H5Screate_simple(rank, dims, NULL));
  H5_CHECK(dset = H5Dcreate2(file, snapshot_fields[k].name, type, fspace, H5P_DEFAULT,
                             H5P_DEFAULT, H5P_DEFAULT));
  H5_CHECK(attr_string(dset, "unit", snapshot_fields[k].unit));
  if (p->cells > 0) {
    H5_CHECK(mspace = H5Screate_simple(rank, count, NULL));
    H5_CHECK(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, NULL, count, NULL));
  } else { /* a rank without planes of the box still takes part */
    H5_CHECK(mspace = H5Screate_simple(1, one, NULL));
    H5_CHECK(H5Sselect_none(mspace));
    H5_CHECK(H5Sselect_none(fspace));
  }
  H5_CHECK(xfer = H5Pcreate(H5P_DATASET_XFER));
  H5_CHECK(H5Pset_dxpl_mpio(xfer, H5FD_MPIO_COLLECTIVE));
  H5_CHECK(H5Dwrite(dset, type, mspace, fspace, xfer, p->buf[k]));
done:
  if (xfer >= 0) H5Pclose(xfer);
  if (dset >= 0) H5Dclose(dset);
  if (mspace >= 0) H5Sclose(mspace);
  if (fspace >= 0) H5Sclose(fspace);
  return rc;
}

/* The cell faces along each axis of the box (m), written by rank 0. */
static int write_mesh(hid_t file, const io_box_t *b, double dx, int rank) {
  static const char *names[3] = {"x", "y", "z"};
  int rc = SALTO_OK;
  hid_t group = -1;
  H5_CHECK(group = H5Gcreate2(file, "mesh", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  for (int a = 0; a < 3 && !rc; ++a) {
    const hsize_t n = (hsize_t)b->n[a] + 1;
    double *v = malloc(n * sizeof *v);
    if (!v) {
      rc = err_set(SALTO_ERR_SYSTEM, "out of memory for the snapshot");
      break;
    }
    for (hsize_t i = 0; i < n; ++i)
      v[i] = (b->lo[a] + (double)i) * dx;
    hid_t space = H5Screate_simple(1, &n, NULL);
    hid_t dset = space < 0 ? -1 : H5Dcreate2(group, names[a], H5T_NATIVE_DOUBLE, space,
                                             H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    herr_t e = dset < 0 ? -1 : attr_string(dset, "unit", "m");
    if (e >= 0 && rank != 0)
      e = H5Sselect_none(space);
    if (e >= 0)
      e = H5Dwrite(dset, H5T_NATIVE_DOUBLE, space, space, H5P_DEFAULT, v);
    if (dset >= 0) H5Dclose(dset);
    if (space >= 0) H5Sclose(space);
    free(v);
    if (e < 0)
      rc = err_set(SALTO_ERR_SYSTEM, "%s", io_h5_reason("H5Dwrite of the mesh"));
  }
done:
  if (group >= 0) H5Gclose(group);
  return rc;
}

static int write_snapshot_attrs(hid_t file, const io_snapshot_info_t *info,
                                const io_snapshot_source_t *src) {
  int rc = SALTO_OK;
  const io_box_t *b = &info->box;
  const double dx = src->units->dx;
  const long offset[3] = {b->lo[0], b->lo[1], b->lo[2]}, cells[3] = {b->n[0], b->n[1], b->n[2]};
  const double origin[3] = {b->lo[0] * dx, b->lo[1] * dx, b->lo[2] * dx};
  H5_CHECK(attr_long(file, "step", info->step));
  H5_CHECK(attr_double(file, "time", info->time));
  H5_CHECK(attr_double(file, "dx", dx));
  H5_CHECK(attr_double(file, "dt", src->units->dt));
  H5_CHECK(attr_string(file, "time_unit", "s"));
  H5_CHECK(attr_string(file, "length_unit", "m"));
  H5_CHECK(attr_string(file, "region", info->region));
  H5_CHECK(attr_array(file, "offset", H5T_NATIVE_LONG, 3, offset));
  H5_CHECK(attr_array(file, "cells", H5T_NATIVE_LONG, 3, cells));
  H5_CHECK(attr_array(file, "origin", H5T_NATIVE_DOUBLE, 3, origin));
  H5_CHECK(attr_string(file, "precision", info->float64 ? "float64" : "float32"));
  H5_CHECK(attr_string(file, "layout", "[z][y][x], x fastest; vectors [z][y][x][3]"));
  H5_CHECK(attr_string(file, "scene", src->scene ? src->scene : ""));
  H5_CHECK(attr_string(file, "git_revision", SALTO_GIT_REV));
  H5_CHECK(attr_long(file, "complete", 1));
done:
  return rc;
}

/* Collective: a new HDF5 file that every rank of comm writes (-1 on failure). */
static hid_t create_collective(const char *path, MPI_Comm comm) {
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  hid_t file = -1;
  if (fapl >= 0 && H5Pset_fapl_mpio(fapl, comm, MPI_INFO_NULL) >= 0)
    file = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  if (fapl >= 0)
    H5Pclose(fapl);
  return file;
}

/* Collective: closes file, which flushes what HDF5 still holds (where a full
 * disk shows too); rc, agreed, is the first failure. */
static int close_collective(hid_t file, MPI_Comm comm, int rc) {
  if (file < 0)
    return rc;
  const int closed = H5Fclose(file) < 0 ? err_set(SALTO_ERR_SYSTEM, "%s", io_h5_reason("H5Fclose"))
                                        : SALTO_OK;
  return err_agree(comm, rc ? rc : closed);
}

/* Bytes free on the file system that holds path's folder (-1: unknown). */
static double bytes_free(const char *path) {
  char dir[4200];
  snprintf(dir, sizeof dir, "%s", path);
  char *slash = strrchr(dir, '/');
  if (slash)
    slash[slash == dir] = '\0';
  struct statvfs fs;
  return statvfs(slash ? dir : ".", &fs) == 0 ? (double)fs.f_bavail * fs.f_frsize : -1.0;
}

/* Every rank, after a failed collective write of tmp: the message names path
 * and gives the first failure's reason, and rank 0 removes tmp. MPI-IO
 * reports a full disk as a short write, without the system's reason: the
 * space that was left tells it. */
static int write_failed(const char *path, const char *tmp, int rank, int rc) {
  char reason[1024];
  snprintf(reason, sizeof reason, "%s", err_message());
  const double left = bytes_free(tmp);
  if (rank == 0)
    unlink(tmp);
  if (left < 0)
    return err_set(rc, "%s: cannot write: %s", path, reason);
  return err_set(rc, "%s: cannot write: %s; %.0f kB were free on its file system", path, reason,
                 left / 1024.0);
}

static int write_snapshot_file(const char *path, const lbm_t *lb, const io_snapshot_info_t *info,
                               const io_snapshot_source_t *src, const box_part_t *p) {
  const decomp_t *d = lbm_decomp(lb);
  int rc = SALTO_OK;
  hid_t file = create_collective(path, d->comm);
  GO_ALL(d->comm, file < 0 ? err_set(SALTO_ERR_SYSTEM, "%s", io_h5_reason("H5Fcreate")) : SALTO_OK);
  for (int k = 0; k < NFIELDS; ++k)
    if (info->fields & snapshot_fields[k].bit)
      GO_ALL(d->comm, write_box_field(file, k, info, p));
  GO_ALL(d->comm, write_mesh(file, &info->box, src->units->dx, d->rank));
  GO_ALL(d->comm, write_snapshot_attrs(file, info, src));
done:
  return close_collective(file, d->comm, rc);
}

int io_snapshot_write(const char *path, const lbm_t *lb, const io_snapshot_info_t *info,
                      const io_snapshot_source_t *src) {
  const decomp_t *d = lbm_decomp(lb);
  char tmp[4200];
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  box_part_t p = {0};
  int rc = (info->fields & IO_GRAIN_ID) && !src->grain_id
               ? err_set(SALTO_ERR_SYSTEM, "%s: grain ids asked for without grains", path)
               : box_part_fill(lb, info, src, &p);
  rc = err_agree(d->comm, rc);
  if (!rc && (rc = write_snapshot_file(tmp, lb, info, src, &p)) != 0)
    rc = write_failed(path, tmp, d->rank, rc);
  box_part_free(&p);
  if (d->rank == 0 && !rc && rename(tmp, path) != 0)
    rc = err_set(SALTO_ERR_SYSTEM, "cannot rename '%s': %s", tmp, strerror(errno));
  return err_agree(d->comm, rc);
}

static int read_snapshot_info(const char *path, hid_t file, io_snapshot_info_t *info) {
  long complete = 0, offset[3], cells[3];
  if (read_attr(file, "complete", H5T_NATIVE_LONG, &complete) < 0 || complete != 1 ||
      read_attr(file, "step", H5T_NATIVE_LONG, &info->step) < 0 ||
      read_attr(file, "time", H5T_NATIVE_DOUBLE, &info->time) < 0 ||
      read_attr(file, "offset", H5T_NATIVE_LONG, offset) < 0 ||
      read_attr(file, "cells", H5T_NATIVE_LONG, cells) < 0)
    return err_set(SALTO_ERR_INPUT, "%s: not a complete salto snapshot", path);
  char *region = read_string_attr(file, "region"), *prec = read_string_attr(file, "precision");
  snprintf(info->region, sizeof info->region, "%s", region ? region : "");
  info->float64 = prec && strcmp(prec, "float64") == 0;
  free(region);
  free(prec);
  for (int a = 0; a < 3; ++a) {
    info->box.lo[a] = (int)offset[a];
    info->box.n[a] = (int)cells[a];
  }
  info->fields = 0;
  for (int k = 0; k < NFIELDS; ++k)
    if (H5Lexists(file, snapshot_fields[k].name, H5P_DEFAULT) > 0)
      info->fields |= snapshot_fields[k].bit;
  return SALTO_OK;
}

int io_snapshot_read_info(const char *path, io_snapshot_info_t *info) {
  memset(info, 0, sizeof *info);
  hid_t file = -1;
  H5E_BEGIN_TRY { file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT); } H5E_END_TRY;
  if (file < 0)
    return err_set(SALTO_ERR_INPUT, "%s: cannot open: missing, truncated or not HDF5", path);
  int rc;
  H5E_BEGIN_TRY { rc = read_snapshot_info(path, file, info); } H5E_END_TRY;
  H5Fclose(file);
  return rc;
}

/* ---- checkpoints ---- */

#ifdef SALTO_FLOAT32
#define H5_REAL H5T_NATIVE_FLOAT
#else
#define H5_REAL H5T_NATIVE_DOUBLE
#endif

/* The populations of this slab's interior, one dataset [19][X][Y][Z], read or
 * written straight from the ghosted field through a memory hyperslab. */
static int populations_io(hid_t file, const lbm_t *lb, int write) {
  const decomp_t *d = lbm_decomp(lb);
  const field_t *fd = lbm_field((lbm_t *)lb);
  int rc = SALTO_OK;
  hsize_t dims[4] = {LB_Q, (hsize_t)d->n[0], (hsize_t)d->n[1], (hsize_t)d->n[2]};
  /* One population of the ghosted slab, and its interior block. */
  hsize_t mdims[3] = {(hsize_t)fd->lx, (hsize_t)fd->ly, (hsize_t)fd->lz};
  hsize_t mstart[3] = {1, 1, 1}, mcount[3] = {(hsize_t)fd->nx, (hsize_t)fd->ny, (hsize_t)fd->nz};
  hid_t fspace = -1, mspace = -1, dset = -1, xfer = -1;
  H5_CHECK(fspace = H5Screate_simple(4, dims, NULL));
  H5_CHECK(mspace = H5Screate_simple(3, mdims, NULL));
  H5_CHECK(H5Sselect_hyperslab(mspace, H5S_SELECT_SET, mstart, NULL, mcount, NULL));
  if (write)
    H5_CHECK(dset = H5Dcreate2(file, "populations", H5_REAL, fspace, H5P_DEFAULT, H5P_DEFAULT,
                               H5P_DEFAULT));
  else
    H5_CHECK(dset = H5Dopen2(file, "populations", H5P_DEFAULT));
  H5_CHECK(xfer = H5Pcreate(H5P_DATASET_XFER));
  H5_CHECK(H5Pset_dxpl_mpio(xfer, H5FD_MPIO_COLLECTIVE));
  for (int i = 0; i < LB_Q; ++i) {
    hsize_t fstart[4] = {(hsize_t)i, (hsize_t)d->x0, 0, 0};
    hsize_t fcount[4] = {1, (hsize_t)fd->nx, (hsize_t)fd->ny, (hsize_t)fd->nz};
    H5_CHECK(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, fstart, NULL, fcount, NULL));
    lb_real_t *fi = fd->f + (size_t)i * fd->ncell;
    const herr_t e = write ? H5Dwrite(dset, H5_REAL, mspace, fspace, xfer, fi)
                           : H5Dread(dset, H5_REAL, mspace, fspace, xfer, fi);
    GO_ALL(d->comm, e < 0 ? err_set(SALTO_ERR_SYSTEM, "%s", io_h5_reason(write ? "H5Dwrite"
                                                                              : "H5Dread"))
                          : SALTO_OK);
  }
done:
  if (xfer >= 0) H5Pclose(xfer);
  if (dset >= 0) H5Dclose(dset);
  if (mspace >= 0) H5Sclose(mspace);
  if (fspace >= 0) H5Sclose(fspace);
  return rc;
}

/* A small array that every rank holds whole: rank 0 writes it, all read it. */
static int small_io(hid_t file, const char *name, double *v, hsize_t n, int write, int rank) {
  int rc = SALTO_OK;
  hsize_t dims[1] = {n};
  hid_t space = -1, dset = -1;
  H5_CHECK(space = H5Screate_simple(1, dims, NULL));
  if (write) {
    H5_CHECK(dset = H5Dcreate2(file, name, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT,
                               H5P_DEFAULT));
    if (rank != 0)
      H5_CHECK(H5Sselect_none(space));
    H5_CHECK(H5Dwrite(dset, H5T_NATIVE_DOUBLE, space, space, H5P_DEFAULT, v));
  } else {
    H5_CHECK(dset = H5Dopen2(file, name, H5P_DEFAULT));
    H5_CHECK(H5Dread(dset, H5T_NATIVE_DOUBLE, space, space, H5P_DEFAULT, v));
  }
done:
  if (dset >= 0) H5Dclose(dset);
  if (space >= 0) H5Sclose(space);
  return rc;
}

/* Bytes that every rank holds whole: rank 0 writes them, all read them
 * (*v malloc'ed on reading; an absent dataset reads as none). */
static int bytes_io(hid_t file, const char *name, unsigned char **v, size_t *len, int write,
                    int rank) {
  int rc = SALTO_OK;
  hsize_t dims[1] = {*len};
  hid_t space = -1, dset = -1;
  if (write) {
    H5_CHECK(space = H5Screate_simple(1, dims, NULL));
    H5_CHECK(dset = H5Dcreate2(file, name, H5T_NATIVE_UCHAR, space, H5P_DEFAULT, H5P_DEFAULT,
                               H5P_DEFAULT));
    if (rank != 0)
      H5_CHECK(H5Sselect_none(space));
    H5_CHECK(H5Dwrite(dset, H5T_NATIVE_UCHAR, space, space, H5P_DEFAULT, *v));
  } else if (H5Lexists(file, name, H5P_DEFAULT) > 0) {
    H5_CHECK(dset = H5Dopen2(file, name, H5P_DEFAULT));
    H5_CHECK(space = H5Dget_space(dset));
    H5_CHECK(H5Sget_simple_extent_dims(space, dims, NULL));
    *len = dims[0];
    if (!(*v = malloc(*len ? *len : 1))) {
      rc = err_set(SALTO_ERR_SYSTEM, "out of memory for the checkpoint");
      goto done;
    }
    H5_CHECK(H5Dread(dset, H5T_NATIVE_UCHAR, space, space, H5P_DEFAULT, *v));
  }
done:
  if (dset >= 0) H5Dclose(dset);
  if (space >= 0) H5Sclose(space);
  return rc;
}

/* The per-plane bed tally, gathered to every rank in global order. */
static int bed_io(hid_t file, const decomp_t *d, double *bed, int write) {
  double *all = calloc(3 * (size_t)d->n[0], sizeof *all);
  if (!all)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the checkpoint");
  int rc = SALTO_OK;
  if (write) {
    for (int k = 0; k < 3 * d->nx; ++k)
      all[3 * d->x0 + k] = bed[k];
    MPI_Allreduce(MPI_IN_PLACE, all, 3 * d->n[0], MPI_DOUBLE, MPI_SUM, d->comm);
  }
  rc = small_io(file, "bed_momentum", all, 3 * (hsize_t)d->n[0], write, d->rank);
  if (!write && !rc)
    for (int k = 0; k < 3 * d->nx; ++k)
      bed[k] = all[3 * d->x0 + k];
  free(all);
  return rc;
}

static int write_checkpoint_attrs(hid_t file, const io_checkpoint_t *c) {
  int rc = SALTO_OK;
  H5_CHECK(attr_long(file, "format", IO_CHECKPOINT_FORMAT));
  H5_CHECK(attr_long(file, "step", c->step));
  H5_CHECK(attr_long(file, "bed_steps", c->bed_steps));
  H5_CHECK(attr_double(file, "density_deviation", c->density_deviation));
  H5_CHECK(attr_double(file, "late_deviation", c->late_deviation));
  H5_CHECK(attr_string(file, "precision", LB_PRECISION));
  H5_CHECK(attr_string(file, "fingerprint", c->fingerprint));
  H5_CHECK(attr_string(file, "initial_hash", c->initial_hash));
  H5_CHECK(attr_string(file, "git_revision", SALTO_GIT_REV));
  H5_CHECK(attr_long(file, "complete", 1));
done:
  return rc;
}

static int write_checkpoint_file(const char *path, const lbm_t *lb, const io_checkpoint_t *c,
                                 const double *bed, const double *outlet) {
  const decomp_t *d = lbm_decomp(lb);
  int rc = SALTO_OK;
  hid_t file = create_collective(path, d->comm);
  GO_ALL(d->comm, file < 0 ? err_set(SALTO_ERR_SYSTEM, "%s", io_h5_reason("H5Fcreate")) : SALTO_OK);
  GO_ALL(d->comm, populations_io(file, lb, 1));
  GO_ALL(d->comm, bed_io(file, d, (double *)bed, 1));
  if (outlet)
    GO_ALL(d->comm, small_io(file, "outlet_previous", (double *)outlet,
                             5 * (hsize_t)d->n[1] * d->n[2], 1, d->rank));
  GO_ALL(d->comm, small_io(file, "initial_totals", (double *)c->totals, 6, 1, d->rank));
  if (c->grains) {
    unsigned char *g = c->grains;
    size_t len = c->grains_len;
    GO_ALL(d->comm, bytes_io(file, "grains", &g, &len, 1, d->rank));
  }
  GO_ALL(d->comm, write_checkpoint_attrs(file, c));
done:
  return close_collective(file, d->comm, rc);
}

int io_checkpoint_write(const char *path, const lbm_t *lb, const io_checkpoint_t *c,
                        const double *bed, const double *outlet) {
  const decomp_t *d = lbm_decomp(lb);
  char tmp[4200];
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  int rc = write_checkpoint_file(tmp, lb, c, bed, outlet);
  if (rc)
    return write_failed(path, tmp, d->rank, rc);
  if (d->rank == 0 && rename(tmp, path) != 0)
    rc = err_set(SALTO_ERR_SYSTEM, "cannot rename '%s': %s", tmp, strerror(errno));
  return err_agree(d->comm, rc);
}

/* The first line of a that b lacks, in `origin: line` form for a message. */
static void first_difference(const char *a, const char *b, char *out, size_t len) {
  const char *p = a;
  while (*p) {
    const char *e = strchr(p, '\n');
    const size_t n = e ? (size_t)(e - p) : strlen(p);
    char line[512];
    snprintf(line, sizeof line, "%.*s", (int)(n < sizeof line ? n : sizeof line - 1), p);
    const char *q = strstr(b, line);
    if (!q || (q != b && q[-1] != '\n') || (q[n] != '\n' && q[n] != '\0')) {
      snprintf(out, len, "%s", line);
      return;
    }
    p += n + (e ? 1 : 0);
  }
  snprintf(out, len, "a key the checkpoint lacks");
}

static int check_checkpoint(const char *path, hid_t file, const io_checkpoint_t *c) {
  long format = 0, complete = 0;
  if (read_attr(file, "complete", H5T_NATIVE_LONG, &complete) < 0 || complete != 1)
    return err_set(SALTO_ERR_INPUT, "%s: not a complete salto checkpoint", path);
  if (read_attr(file, "format", H5T_NATIVE_LONG, &format) < 0 || format != IO_CHECKPOINT_FORMAT)
    return err_set(SALTO_ERR_INPUT, "%s: checkpoint format %ld, this salto reads format %d", path,
                   format, IO_CHECKPOINT_FORMAT);
  char *prec = read_string_attr(file, "precision"), *fp = read_string_attr(file, "fingerprint");
  int rc = SALTO_OK;
  if (!prec || strcmp(prec, LB_PRECISION) != 0)
    rc = err_set(SALTO_ERR_INPUT, "%s: a %s precision checkpoint, this salto stores %s", path,
                 prec ? prec : "unknown", LB_PRECISION);
  else if (!fp || strcmp(fp, c->fingerprint) != 0) {
    char line[512];
    first_difference(c->fingerprint, fp ? fp : "", line, sizeof line);
    rc = err_set(SALTO_ERR_INPUT, "%s: the checkpoint is of another scene: it does not have '%s'",
                 path, line);
  }
  free(prec);
  free(fp);
  return rc;
}

static int read_checkpoint_file(const char *path, lbm_t *lb, io_checkpoint_t *c, double *bed,
                                double *outlet) {
  const decomp_t *d = lbm_decomp(lb);
  int rc = SALTO_OK;
  hid_t fapl = -1, file = -1;
  H5_CHECK(fapl = H5Pcreate(H5P_FILE_ACCESS));
  H5_CHECK(H5Pset_fapl_mpio(fapl, d->comm, MPI_INFO_NULL));
  H5E_BEGIN_TRY { file = H5Fopen(path, H5F_ACC_RDONLY, fapl); } H5E_END_TRY;
  if (file < 0) {
    rc = err_set(SALTO_ERR_INPUT, "%s: cannot open: missing, truncated or not HDF5", path);
    goto done;
  }
  GO(check_checkpoint(path, file, c));
  char *hash = read_string_attr(file, "initial_hash");
  snprintf(c->initial_hash, sizeof c->initial_hash, "%s", hash ? hash : "");
  free(hash);
  H5_CHECK(read_attr(file, "step", H5T_NATIVE_LONG, &c->step));
  H5_CHECK(read_attr(file, "bed_steps", H5T_NATIVE_LONG, &c->bed_steps));
  H5_CHECK(read_attr(file, "density_deviation", H5T_NATIVE_DOUBLE, &c->density_deviation));
  H5_CHECK(read_attr(file, "late_deviation", H5T_NATIVE_DOUBLE, &c->late_deviation));
  GO(small_io(file, "initial_totals", c->totals, 6, 0, d->rank));
  GO(populations_io(file, lb, 0));
  GO(bed_io(file, d, bed, 0));
  if (outlet)
    GO(small_io(file, "outlet_previous", outlet, 5 * (hsize_t)d->n[1] * d->n[2], 0, d->rank));
  c->grains = NULL;
  c->grains_len = 0;
  GO(bytes_io(file, "grains", &c->grains, &c->grains_len, 0, d->rank));
done:
  if (file >= 0) H5Fclose(file);
  if (fapl >= 0) H5Pclose(fapl);
  return rc;
}

int io_checkpoint_read(const char *path, lbm_t *lb, io_checkpoint_t *c, double *bed,
                       double *outlet) {
  return err_agree(lbm_decomp(lb)->comm, read_checkpoint_file(path, lb, c, bed, outlet));
}
