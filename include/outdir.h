/* outdir: the files a run writes into its output folder, told apart from
 * everything else there, so that a new run neither mixes its outputs with
 * another run's nor deletes a file that salto did not write. Not collective:
 * call on one rank. */
#ifndef SALTO_OUTDIR_H
#define SALTO_OUTDIR_H

#include <stddef.h>

/* 1 if dir holds a run's outputs (anything salto writes but scene.ini), the
 * first one found named in first; 0 if not or dir does not exist. */
int outdir_holds_run(const char *dir, char *first, size_t len);

/* Removes the outputs of a run from dir (snapshots/ included, the folder
 * only if nothing else is in it), nothing else; scene.ini stays for the new
 * run to replace. */
int outdir_clear(const char *dir);

#endif
