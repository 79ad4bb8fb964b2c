/* PLACEHOLDER until the subcommand lands. */
#include <stdio.h>

#include "vibctl.h"

int vibctl_analyze(int argc, char **argv)
{
    (void)argc;
    fprintf(stderr, "vibctl %s: not built yet\n", argv[0]);
    return 1;
}
