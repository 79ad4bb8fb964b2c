/* PLACEHOLDER: the candump source is not built yet. */
#include "source_kinds.h"

const vibd_source_kind vibd_source_kind_candump = {.built = false, .open = NULL};
