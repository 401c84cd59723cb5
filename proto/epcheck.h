/* epcheck.h - what an endpoint string says before libzmq sees it: whether
 * only this host can reach it (CURVE is required on any other), and tcp
 * ports and hosts libzmq would take without a word and then never reach.
 * The broker's binds, the worker's configuration and the client all ask
 * here, so the three refuse the same endpoints with the same words. */
#ifndef TS_EPCHECK_H
#define TS_EPCHECK_H

/* 1 if the endpoint can only be reached from this host (ipc://, inproc://,
 * tcp:// on 127.0.0.0/8, ::1, localhost or the interface lo), 0 otherwise (a wildcard such as tcp:// then "*:5555",
 * tcp://0.0.0.0:..., an interface name or another address). */
int epcheck_is_loopback(const char *endpoint);

/* 0 if a tcp:// endpoint's port (after its last ':') is neither '*' nor a
 * number from 1 to 65535 (libzmq keeps only the low 16 bits of a larger
 * one: :99999 would be :34463 without a word); 1 otherwise, and for every
 * other transport. */
int epcheck_port_ok(const char *endpoint);

/* NULL if a tcp:// endpoint's host is well formed (and for every other
 * transport); otherwise what is wrong with it and how to write it, e.g.
 * "the IPv6 address has no closing ']' (write an IPv6 address in
 * brackets, e.g. tcp://[::1]:5556)". Refused: a host that starts with '['
 * without its ']' directly before the last ':' (the ':PORT'), an empty
 * host ("tcp://:5556", "tcp://[]:5556"), a '[' or ']' in a host not in
 * brackets, and an IPv6 address not in brackets ("tcp://::1:5556": hex
 * digits, ':' and '.'; which ':' starts the port is a guess). libzmq
 * connects to such an endpoint without an error and then never reaches
 * anything; its bind says "No such device". Only the part
 * after a "SOURCE;" prefix is judged. */
const char *epcheck_host_problem(const char *endpoint);

#endif
