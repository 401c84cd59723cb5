/* csv.h - a small CSV reader for experiment results: a header line of
 * column names, then one record per line; fields separated by commas,
 * optionally double-quoted ("" inside quotes is a quote); blank lines and
 * lines starting with '#' are skipped; surrounding spaces are trimmed;
 * a leading UTF-8 byte order mark is skipped; LF, CRLF and lone CR (old
 * Mac) line ends read alike, and one inside quotes is part of the field.
 * Parses a buffer the caller has read (no I/O here); every conversion
 * error names the file line and the column. */
#ifndef TS_CSV_H
#define TS_CSV_H

#include <stddef.h>

typedef struct csv csv_t;

/* Parse text[0..len). TS_EINVAL (with "line N: ...") for an empty file, a
 * duplicate or empty header name, a record with another number of fields
 * than the header, or an unterminated quote. *out is freed with
 * csv_destroy. */
int csv_parse(const char *text, size_t len, csv_t **out, char *err, size_t errlen);
void csv_destroy(csv_t **c);

size_t csv_ncols(const csv_t *c);
size_t csv_nrows(const csv_t *c);
const char *csv_header(const csv_t *c, size_t col);
/* The file line of data record row (0-based row), 1-based. */
size_t csv_line(const csv_t *c, size_t row);
const char *csv_cell(const csv_t *c, size_t row, size_t col);

/* Column by header name (exact, then case-insensitive), or by a 1-based
 * number if spec is all digits and no header has that name; -1 if none. */
int csv_find(const csv_t *c, const char *spec);

/* Column col as finite doubles into out[nrows]. TS_EINVAL naming the line
 * and column for an empty, non-numeric or non-finite cell. */
int csv_column_double(const csv_t *c, size_t col, double *out, char *err, size_t errlen);

#endif
