// The WebSocket upgrade's query string (server/ws/ws_query.h): percent-decoding and the
// subscription (topics, since) any client may send before it is authorized.
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>

#include "server/ws/ws_query.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view query(reinterpret_cast<const char*>(data), size);
  std::string decoded;
  if (server::PercentDecode(query, &decoded)) {
    FUZZ_CHECK(decoded.size() <= query.size(), "decoding never grows");
  }
  std::map<std::string, std::string> params;
  if (!server::ParseQuery(query, &params)) return 0;
  server::WsSubscription sub;
  if (!server::ParseWsSubscription(params, &sub).empty()) return 0;
  FUZZ_CHECK(!sub.topics.empty() && sub.topics.size() <= server::kMaxWsTopics, "topic count");
  for (const std::string& topic : sub.topics) {
    FUZZ_CHECK(topic == "jobs" || (topic.rfind("run:", 0) == 0 && topic.size() > 4 &&
                                   topic[4] >= '1' && topic[4] <= '9'),
               topic.c_str());
  }
  FUZZ_CHECK(sub.since >= -1, "since");
  return 0;
}
