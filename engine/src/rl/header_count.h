// The counts in the JSON headers of model files and checkpoints (frames, seeds, widths, K),
// read as what they are: non-negative integers in a range. Not json::get<int>() or value():
// they cast any number, and a double beyond the target type's range ("seed": 1e30) is undefined
// behaviour (tests/fuzz/corpus/{model_file,checkpoint}_fuzz/regression-* hold such headers).
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/status.h"

namespace engine {

// object[key] into *out when it is an integer in [lo, hi]; when absent, *out keeps its value
// unless the key is required. Errors are Corrupt: "<what><key> must be an integer in [lo, hi]",
// with `what` saying where ("model header: net.").
template <class T>
Status ReadHeaderCount(const nlohmann::json& object, const std::string& what, const char* key,
                       bool required, uint64_t lo, uint64_t hi, T* out) {
  if (!object.is_object() || !object.contains(key)) {
    return required ? Status::Corrupt(what + key + " is missing") : Status::Ok();
  }
  const nlohmann::json& v = object[key];
  const bool non_negative =
      v.is_number_unsigned() || (v.is_number_integer() && v.get<int64_t>() >= 0);
  if (!non_negative || v.get<uint64_t>() < lo || v.get<uint64_t>() > hi) {
    return Status::Corrupt(what + key + " must be an integer in [" + std::to_string(lo) + ", " +
                           std::to_string(hi) + "], got " + v.dump());
  }
  *out = static_cast<T>(v.get<uint64_t>());
  return Status::Ok();
}

}  // namespace engine
