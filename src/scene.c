/* scene: parsing, overriding, checking and writing scene files (see scene.h).
 *
 * Every value, whether from a default, the file or the command line, goes through
 * one function (value_set), so the three sources obey the same rules and a
 * written scene parses back to bitwise identical values. No MPI here: the fuzz
 * harness runs this file without MPI_Init. */
#include "scene.h"

#include "error.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

enum { ORIGIN_NONE, ORIGIN_DEFAULT, ORIGIN_FILE, ORIGIN_CLI };
enum { WHERE_MAX = 512 }; /* an origin text; longer file names are cut */

typedef struct {
  int origin;   /* ORIGIN_*: where the value came from, for messages */
  int line;     /* ORIGIN_FILE: its line */
  long i;       /* INT, BOOL (0/1), CHOICE (index) */
  double r;     /* REAL, in SI */
  char *str;    /* STRING, owned */
} value_t;

struct scene_s {
  char *name;
  const scene_key_t *keys; /* the caller's table, which outlives the scene */
  int nkeys;
  value_t *vals;           /* one per key, in table order */
};

/* ---- units ---------------------------------------------------------------- */

typedef struct {
  const char *canon, *spelling;
  double factor; /* SI value = number * factor */
} unit_t;

static const unit_t units[] = {
    {"m", "m", 1},         {"m", "mm", 1e-3},          {"m", "cm", 1e-2},
    {"m", "um", 1e-6},     {"s", "s", 1},              {"s", "ms", 1e-3},
    {"s", "us", 1e-6},     {"s", "min", 60},           {"s", "h", 3600},
    {"m/s", "m/s", 1},     {"m/s", "mm/s", 1e-3},      {"m/s", "cm/s", 1e-2},
    {"m/s2", "m/s2", 1},   {"m/s2", "m/s^2", 1},       {"m/s2", "mm/s2", 1e-3},
    {"m/s2", "mm/s^2", 1e-3},
    {"m2/s", "m2/s", 1},   {"m2/s", "m^2/s", 1},       {"m2/s", "mm2/s", 1e-6},
    {"m2/s", "mm^2/s", 1e-6}, {"m2/s", "cSt", 1e-6},
    {"kg/m3", "kg/m3", 1}, {"kg/m3", "kg/m^3", 1},     {"kg/m3", "g/cm3", 1e3},
    {"kg/m3", "g/cm^3", 1e3},
    {"m3/s", "m3/s", 1},   {"m3/s", "m^3/s", 1},       {"m3/s", "L/s", 1e-3},
    {"m3/s", "l/s", 1e-3}, {"m3/s", "L/min", 1e-3 / 60},
    {"Pa", "Pa", 1},       {"Pa", "kPa", 1e3},
    {"Pa s", "Pa s", 1},   {"Pa s", "Pa.s", 1},        {"Pa s", "mPa.s", 1e-3},
};
enum { NUNITS = sizeof units / sizeof units[0] };

/* The factor that takes `spelling` to the SI unit `canon`; 0 if it is not one of
 * its spellings. A unit missing from the table accepts only its own spelling. */
static double unit_factor(const char *canon, const char *spelling) {
  int known = 0;
  for (int u = 0; u < NUNITS; u++) {
    if (strcmp(units[u].canon, canon) != 0)
      continue;
    known = 1;
    if (strcmp(units[u].spelling, spelling) == 0)
      return units[u].factor;
  }
  return (!known && strcmp(canon, spelling) == 0) ? 1 : 0;
}

/* ---- small text helpers --------------------------------------------------- */

static char *str_dup(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = malloc(n);
  if (d)
    memcpy(d, s, n);
  return d;
}

/* Trims in place; returns the first non-blank character. */
static char *trim(char *s) {
  while (isspace((unsigned char)*s))
    s++;
  size_t n = strlen(s);
  while (n > 0 && isspace((unsigned char)s[n - 1]))
    s[--n] = '\0';
  return s;
}

/* Where a comment starts: at the first `#` preceded by a blank, or at the first
 * character when start_counts (a value after "= ", whose blank was trimmed). */
static size_t comment_at(const char *s, int start_counts) {
  size_t i = 0;
  for (; s[i]; i++)
    if (s[i] == '#' && (i == 0 ? start_counts : isspace((unsigned char)s[i - 1])))
      break;
  return i; /* strlen(s) when there is none */
}

/* Shortest %g text that reads back as v, so messages show 0.1, not
 * 0.10000000000000001, and 1500, not 1.5e+03. */
static void fmt_real(char *buf, size_t n, double v) {
  if (isinf(v)) {
    snprintf(buf, n, "%s", v < 0 ? "-inf" : "inf");
    return;
  }
  int prec = 1;
  while (prec < 17) {
    snprintf(buf, n, "%.*g", prec, v);
    if (strtod(buf, NULL) == v)
      break;
    prec++;
  }
  if (fabs(v) >= 1 && fabs(v) < 1e15) /* enough digits for %g to keep the integer part */
    prec = (int)fmax(prec, floor(log10(fabs(v))) + 1);
  snprintf(buf, n, "%.*g", prec, v);
}

/* A bound of a key's range: integers of an INT key without an exponent. */
static void fmt_bound(char *buf, size_t n, const scene_key_t *k, double v) {
  if (k->type == SCENE_INT && fabs(v) < 1e15)
    snprintf(buf, n, "%.0f", v);
  else
    fmt_real(buf, n, v);
}

/* "[min, max]" with ( ) for open or infinite bounds (inf is never a value). */
static void fmt_range(char *buf, size_t n, const scene_key_t *k) {
  char lo[32], hi[32];
  fmt_bound(lo, sizeof lo, k, k->min);
  fmt_bound(hi, sizeof hi, k, k->max);
  snprintf(buf, n, "%c%s, %s%c", (k->min_open || isinf(k->min)) ? '(' : '[', lo, hi,
           (k->max_open || isinf(k->max)) ? ')' : ']');
}

/* ---- the key table -------------------------------------------------------- */

/* Index of "section.name" in keys, or -1. */
static int key_find(const scene_key_t *keys, int nkeys, const char *full) {
  for (int k = 0; k < nkeys; k++) {
    size_t ns = strlen(keys[k].section);
    if (strncmp(full, keys[k].section, ns) == 0 && full[ns] == '.' &&
        strcmp(full + ns + 1, keys[k].name) == 0)
      return k;
  }
  return -1;
}

/* Levenshtein distance, or 3 (= too far) as soon as it must exceed 2. */
static int edit_distance(const char *a, const char *b) {
  size_t la = strlen(a), lb = strlen(b);
  if ((la > lb ? la - lb : lb - la) > 2)
    return 3;
  int *row = malloc((lb + 1) * sizeof *row);
  if (!row)
    return 3; /* no suggestion is a harmless answer */
  for (size_t j = 0; j <= lb; j++)
    row[j] = (int)j;
  for (size_t i = 1; i <= la; i++) {
    int diag = row[0];
    row[0] = (int)i;
    for (size_t j = 1; j <= lb; j++) {
      int up = row[j];
      int best = diag + (a[i - 1] != b[j - 1]);
      if (up + 1 < best)
        best = up + 1;
      if (row[j - 1] + 1 < best)
        best = row[j - 1] + 1;
      row[j] = best;
      diag = up;
    }
  }
  int d = row[lb];
  free(row);
  return d;
}

/* The closest key to `full` within distance 2, or -1. A file line's key is
 * compared with the keys of its section; a command-line key, whose section may
 * be the typo, with every key. */
static int key_suggest(const scene_key_t *keys, int nkeys, const char *section,
                       const char *full) {
  int best = -1, best_d = 3;
  for (int k = 0; k < nkeys; k++) {
    if (section && strcmp(keys[k].section, section) != 0)
      continue;
    char cand[256];
    snprintf(cand, sizeof cand, "%s.%s", keys[k].section, keys[k].name);
    int d = edit_distance(full, cand);
    if (d < best_d)
      best = k, best_d = d;
  }
  return best;
}

static int unknown_key(const scene_t *s, const char *where, const char *section,
                       const char *full) {
  int k = key_suggest(s->keys, s->nkeys, section, full);
  if (k < 0)
    return err_set(SALTO_ERR_INPUT, "%s: %s: unknown key", where, full);
  return err_set(SALTO_ERR_INPUT, "%s: %s: unknown key (did you mean %s.%s?)", where,
                 full, s->keys[k].section, s->keys[k].name);
}

/* ---- parsing one value ---------------------------------------------------- */

/* Reports a value outside the key's range; v is the value as text. */
static int out_of_range(const char *where, const char *full, const scene_key_t *k,
                        const char *v) {
  char range[80];
  fmt_range(range, sizeof range, k);
  return err_set(SALTO_ERR_INPUT, "%s: %s: value %s is out of range %s", where, full, v,
                 range);
}

static int in_range(const scene_key_t *k, double v) {
  if (v < k->min || (k->min_open && v == k->min))
    return 0;
  return !(v > k->max || (k->max_open && v == k->max));
}

static int parse_int(const char *where, const char *full, const scene_key_t *k,
                     const char *v, value_t *out) {
  char *end = NULL;
  errno = 0;
  long i = strtol(v, &end, 10);
  if (end == v || (*end && !isspace((unsigned char)*end)))
    return err_set(SALTO_ERR_INPUT, "%s: %s: '%s' is not a whole number", where, full, v);
  if (*end) /* "64 cells": a whole number followed by something unit-like */
    return err_set(SALTO_ERR_INPUT, "%s: %s: unit '%s' takes no unit", where, full,
                   end + strspn(end, " \t\r\f\v"));
  if (errno == ERANGE || !in_range(k, (double)i))
    return out_of_range(where, full, k, v);
  out->i = i;
  return SALTO_OK;
}

/* Converts the unit text after a number; *factor is its scale to SI. */
static int parse_unit(const char *where, const char *full, const scene_key_t *k,
                      const char *unit, double *factor) {
  if (k->unit[0] == '\0')
    return err_set(SALTO_ERR_INPUT, "%s: %s: unit '%s' takes no unit", where, full, unit);
  *factor = unit_factor(k->unit, unit);
  if (*factor == 0)
    return err_set(SALTO_ERR_INPUT, "%s: %s: unit '%s' is not %s", where, full, unit,
                   k->unit);
  return SALTO_OK;
}

static int parse_real(const char *where, const char *full, const scene_key_t *k,
                      const char *v, value_t *out) {
  char *end = NULL;
  double r = strtod(v, &end), factor = 1;
  if (end != v && *end && !isspace((unsigned char)*end) && k->unit[0] &&
      unit_factor(k->unit, end) != 0)
    return err_set(SALTO_ERR_INPUT, "%s: %s: '%s' is not a number: a unit goes after a space, "
                   "'%.*s %s'", where, full, v, (int)(end - v), v, end);
  if (end == v || (*end && !isspace((unsigned char)*end)))
    return err_set(SALTO_ERR_INPUT, "%s: %s: '%s' is not a number", where, full, v);
  if (*end)
    CHECK(parse_unit(where, full, k, end + strspn(end, " \t\r\f\v"), &factor));
  r *= factor;
  if (!isfinite(r)) /* inf, nan, or a huge number that overflowed */
    return err_set(SALTO_ERR_INPUT, "%s: %s: '%s' is not a number", where, full, v);
  if (!in_range(k, r)) {
    char text[32];
    fmt_real(text, sizeof text, r);
    return out_of_range(where, full, k, text);
  }
  out->r = r;
  return SALTO_OK;
}

/* ASCII case-insensitive equality (strcasecmp would follow the locale). */
static int same_nocase(const char *a, const char *b) {
  for (; *a && *b; a++, b++)
    if (tolower((unsigned char)*a) != tolower((unsigned char)*b))
      return 0;
  return *a == *b;
}

static int parse_bool(const char *where, const char *full, const char *v, value_t *out) {
  static const char *const words[] = {"false", "true", "no", "yes", "off", "on", "0", "1"};
  for (int w = 0; w < 8; w++)
    if (same_nocase(v, words[w])) {
      out->i = w % 2;
      return SALTO_OK;
    }
  return err_set(SALTO_ERR_INPUT, "%s: %s: '%s' is not one of true|false|yes|no|on|off|1|0",
                 where, full, v);
}

static int parse_choice(const char *where, const char *full, const scene_key_t *k,
                        const char *v, value_t *out) {
  size_t n = strlen(v);
  const char *c = k->choices;
  for (long idx = 0;; idx++) {
    size_t len = strcspn(c, "|");
    if (len == n && strncmp(c, v, n) == 0) {
      out->i = idx;
      return SALTO_OK;
    }
    if (c[len] == '\0')
      break;
    c += len + 1;
  }
  return err_set(SALTO_ERR_INPUT, "%s: %s: '%s' is not one of %s", where, full, v,
                 k->choices);
}

static int parse_string(const char *where, const char *full, const char *v, value_t *out) {
  if (*v == '\0')
    return err_set(SALTO_ERR_INPUT, "%s: %s: the value is empty", where, full);
  out->str = str_dup(v);
  if (!out->str)
    return err_set(SALTO_ERR_SYSTEM, "%s: %s: out of memory", where, full);
  return SALTO_OK;
}

/* Parses the trimmed text v for key k into *out (whose str, if any, the caller
 * then owns). where is the origin for messages. */
static int value_parse(const char *where, const scene_key_t *k, const char *v,
                       value_t *out) {
  char full[256];
  snprintf(full, sizeof full, "%s.%s", k->section, k->name);
  if (strchr(v, '\n') || v[comment_at(v, 1)]) /* scene_write could not keep it */
    return err_set(SALTO_ERR_INPUT, "%s: %s: '%s' holds a line break or a '#' comment",
                   where, full, v);
  switch (k->type) {
  case SCENE_INT: return parse_int(where, full, k, v, out);
  case SCENE_REAL: return parse_real(where, full, k, v, out);
  case SCENE_BOOL: return parse_bool(where, full, v, out);
  case SCENE_CHOICE: return parse_choice(where, full, k, v, out);
  case SCENE_STRING: return parse_string(where, full, v, out);
  }
  return err_set(SALTO_ERR_INPUT, "%s: %s: key of unknown type", where, full);
}

/* Parses text (a default, a file value or an override: one path for all three)
 * into the scene's value of key k. The old value is replaced only when the new
 * one is good, so a failed override leaves the scene as it was. */
static int value_set(scene_t *s, int k, const char *where, const char *text, int origin,
                     int line) {
  char *copy = str_dup(text);
  if (!copy)
    return err_set(SALTO_ERR_SYSTEM, "%s: out of memory", where);
  value_t nv = {origin, line, 0, 0, NULL};
  int rc = value_parse(where, &s->keys[k], trim(copy), &nv);
  free(copy);
  CHECK(rc);
  free(s->vals[k].str);
  s->vals[k] = nv;
  return SALTO_OK;
}

/* ---- scenes --------------------------------------------------------------- */

/* A bad table is the program's fault, not the user's: stop at once. */
static void table_fail(const char *what) {
  fprintf(stderr, "scene: bad key table: %s\n", what);
  abort();
}

/* Checks the table and fills in every default. */
static void set_defaults(scene_t *s) {
  for (int k = 0; k < s->nkeys; k++) {
    const scene_key_t *key = &s->keys[k];
    if (!key->section || !key->name || !key->unit || !key->help ||
        (key->type == SCENE_CHOICE && !key->choices))
      table_fail("a key lacks a section, name, unit, help or choices");
    char full[256];
    snprintf(full, sizeof full, "%s.%s", key->section, key->name);
    if (key_find(s->keys, k, full) >= 0)
      table_fail(full); /* given twice */
    if (key->def && value_set(s, k, "default", key->def, ORIGIN_DEFAULT, 0) != SALTO_OK)
      table_fail(err_message());
  }
}

static scene_t *scene_new(const char *name, const scene_key_t *keys, int nkeys) {
  scene_t *s = calloc(1, sizeof *s);
  if (!s)
    return NULL;
  s->name = str_dup(name ? name : "");
  s->vals = calloc(nkeys > 0 ? (size_t)nkeys : 1, sizeof *s->vals);
  s->keys = keys;
  s->nkeys = nkeys;
  if (!s->name || !s->vals) {
    scene_free(&s);
    return NULL;
  }
  set_defaults(s);
  return s;
}

void scene_free(scene_t **s) {
  if (!s || !*s)
    return;
  if ((*s)->vals)
    for (int k = 0; k < (*s)->nkeys; k++)
      free((*s)->vals[k].str);
  free((*s)->vals);
  free((*s)->name);
  free(*s);
  *s = NULL;
}

/* Parser state across the lines of one file. */
typedef struct {
  scene_t *s;
  const char *section; /* the table's spelling of the current section; NULL before any */
  int line;
  char where[WHERE_MAX];
} parser_t;

static int parse_header(parser_t *p, char *line) {
  size_t n = strlen(line);
  line[n - 1] = '\0';
  const char *name = trim(line + 1);
  for (int k = 0; k < p->s->nkeys; k++)
    if (strcmp(p->s->keys[k].section, name) == 0) {
      p->section = p->s->keys[k].section;
      return SALTO_OK;
    }
  return err_set(SALTO_ERR_INPUT, "%s: %s: unknown section", p->where, name);
}

static int parse_assignment(parser_t *p, char *key, char *v) {
  if (!p->section)
    return err_set(SALTO_ERR_INPUT, "%s: %s: key before any [section]", p->where, key);
  scene_t *s = p->s;
  char *full = malloc(strlen(p->section) + strlen(key) + 2);
  if (!full)
    return err_set(SALTO_ERR_SYSTEM, "%s: out of memory", p->where);
  sprintf(full, "%s.%s", p->section, key);
  int k = key_find(s->keys, s->nkeys, full), rc;
  if (k < 0)
    rc = unknown_key(s, p->where, p->section, full);
  else if (s->vals[k].origin == ORIGIN_FILE)
    rc = err_set(SALTO_ERR_INPUT, "%s: %s: given twice (first at line %d)", p->where, full,
                 s->vals[k].line);
  else {
    v[comment_at(v, 1)] = '\0'; /* "key =#x" reads like "key = #x", as written */
    rc = value_set(s, k, p->where, v, ORIGIN_FILE, p->line);
  }
  free(full);
  return rc;
}

/* One line, without its newline, as a string the parser may cut up. */
static int parse_line(parser_t *p, char *text) {
  char *line = trim(text);
  if (line[0] == '\0' || line[0] == '#' || line[0] == ';')
    return SALTO_OK;
  line[comment_at(line, 0)] = '\0';
  line = trim(line);
  size_t n = strlen(line);
  if (line[0] == '[' && line[n - 1] == ']')
    return parse_header(p, line);
  char *eq = strchr(line, '=');
  if (eq) {
    *eq = '\0';
    char *key = trim(line);
    if (key[0])
      return parse_assignment(p, key, trim(eq + 1));
    *eq = '=';
  }
  return err_set(SALTO_ERR_INPUT, "%s: '%s': expected 'key = value' or '[section]'",
                 p->where, line);
}

static int parse_text(parser_t *p, const char *text, size_t len) {
  size_t start = 0;
  while (start < len) {
    const char *nl = memchr(text + start, '\n', len - start);
    size_t n = nl ? (size_t)(nl - (text + start)) : len - start;
    p->line++;
    snprintf(p->where, sizeof p->where, "%s:%d", p->s->name, p->line);
    if (memchr(text + start, '\0', n)) /* C strings would silently cut the line */
      return err_set(SALTO_ERR_INPUT, "%s: the line holds a NUL byte", p->where);
    char *copy = malloc(n + 1);
    if (!copy)
      return err_set(SALTO_ERR_SYSTEM, "%s: out of memory", p->where);
    memcpy(copy, text + start, n);
    copy[n] = '\0';
    int rc = parse_line(p, copy);
    free(copy);
    CHECK(rc);
    start += n + 1;
  }
  return SALTO_OK;
}

int scene_parse(const char *name, const char *text, size_t len, const scene_key_t *keys,
                int nkeys, scene_t **out) {
  *out = NULL;
  parser_t p = {scene_new(name, keys, nkeys), NULL, 0, ""};
  if (!p.s)
    return err_set(SALTO_ERR_SYSTEM, "%s: out of memory", name ? name : "scene");
  int rc = parse_text(&p, text, text ? len : 0);
  if (rc != SALTO_OK) {
    scene_free(&p.s);
    return rc;
  }
  *out = p.s;
  return SALTO_OK;
}

int scene_override(scene_t *s, const char *assignment) {
  const char *where = "command line";
  const char *eq = strchr(assignment, '=');
  if (!eq)
    return err_set(SALTO_ERR_INPUT, "%s: '%s': expected section.key=value", where,
                   assignment);
  char *copy = str_dup(assignment);
  if (!copy)
    return err_set(SALTO_ERR_SYSTEM, "%s: out of memory", where);
  copy[eq - assignment] = '\0';
  char *full = trim(copy), *v = copy + (eq - assignment) + 1;
  int k = key_find(s->keys, s->nkeys, full);
  int rc = k < 0 ? unknown_key(s, where, NULL, full)
                 : value_set(s, k, where, v, ORIGIN_CLI, 0);
  free(copy);
  return rc;
}

int scene_validate(const scene_t *s) {
  for (int k = 0; k < s->nkeys; k++)
    if (s->vals[k].origin == ORIGIN_NONE)
      return err_set(SALTO_ERR_INPUT, "%s: %s.%s: required key missing", s->name,
                     s->keys[k].section, s->keys[k].name);
  return SALTO_OK;
}

const char *scene_name(const scene_t *s) { return s->name; }

/* ---- getters -------------------------------------------------------------- */

/* The value of key, which must exist, have type and be set: else the calling
 * code is wrong, and no input could fix it. */
static const value_t *value_get(const scene_t *s, const char *key, scene_type_t type) {
  int k = key_find(s->keys, s->nkeys, key);
  if (k < 0 || s->keys[k].type != type || s->vals[k].origin == ORIGIN_NONE) {
    fprintf(stderr, "scene: %s: %s\n", key,
            k < 0 ? "not in the key table"
                  : (s->keys[k].type != type ? "read as the wrong type" : "read unset"));
    abort();
  }
  return &s->vals[k];
}

long scene_int(const scene_t *s, const char *key) { return value_get(s, key, SCENE_INT)->i; }

double scene_real(const scene_t *s, const char *key) {
  return value_get(s, key, SCENE_REAL)->r;
}

int scene_bool(const scene_t *s, const char *key) {
  return (int)value_get(s, key, SCENE_BOOL)->i;
}

int scene_is_default(const scene_t *s, const char *key) {
  const int k = key_find(s->keys, s->nkeys, key);
  return k >= 0 && s->vals[k].origin == ORIGIN_DEFAULT;
}

const char *scene_string(const scene_t *s, const char *key) {
  return value_get(s, key, SCENE_STRING)->str;
}

int scene_choice(const scene_t *s, const char *key) {
  return (int)value_get(s, key, SCENE_CHOICE)->i;
}

/* Index of a key that must be in the table (else a programming error). */
static int key_index(const scene_t *s, const char *key) {
  int k = key_find(s->keys, s->nkeys, key);
  if (k < 0) {
    fprintf(stderr, "scene: %s: not in the key table\n", key);
    abort();
  }
  return k;
}

scene_origin_t scene_origin(const scene_t *s, const char *key) {
  const value_t *v = &s->vals[key_index(s, key)];
  return v->origin == ORIGIN_CLI    ? SCENE_FROM_COMMAND_LINE
         : v->origin == ORIGIN_FILE ? SCENE_FROM_FILE
                                    : SCENE_FROM_DEFAULT;
}

int scene_error(const scene_t *s, const char *key, const char *fmt, ...) {
  const int k = key_index(s, key);
  char where[WHERE_MAX], what[1024];
  const value_t *v = &s->vals[k];
  if (v->origin == ORIGIN_FILE)
    snprintf(where, sizeof where, "%s:%d", s->name, v->line);
  else if (v->origin == ORIGIN_CLI)
    snprintf(where, sizeof where, "command line");
  else if (v->origin == ORIGIN_DEFAULT)
    snprintf(where, sizeof where, "%s (default)", s->name);
  else
    snprintf(where, sizeof where, "%s", s->name);
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(what, sizeof what, fmt, ap);
  va_end(ap);
  return err_set(SALTO_ERR_INPUT, "%s: %s: %s", where, key, what);
}

/* ---- writing -------------------------------------------------------------- */

/* Index of the first key of the section of key k: sections print in the order
 * they first appear in the table, each once, even if its keys are scattered. */
static int section_first(const scene_key_t *keys, int k) {
  for (int j = 0; j < k; j++)
    if (strcmp(keys[j].section, keys[k].section) == 0)
      return j;
  return k;
}

static void write_value(const scene_key_t *k, const value_t *v, FILE *out) {
  switch (k->type) {
  case SCENE_INT: fprintf(out, "%ld", v->i); break;
  case SCENE_REAL:
    fprintf(out, "%.17g%s%s", v->r, k->unit[0] ? " " : "", k->unit);
    break;
  case SCENE_BOOL: fputs(v->i ? "true" : "false", out); break;
  case SCENE_STRING: fputs(v->str, out); break;
  case SCENE_CHOICE: {
    const char *c = k->choices;
    for (long i = 0; i < v->i; i++)
      c += strcspn(c, "|") + 1;
    fprintf(out, "%.*s", (int)strcspn(c, "|"), c);
    break;
  }
  }
}

static void write_section(const scene_t *s, int first, FILE *out) {
  fprintf(out, "\n[%s]\n", s->keys[first].section);
  for (int k = first; k < s->nkeys; k++) {
    const scene_key_t *key = &s->keys[k];
    if (strcmp(key->section, s->keys[first].section) != 0)
      continue;
    fprintf(out, "# %s%s%s%s\n", key->help, key->unit[0] ? " [" : "", key->unit,
            key->unit[0] ? "]" : "");
    fprintf(out, "%s = ", key->name);
    write_value(key, &s->vals[k], out);
    fputc('\n', out);
  }
}

int scene_write(const scene_t *s, FILE *out) {
  CHECK(scene_validate(s)); /* a missing value cannot be written */
  fputs("# salto scene: every key with its resolved value, in SI units; from ", out);
  for (const char *c = s->name; *c; c++) /* a newline in the name would end the comment */
    fputc(iscntrl((unsigned char)*c) ? '?' : *c, out);
  fputc('\n', out);
  for (int k = 0; k < s->nkeys; k++)
    if (section_first(s->keys, k) == k)
      write_section(s, k, out);
  if (fflush(out) != 0 || ferror(out))
    return err_set(SALTO_ERR_SYSTEM, "%s: writing the scene failed", s->name);
  return SALTO_OK;
}

/* ---- listing the table ---------------------------------------------------- */

static const char *type_name(scene_type_t t) {
  static const char *const names[] = {"int", "real", "bool", "string", "choice"};
  return (unsigned)t < 5 ? names[t] : "?";
}

/* The range column: a numeric range, the choices, or "-". */
static void fmt_domain(char *buf, size_t n, const scene_key_t *k) {
  if (k->type == SCENE_INT || k->type == SCENE_REAL)
    fmt_range(buf, n, k);
  else if (k->type == SCENE_CHOICE)
    snprintf(buf, n, "%s", k->choices);
  else if (k->type == SCENE_BOOL)
    snprintf(buf, n, "true|false");
  else
    snprintf(buf, n, "-");
}

typedef struct {
  char full[256], unit[64], def[1024], domain[1024];
} row_t;

static void row_fill(row_t *r, const scene_key_t *k) {
  snprintf(r->full, sizeof r->full, "%s.%s", k->section, k->name);
  if (k->unit[0])
    snprintf(r->unit, sizeof r->unit, "[%s]", k->unit);
  else
    snprintf(r->unit, sizeof r->unit, "-");
  snprintf(r->def, sizeof r->def, "%s", k->def ? k->def : "required");
  fmt_domain(r->domain, sizeof r->domain, k);
}

static int max_int(int a, int b) { return a > b ? a : b; }

static void list_text(const scene_key_t *keys, int nkeys, FILE *out) {
  int w[4] = {0, 0, 0, 0};
  row_t r;
  for (int k = 0; k < nkeys; k++) { /* first pass: column widths */
    row_fill(&r, &keys[k]);
    w[0] = max_int(w[0], (int)strlen(r.full));
    w[1] = max_int(w[1], (int)strlen(r.unit));
    w[2] = max_int(w[2], (int)strlen(r.def));
    w[3] = max_int(w[3], (int)strlen(r.domain));
  }
  for (int k = 0; k < nkeys; k++) {
    row_fill(&r, &keys[k]);
    fprintf(out, "%-*s  %-6s  %-*s  %-*s  %-*s  %s\n", w[0], r.full, type_name(keys[k].type),
            w[1], r.unit, w[2], r.def, w[3], r.domain, keys[k].help);
  }
}

/* Markdown table cell text: a '|' would end the cell. */
static void md_cell(FILE *out, const char *text) {
  for (const char *c = text; *c; c++) {
    if (*c == '|')
      fputc('\\', out);
    fputc(*c, out);
  }
}

static void md_units(FILE *out) {
  for (int u = 0; u < NUNITS; u++) {
    int first = (u == 0 || strcmp(units[u - 1].canon, units[u].canon) != 0);
    int last = (u + 1 == NUNITS || strcmp(units[u + 1].canon, units[u].canon) != 0);
    if (first)
      fprintf(out, "- `%s`:", units[u].canon);
    fprintf(out, " `%s`%s", units[u].spelling, last ? "\n" : ",");
  }
}

static void md_intro(FILE *out) {
  fputs("# Scene keys\n\n"
        "This file is generated by `make docs` from the key table in the source; "
        "do not edit it by hand.\n\n"
        "A scene file is made of `[section]` headers followed by `key = value` lines. "
        "Blank lines and lines starting with `#` or `;` are comments, and a `#` after "
        "a blank starts a comment at the end of a line. A number may be followed by its "
        "unit after a blank (`viscosity = 1.0 mm2/s`); the unit must be the key's unit "
        "or one of its accepted spellings, and the value is converted to SI:\n\n",
        out);
  md_units(out);
  fputs("\nA unit not listed accepts only its own spelling. A boolean is one of "
        "`true`, `false`, `yes`, `no`, `on`, `off`, `1`, `0`.\n", out);
  fputs("\nAny key can be overridden on the command line with `section.key=value`, "
        "which replaces the value in the file. Keys whose default is `required` must "
        "be given.\n",
        out);
}

static void md_section(const scene_key_t *keys, int nkeys, int first, FILE *out) {
  fprintf(out, "\n## [%s]\n\n", keys[first].section);
  fputs("| Key | Type | Unit | Default | Range / choices | Meaning |\n"
        "|-----|------|------|---------|-----------------|---------|\n",
        out);
  row_t r;
  for (int k = first; k < nkeys; k++) {
    if (strcmp(keys[k].section, keys[first].section) != 0)
      continue;
    row_fill(&r, &keys[k]);
    fprintf(out, "| `%s` | %s | ", r.full, type_name(keys[k].type));
    md_cell(out, keys[k].unit[0] ? keys[k].unit : "-");
    fputs(" | ", out);
    md_cell(out, r.def);
    fputs(" | ", out);
    md_cell(out, r.domain);
    fputs(" | ", out);
    md_cell(out, keys[k].help);
    fputs(" |\n", out);
  }
}

void scene_list_keys(const scene_key_t *keys, int nkeys, FILE *out, int markdown) {
  if (!markdown) {
    list_text(keys, nkeys, out);
    return;
  }
  md_intro(out);
  for (int k = 0; k < nkeys; k++)
    if (section_first(keys, k) == k)
      md_section(keys, nkeys, k, out);
}
