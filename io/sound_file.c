#include "sound_file.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <sndfile.h>

struct vib_sound {
    SNDFILE *sf;
    char path[4096];
    vib_sound_info info;
    uint64_t frames_read;
    bool float32;          /* 32-bit float samples: read as floats (see vib_sound_read) */
    float *staging;        /* their read buffer, staging_frames frames */
    size_t staging_frames;
};

static bool is_integer_pcm(int format)
{
    switch (format & SF_FORMAT_SUBMASK) {
    case SF_FORMAT_PCM_S8:
    case SF_FORMAT_PCM_U8:
    case SF_FORMAT_PCM_16:
    case SF_FORMAT_PCM_24:
    case SF_FORMAT_PCM_32:
        return true;
    default:
        return false;
    }
}

/* libsndfile clamps the data length of a truncated file to what is there and
 * only notes it in its log, e.g. "data : 40000 (should be 19978)". */
static bool header_claims_more(SNDFILE *sf)
{
    char log[16384] = "";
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

static SNDFILE *open_quietly(const char *path, SF_INFO *info, bool quiet)
{
    int saved = -1;
    if (quiet) {
        fflush(stderr);
        int devnull = open("/dev/null", O_WRONLY);
        if (devnull >= 0) {
            saved = dup(STDERR_FILENO);
            dup2(devnull, STDERR_FILENO);
            close(devnull);
        }
    }
    SNDFILE *sf = sf_open(path, SFM_READ, info);
    if (saved >= 0) {
        dup2(saved, STDERR_FILENO);
        close(saved);
    }
    return sf;
}

/* A file whose header does not state its length (a FLAC stream cut short,
 * e.g. a recording when its writer was killed: libsndfile says SF_COUNT_MAX
 * frames) is read through once to count what it holds, then opened afresh.
 * Returns the count, or -1 on a read error. */
static sf_count_t count_frames(SNDFILE *sf, int channels)
{
    enum { CHUNK = 4096 };
    double *buf = malloc((size_t)CHUNK * (size_t)channels * sizeof *buf);
    if (!buf)
        return -1;
    sf_count_t total = 0, got;
    while ((got = sf_readf_double(sf, buf, CHUNK)) > 0)
        total += got;
    free(buf);
    return got < 0 || sf_error(sf) != SF_ERR_NO_ERROR ? -1 : total;
}

vib_sound *vib_sound_open(const char *path, bool counts, bool quiet, vib_error *err)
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
    SNDFILE *sf = open_quietly(path, &sfi, quiet);
    if (!sf) {
        /* The file was just found regular and readable: libsndfile's "does not
         * exist" (its reaction to a probe that read garbage) would mislead. */
        const char *why = sf_strerror(NULL);
        if (strstr(why, "does not exist"))
            why = "unrecognised or damaged data";
        vib_fail(err, VIB_EDATA, "%s: not a sound file libsndfile can read (%s)", path, why);
        return NULL;
    }
    if (sfi.frames == SF_COUNT_MAX && sfi.channels > 0) {
        sf_count_t held = count_frames(sf, sfi.channels);
        sf_close(sf);
        sf = held >= 0 ? open_quietly(path, &sfi, quiet) : NULL;
        if (!sf) {
            vib_fail(err, VIB_EDATA, "%s: its length is not in its header, and reading it "
                     "through failed", path);
            return NULL;
        }
        sfi.frames = held;
    }
    vib_sound *snd = calloc(1, sizeof *snd);
    if (!snd) {
        sf_close(sf);
        vib_fail(err, VIB_ENOMEM, "%s: out of memory", path);
        return NULL;
    }
    snd->sf = sf;
    snprintf(snd->path, sizeof snd->path, "%s", path);
    snd->info.fs = sfi.samplerate;
    snd->info.channels = sfi.channels > 0 ? (unsigned)sfi.channels : 0;
    snd->info.frames = sfi.frames > 0 ? (uint64_t)sfi.frames : 0;
    snd->info.integer = is_integer_pcm(sfi.format);
    snd->float32 = (sfi.format & SF_FORMAT_SUBMASK) == SF_FORMAT_FLOAT;
    format_name(sfi.format, snd->info.format, sizeof snd->info.format);

    char problem[160] = "";
    if (sfi.samplerate <= 0)
        snprintf(problem, sizeof problem, "no valid sample rate (%d)", sfi.samplerate);
    else if (sfi.channels <= 0)
        snprintf(problem, sizeof problem, "no channels");
    else if (header_claims_more(sf))
        snprintf(problem, sizeof problem,
                 "truncated: its header announces more data than the file holds");
    else if (counts && !snd->info.integer)
        snprintf(problem, sizeof problem, "--counts needs integer PCM samples, not %s",
                 snd->info.format);
    if (problem[0]) {
        vib_fail(err, VIB_EDATA, "%s: %s", path, problem);
        vib_sound_close(snd);
        return NULL;
    }
    sf_command(sf, SFC_SET_NORM_DOUBLE, NULL, counts ? SF_FALSE : SF_TRUE);
    return snd;
}

void vib_sound_close(vib_sound *snd)
{
    if (!snd)
        return;
    sf_close(snd->sf);
    free(snd->staging);
    free(snd);
}

const vib_sound_info *vib_sound_info_of(const vib_sound *snd) { return &snd->info; }

/* Float files: libsndfile reads the floats straight into the buffer, and
 * the widening to double (exact: the same values sf_readf_double gives) is
 * one loop the compiler vectorises; sf_readf_double converts through a small
 * internal buffer, element by element, which made it vibctl analyze's
 * largest cost after the transform. */
static sf_count_t read_floats(vib_sound *snd, double *buf, size_t max_frames)
{
    if (max_frames > snd->staging_frames) {
        float *f = realloc(snd->staging, max_frames * snd->info.channels * sizeof *f);
        if (!f)
            return sf_readf_double(snd->sf, buf, (sf_count_t)max_frames);
        snd->staging = f;
        snd->staging_frames = max_frames;
    }
    sf_count_t got = sf_readf_float(snd->sf, snd->staging, (sf_count_t)max_frames);
    size_t n = got > 0 ? (size_t)got * snd->info.channels : 0;
    for (size_t i = 0; i < n; i++)
        buf[i] = snd->staging[i];
    return got;
}

long vib_sound_read(vib_sound *snd, double *buf, size_t max_frames, vib_error *err)
{
    sf_count_t got = snd->float32 ? read_floats(snd, buf, max_frames)
                                  : sf_readf_double(snd->sf, buf, (sf_count_t)max_frames);
    if (got < 0 || sf_error(snd->sf) != SF_ERR_NO_ERROR)
        return vib_fail(err, VIB_EDATA, "%s: read error at frame %llu: %s", snd->path,
                        (unsigned long long)snd->frames_read, sf_strerror(snd->sf));
    snd->frames_read += (uint64_t)got;
    if (got == 0 && snd->frames_read < snd->info.frames)
        return vib_fail(err, VIB_EDATA, "%s: truncated: the data end at frame %llu of %llu",
                        snd->path, (unsigned long long)snd->frames_read,
                        (unsigned long long)snd->info.frames);
    return (long)got;
}

int vib_sound_rewind(vib_sound *snd, vib_error *err)
{
    if (sf_seek(snd->sf, 0, SEEK_SET) != 0)
        return vib_fail(err, VIB_EDATA, "%s: cannot go back to the start: %s", snd->path,
                        sf_strerror(snd->sf));
    snd->frames_read = 0;
    return VIB_OK;
}
