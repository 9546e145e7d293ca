// A whole file as a string, for tests that read what a process wrote (logs, events, specs).
#pragma once

#include <fstream>
#include <sstream>
#include <string>

namespace testutil {

// The file's bytes; "" when it cannot be read (not written yet, say).
inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace testutil
