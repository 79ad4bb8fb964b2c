/* PLACEHOLDER: the file source is not built yet. */
#include "source_kinds.h"

const vibd_source_kind vibd_source_kind_file = {.built = false, .open = NULL};
