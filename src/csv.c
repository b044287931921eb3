#include "csv.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "error.h"

struct csv_s {
  char *path;
  FILE *in;
  int lineno;
  char *line, *raw; /* the current line, split in place; and as it was, for messages */
  size_t line_size, raw_size;
  char **fields;
  int cap;
};

int csv_open(const char *path, csv_t **out) {
  *out = NULL;
  struct stat st;
  if (stat(path, &st) != 0)
    return err_set(SALTO_ERR_INPUT, "%s: cannot read: %s", path, strerror(errno));
  if (S_ISDIR(st.st_mode))
    return err_set(SALTO_ERR_INPUT, "%s: cannot read: %s", path, strerror(EISDIR));
  if (!S_ISREG(st.st_mode))
    return err_set(SALTO_ERR_INPUT, "%s: cannot read: not a regular file (a FIFO, device or "
                   "socket)", path);
  csv_t *c = calloc(1, sizeof *c);
  if (!c || !(c->path = strdup(path))) {
    free(c);
    return err_set(SALTO_ERR_SYSTEM, "%s: out of memory", path);
  }
  if (!(c->in = fopen(path, "r"))) {
    const int e = errno;
    csv_close(&c);
    return err_set(SALTO_ERR_INPUT, "%s: cannot read: %s", path, strerror(e));
  }
  *out = c;
  return SALTO_OK;
}

void csv_close(csv_t **c) {
  if (!c || !*c)
    return;
  if ((*c)->in)
    fclose((*c)->in);
  free((*c)->path);
  free((*c)->line);
  free((*c)->raw);
  free((*c)->fields);
  free(*c);
  *c = NULL;
}

static int is_blank(char ch) { return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n'; }

/* s without its leading and trailing blanks (cut in place). */
static char *trim(char *s) {
  while (is_blank(*s))
    ++s;
  char *e = s + strlen(s);
  while (e > s && is_blank(e[-1]))
    *--e = '\0';
  return s;
}

void csv_excerpt(const char *s, char *out, int len) {
  int k = 0;
  for (; *s && k < len - 8; ++s) {
    const unsigned char ch = (unsigned char)*s;
    if (ch >= 0x20 && ch < 0x7f && ch != '\\')
      out[k++] = (char)ch;
    else
      k += snprintf(out + k, (size_t)(len - k), ch == '\\' ? "\\\\" : "\\x%02x", ch);
  }
  if (*s)
    k += snprintf(out + k, (size_t)(len - k), "...");
  out[k] = '\0';
}

int csv_error(const csv_t *c, const char *fmt, ...) {
  char what[512], excerpt[CSV_EXCERPT + 8];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(what, sizeof what, fmt, ap);
  va_end(ap);
  csv_excerpt(c->raw ? c->raw : "", excerpt, (int)sizeof excerpt);
  return err_set(SALTO_ERR_INPUT, "%s:%d: '%s': %s", c->path, c->lineno, excerpt, what);
}

/* Keeps s as the line that messages quote. */
static int keep_raw(csv_t *c, const char *s) {
  const size_t need = strlen(s) + 1;
  if (need > c->raw_size) {
    char *grown = realloc(c->raw, need);
    if (!grown)
      return err_set(SALTO_ERR_SYSTEM, "%s: out of memory", c->path);
    c->raw = grown;
    c->raw_size = need;
  }
  memcpy(c->raw, s, need);
  return SALTO_OK;
}

/* Splits the trimmed line at its commas into c->fields. */
static int split(csv_t *c, char *s, int *n) {
  *n = 0;
  for (char *f = s;; ++*n) {
    if (*n == c->cap) {
      const int cap = c->cap ? 2 * c->cap : 8;
      char **grown = realloc(c->fields, (size_t)cap * sizeof *grown);
      if (!grown)
        return err_set(SALTO_ERR_SYSTEM, "%s: out of memory", c->path);
      c->fields = grown;
      c->cap = cap;
    }
    char *comma = strchr(f, ',');
    if (comma)
      *comma = '\0';
    c->fields[*n] = trim(f);
    if (!comma) {
      ++*n;
      return SALTO_OK;
    }
    f = comma + 1;
  }
}

int csv_next(csv_t *c, char ***fields, int *n) {
  *n = 0;
  *fields = NULL;
  ssize_t len;
  errno = 0;
  while ((len = getline(&c->line, &c->line_size, c->in)) >= 0) {
    ++c->lineno;
    char *s = c->line;
    if ((size_t)len != strlen(s)) { /* quote what precedes the NUL */
      CHECK(keep_raw(c, s));
      return csv_error(c, "the line holds a NUL byte at byte %zu", strlen(s) + 1);
    }
    /* A byte-order mark would otherwise make a header of a first data row. */
    if (c->lineno == 1 && strncmp(s, "\xEF\xBB\xBF", 3) == 0)
      s += 3;
    s = trim(s);
    if (*s == '\0' || *s == '#')
      continue;
    CHECK(keep_raw(c, s));
    CHECK(split(c, s, n));
    *fields = c->fields;
    return SALTO_OK;
  }
  if (ferror(c->in))
    return err_set(SALTO_ERR_INPUT, "%s: cannot read: %s", c->path, strerror(errno ? errno : EIO));
  return SALTO_OK;
}

int csv_on_first_line(const csv_t *c) { return c->lineno == 1; }

int csv_number(const char *field, double *v) {
  char *end = NULL;
  errno = 0;
  *v = strtod(field, &end);
  if (end == field || *end != '\0')
    return 0;
  return isfinite(*v) ? 1 : -1;
}

int csv_numbers(char **fields, int n, double *v) {
  int worst = 1;
  for (int k = 0; k < n; ++k) {
    const int r = csv_number(fields[k], &v[k]);
    if (r == 0)
      return 0;
    worst = r < worst ? r : worst;
  }
  return worst;
}

const char *csv_path(const csv_t *c) { return c->path; }
int csv_lineno(const csv_t *c) { return c->lineno; }
