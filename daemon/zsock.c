#include "zsock.h"

#include <errno.h>
#include <stddef.h>

#include <zmq.h>

void *vibd_zsock_bind(void *zctx, int type, const char *role, const char *endpoint,
                      int64_t maxmsg, vib_error *err)
{
    void *s = zmq_socket(zctx, type);
    if (!s) {
        vib_fail(err, VIB_ENOMEM, "%s %s: socket: %s", role, endpoint, zmq_strerror(errno));
        return NULL;
    }
    int linger = 0;
    zmq_setsockopt(s, ZMQ_LINGER, &linger, sizeof linger);
    if (zmq_setsockopt(s, ZMQ_MAXMSGSIZE, &maxmsg, sizeof maxmsg) ||
        zmq_bind(s, endpoint)) {
        vib_fail(err, VIB_EINVAL, "%s = %s: cannot bind: %s", role, endpoint,
                 zmq_strerror(errno));
        zmq_close(s);
        return NULL;
    }
    return s;
}

void vibd_zsock_close(void *sock)
{
    if (sock)
        zmq_close(sock);
}

int vibd_zsock_last_endpoint(void *sock, char *buf, size_t cap)
{
    size_t len = cap;
    if (zmq_getsockopt(sock, ZMQ_LAST_ENDPOINT, buf, &len))
        return -1;
    if (cap)
        buf[cap - 1] = 0;
    return 0;
}
