// What the fuzz targets share: a property check whose failure is a finding (abort, so libFuzzer
// keeps the input as a crash), and the input as text for the JSON readers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

// Not assert(): it must hold in every build, and say which property broke.
#define FUZZ_CHECK(cond, what)                                             \
  do {                                                                     \
    if (!(cond)) {                                                         \
      std::fprintf(stderr, "FUZZ_CHECK failed: %s (%s)\n", #cond, (what)); \
      std::abort();                                                        \
    }                                                                      \
  } while (false)

namespace fuzz {

inline std::string Text(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

}  // namespace fuzz
