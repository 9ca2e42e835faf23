/* Log-law wall functions (Launder & Spalding 1974; Zhao thesis Eqs. 3.52-3.59). */
#include "grid_internal.h"
