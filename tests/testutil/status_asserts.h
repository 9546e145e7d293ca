// ASSERT_OK / EXPECT_OK for anything with ok() and ToString() (engine::Status, hw::Status):
// on failure the test prints the status's own words.
#pragma once

#include <gtest/gtest.h>

#define ASSERT_OK(expr)                                    \
  do {                                                     \
    const auto assert_ok_ = (expr);                        \
    ASSERT_TRUE(assert_ok_.ok()) << assert_ok_.ToString(); \
  } while (0)
#define EXPECT_OK(expr)                                    \
  do {                                                     \
    const auto expect_ok_ = (expr);                        \
    EXPECT_TRUE(expect_ok_.ok()) << expect_ok_.ToString(); \
  } while (0)
