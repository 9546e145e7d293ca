// Fresh folders for tests: MakeTempDir leaves its folder behind (end-to-end tests keep a failed
// server's data to look at); TempDir removes its own when the test ends.
#pragma once

#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include <stdlib.h>

namespace testutil {

// A new empty folder /tmp/PREFIX_XXXXXX (or TMPDIR's); "" when none could be made.
inline std::string MakeTempDir(const std::string& prefix) {
  std::string pattern = (std::filesystem::temp_directory_path() / (prefix + "_XXXXXX")).string();
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  return mkdtemp(buf.data()) != nullptr ? std::string(buf.data()) : std::string();
}

class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "artiqn_test") : path_(MakeTempDir(prefix)) {}
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

}  // namespace testutil
