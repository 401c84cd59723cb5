/* wjob.h - what a worker needs to fly a job of protocol version 3: the
 * study specs the broker sent it, parsed and kept by digest (at most
 * PROTO_SPEC_CACHE, the least recently used dropped first), and a job's
 * inputs generated from its spec with the broker's own code
 * (core/study.h study_rows): the rows a version-2 broker would have sent,
 * bit for bit. The slow parts - a spec that takes seconds to parse, a
 * quasi-random sequence stepped to far rows - call the worker's tick (its
 * heartbeat) as they go. */
#ifndef TS_WJOB_H
#define TS_WJOB_H

#include "core/study.h"
#include "proto/proto.h"

#include <stddef.h>
#include <stdint.h>

typedef struct wspecs wspecs;

/* A new, empty cache; NULL when out of memory. */
wspecs *wspecs_new(void);
/* Free the cache and every parsed spec; accepts NULL, sets *c = NULL. */
void wspecs_free(wspecs **c);
/* Specs kept now. */
size_t wspecs_count(const wspecs *c);

/* The parsed spec of a job: the spec text the job carries, parsed and
 * kept (replacing an older one with the same digest), else the one kept
 * under the job's digest. Returns TS_OK with *out (owned by the cache;
 * valid until the cache drops it), or TS_EINVAL with code set to the
 * reject code - "unknown_spec" (no spec with that digest is kept),
 * "bad_spec" (the text does not parse here: the message gives the
 * parser's reason) or "bad_rows" (the spec has no rows: a composite
 * kind) - and msg saying what and how to fix it. */
int wspecs_get(wspecs *c, const proto_msg *job, study_t **out, char *code, size_t codelen,
               char *msg, size_t msglen);

/* TS_OK if every row of rows[n] (increasing, as a job lists them) is one
 * of study st's; else TS_EINVAL with the message wjob_inputs would give
 * (checked up front, so that a job is not flown in part and then
 * rejected). */
int wjob_rows_ok(const study_t *st, const uint64_t *rows, size_t n, char *err, size_t errlen);

/* The inputs of rows[n] (increasing, as a job lists them) of study st
 * into in[n * nparams] (nparams of st's model), run by run of consecutive
 * rows. TS_EINVAL with a message if a row is past the study's rows. */
int wjob_inputs(const study_t *st, const uint64_t *rows, size_t n, double *in, char *err,
                size_t errlen);

/* Called by wjob_inputs_ticked every WJOB_ADVANCE_STEP points while a
 * quasi-random sequence is stepped to a job's rows (study_rows_advance: a
 * row 10^9 points ahead is seconds of work, 2^53 points years): the
 * worker's heartbeat. Returns nonzero to give the job up (a stop signal). */
typedef int (*wjob_tick)(void *arg);
#define WJOB_ADVANCE_STEP ((uint64_t)1 << 16)

/* wjob_inputs with tick(arg) called between steps of the sequence (tick
 * may be NULL). TS_ELIMIT with a message if tick asked to give up. */
int wjob_inputs_ticked(const study_t *st, const uint64_t *rows, size_t n, double *in,
                       wjob_tick tick, void *arg, char *err, size_t errlen);

/* wspecs_get with tick(arg) every WJOB_PARSE_TICK_MS while the spec the
 * job carries is parsed (on a thread of its own: a correlated Latin
 * hypercube's spec takes seconds); tick's answer is ignored, a parse is
 * bounded. tick may be NULL. */
#define WJOB_PARSE_TICK_MS 50
int wspecs_get_ticked(wspecs *c, const proto_msg *job, wjob_tick tick, void *arg, study_t **out,
                      char *code, size_t codelen, char *msg, size_t msglen);

#endif
