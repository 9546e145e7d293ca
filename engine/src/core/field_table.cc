#include "engine/json/field_table.h"

#include <cstdio>
#include <cstdlib>

namespace engine {

double ShortestDecimal(float value) {
  char buf[32];
  for (int precision = 6; precision <= 9; ++precision) {
    std::snprintf(buf, sizeof(buf), "%.*g", precision, static_cast<double>(value));
    if (std::strtof(buf, nullptr) == value) break;
  }
  return std::strtod(buf, nullptr);
}

namespace json_fields {

std::string RangeText(double lo, double hi, bool lo_open) {
  return std::string(lo_open ? "(" : "[") + nlohmann::json(lo).dump() + ", " +
         nlohmann::json(hi).dump() + "]";
}

nlohmann::json NumberSchema(bool integral, double lo, double hi, bool lo_open) {
  nlohmann::json schema = {{"type", integral ? "integer" : "number"}};
  // Integral limits are written as integers, so a client compares like with like.
  if (integral) {
    schema["minimum"] = static_cast<int64_t>(lo);
    schema["maximum"] = static_cast<int64_t>(hi);
  } else {
    schema["minimum"] = lo;
    schema["maximum"] = hi;
  }
  if (lo_open) schema["exclusiveMinimum"] = true;  // OpenAPI 3.0's boolean form
  return schema;
}

}  // namespace json_fields
}  // namespace engine
