/* vibctl's subcommands: each is a main-like function in clients/vibctl_NAME.c
 * that parses its own options (argv[0] is the subcommand's name) and returns
 * the process exit status. */
#ifndef VIBCTL_H
#define VIBCTL_H

int vibctl_windows(int argc, char **argv);
int vibctl_analyze(int argc, char **argv);

#endif
