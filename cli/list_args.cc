#include "cli/list_args.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace cli {

engine::StatusOr<std::vector<int>> ParseIntList(const std::string& text, const std::string& field) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v < 0 || v > 64)
      return engine::Status::InvalidArgument(field,
                                             "must be integers in [0, 64] separated by commas");
    out.push_back(static_cast<int>(v));
  }
  if (out.empty()) return engine::Status::InvalidArgument(field, "needs at least one value");
  return out;
}

engine::StatusOr<std::vector<float>> ParseFloatList(const std::string& text,
                                                    const std::string& field) {
  std::vector<float> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0')
      return engine::Status::InvalidArgument(field, "must be numbers separated by commas");
    if (!std::isfinite(v)) return engine::Status::InvalidArgument(field, "must be finite");
    // A repeated value would only run the same candidate twice.
    if (std::find(out.begin(), out.end(), static_cast<float>(v)) == out.end())
      out.push_back(static_cast<float>(v));
  }
  if (out.empty()) return engine::Status::InvalidArgument(field, "needs at least one value");
  return out;
}

}  // namespace cli
