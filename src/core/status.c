/* Status codes: names and descriptions from the one table in granula.h. */
#include "core.h"

const char *granula_strerror(int status) {
  switch (status) {
#define GRANULA__CASE(name, value, text) \
  case value:                            \
    return text;
    GRANULA_STATUS_LIST(GRANULA__CASE)
#undef GRANULA__CASE
  default:
    return "unknown status";
  }
}

const char *granula_status_name(int status) {
  switch (status) {
#define GRANULA__CASE(name, value, text) \
  case value:                            \
    return #name;
    GRANULA_STATUS_LIST(GRANULA__CASE)
#undef GRANULA__CASE
  default:
    return "GRANULA_UNKNOWN";
  }
}

int granula_version_number(void) { return GRANULA_VERSION_NUMBER; }

const char *granula_version_string(void) { return GRANULA_VERSION_STRING; }
