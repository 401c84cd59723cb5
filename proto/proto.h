/* proto.h - tsimoa's wire format: every message the broker, the workers and
 * the clients exchange, its fields, the protocol version and the limits;
 * encode, decode and validate. Nothing else builds or parses protocol JSON.
 *
 * A message is a JSON header frame holding one object with the protocol
 * version "v" and the message "type" (docs/PROTOCOL.md gives every field);
 * a result and a results page (a `tables` reply with rows) add one data
 * frame of little-endian IEEE-754 doubles and status bytes
 * (proto_encode_msg / proto_decode_msg). The broker's ROUTER
 * sockets see [identity, (empty,) header (, data)]; DEALER peers send just
 * [header (, data)] (a REQ peer's empty delimiter is accepted and echoed).
 * The worker side follows the ZeroMQ guide's Paranoid Pirate / Majordomo
 * (RFC 7) pattern: ready, job, result, reject, heartbeat both ways,
 * disconnect.
 *
 * Jobs carry row numbers (as ranges) and the digest of the study's spec,
 * not inputs: rows are a pure function of (spec, row number), and a worker
 * generates them itself with the broker's code (core/study.h). The spec
 * text rides along on the first job of that digest to a worker. Results
 * carry the outputs in the data frame. Results pages for clients carry
 * the column names once in the header and their numbers in a data frame
 * too (the nominal inputs, the input columns that vary, the outputs,
 * status bytes). Every double arrives bit for bit.
 *
 * Ownership: proto_decode fills a proto_msg that the caller releases with
 * proto_msg_clear; proto_encode returns a malloc'd buffer the caller frees.
 * Decoding validates everything (types, ranges, sizes, unknown fields,
 * non-finite numbers, trailing bytes) and fails with TS_EINVAL or
 * TS_ELIMIT and a message naming the field; it never asserts. */
#ifndef TS_PROTO_H
#define TS_PROTO_H

#include <stddef.h>
#include <stdint.h>

#include <cjson/cJSON.h>

/* Version 4: a results page (a `tables` reply with rows) as a JSON header
 * + a binary data frame, the analysis tables only on the page at offset 0.
 * Version 3: jobs as spec digest + row ranges (the spec sent once per
 * worker), results as a JSON header + a binary data frame, reject, and
 * ready.generator; pages as base64 JSON row blocks. Version 2 had inputs
 * in every job and base64 results; version 1 model names without
 * digests. A peer accepts its own version only. */
#define PROTO_VERSION 4

/* Hard ceilings (configuration may lower, never raise them). */
#define PROTO_MAX_FRAMES 4            /* identity, optional empty, header, data (results, pages) */
#define PROTO_MAX_MSG_BYTES (64u << 20) /* 64 MiB: ceiling for max_msg */
#define PROTO_MAX_COLS 256            /* inputs or outputs per row */
#define PROTO_MAX_NAME 64             /* column, model, status name bytes */
#define PROTO_MAX_REASON 512          /* failure reason, error message bytes */
#define PROTO_MAX_REQ 64              /* request tag bytes */
#define PROTO_MAX_ROW ((uint64_t)1 << 53) /* row numbers are < 2^53 */
#define PROTO_MAX_CELLS 4000000       /* rows x inputs (or outputs) per message */
#define PROTO_MAX_MODELS 64           /* models one worker announces */
#define PROTO_DIGEST_HEX 64           /* a model or spec digest: SHA-256 as lower-case hex */
#define PROTO_MAX_GENERATOR 128       /* ready.generator bytes */
#define PROTO_MAX_STATUSES 255        /* distinct failure statuses in one result */
#define PROTO_SPEC_CACHE 8            /* parsed specs a worker keeps (the broker
                                         sends a spec again once it may be gone) */

/* Defaults (conf/broker.conf). */
#define PROTO_DEF_MSG_BYTES (16u << 20) /* 16 MiB */
#define PROTO_DEF_ROWS_PER_MSG 100000
#define PROTO_DEF_HEARTBEAT_MS 1000   /* msecs between heartbeats */
#define PROTO_DEF_LIVENESS 3          /* heartbeats missed = peer lost */

typedef enum {
    PROTO_NONE = 0,
    /* client -> broker */
    PROTO_SUBMIT,     /* spec -> submitted */
    PROTO_STATUS,     /* study -> state | unknown */
    PROTO_LIST,       /* -> studies */
    PROTO_RESULTS,    /* study [rows offset limit] -> tables | unknown */
    PROTO_CANCEL,     /* study -> cancelled | unknown */
    PROTO_PING,       /* -> pong */
    /* broker -> client */
    PROTO_SUBMITTED,  /* study: stored, will run */
    PROTO_STATE,      /* info: one study's state and progress */
    PROTO_STUDIES,    /* studies[]: list of info */
    PROTO_TABLES,     /* info, tables (cJSON), optional rows (data frame) */
    PROTO_CANCELLED,  /* info after the cancel */
    PROTO_PONG,       /* version, counts */
    PROTO_ERROR,      /* code, message: the request was not accepted */
    PROTO_UNKNOWN,    /* study: the broker has never seen this id */
    /* worker <-> broker */
    PROTO_READY,      /* worker -> broker: capacity, models */
    PROTO_JOB,        /* broker -> worker: job, study, digest, rows (ranges), [spec] */
    PROTO_RESULT,     /* worker -> broker: job, study, rows + outputs/failures (data frame) */
    PROTO_HEARTBEAT,  /* both ways; broker's carries interval and liveness */
    PROTO_DISCONNECT, /* both ways: reason */
    /* client -> broker, added in version 2 */
    PROTO_DELETE,     /* study -> deleted | unknown | error (still running, a child) */
    PROTO_ANALYZE,    /* study -> state (tables stored) | unknown | error */
    /* broker -> client, added in version 2 */
    PROTO_DELETED,    /* study: removed with its rows (and its children) */
    /* worker -> broker, added in version 3 */
    PROTO_REJECT,     /* job, study, code, message: the job cannot be flown here */
    PROTO_NTYPES
} proto_type;

/* Who may send a type: used to reject a worker message on the client
 * socket and vice versa. */
enum { PROTO_FROM_CLIENT = 1, PROTO_FROM_BROKER = 2, PROTO_FROM_WORKER = 4 };

/* Study states, in the order of their life. */
typedef enum {
    PROTO_QUEUED = 0, PROTO_RUNNING, PROTO_DONE, PROTO_FAILED, PROTO_CANCELLED_STATE,
    PROTO_NSTATES
} proto_state;

/* Rows of a job, a result or a results page.
 * in[i*nin + j] is row i's input named in_names[j]; out likewise.
 * status[i] == NULL: row i flew normally; otherwise the model's status
 * name ("skipped_out", "timeout", "invalid_input", ...) and reason[i] a
 * message; its outputs are whatever the model filled (NaN = none).
 * Doubles in in/out may be NaN (an absent optional input, an output the
 * model could not give) but never infinite. */
typedef struct {
    size_t n;
    uint64_t *row;          /* n row numbers, each < PROTO_MAX_ROW, distinct */
    size_t nin;
    char **in_names;        /* nin names, or NULL when nin == 0 */
    double *in;             /* n x nin, or NULL */
    size_t nout;
    char **out_names;
    double *out;            /* n x nout, or NULL */
    char **status;          /* n entries (NULL = normal), or NULL: all normal */
    char **reason;          /* n entries parallel to status, or NULL */
    int out_borrowed;       /* out points into the decoded data frame (not freed) */
} proto_rows;

/* A model a worker announces in ready: its name and the digest of its
 * manifest and files (model/registry.h), so the broker gives it only the
 * jobs of the same version of that model as its own. */
typedef struct {
    char name[PROTO_MAX_NAME + 1];
    char digest[PROTO_DIGEST_HEX + 1]; /* 64 lower-case hex digits */
} proto_model;

/* One study as the broker reports it (state, list, tables, cancelled). */
typedef struct {
    uint64_t id;
    uint64_t parent;        /* 0 = none */
    char name[128];
    char kind[32];
    char model[PROTO_MAX_NAME];
    proto_state state;
    uint64_t rows_total;
    uint64_t rows_done;     /* rows with a stored result, failed included */
    uint64_t rows_failed;
    double rate;            /* rows/s over the study's running time */
    double elapsed;         /* s since the study started running (0 if queued) */
    double eta;             /* s left, < 0 when unknown */
    uint64_t children;      /* child studies spawned (composite kinds) */
    char message[PROTO_MAX_REASON]; /* why it failed / was cancelled, or "" */
} proto_study;

typedef struct {
    proto_type type;
    char req[PROTO_MAX_REQ + 1]; /* optional request tag, echoed in the reply */

    uint64_t study;         /* status results cancel submitted unknown job result */
    uint64_t job;           /* job result reject */
    char digest[PROTO_DIGEST_HEX + 1]; /* job: SHA-256 of the study's spec text */
    char *spec_text;        /* job: the spec text (owned, NUL-terminated), or NULL
                               when the worker has it already */
    size_t spec_len;

    cJSON *spec;            /* submit: the study spec (owned) */
    cJSON *tables;          /* tables: the analysis tables (owned; may be NULL) */

    int want_rows;          /* results: include rows */
    uint64_t offset, limit; /* results: rows page (limit 0 = broker's max) */
    uint64_t next;          /* tables: offset of the next page, 0 = last */

    uint32_t capacity;      /* ready: jobs the worker holds at once (>= 1) */
    uint32_t max_rows;      /* ready: rows per job it wants (0 = broker's choice) */
    size_t nmodels;         /* ready: models the worker flies (<= PROTO_MAX_MODELS) */
    proto_model *models;    /* owned: proto_msg_clear frees it */
    char generator[PROTO_MAX_GENERATOR + 1]; /* ready: the row generator's build
                               (core/study.h study_generator): rows are
                               bit-identical only between equal builds */

    uint32_t interval_ms;   /* heartbeat from broker: interval (0 = absent) */
    uint32_t liveness;      /* heartbeat from broker: liveness (0 = absent) */

    proto_rows rows;        /* job, result, tables (when rows were asked) */
    proto_study info;       /* state, tables, cancelled */
    size_t nstudies;        /* studies */
    proto_study *studies;

    char code[32];          /* error: "invalid", "limit", "io", "internal";
                               reject: "unknown_spec", "bad_spec", "bad_rows",
                               "stopping" */
    char message[PROTO_MAX_REASON]; /* error, disconnect, reject: what happened */

    char version[32];       /* pong: broker's program version */
    uint64_t workers;       /* pong: connected workers */
    uint64_t nstudies_total;/* pong: studies in the store */
    uint64_t slow_steps;    /* pong: loop steps over slow_step_ms since the start (0: absent) */
    double slow_step_max_ms;/* pong: the longest loop step, ms (>= 0; 0: absent) */
} proto_msg;

/* Limits a decoder enforces; proto_limits_default gives the defaults. */
typedef struct {
    size_t max_msg;         /* bytes per frame (<= PROTO_MAX_MSG_BYTES) */
    size_t max_rows;        /* rows per job / result / page */
    /* A result's outputs may be read in place from its data frame (on a
     * little-endian host, when the frame is aligned for doubles) instead
     * of copied: m->rows.out then points into the frame, which must
     * outlive the message and must not change while it is in use. Off by
     * default; the broker turns it on (it keeps the frame until the
     * message is handled). */
    int borrow_data;
} proto_limits;

void proto_limits_default(proto_limits *l);

/* Zero a message (type PROTO_NONE). This function can't fail. */
void proto_msg_init(proto_msg *m, proto_type type);

/* Free everything a message owns and zero it; m may be NULL. */
void proto_msg_clear(proto_msg *m);

/* Decode a message: the header frame hdr of hlen bytes (not
 * NUL-terminated) and, when ndata is 1, the data frame data of dlen bytes
 * (ndata > 1: too many frames). *m is initialised here; clear it
 * afterwards even on failure. from is the PROTO_FROM_* of the expected
 * sender: a type that sender may not send is rejected. A result and a
 * results page (tables with rows) must have exactly one data frame of
 * exactly the size their header announces; every other type none. l may be NULL for the defaults. Returns 0, TS_EINVAL
 * (bad JSON, version, type, field, frame) or TS_ELIMIT (too big), with a
 * message that names the field; if the header was valid JSON with a "req"
 * tag, m->req holds it so the error reply can echo it. */
int proto_decode_msg(const void *hdr, size_t hlen, const void *data, size_t dlen, int ndata,
                     int from, const proto_limits *l, proto_msg *m, char *err, size_t errlen);
/* One frame: proto_decode_msg without a data frame. */
int proto_decode(const void *buf, size_t len, int from, const proto_limits *l,
                 proto_msg *m, char *err, size_t errlen);

/* Encode *m: the header into a malloc'd buffer (*hdr, *hlen; not
 * NUL-terminated, though a NUL follows for convenience) and, for a
 * result, the data frame into another (*data, *dlen; NULL and 0 for other
 * types; data may be NULL only for types without one). Validates like the
 * decoder (so a sender cannot emit what a receiver would refuse). Returns
 * 0, TS_EINVAL, TS_ENOMEM; nothing allocated on failure. */
int proto_encode_msg(const proto_msg *m, char **hdr, size_t *hlen, void **data, size_t *dlen,
                     char *err, size_t errlen);
/* One frame: every type but a result or a results page (TS_EINVAL). */
/* A result encoded without copying its outputs: m->rows.out was made by
 * proto_result_out_alloc (room for the status bytes after the n x nout
 * doubles), the status bytes are written there, and the data frame is
 * the *dlen bytes at m->rows.out (the caller may hand the buffer on, e.g.
 * to zmq_msg_init_data with free, and set m->rows.out to NULL). The header
 * into *hdr as proto_encode_msg; the same checks and bytes. */
int proto_encode_result_inplace(const proto_msg *m, char **hdr, size_t *hlen, size_t *dlen,
                                char *err, size_t errlen);
/* A zeroed output block of n x nout doubles with room for a result's n
 * status bytes after it (proto_encode_result_inplace); free() it, or let
 * proto_rows_clear. NULL when out of memory or past the limits. */
double *proto_result_out_alloc(size_t n, size_t nout);
int proto_encode(const proto_msg *m, char **out, size_t *outlen,
                 char *err, size_t errlen);

/* The digest a job names its spec by: SHA-256 of the spec text's len
 * bytes, as PROTO_DIGEST_HEX lower-case hex digits. */
void proto_spec_digest(const char *text, size_t len, char hex[PROTO_DIGEST_HEX + 1]);

/* Rows: allocate n rows with nin inputs and nout outputs (names NULL,
 * numbers zero, status NULL); with_status allocates status/reason arrays.
 * Returns 0 or TS_ENOMEM. proto_rows_clear frees and zeroes. */
int proto_rows_alloc(proto_rows *r, size_t n, size_t nin, size_t nout,
                     int with_status);
void proto_rows_clear(proto_rows *r);

/* Set a name / status: copies s (truncated at PROTO_MAX_NAME or
 * PROTO_MAX_REASON). Return 0 or TS_ENOMEM. */
int proto_rows_set_in_name(proto_rows *r, size_t j, const char *s);
int proto_rows_set_out_name(proto_rows *r, size_t j, const char *s);
int proto_rows_set_failure(proto_rows *r, size_t i, const char *status,
                           const char *reason);

/* Names. proto_type_name(PROTO_JOB) = "job"; proto_type_from_name("job") =
 * PROTO_JOB or PROTO_NONE. proto_state_name(PROTO_RUNNING) = "running". */
const char *proto_type_name(proto_type t);
proto_type proto_type_from_name(const char *s);
const char *proto_state_name(proto_state s);
int proto_state_from_name(const char *s); /* -1 if unknown */

/* A digest: exactly PROTO_DIGEST_HEX lower-case hex digits? */
int proto_digest_ok(const char *s);

/* 64-bit ids travel as decimal strings: "1" .. "18446744073709551615".
 * proto_id_parse returns 0 or TS_EINVAL (empty, non-digit, leading zero,
 * overflow, or 0). proto_id_format writes at least 21 bytes. */
int proto_id_parse(const char *s, uint64_t *id);
void proto_id_format(uint64_t id, char buf[21]);

/* Convenience: build and encode an error reply (code, message, echoed req
 * tag). Returns like proto_encode. */
int proto_encode_error(const char *req, const char *code, const char *message,
                       char **out, size_t *outlen);

#endif
