// SPDX-License-Identifier: MIT
// The doctest main of hall_flow_tests (the example's unit tests).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>
