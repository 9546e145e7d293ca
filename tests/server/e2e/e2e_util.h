// Small helpers of the end-to-end tests: one HTTP call as {status, body}, a tiny training job,
// waiting for a job, polling a resource.
#pragma once

#include <cstdio>
#include <functional>
#include <string>

#include <httplib.h>

#include <nlohmann/json.hpp>

#include "tests/testutil/wait_until.h"

namespace e2e {

using nlohmann::json;

struct Reply {
  int status = 0;
  json body;
  std::string text;
};

inline Reply Call(httplib::Client& c, const std::string& method, const std::string& path,
                  const std::string& body = "", const httplib::Headers& headers = {}) {
  httplib::Result r = method == "GET"      ? c.Get(path.c_str(), headers)
                      : method == "DELETE" ? c.Delete(path.c_str(), headers)
                      : method == "PATCH" ? c.Patch(path.c_str(), headers, body, "application/json")
                                          : c.Post(path.c_str(), headers, body, "application/json");
  Reply out;
  if (!r) return out;
  out.status = r->status;
  out.text = r->body;
  out.body = json::parse(r->body, nullptr, false);
  return out;
}

inline std::string UrlEncode(const std::string& s) {
  std::string out;
  char buf[4];
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      std::snprintf(buf, sizeof(buf), "%%%02X", c);
      out += buf;
    }
  }
  return out;
}

inline const char* kTinyTrain =
    R"({"net": {"hidden": 16, "n_cos": 8}, "n_taus": 4, "n_target_taus": 4,
  "k_policy": 8, "batch_size": 8, "replay_capacity": 1000, "threads": 1)";

inline std::string TrainBody(const std::string& name, int64_t frames,
                             int64_t checkpoint_every = 200) {
  return std::string(R"({"kind": "train", "name": ")") + name + R"(", "config": )" + kTinyTrain +
         ", \"frames\": " + std::to_string(frames) +
         ", \"checkpoint_every_frames\": " + std::to_string(checkpoint_every) + "}}";
}

inline json WaitJob(httplib::Client& c, int64_t job, int seconds = 120) {
  return Call(c, "GET", "/api/v1/jobs/" + std::to_string(job) + "?wait=" + std::to_string(seconds))
      .body;
}

// Polls until `pred` holds on GET path (or the time runs out).
inline json PollUntil(httplib::Client& c, const std::string& path,
                      const std::function<bool(const json&)>& pred, int seconds = 60) {
  json last;
  testutil::WaitUntil(
      [&] {
        last = Call(c, "GET", path).body;
        return pred(last);
      },
      seconds, /*poll_ms=*/50);
  return last;
}

}  // namespace e2e
