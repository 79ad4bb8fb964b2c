/* vibbench vs-scipy: vibctl analyze against what an engineer would write in
 * Python (bench/welch_scipy.py: scipy.io.wavfile + scipy.signal.welch per
 * channel, same window, n, overlap and scaling) on the same large WAV,
 * generated here with libsndfile (8 channels of float32, 51.2 kHz, 10
 * minutes by default: about 1 GB) in a temporary directory.
 *
 * Both must agree: per channel, the largest difference of the PSDs at most
 * 1e-6 of the largest value.  Times: scipy's own (reading the file and every
 * welch; its interpreter start and imports left out) against vibctl's wall
 * time as a process (start, reading, analysis, JSON out), each the median of
 * --runs runs, the two interleaved; the CPU times of the same spans too.
 * Last line: `speedup_vs_scipy = X` (the wall-time ratio).
 *
 * Usage: vibbench vs-scipy [--seconds S] [--channels C] [--runs R] */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <jansson.h>
#include <sndfile.h>

#include "bench.h"
#include "vibd_proc.h"

#define FS 51200
#define NFFT 4096
#define LINES (NFFT / 2 + 1)
#define MAX_RUNS 15
#define TOLERANCE 1e-6
#define PYTHON "/usr/bin/python3"

typedef struct {
    double seconds;
    int channels, runs;
} options;

static int parse_args(int argc, char **argv, options *o)
{
    *o = (options){.seconds = 600, .channels = 8, .runs = 3};
    for (int i = 1; i < argc; i += 2) {
        char *end = NULL;
        double x = i + 1 < argc ? strtod(argv[i + 1], &end) : NAN;
        bool num = end && !*end;
        if (!strcmp(argv[i], "--seconds") && num && x >= 1 && x <= 3600)
            o->seconds = x;
        else if (!strcmp(argv[i], "--channels") && num && x >= 1 && x <= 64)
            o->channels = (int)x;
        else if (!strcmp(argv[i], "--runs") && num && x >= 1 && x <= MAX_RUNS)
            o->runs = (int)x;
        else {
            fprintf(stderr, "vibbench vs-scipy: %s: unknown option or bad value (--seconds "
                    "1..3600, --channels 1..64, --runs 1..%d)\n", argv[i], MAX_RUNS);
            return -1;
        }
    }
    return 0;
}

/* Channel c: three tones and a white-noise floor, all within +-1. */
static int write_wav(const char *path, const options *o)
{
    SF_INFO info = {.samplerate = FS, .channels = o->channels,
                    .format = SF_FORMAT_WAV | SF_FORMAT_FLOAT};
    SNDFILE *sf = sf_open(path, SFM_WRITE, &info);
    if (!sf) {
        fprintf(stderr, "vibbench vs-scipy: %s: %s\n", path, sf_strerror(NULL));
        return -1;
    }
    sf_command(sf, SFC_SET_ADD_PEAK_CHUNK, NULL, SF_FALSE);   /* plain WAV for scipy */
    enum { CHUNK = 65536 };
    float *buf = malloc((size_t)CHUNK * (size_t)o->channels * sizeof *buf);
    if (!buf) {
        sf_close(sf);
        return -1;
    }
    uint64_t frames = (uint64_t)llround(o->seconds * FS), done = 0;
    uint32_t rng = 1;
    int rc = 0;
    while (done < frames && !rc) {
        size_t n = frames - done < CHUNK ? (size_t)(frames - done) : CHUNK;
        for (size_t i = 0; i < n; i++) {
            double t = (double)(done + i) / FS;
            for (int c = 0; c < o->channels; c++) {
                rng = rng * 1664525u + 1013904223u;
                double noise = ((double)(rng >> 8) / 16777216.0 - 0.5) * 0.02;
                buf[i * (size_t)o->channels + (size_t)c] =
                    (float)(0.5 * sin(2 * M_PI * (97.3 + 13 * c) * t) +
                            0.2 * sin(2 * M_PI * (1234.5 + 101 * c) * t) +
                            0.05 * sin(2 * M_PI * 15000.25 * t) + noise);
            }
        }
        if (sf_writef_float(sf, buf, (sf_count_t)n) != (sf_count_t)n) {
            fprintf(stderr, "vibbench vs-scipy: %s: %s\n", path, sf_strerror(sf));
            rc = -1;
        }
        done += n;
    }
    free(buf);
    if (sf_close(sf))
        rc = -1;
    return rc;
}

/* Runs argv with stdout into out_path; wall seconds in *wall.  Killed after
 * timeout_s.  0 when it exited 0. */
static int run_cmd(char *const argv[], const char *out_path, double timeout_s, double *wall,
                   double *cpu)
{
    double t0 = bench_now();
    pid_t pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0) {
        int fd = open(out_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0)
            dup2(fd, 1);
        execv(argv[0], argv);
        fprintf(stderr, "vibbench vs-scipy: exec %s: %s\n", argv[0], strerror(errno));
        _exit(127);
    }
    int status = 0;
    struct rusage ru;
    for (;;) {
        pid_t r = wait4(pid, &status, WNOHANG, &ru);
        if (r == pid)
            break;
        if (bench_now() - t0 > timeout_s) {
            fprintf(stderr, "vibbench vs-scipy: %s: no result within %.0f s: killed\n",
                    argv[0], timeout_s);
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            return -1;
        }
        usleep(2000);
    }
    *wall = bench_now() - t0;
    *cpu = (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
           (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
    if (!WIFEXITED(status) || WEXITSTATUS(status)) {
        fprintf(stderr, "vibbench vs-scipy: %s failed (status %d)\n", argv[0], status);
        return -1;
    }
    return 0;
}

static double scipy_seconds(const char *out_path, const char *key)
{
    FILE *f = fopen(out_path, "r");
    if (!f)
        return -1;
    char line[256];
    double s = -1;
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, key, strlen(key)) && !strncmp(line + strlen(key), " = ", 3))
            s = strtod(line + strlen(key) + 3, NULL);
    fclose(f);
    return s;
}

/* Largest |vibctl - scipy| / max(scipy) over every channel; -1 on a problem. */
static double compare(const char *vib_json, const char *scipy_bin, int channels)
{
    json_error_t jerr;
    json_t *doc = json_load_file(vib_json, 0, &jerr);
    FILE *f = fopen(scipy_bin, "rb");
    double *ref = malloc((size_t)channels * LINES * sizeof *ref);
    double worst = -1;
    if (!doc || !f || !ref ||
        fread(ref, sizeof *ref, (size_t)channels * LINES, f) != (size_t)channels * LINES) {
        fprintf(stderr, "vibbench vs-scipy: cannot read the results (%s / %s)%s%s\n", vib_json,
                scipy_bin, doc ? "" : ": ", doc ? "" : jerr.text);
        goto out;
    }
    if (json_is_object(doc)) {   /* one channel: an object, not an array */
        json_t *arr = json_array();
        json_array_append(arr, doc);
        json_decref(doc);
        doc = arr;
    }
    if ((int)json_array_size(doc) != channels) {
        fprintf(stderr, "vibbench vs-scipy: vibctl reported %zu channels, not %d\n",
                json_array_size(doc), channels);
        goto out;
    }
    worst = 0;
    for (int c = 0; c < channels; c++) {
        json_t *vals = json_object_get(json_array_get(doc, (size_t)c), "values");
        const double *r = ref + (size_t)c * LINES;
        if (json_array_size(vals) != LINES) {
            fprintf(stderr, "vibbench vs-scipy: channel %d: %zu lines, not %d\n", c,
                    json_array_size(vals), LINES);
            worst = -1;
            goto out;
        }
        double top = 0, diff = 0;
        for (size_t k = 0; k < LINES; k++)
            top = fmax(top, fabs(r[k]));
        for (size_t k = 0; k < LINES; k++)
            diff = fmax(diff, fabs(json_number_value(json_array_get(vals, k)) - r[k]));
        double rel = top > 0 ? diff / top : diff;
        if (rel > worst)
            worst = rel;
    }
out:
    json_decref(doc);
    if (f)
        fclose(f);
    free(ref);
    return worst;
}

static double median(double *v, int n)
{
    for (int i = 1; i < n; i++)   /* insertion sort: a handful of values */
        for (int j = i; j > 0 && v[j] < v[j - 1]; j--) {
            double t = v[j];
            v[j] = v[j - 1];
            v[j - 1] = t;
        }
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* bench/welch_scipy.py of the source tree: ../bench/ from build/vibbench. */
static int find_script(char *out, size_t cap)
{
    char vibctl[BENCH_PATH_SIZE];
    if (bench_sibling("vibbench", vibctl, sizeof vibctl) == 0) {
        char *slash = strrchr(vibctl, '/');
        if (slash)
            *slash = 0;
        int w = snprintf(out, cap, "%s/../bench/welch_scipy.py", vibctl);
        if (w > 0 && (size_t)w < cap && !access(out, R_OK))
            return 0;
    }
    snprintf(out, cap, "bench/welch_scipy.py");
    if (!access(out, R_OK))
        return 0;
    fprintf(stderr, "vibbench vs-scipy: bench/welch_scipy.py not found\n");
    return -1;
}

int bench_scipy(int argc, char **argv)
{
    options o;
    if (parse_args(argc, argv, &o))
        return 2;
    char vibctl[BENCH_PATH_SIZE], script[BENCH_PATH_SIZE];
    if (bench_sibling("vibctl", vibctl, sizeof vibctl) || find_script(script, sizeof script))
        return 1;
    if (access(PYTHON, X_OK)) {
        fprintf(stderr, "vibbench vs-scipy: %s not found\n", PYTHON);
        return 1;
    }
    char dir[] = "/tmp/vibbench-scipy-XXXXXX";
    if (!mkdtemp(dir)) {
        fprintf(stderr, "vibbench vs-scipy: mkdtemp: %s\n", strerror(errno));
        return 1;
    }
    char wav[64], vib_out[64], py_out[64], py_psd[64];
    snprintf(wav, sizeof wav, "%s/rec.wav", dir);
    snprintf(vib_out, sizeof vib_out, "%s/vibctl.json", dir);
    snprintf(py_out, sizeof py_out, "%s/scipy.txt", dir);
    snprintf(py_psd, sizeof py_psd, "%s/scipy.f64", dir);
    int rc = 1;
    double tgen = bench_now();
    if (write_wav(wav, &o))
        goto out;
    struct stat stt;
    stat(wav, &stt);
    printf("vs-scipy: %s: %d channels float32, %d Hz, %.0f s (%.0f MB, written in %.1f s)\n",
           wav, o.channels, FS, o.seconds, (double)stt.st_size / 1e6, bench_now() - tgen);
    printf("both: hann (periodic), n %d, overlap 0.5, one-sided PSD, no detrend, mean of every "
           "block; vibctl with its defaults (diagnostics and 5 peaks on)\n", NFFT);
    char *vib_argv[] = {vibctl, "analyze", wav, "--format", "json", NULL};
    char *py_argv[] = {PYTHON, script, wav, "--n", "4096", "--overlap", "0.5", "--out", py_psd,
                       NULL};
    double timeout = 120 + 2 * o.seconds;
    double t_vib[MAX_RUNS], t_py[MAX_RUNS], c_vib[MAX_RUNS], c_py[MAX_RUNS], w_py, c_pyall;
    printf("%-4s %10s %10s %10s %10s   (s; scipy: read + welch, vibctl: the whole process)\n",
           "run", "vibctl", "scipy", "vibctl cpu", "scipy cpu");
    for (int r = 0; r < o.runs; r++) {
        if (run_cmd(py_argv, py_out, timeout, &w_py, &c_pyall) ||
            (t_py[r] = scipy_seconds(py_out, "seconds")) < 0 ||
            (c_py[r] = scipy_seconds(py_out, "cpu_seconds")) < 0 ||
            run_cmd(vib_argv, vib_out, timeout, &t_vib[r], &c_vib[r]))
            goto out;
        printf("%-4d %10.3f %10.3f %10.3f %10.3f\n", r + 1, t_vib[r], t_py[r], c_vib[r], c_py[r]);
        fflush(stdout);
        if (r == 0) {
            double rel = compare(vib_out, py_psd, o.channels);
            if (rel < 0)
                goto out;
            printf("agreement: largest |vibctl - scipy| = %.3g of the largest PSD value "
                   "(limit %.0e): %s\n", rel, TOLERANCE, rel <= TOLERANCE ? "ok" : "FAILED");
            if (rel > TOLERANCE)
                goto out;
        }
    }
    double mv = median(t_vib, o.runs), mp = median(t_py, o.runs);
    double cv = median(c_vib, o.runs), cp = median(c_py, o.runs);
    printf("median CPU time: vibctl %.3f s, scipy %.3f s: ratio %.2f (less hit by a busy "
           "machine than wall time)\n", cv, cp, cp / cv);
    printf("median: vibctl %.3f s (%.1f Msamples/s), scipy %.3f s (%.1f Msamples/s)\n", mv,
           o.seconds * FS * o.channels / mv / 1e6, mp, o.seconds * FS * o.channels / mp / 1e6);
    printf("speedup_vs_scipy = %.2f\n", mp / mv);
    rc = 0;
out:
    unlink(wav);
    unlink(vib_out);
    unlink(py_out);
    unlink(py_psd);
    rmdir(dir);
    return rc;
}
