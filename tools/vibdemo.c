/* vibdemo: writes the bundled demo recording, a deterministic 3-channel "bench"
 * WAV (float32, 25.6 kHz, 20 s):
 *   0 accel_x  a motor at 1482 rpm (24.7 Hz) with its 2nd..4th orders, a
 *              bearing tone at 1137.5 Hz, and broadband noise         [g]
 *   1 accel_y  a structural resonance (fn = 317 Hz, zeta = 0.012) rung by a
 *              hammer tap every 2 s, plus the motor's 1st order        [g]
 *   2 hammer   the tap force: half-sine pulses of 0.4 ms              [kN]
 * The same bytes every run: the noise comes from a fixed-seed generator. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <sndfile.h>

#define FS 25600
#define SECONDS 20
#define CHANNELS 3

static uint64_t rng_state = 0x9E3779B97F4A7C15u;

static double uniform01(void)  /* xorshift64*, deterministic across machines */
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (double)((rng_state * 2685821657736338717u) >> 11) * (1.0 / 9007199254740992.0);
}

static double gaussian(void)
{
    double u1 = uniform01(), u2 = uniform01();
    if (u1 < 1e-300)
        u1 = 1e-300;
    return sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: vibdemo OUT.wav\n");
        return 2;
    }
    SF_INFO info = {.samplerate = FS, .channels = CHANNELS,
                    .format = SF_FORMAT_WAV | SF_FORMAT_FLOAT};
    SNDFILE *sf = sf_open(argv[1], SFM_WRITE, &info);
    if (!sf) {
        fprintf(stderr, "vibdemo: %s: %s\n", argv[1], sf_strerror(NULL));
        return 1;
    }
    const double f_run = 1482.0 / 60.0, f_bearing = 1137.5;
    const double fn = 317.0, zeta = 0.012, tap_period = 2.0, tap_width = 0.0004;
    const double wd = 2 * M_PI * fn * sqrt(1 - zeta * zeta);
    float frame[CHANNELS];
    for (long i = 0; i < (long)FS * SECONDS; i++) {
        double t = (double)i / FS;
        double motor = 0.20 * sin(2 * M_PI * f_run * t) + 0.08 * sin(2 * M_PI * 2 * f_run * t + 0.3)
                     + 0.05 * sin(2 * M_PI * 3 * f_run * t + 1.1) + 0.02 * sin(2 * M_PI * 4 * f_run * t + 2.0);
        double bearing = 0.015 * sin(2 * M_PI * f_bearing * t);
        double since_tap = fmod(t, tap_period) - 0.25;   /* first tap at 0.25 s */
        double ring = 0, force = 0;
        if (since_tap >= 0) {
            ring = 0.6 * exp(-zeta * 2 * M_PI * fn * since_tap) * sin(wd * since_tap);
            if (since_tap < tap_width)
                force = 0.9 * sin(M_PI * since_tap / tap_width);
        }
        frame[0] = (float)(motor + bearing + 0.01 * gaussian());
        frame[1] = (float)(ring + 0.05 * sin(2 * M_PI * f_run * t + 0.7) + 0.005 * gaussian());
        frame[2] = (float)(force + 0.001 * gaussian());
        if (sf_writef_float(sf, frame, 1) != 1) {
            fprintf(stderr, "vibdemo: %s: %s\n", argv[1], sf_strerror(sf));
            sf_close(sf);
            return 1;
        }
    }
    if (sf_close(sf) != 0) {
        fprintf(stderr, "vibdemo: %s: close failed\n", argv[1]);
        return 1;
    }
    printf("vibdemo: wrote %s (%d channels, %d Hz, %d s)\n", argv[1], CHANNELS, FS, SECONDS);
    return 0;
}
