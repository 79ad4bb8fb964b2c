/* vibd --proxy: several vibd instances seen as one service (docs/deployment.md,
 * docs/protocol.md "Proxy").
 *
 * Spectra: an XSUB socket connects to every instance's publish endpoint and an
 * XPUB socket is bound where subscribers connect; zmq_proxy_steerable joins
 * the two in a thread of its own (subscriptions travel up, messages down),
 * steered through a PAIR socket: STATISTICS for status, TERMINATE to stop.
 *
 * Queries: a ROUTER bound where clients send requests, served by the main
 * thread's zmq_poll loop, and one DEALER per instance connected to its query
 * endpoint.  list and status go to every instance and the answers are merged;
 * a command naming a channel goes to the instance that owns it (a map learned
 * from list answers, asked again on a miss and every refresh_s) and its reply
 * frames come back unchanged; replay goes to the instance named by an
 * "instance" argument.  Every request sent to an instance is answered: by the
 * instance, or with an error when it is not connected, has too many requests
 * under way (inflight) or does not answer within timeout_ms; a slow or dead
 * instance never holds up the others.
 *
 * Exit codes as vibd's: 0 ok (also after SIGTERM/SIGINT), 1 a bad
 * configuration or an endpoint that cannot be bound, 2 bad arguments. */
#ifndef VIBD_PROXY_H
#define VIBD_PROXY_H

/* The whole program for `vibd --proxy -c FILE [--check]`: argv as main's. */
int vibd_proxy_main(int argc, char **argv);

#endif
