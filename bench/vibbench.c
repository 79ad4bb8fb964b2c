/* PLACEHOLDER until the benchmark lands. */
#include <stdio.h>
int main(void) { fprintf(stderr, "vibbench: not built yet\n"); return 1; }
