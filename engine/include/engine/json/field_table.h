// A config struct's JSON form as one table of fields. Each field reads its key (type and range
// checked; an error names the field and the limit), writes it back, and describes itself as JSON
// Schema. The readers, the writers, Validate() and the schema the API publishes all come from
// the same entries, so every limit is written once. Used only by the JSON readers and writers.
#pragma once

#include <cmath>
#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/status.h"

namespace engine {

// The shortest decimal that reads back as the same float (0.1f is written 0.1); also declared in
// engine/rl/config_json.h for the writers that do not use a field table.
double ShortestDecimal(float value);

namespace json_fields {

// Keeps S deduced from the member pointer alone, so a plain lambda can be passed as `is_set`.
template <class S>
using IsSet = typename std::enable_if<true, std::function<bool(const S&)>>::type;

template <class S>
struct Field {
  std::string name;
  std::function<Status(const nlohmann::json& value, S* out, const std::string& path)> read;
  // Writes nothing for an optional field that is unset.
  std::function<void(const S& in, nlohmann::json* out)> write;
  nlohmann::json schema;
};

// "[lo, hi]", or "(lo, hi]" when lo itself is refused.
std::string RangeText(double lo, double hi, bool lo_open);
nlohmann::json NumberSchema(bool integral, double lo, double hi, bool lo_open);

// A number in [lo, hi] (or (lo, hi]) at the member `get(s)` returns (`get` takes S& and
// const S&: a generic lambda). `is_set`, when given, makes
// the field optional: it is written only when set (a sentinel such as eta < 0 means "absent").
template <class S, class T, class Get>
Field<S> NumberAt(const char* name, Get get, double lo, double hi, bool lo_open = false,
                  IsSet<S> is_set = nullptr) {
  constexpr bool kIntegral = std::is_integral<T>::value;
  Field<S> f;
  f.name = name;
  f.schema = NumberSchema(kIntegral, lo, hi, lo_open);
  f.read = [=](const nlohmann::json& v, S* s, const std::string& path) -> Status {
    if (!v.is_number() || (kIntegral && !v.is_number_integer()))
      return Status::InvalidArgument(path, kIntegral ? "must be an integer" : "must be a number");
    const double d = v.get<double>();
    bool in_range = std::isfinite(d) && d >= lo && d <= hi && !(lo_open && d == lo);
    if (kIntegral && in_range) {
      // Integers beyond 2^53 round when read as doubles: compare them as integers.
      in_range = v.is_number_unsigned() ? v.get<uint64_t>() <= static_cast<uint64_t>(hi)
                                        : v.get<int64_t>() >= static_cast<int64_t>(lo) &&
                                              v.get<int64_t>() <= static_cast<int64_t>(hi);
    }
    if (!in_range)
      return Status::InvalidArgument(
          path, "must be in " + RangeText(lo, hi, lo_open) + ", got " + v.dump());
    T& member = get(*s);
    if constexpr (std::is_same<T, uint64_t>::value) {
      member = v.get<uint64_t>();
    } else if constexpr (kIntegral) {
      member = static_cast<T>(v.get<int64_t>());
    } else {
      member = static_cast<T>(d);
    }
    return Status::Ok();
  };
  f.write = [=](const S& s, nlohmann::json* out) {
    if (is_set && !is_set(s)) return;
    const T& member = get(s);
    if constexpr (std::is_floating_point<T>::value) {
      (*out)[name] = ShortestDecimal(static_cast<float>(member));
    } else {
      (*out)[name] = member;
    }
  };
  return f;
}

template <class S, class T>
Field<S> Number(const char* name, T S::*member, double lo, double hi, bool lo_open = false,
                IsSet<S> is_set = nullptr) {
  return NumberAt<S, T>(
      name, [member](auto& s) -> auto& { return s.*member; }, lo, hi, lo_open, std::move(is_set));
}

template <class S, class Get>
Field<S> BoolAt(const char* name, Get get) {
  Field<S> f;
  f.name = name;
  f.schema = {{"type", "boolean"}};
  f.read = [=](const nlohmann::json& v, S* s, const std::string& path) -> Status {
    if (!v.is_boolean()) return Status::InvalidArgument(path, "must be true or false");
    get(*s) = v.get<bool>();
    return Status::Ok();
  };
  f.write = [=](const S& s, nlohmann::json* out) { (*out)[name] = static_cast<bool>(get(s)); };
  return f;
}

template <class S>
Field<S> Bool(const char* name, bool S::*member) {
  return BoolAt<S>(
      name, [member](auto& s) -> auto& { return s.*member; });
}

// One of a fixed list of names, each standing for a value of the member (an enum or a string).
template <class S, class E>
Field<S> Enum(const char* name, E S::*member, std::vector<std::pair<std::string, E>> names) {
  Field<S> f;
  f.name = name;
  nlohmann::json values = nlohmann::json::array();
  std::string allowed;
  for (const auto& entry : names) {
    values.push_back(entry.first);
    allowed += (allowed.empty() ? "\"" : ", \"") + entry.first + "\"";
  }
  f.schema = {{"type", "string"}, {"enum", values}};
  f.read = [=](const nlohmann::json& v, S* s, const std::string& path) -> Status {
    for (const auto& [text, value] : names) {
      if (v.is_string() && v.get<std::string>() == text) {
        s->*member = value;
        return Status::Ok();
      }
    }
    return Status::InvalidArgument(path, "must be one of " + allowed + ", got " + v.dump());
  };
  f.write = [=](const S& s, nlohmann::json* out) {
    for (const auto& [text, value] : names)
      if (s.*member == value) (*out)[name] = text;
  };
  return f;
}

// Reads every key of `object` through its field; a key with no field is refused.
template <class S>
Status ApplyFields(const nlohmann::json& object, const std::vector<Field<S>>& fields,
                   const std::string& prefix, S* out) {
  for (const auto& [key, value] : object.items()) {
    const Field<S>* field = nullptr;
    for (const auto& f : fields)
      if (f.name == key) field = &f;
    if (field == nullptr) return Status::InvalidArgument(prefix + key, "unknown field");
    ENGINE_RETURN_IF_ERROR(field->read(value, out, prefix + key));
  }
  return Status::Ok();
}

template <class S>
nlohmann::json WriteFields(const S& s, const std::vector<Field<S>>& fields) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& f : fields) f.write(s, &out);
  return out;
}

// A struct filled in code (CLI flags, presets) held to the same limits as one read from JSON:
// every field is written and read back through its own check.
template <class S>
Status CheckFields(const S& s, const std::vector<Field<S>>& fields, const std::string& prefix) {
  S copy = s;
  return ApplyFields(WriteFields(s, fields), fields, prefix, &copy);
}

template <class S>
nlohmann::json ObjectSchema(const std::vector<Field<S>>& fields) {
  nlohmann::json properties = nlohmann::json::object();
  for (const auto& f : fields) properties[f.name] = f.schema;
  return {{"type", "object"}, {"additionalProperties", false}, {"properties", properties}};
}

}  // namespace json_fields
}  // namespace engine
