// The query string of a WebSocket upgrade (/ws?topics=run:1,jobs&since=SEQ&token=T): its
// percent-decoding and the subscription it asks for. Apart from Beast (ws_server.cc) so these
// bytes from any client can be unit-tested and fuzzed without a socket. Thread-safe: pure
// functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace server {

inline constexpr size_t kMaxWsTopics = 32;

// One query component, %XX-decoded ('+' is a space). False on a broken escape.
bool PercentDecode(std::string_view in, std::string* out);
// key -> decoded value; the first occurrence of a key wins. False on a broken escape.
bool ParseQuery(std::string_view query, std::map<std::string, std::string>* params);

struct WsSubscription {
  std::vector<std::string> topics;  // "jobs" or "run:ID", each once, in the order asked
  int64_t since = -1;               // -1: live messages only
};
// The "topics" (required) and "since" of decoded query parameters. Returns the reason for a
// refusal (the 400 response's body), or an empty string when *sub is filled.
std::string ParseWsSubscription(const std::map<std::string, std::string>& params,
                                WsSubscription* sub);

}  // namespace server
