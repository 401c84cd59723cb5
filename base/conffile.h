/* conffile.h - what the broker's and the worker's `key = value`
 * configuration files have in common: opening one with care (a directory
 * or a file that group or others may change is refused: whoever can write
 * it controls the program's keys and endpoints), reading it line by line
 * (a line too long for the buffer is refused, not cut in two), where its
 * comments start and
 * catching a key given twice (the second would silently win). */
#ifndef TS_CONFFILE_H
#define TS_CONFFILE_H

#include <stddef.h>
#include <stdio.h>

#define CONFFILE_MAX_KEYS 128

/* Open path for reading. Refuses (TS_EINVAL, with the fix in the message)
 * a directory, anything but a regular file, and a file group or others
 * may write ("chmod go-w FILE"); TS_EIO if it cannot be opened. A UTF-8
 * byte-order mark at its start is skipped. */
int conffile_open(const char *path, FILE **out, char *err, size_t errlen);

/* The longest line a configuration file may hold, its newline aside:
 * room for the longest value (a model_path of 4095 bytes) with its key. */
#define CONFFILE_LINE_MAX 8192

/* Read the next line of f (path names it in messages) into line, of at
 * least CONFFILE_LINE_MAX + 1 bytes, without its newline; *no counts the
 * lines read. 1: a line; 0: the end of the file (a last line without a
 * newline is a line); TS_EINVAL: a line longer than CONFFILE_LINE_MAX
 * (its rest would otherwise be read as a line of its own) or one holding
 * a NUL byte (the string would end there), "PATH:N: ..."; TS_EIO: reading
 * failed. */
int conffile_line(FILE *f, const char *path, char *line, int *no, char *err, size_t errlen);

/* Cut line at its comment: a '#' at the start of the line or after a
 * space or tab. A '#' inside a word is part of the value (a path such as
 * /srv/run#2/tsimoa.db was cut to /srv/run without a word). */
void conffile_cut_comment(char *line);

/* The keys of one file so far. Zero it before the first line. */
typedef struct {
    char key[CONFFILE_MAX_KEYS][64];
    int line[CONFFILE_MAX_KEYS];
    size_t n;
} conffile_keys;

/* Note key on line; returns the line it was first given on if it was
 * given before (a duplicate), else 0. Keys past CONFFILE_MAX_KEYS, or
 * longer than 63 bytes, are not tracked (the caller refuses those as
 * unknown anyway). */
int conffile_seen(conffile_keys *k, const char *key, int line);

#endif
