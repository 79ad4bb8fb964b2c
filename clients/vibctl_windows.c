/* PLACEHOLDER until the subcommand lands. */
#include <stdio.h>

#include "vibctl.h"

int vibctl_windows(int argc, char **argv)
{
    (void)argc;
    fprintf(stderr, "vibctl %s: not built yet\n", argv[0]);
    return 1;
}
