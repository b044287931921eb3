/* csv: the one reader of salto's CSV input files (the inflow profile, the bed
 * spheres, the grains, the stability map).
 *
 * A file is lines of comma-separated fields. Blank lines and lines whose
 * first non-blank byte is `#` are skipped; a UTF-8 byte-order mark, CRLF
 * endings and blanks around a field are accepted. Lines have no length
 * limit. A NUL byte anywhere is refused (it would cut the line short without
 * a word). Every message names the file and line, `path:line: ...`, and
 * quotes the line as printable text (other bytes as \xNN, cut at
 * CSV_EXCERPT bytes). Only regular files are opened: a FIFO would block and a
 * folder reads as nothing. Messages are SALTO_ERR_INPUT unless the machine
 * failed (out of memory: SALTO_ERR_SYSTEM). No MPI. */
#ifndef SALTO_CSV_H
#define SALTO_CSV_H

enum { CSV_EXCERPT = 80 };

typedef struct csv_s csv_t;

/* Opens path; the message names it when it is missing or not a regular file. */
int csv_open(const char *path, csv_t **out);
void csv_close(csv_t **c);

/* The next line that is not blank or a comment, split into *n fields (each
 * trimmed; borrowed until the next call). *n is 0 at the end of the file. */
int csv_next(csv_t *c, char ***fields, int *n);

/* Line 1 of the file is the current line: where a header may stand. */
int csv_on_first_line(const csv_t *c);

/* Field text as a number, strictly one and nothing else: 1 a finite number,
 * -1 an infinite or NaN one (1e400 overflows to one), 0 not a number. */
int csv_number(const char *field, double *v);

/* The first n fields as numbers: 0 if one is not a number, else -1 if one is
 * not finite, else 1. */
int csv_numbers(char **fields, int n, double *v);

/* SALTO_ERR_INPUT with `path:line: 'excerpt': ` and the formatted text. */
int csv_error(const csv_t *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

const char *csv_path(const csv_t *c);
int csv_lineno(const csv_t *c);

/* The printable excerpt of s (as csv_error quotes it) into out. */
void csv_excerpt(const char *s, char *out, int len);

#endif
