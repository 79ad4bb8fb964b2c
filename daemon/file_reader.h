/* Reading a sound file (anything libsndfile reads) as interleaved doubles
 * normalised to +-1 full scale, for the daemon's file source.  The same
 * approach as clients/common/soundfile_input (which the daemon does not
 * link), without its fd-2 silencing: the daemon's stderr is its log.
 *
 * A file whose data are shorter than its header claims is an error, at open
 * when libsndfile's log betrays it, at the end of reading otherwise. */
#ifndef VIBD_FILE_READER_H
#define VIBD_FILE_READER_H

#include <stddef.h>
#include <stdint.h>

#include "error.h"

typedef struct {
    double fs;             /* Hz */
    unsigned channels;
    uint64_t frames;       /* as the header states them */
    char format[96];       /* e.g. "WAV (Microsoft), Signed 16 bit PCM" */
} vibd_file_info;

typedef struct vibd_file_reader vibd_file_reader;

vibd_file_reader *vibd_file_reader_open(const char *path, vib_error *err);
void vibd_file_reader_close(vibd_file_reader *r);
const vibd_file_info *vibd_file_reader_info(const vibd_file_reader *r);

/* Up to max_frames frames into buf (max_frames * channels doubles): the
 * number read, 0 at the end of the data, or a negative vib_rc with err naming
 * the file and frame (a file ending before its announced frames included). */
long vibd_file_reader_read(vibd_file_reader *r, double *buf, size_t max_frames, vib_error *err);

/* Back to frame 0 (loop). */
int vibd_file_reader_rewind(vibd_file_reader *r, vib_error *err);

#endif
