/* cats_embedded: ADRC in double (_d) and float (_f). */
#include "cats_embedded/cats_embedded.h"

#define CATS_EMB_REAL double
#define CATS_EMB_SUFFIX _d
#include "adrc.inc"
#undef CATS_EMB_REAL
#undef CATS_EMB_SUFFIX
#define CATS_EMB_REAL float
#define CATS_EMB_SUFFIX _f
#include "adrc.inc"
