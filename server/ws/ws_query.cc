#include "server/ws/ws_query.h"

#include <set>
#include <utility>

namespace server {
namespace {

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// A decimal integer >= 0 of at most 18 digits (so it cannot overflow int64).
bool ParseDecimal(std::string_view s, int64_t* value) {
  if (s.empty() || s.size() > 18) return false;
  int64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  *value = v;
  return true;
}

// "jobs" or "run:<positive integer>" (written back without leading zeros, so "run:01" and
// "run:1" are one topic).
bool ParseTopic(std::string_view s, std::string* topic) {
  if (s == "jobs") {
    *topic = "jobs";
    return true;
  }
  int64_t id = 0;
  if (s.substr(0, 4) != "run:" || !ParseDecimal(s.substr(4), &id) || id <= 0) return false;
  *topic = "run:" + std::to_string(id);
  return true;
}

}  // namespace

bool PercentDecode(std::string_view in, std::string* out) {
  out->clear();
  for (size_t i = 0; i < in.size(); ++i) {
    if (in[i] == '+') {
      out->push_back(' ');
    } else if (in[i] == '%') {
      if (i + 2 >= in.size()) return false;
      const int hi = HexValue(in[i + 1]);
      const int lo = HexValue(in[i + 2]);
      if (hi < 0 || lo < 0) return false;
      out->push_back(static_cast<char>(hi * 16 + lo));
      i += 2;
    } else {
      out->push_back(in[i]);
    }
  }
  return true;
}

bool ParseQuery(std::string_view query, std::map<std::string, std::string>* params) {
  while (!query.empty()) {
    const size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view() : query.substr(amp + 1);
    if (pair.empty()) continue;
    const size_t eq = pair.find('=');
    std::string key, value;
    if (!PercentDecode(pair.substr(0, eq), &key)) return false;
    if (eq != std::string_view::npos && !PercentDecode(pair.substr(eq + 1), &value)) return false;
    params->emplace(std::move(key), std::move(value));
  }
  return true;
}

std::string ParseWsSubscription(const std::map<std::string, std::string>& params,
                                WsSubscription* sub) {
  const auto topics = params.find("topics");
  if (topics == params.end() || topics->second.empty()) {
    return "topics: required, e.g. ?topics=run:1,jobs";
  }
  std::set<std::string> seen;
  std::string_view list = topics->second;
  while (true) {
    const size_t comma = list.find(',');
    const std::string_view item = list.substr(0, comma);
    std::string topic;
    if (!ParseTopic(item, &topic)) {
      return "topics: '" + std::string(item.substr(0, 64)) + "' is not jobs or run:<id>";
    }
    if (seen.insert(topic).second) sub->topics.push_back(topic);
    if (comma == std::string_view::npos) break;
    list = list.substr(comma + 1);
  }
  if (sub->topics.size() > kMaxWsTopics) {
    return "topics: at most " + std::to_string(kMaxWsTopics);
  }
  const auto since = params.find("since");
  if (since != params.end() && !ParseDecimal(since->second, &sub->since)) {
    return "since: must be an integer >= 0";
  }
  return "";
}

}  // namespace server
