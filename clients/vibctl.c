/* vibctl: the command-line client of vibd, and the offline analyser. */
#include <stdio.h>
#include <string.h>

#include "vibctl.h"

static const struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} commands[] = {
    {"analyze", vibctl_analyze, "FILE [options]   spectrum of a sound file (offline)"},
    {"windows", vibctl_windows, "[--n N] [--format json|table]   window properties"},
};

static void usage(FILE *out)
{
    fprintf(out, "usage: vibctl COMMAND [options]\n\ncommands:\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(out, "  %s %s\n", commands[i].name, commands[i].summary);
    fprintf(out, "\n'vibctl COMMAND --help' describes a command's options.\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return 0;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name))
            return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "vibctl: unknown command '%s' (try 'vibctl --help')\n", argv[1]);
    return 2;
}
