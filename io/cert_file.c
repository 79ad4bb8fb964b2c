#include "cert_file.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <zmq.h>

int vib_cert_load(const char *path, bool secret, vib_zcert *out, vib_error *err)
{
    memset(out, 0, sizeof *out);
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
        return vib_fail(err, VIB_EINVAL, "%s: cannot open: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fd, &st)) {
        int e = errno;
        close(fd);
        return vib_fail(err, VIB_EINVAL, "%s: cannot stat: %s", path, strerror(e));
    }
    if (!S_ISREG(st.st_mode)) {
        close(fd);
        return vib_fail(err, VIB_EINVAL, "%s: not a regular file%s", path,
                        S_ISDIR(st.st_mode) ? " (a directory)" : "");
    }
    if (st.st_size > VIB_ZCERT_TEXT_MAX) {
        close(fd);
        return vib_fail(err, VIB_EINVAL, "%s: larger than %d bytes: not a certificate", path,
                        VIB_ZCERT_TEXT_MAX);
    }
    char *text = malloc(VIB_ZCERT_TEXT_MAX + 1);
    if (!text) {
        close(fd);
        return vib_fail(err, VIB_ENOMEM, "%s: out of memory", path);
    }
    size_t len = 0;
    int rc = VIB_OK;
    for (;;) {
        ssize_t got = read(fd, text + len, VIB_ZCERT_TEXT_MAX + 1 - len);
        if (got < 0 && errno == EINTR)
            continue;
        if (got < 0) {
            rc = vib_fail(err, VIB_EINVAL, "%s: cannot read: %s", path, strerror(errno));
            break;
        }
        if (got == 0)
            break;
        len += (size_t)got;
        if (len > VIB_ZCERT_TEXT_MAX) {
            rc = vib_fail(err, VIB_EINVAL, "%s: larger than %d bytes: not a certificate", path,
                          VIB_ZCERT_TEXT_MAX);
            break;
        }
    }
    close(fd);
    int line = 0;
    vib_error perr;
    if (!rc && vib_zcert_parse(text, len, out, &line, &perr)) {
        if (line)
            rc = vib_fail(err, VIB_EINVAL, "%s:%d: %s", path, line, perr.msg);
        else
            rc = vib_fail(err, VIB_EINVAL, "%s: %s", path, perr.msg);
    }
    explicit_bzero(text, len);
    free(text);
    if (rc)
        return rc;
    if (secret && !out->has_secret) {
        memset(out, 0, sizeof *out);
        return vib_fail(err, VIB_EINVAL, "%s: curve: no secret-key (a public certificate where "
                        "the secret one is needed)", path);
    }
    if (secret && (st.st_mode & 077)) {
        explicit_bzero(out, sizeof *out);
        return vib_fail(err, VIB_EINVAL, "%s: a secret certificate readable by group or others "
                        "(mode %04o): chmod 600 it", path, (unsigned)(st.st_mode & 07777));
    }
    if (!secret && out->has_secret) {
        explicit_bzero(out, sizeof *out);
        return vib_fail(err, VIB_EINVAL, "%s: holds a secret-key: a public certificate must "
                        "not (give the NAME.key file, never NAME.key_secret)", path);
    }
    if (secret) {
        char sec[VIB_Z85_KEY_LEN + 1], pub[VIB_Z85_KEY_LEN + 1], want[VIB_Z85_KEY_LEN + 1];
        vib_z85_encode_key(out->secret_key, sec);
        vib_z85_encode_key(out->public_key, pub);
        int bad = zmq_curve_public(want, sec) != 0;
        explicit_bzero(sec, sizeof sec);
        if (bad) {
            explicit_bzero(out, sizeof *out);
            return vib_fail(err, VIB_EINVAL, "%s: cannot derive the public key: %s", path,
                            zmq_strerror(errno));
        }
        if (strcmp(want, pub)) {
            explicit_bzero(out, sizeof *out);
            return vib_fail(err, VIB_EINVAL, "%s: curve: public-key is not the public key of "
                            "secret-key (a damaged or edited certificate)", path);
        }
    }
    return VIB_OK;
}

static int write_new(const char *path, mode_t mode, const char *text, size_t len,
                     vib_error *err)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
    if (fd < 0)
        return vib_fail(err, VIB_EINVAL, "%s: cannot create: %s%s", path, strerror(errno),
                        errno == EEXIST ? " (keys are never overwritten: remove it first)" : "");
    int rc = VIB_OK;
    if (fchmod(fd, mode))   /* the umask must not loosen nor tighten what was asked */
        rc = vib_fail(err, VIB_EINVAL, "%s: chmod: %s", path, strerror(errno));
    for (size_t done = 0; !rc && done < len;) {
        ssize_t w = write(fd, text + done, len - done);
        if (w < 0 && errno == EINTR)
            continue;
        if (w < 0)
            rc = vib_fail(err, VIB_EINVAL, "%s: cannot write: %s", path, strerror(errno));
        else
            done += (size_t)w;
    }
    if (!rc && fsync(fd))
        rc = vib_fail(err, VIB_EINVAL, "%s: fsync: %s", path, strerror(errno));
    if (close(fd) && !rc)
        rc = vib_fail(err, VIB_EINVAL, "%s: close: %s", path, strerror(errno));
    if (rc)
        unlink(path);
    return rc;
}

int vib_cert_generate(const char *base, vib_zcert *out, vib_error *err)
{
    memset(out, 0, sizeof *out);
    char secret_path[4096];
    if (snprintf(secret_path, sizeof secret_path, "%s_secret", base) >= (int)sizeof secret_path)
        return vib_fail(err, VIB_EINVAL, "%s: name too long", base);
    char pub[VIB_Z85_KEY_LEN + 1], sec[VIB_Z85_KEY_LEN + 1];
    if (zmq_curve_keypair(pub, sec))
        return vib_fail(err, VIB_EINVAL, "cannot make a CURVE key pair: %s (libzmq without "
                        "libsodium?)", zmq_strerror(errno));
    vib_error e;
    int rc = vib_z85_decode_key(pub, VIB_Z85_KEY_LEN, out->public_key, &e) ||
             vib_z85_decode_key(sec, VIB_Z85_KEY_LEN, out->secret_key, &e);
    explicit_bzero(sec, sizeof sec);
    if (rc)
        return vib_fail(err, VIB_EINVAL, "libzmq gave a key that is not Z85: %s", e.msg);
    out->has_secret = true;
    char stamp[64];
    time_t now = time(NULL);
    struct tm tm;
    if (!localtime_r(&now, &tm) || !strftime(stamp, sizeof stamp, "%Y-%m-%d %H:%M:%S", &tm))
        snprintf(stamp, sizeof stamp, "?");
    char text[1024];
    int n = vib_zcert_format(out, false, stamp, text, sizeof text);
    if (n < 0 || (rc = write_new(base, 0644, text, (size_t)n, err))) {
        explicit_bzero(out, sizeof *out);
        return n < 0 ? vib_fail(err, VIB_ERANGE, "certificate text too long") : rc;
    }
    n = vib_zcert_format(out, true, stamp, text, sizeof text);
    rc = n < 0 ? vib_fail(err, VIB_ERANGE, "certificate text too long")
               : write_new(secret_path, 0600, text, (size_t)n, err);
    explicit_bzero(text, sizeof text);
    if (rc) {
        unlink(base);   /* no half pair */
        explicit_bzero(out, sizeof *out);
    }
    return rc;
}

int vib_cert_server_key(const char *arg, uint8_t key[VIB_CURVE_KEY_BYTES], vib_error *err)
{
    vib_error zerr;
    if (access(arg, F_OK) != 0) {
        if (strlen(arg) != VIB_Z85_KEY_LEN)
            return vib_fail(err, VIB_EINVAL, "--server-key %.200s: neither a file nor a key of "
                            "%d Z85 characters", arg, VIB_Z85_KEY_LEN);
        if (vib_z85_decode_key(arg, VIB_Z85_KEY_LEN, key, &zerr))
            return vib_fail(err, VIB_EINVAL, "--server-key: %s", zerr.msg);
        return VIB_OK;
    }
    vib_zcert c;
    int rc = vib_cert_load(arg, false, &c, err);
    if (!rc)
        memcpy(key, c.public_key, VIB_CURVE_KEY_BYTES);
    return rc;
}
