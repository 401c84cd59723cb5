/* wsend.c - see wsend.h. */
#include "worker/wsend.h"

#include "base/err.h"
#include "core/study.h"
#include "model/model.h"
#include "model/registry.h"
#include "worker/worker_log.h"

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <zmq.h>

static void s_free_frame(void *data, void *hint)
{
    (void)hint;
    free(data);
}

/* Send an encoded message: its header (buf, len; freed here) and, when
 * data is not NULL, a data frame handed to ZeroMQ as it is (not copied;
 * freed by ZeroMQ once sent). 0 or -1 (the broker is not taking
 * messages). */
static int s_send_frames(void *sock, int log_level, proto_type type, char *buf, size_t len,
                         void *data, size_t dlen)
{
    int more = data != NULL;
    zmq_msg_t frame;
    if (more && zmq_msg_init_data(&frame, data, dlen, s_free_frame, NULL) != 0) {
        free(buf);
        free(data);
        return -1;
    }
    for (int part = 0; part < 1 + more;) {
        if ((part ? zmq_msg_send(&frame, sock, 0)
                  : zmq_send(sock, buf, len, more ? ZMQ_SNDMORE : 0)) >= 0) {
            part++;
            continue;
        }
        if (errno == EINTR)
            continue;
        if (errno == EAGAIN) { /* its send timeout: no connection took it */
            int ms = 0;
            size_t ml = sizeof ms;
            zmq_getsockopt(sock, ZMQ_SNDTIMEO, &ms, &ml);
            worker_log(log_level, WLOG_WARN, "sending %s failed: no connection to the broker "
                       "took it within %d ms (the broker is down or unreachable, or refused "
                       "this worker's connection)", proto_type_name(type), ms);
        } else
            worker_log(log_level, WLOG_WARN, "sending %s failed: %s", proto_type_name(type),
                       zmq_strerror(errno));
        free(buf);
        if (more)
            zmq_msg_close(&frame); /* frees data */
        return -1;
    }
    free(buf); /* the data frame is ZeroMQ's now */
    return 0;
}

int wsend_msg(void *sock, int log_level, const proto_msg *m)
{
    char *buf = NULL;
    size_t len = 0;
    char err[TS_ERRLEN];
    if (proto_encode(m, &buf, &len, err, sizeof err) != TS_OK) {
        worker_log(log_level, WLOG_ERROR, "cannot encode %s: %s", proto_type_name(m->type), err);
        return -1;
    }
    return s_send_frames(sock, log_level, m->type, buf, len, NULL, 0);
}

int wsend_result(void *sock, int log_level, proto_msg *res)
{
    char *buf = NULL;
    size_t len = 0, dlen = 0;
    char err[TS_ERRLEN];
    if (proto_encode_result_inplace(res, &buf, &len, &dlen, err, sizeof err) != TS_OK) {
        worker_log(log_level, WLOG_ERROR, "cannot encode %s: %s", proto_type_name(res->type),
                   err);
        return -1;
    }
    void *data = res->rows.out;
    res->rows.out = NULL;
    return s_send_frames(sock, log_level, res->type, buf, len, data, dlen);
}

int wsend_simple(void *sock, int log_level, proto_type t, const char *message)
{
    proto_msg m;
    proto_msg_init(&m, t);
    if (message)
        snprintf(m.message, sizeof m.message, "%s", message);
    int rc = wsend_msg(sock, log_level, &m);
    proto_msg_clear(&m);
    return rc;
}

size_t wsend_job_rows(const worker_conf *c)
{
    size_t n = c->max_rows > 0 ? (size_t)c->max_rows : PROTO_DEF_ROWS_PER_MSG;
    for (size_t i = 0; i < model_count() && i < PROTO_MAX_MODELS; i++) {
        size_t no = model_at(i)->noutputs;
        if (no > 0 && n > PROTO_MAX_CELLS / no)
            n = PROTO_MAX_CELLS / no;
    }
    return n > 0 ? n : 1;
}

int wsend_ready(void *sock, int log_level, int capacity, size_t max_rows)
{
    proto_msg m;
    proto_model models[PROTO_MAX_MODELS];
    size_t nm = model_count() < PROTO_MAX_MODELS ? model_count() : PROTO_MAX_MODELS;

    proto_msg_init(&m, PROTO_READY);
    m.capacity = (uint32_t)capacity;
    m.max_rows = (uint32_t)max_rows;
    snprintf(m.generator, sizeof m.generator, "%s", study_generator());
    for (size_t i = 0; i < nm; i++) {
        snprintf(models[i].name, sizeof models[i].name, "%s", model_at(i)->name);
        snprintf(models[i].digest, sizeof models[i].digest, "%s", model_digest(model_at(i)));
    }
    if (model_count() > nm)
        worker_log(log_level, WLOG_WARN, "announcing %zu of %zu models (the protocol's limit)",
                   nm, model_count());
    m.nmodels = nm;
    m.models = models;
    int rc = wsend_msg(sock, log_level, &m);
    m.models = NULL; /* not ours to free */
    m.nmodels = 0;
    proto_msg_clear(&m);
    return rc;
}
