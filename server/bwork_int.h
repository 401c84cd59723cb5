/* bwork_int.h - what bwork.c (the worker side's peers) and bjob.c (their
 * jobs) share. Not for use outside server/. */
#ifndef TS_BWORK_INT_H
#define TS_BWORK_INT_H

#include "server/broker_int.h"

/* bwork.c */
/* Send [id][(empty)][body] on a ROUTER; the body is handed to ZeroMQ and
 * freed (own) or copied. 0, or -1 (peer gone / HWM). */
int bwork_send(void *sock, const unsigned char *id, size_t idlen, int empty, char *body,
               size_t len, int own);
int bwork_send_msg(broker_t *b, const unsigned char *id, size_t idlen, proto_msg *m);
void bwork_send_disconnect(broker_t *b, const unsigned char *id, size_t idlen, const char *why);
void bwork_hex(const unsigned char *id, size_t idlen, char *buf, size_t len);
void bwork_idstr(const bworker *w, char *buf, size_t len);
/* A ring of job ids whose lease ended: remember one, recall one. */
void bwork_remember(uint64_t *ring, size_t *n, uint64_t job);
int bwork_recalls(const uint64_t *ring, size_t n, uint64_t job);
/* The stranger with this identity (created when create is set; NULL if
 * none or out of memory). */
bpeer *bwork_stranger(broker_t *b, const unsigned char *id, size_t idlen, int create);
/* Remove a worker, its jobs re-queued (charge: a row it held alone is
 * charged an attempt); ban: its later messages are ignored. */
void bwork_remove_as(broker_t *b, bworker *w, int charge, int ban, const char *why);
void bwork_remove(broker_t *b, bworker *w, const char *why);

/* bjob.c */
void bjob_unlink(broker_t *b, bjob *j);
void bjob_free(bjob *j);
/* A job whose lease ended: its rows back to the queue (bjob.c). */
void bjob_requeue(broker_t *b, bjob *j, int charge, const char *why);
/* A result or a reject from a peer (w NULL: not a worker). Returns -1 if
 * the result does not fit its study's model (err says why; the caller
 * drops the worker), else 0 (accepted, ignored or refused). */
int bjob_on_result(broker_t *b, bworker *w, const unsigned char *id, size_t idlen,
                   const proto_msg *m, char *err, size_t errlen);
void bjob_on_reject(broker_t *b, bworker *w, const unsigned char *id, size_t idlen,
                    const proto_msg *m);
/* Does w fly model m (announced with the broker's digest)? */
int bjob_flies(const bworker *w, const model_t *m);
/* Timeouts and jobs of studies that ended. */
void bjob_tick(broker_t *b, double now);

#endif
