#include "server/api/route_helpers.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>

namespace server {

bool ParseId(const std::string& text, const std::string& field, int64_t* out, HttpResponse* res,
             int status_on_error) {
  if (text.empty() || text.size() > 18 ||
      !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    WriteError(res, status_on_error, status_on_error == 404 ? "not_found" : "invalid_argument",
               field + " must be a positive integer", field);
    return false;
  }
  *out = std::stoll(text);
  if (*out <= 0) {
    WriteError(res, status_on_error, "invalid_argument", field + " must be positive", field);
    return false;
  }
  return true;
}

bool QueryInt(const HttpRequest& req, const std::string& key, int64_t lo, int64_t hi,
              int64_t fallback, int64_t* out, HttpResponse* res) {
  if (!req.HasQuery(key)) {
    *out = fallback;
    return true;
  }
  const std::string v = req.Query(key);
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0 || x < lo || x > hi) {
    WriteError(
        res, 400, "invalid_argument",
        key + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
        key);
    return false;
  }
  *out = x;
  return true;
}

void Ok(HttpResponse* res, const nlohmann::json& body, int status) {
  WriteJson(res, status, body.dump());
}

bool RefuseField(HttpResponse* res, const std::string& field, const std::string& message) {
  WriteError(res, 400, "invalid_argument", message, field);
  return false;
}

}  // namespace server
