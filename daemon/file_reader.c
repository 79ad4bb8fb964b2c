#include "file_reader.h"

#include <errno.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <sndfile.h>

struct vibd_file_reader {
    SNDFILE *sf;
    char path[4096];
    vibd_file_info info;
    uint64_t frames_read;   /* in this pass */
};

/* libsndfile clamps the data length of a truncated file to what is there and
 * only notes it in its log, e.g. "data : 40000 (should be 19978)". */
static bool header_claims_more(SNDFILE *sf)
{
    static char log[16384];   /* one thread; too large for the stack */
    log[0] = 0;
    sf_command(sf, SFC_GET_LOG_INFO, log, sizeof log);
    char *save = NULL;
    for (char *line = strtok_r(log, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        bool data_chunk = !strncmp(line, "data", 4) || !strncmp(line, "SSND", 4);
        if (data_chunk && strstr(line, "should be"))
            return true;
    }
    return false;
}

static void format_name(int format, char *out, size_t len)
{
    SF_FORMAT_INFO major = {.format = format & SF_FORMAT_TYPEMASK};
    SF_FORMAT_INFO sub = {.format = format & SF_FORMAT_SUBMASK};
    bool ok_major = sf_command(NULL, SFC_GET_FORMAT_INFO, &major, sizeof major) == 0;
    bool ok_sub = sf_command(NULL, SFC_GET_FORMAT_INFO, &sub, sizeof sub) == 0;
    snprintf(out, len, "%s, %s", ok_major ? major.name : "?", ok_sub ? sub.name : "?");
}

vibd_file_reader *vibd_file_reader_open(const char *path, vib_error *err)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        vib_fail(err, VIB_EINVAL, "%s: %s", path, strerror(errno));
        return NULL;
    }
    if (!S_ISREG(st.st_mode)) {
        vib_fail(err, VIB_EINVAL, "%s: not a regular file", path);
        return NULL;
    }
    if (access(path, R_OK) != 0) {
        vib_fail(err, VIB_EINVAL, "%s: %s", path, strerror(errno));
        return NULL;
    }
    SF_INFO sfi = {0};
    SNDFILE *sf = sf_open(path, SFM_READ, &sfi);
    if (!sf) {
        /* Found regular and readable: libsndfile's "does not exist" (its
         * reaction to a probe that read garbage) would mislead. */
        const char *why = sf_strerror(NULL);
        if (strstr(why, "does not exist"))
            why = "unrecognised or damaged data";
        vib_fail(err, VIB_EDATA, "%s: not a sound file libsndfile can read (%s)", path, why);
        return NULL;
    }
    vibd_file_reader *r = calloc(1, sizeof *r);
    if (!r) {
        sf_close(sf);
        vib_fail(err, VIB_ENOMEM, "%s: out of memory", path);
        return NULL;
    }
    r->sf = sf;
    snprintf(r->path, sizeof r->path, "%s", path);
    r->info.fs = sfi.samplerate;
    r->info.channels = sfi.channels > 0 ? (unsigned)sfi.channels : 0;
    r->info.frames = sfi.frames > 0 ? (uint64_t)sfi.frames : 0;
    format_name(sfi.format, r->info.format, sizeof r->info.format);
    const char *problem = NULL;
    if (sfi.samplerate <= 0)
        problem = "no valid sample rate";
    else if (sfi.channels <= 0)
        problem = "no channels";
    else if (header_claims_more(sf))
        problem = "truncated: its header announces more data than the file holds";
    if (problem) {
        vib_fail(err, VIB_EDATA, "%s: %s", path, problem);
        vibd_file_reader_close(r);
        return NULL;
    }
    sf_command(sf, SFC_SET_NORM_DOUBLE, NULL, SF_TRUE);
    return r;
}

void vibd_file_reader_close(vibd_file_reader *r)
{
    if (!r)
        return;
    sf_close(r->sf);
    free(r);
}

const vibd_file_info *vibd_file_reader_info(const vibd_file_reader *r) { return &r->info; }

long vibd_file_reader_read(vibd_file_reader *r, double *buf, size_t max_frames, vib_error *err)
{
    sf_count_t got = sf_readf_double(r->sf, buf, (sf_count_t)max_frames);
    if (got < 0 || sf_error(r->sf) != SF_ERR_NO_ERROR)
        return vib_fail(err, VIB_EDATA, "%s: read error at frame %llu: %s", r->path,
                        (unsigned long long)r->frames_read, sf_strerror(r->sf));
    r->frames_read += (uint64_t)got;
    if (got == 0 && r->frames_read < r->info.frames)
        return vib_fail(err, VIB_EDATA, "%s: truncated: the data end at frame %llu of %llu",
                        r->path, (unsigned long long)r->frames_read,
                        (unsigned long long)r->info.frames);
    return (long)got;
}

int vibd_file_reader_rewind(vibd_file_reader *r, vib_error *err)
{
    if (sf_seek(r->sf, 0, SEEK_SET) != 0)
        return vib_fail(err, VIB_EDATA, "%s: cannot go back to the start: %s", r->path,
                        sf_strerror(r->sf));
    r->frames_read = 0;
    return VIB_OK;
}
