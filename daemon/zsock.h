/* ZeroMQ socket set-up shared by the daemon's sockets: bound, LINGER 0 (a
 * stopping daemon does not wait for vanished peers), ZMQ_MAXMSGSIZE on every
 * socket that receives (a larger frame drops the connection before it is
 * buffered), and errors that name the role and the endpoint. */
#ifndef VIBD_ZSOCK_H
#define VIBD_ZSOCK_H

#include <stddef.h>
#include <stdint.h>

#include "error.h"

/* role: "query", "publish", "ingest".  maxmsg: bytes per received frame. */
void *vibd_zsock_bind(void *zctx, int type, const char *role, const char *endpoint,
                      int64_t maxmsg, vib_error *err);
void vibd_zsock_close(void *sock);

/* The endpoint actually bound ("tcp://127.0.0.1:40123" for a "*" port). */
int vibd_zsock_last_endpoint(void *sock, char *buf, size_t cap);

#endif
