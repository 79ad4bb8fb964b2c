/* vibd's entry point.  For now it validates a configuration (--check); the
 * main loop comes with the daemon.
 * Exit codes: 0 ok, 1 a bad configuration (one line per problem on stderr),
 * 2 bad arguments. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"

#define EXIT_CONFIG 1
#define EXIT_USAGE 2

static void usage(FILE *to)
{
    fputs("usage: vibd -c FILE [--check]\n"
          "  -c, --config FILE  the configuration (INI, see docs/config.md)\n"
          "      --check        validate FILE and exit: 0 if it is good, 1 with one line\n"
          "                     per problem (file:line: [section] key: why)\n"
          "  -h, --help         this text\n",
          to);
}

static int usage_error(const char *fmt, const char *arg)
{
    fputs("vibd: ", stderr);
    fprintf(stderr, fmt, arg);
    fputs(" (try 'vibd --help')\n", stderr);
    return EXIT_USAGE;
}

int main(int argc, char **argv)
{
    const char *path = NULL;
    int check = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(a, "--check")) {
            check = 1;
        } else if (!strcmp(a, "-c") || !strcmp(a, "--config")) {
            if (i + 1 >= argc)
                return usage_error("%s needs a file", a);
            if (path)
                return usage_error("%s given twice", a);
            path = argv[++i];
        } else if (!strncmp(a, "--config=", 9)) {
            if (path)
                return usage_error("%s: config given twice", a);
            path = a + 9;
        } else {
            return usage_error("unknown argument '%s'", a);
        }
    }
    if (!path)
        return usage_error("%s", "no configuration: -c FILE");

    vibd_config *cfg = malloc(sizeof *cfg);
    vibd_config_problems *probs = malloc(sizeof *probs);
    if (!cfg || !probs) {
        fputs("vibd: out of memory\n", stderr);
        free(cfg);
        free(probs);
        return EXIT_CONFIG;
    }
    int rc;
    if (vibd_config_load(path, cfg, probs) != VIB_OK) {
        for (size_t i = 0; i < probs->count; i++)
            fprintf(stderr, "%s\n", probs->items[i].text);
        if (probs->more)
            fprintf(stderr, "%s: %zu more problems not shown\n", path, probs->more);
        rc = EXIT_CONFIG;
    } else if (check) {
        printf("config OK: %zu sources, %zu channels\n", cfg->nsources, cfg->nchannels);
        rc = 0;
    } else {
        /* PLACEHOLDER: the main loop lands with the daemon */
        fprintf(stderr, "vibd: %s is valid, but the daemon is not built yet\n", path);
        rc = EXIT_CONFIG;
    }
    free(cfg);
    free(probs);
    return rc;
}
