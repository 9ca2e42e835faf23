/* The test runner: one Check SRunner with a suite per area.  Suites are
 * collected from tests/test_*.c (each defines Suite *granula_suite_NAME).
 * Run one suite with CK_RUN_SUITE=NAME; CK_FORK=no for gdb/valgrind. */
#include <check.h>
#include <stdlib.h>

#define X(name) Suite *granula_suite_##name(void);
#include "suites.h"
#undef X

int main(void) {
  SRunner *sr = srunner_create(NULL);
#define X(name) srunner_add_suite(sr, granula_suite_##name());
#include "suites.h"
#undef X
  srunner_run_all(sr, CK_NORMAL);
  int failed = srunner_ntests_failed(sr);
  srunner_free(sr);
  return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
