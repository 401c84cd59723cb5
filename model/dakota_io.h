/* dakota_io.h - Dakota's file formats for analysis drivers: the parameters
 * file Dakota writes before each evaluation and the results file the
 * driver writes back. Existing Dakota drivers read the first and write
 * the second; with these two functions tsimoa runs them unchanged.
 *
 * Parameters file (Dakota User's Manual, "Dakota Parameters File Data
 * Formats", standard and APREPRO; layout as Dakota's
 * StandardParametersFileWriter writes it, 6.16 and newer): blocks of
 * "<count> <tag>" followed by "<value> <label>" lines, in this order:
 *
 *                                           2 variables
 *                       1.500000000000000e+00 x1
 *                       1.500000000000000e+00 x2
 *                                           1 functions
 *                                           1 ASV_1:f
 *                                           2 derivative_variables
 *                                           1 DVV_1:x1
 *                                           2 DVV_2:x2
 *                                           0 analysis_components
 *                                           1 eval_id
 *                                           0 metadata
 *
 * Every field is 21 blanks and the value right-aligned in a field of
 * (precision + 7) characters, then one blank and the label. Dakota
 * writes reals with 16 significant digits ("%.15e"); that does not always
 * give back the same double, so by default these files carry 17 digits
 * ("%.16e", one character wider), which do. digits = 16 reproduces
 * Dakota's files byte for byte. Every function value is requested
 * (ASV 1), every variable is a derivative variable, no metadata.
 *
 * Results file ("Dakota Results File Data Format"): one value per
 * function in order, each optionally followed by a label, separated by
 * white space. A failed evaluation is reported with the word "fail" (any
 * case; Dakota's failure capturing checks the file's first word): here a
 * word beginning with "fail" where a value is due, or the word "fail"
 * itself after a value, anywhere in the file. Gradients and Hessians are
 * never requested, so none may follow.
 *
 * Pure functions over buffers, plus one helper each that writes or reads
 * a file. Errors follow base/err.h and name the file and line. */
#ifndef TS_DAKOTA_IO_H
#define TS_DAKOTA_IO_H

#include <stddef.h>

enum {
    DAKOTA_STANDARD = 0, /* "<value> <label>" lines */
    DAKOTA_APREPRO = 1   /* "{ <label> = <value> }" lines */
};

/* The largest results file read (bytes); a bigger one is an error. */
#define DAKOTA_RESULTS_MAX (1u << 20)

typedef struct {
    int format;                  /* DAKOTA_STANDARD or DAKOTA_APREPRO */
    int digits;                  /* significant digits of reals: 16 (as
                                  * Dakota) or 17 (exact); 0 means 17 */
    size_t nvars;
    const char *const *var_names; /* descriptors: no blanks, not empty */
    const double *vars;
    size_t nfns;
    const char *const *fn_names;  /* response descriptors, same rules */
    size_t ncomps;                /* analysis components (may be 0) */
    const char *const *comps;     /* one line each: no newline */
    const char *driver;           /* name in the AC_i:driver tags */
    const char *eval_id;          /* "1", or hierarchical "4:9:2" */
} dakota_params;

/* Format the parameters file into a new buffer *out (NUL-terminated,
 * *len bytes; the caller frees it). TS_EINVAL names a descriptor or
 * string that cannot be written (empty, blanks, newline); TS_ENOMEM. */
int dakota_params_format(const dakota_params *p, char **out, size_t *len,
                         char *err, size_t errlen);

/* Format and write to path (created or truncated, mode 0644). TS_EIO
 * names the path and the reason. */
int dakota_params_write(const char *path, const dakota_params *p,
                        char *err, size_t errlen);

/* Parse a results file's text (len bytes, not necessarily NUL-terminated)
 * into out[nfns]. name is the file's name for messages. labeled != 0
 * requires every value's label to equal its function's name (Dakota's
 * "labeled" results); otherwise labels are optional and not checked,
 * except that one naming another function (values out of order) is an
 * error.
 * Returns TS_OK; TS_EMODEL when the driver reported a failure ("fail");
 * TS_EINVAL for a wrong count, a word that is not a number, a wrong
 * label, or a NUL byte - each message names the file and line. */
int dakota_results_parse(const char *text, size_t len, const char *name,
                         size_t nfns, const char *const *fn_names,
                         int labeled, double *out, char *err,
                         size_t errlen);

/* Read path and parse it as above. TS_ENOTFOUND when the file does not
 * exist, TS_EIO when it cannot be read, TS_ELIMIT when it is larger than
 * DAKOTA_RESULTS_MAX. Messages name the file as name (the path when name
 * is NULL). */
int dakota_results_read(const char *path, const char *name, size_t nfns,
                        const char *const *fn_names, int labeled,
                        double *out, char *err, size_t errlen);

#endif
