// The upgrade's query string without a socket: percent-decoding at the ends of the input, the
// first occurrence of a key winning, and the subscription's refusals (the same 400 bodies the
// server sends, ws_server_test checks them over a real connection).
#include "server/ws/ws_query.h"

#include <map>
#include <string>

#include <gtest/gtest.h>

namespace server {
namespace {

TEST(WsQuery, PercentDecodesAndRefusesBrokenEscapes) {
  std::string out;
  EXPECT_TRUE(PercentDecode("run%3A1%2cjobs+x", &out));
  EXPECT_EQ(out, "run:1,jobs x");
  EXPECT_TRUE(PercentDecode("%41", &out));  // an escape that ends the input
  EXPECT_EQ(out, "A");
  for (const char* broken : {"%", "%4", "a%4", "%G1", "%1g"}) {
    EXPECT_FALSE(PercentDecode(broken, &out)) << broken;
  }
}

TEST(WsQuery, TheFirstOccurrenceOfAKeyWins) {
  std::map<std::string, std::string> params;
  ASSERT_TRUE(ParseQuery("topics=jobs&&since&topics=run:1&token=a%20b", &params));
  EXPECT_EQ(params.at("topics"), "jobs");
  EXPECT_EQ(params.at("since"), "");
  EXPECT_EQ(params.at("token"), "a b");
  EXPECT_FALSE(ParseQuery("topics=jobs&since=%zz", &params));
}

TEST(WsQuery, ReadsTopicsOnceEachAndSince) {
  WsSubscription sub;
  EXPECT_EQ(ParseWsSubscription({{"topics", "run:01,jobs,run:1"}, {"since", "7"}}, &sub), "");
  EXPECT_EQ(sub.topics, (std::vector<std::string>{"run:1", "jobs"}));
  EXPECT_EQ(sub.since, 7);
}

TEST(WsQuery, RefusesWhatTheServerAnswers400To) {
  std::string many;
  for (int i = 1; i <= static_cast<int>(kMaxWsTopics) + 1; ++i) {
    many += (many.empty() ? "run:" : ",run:") + std::to_string(i);
  }
  const std::map<std::string, std::string> bad[] = {
      {},
      {{"topics", ""}},
      {{"topics", "run:0"}},
      {{"topics", "run:1,,jobs"}},
      {{"topics", "run:1234567890123456789"}},  // 19 digits: would overflow
      {{"topics", many}},
      {{"topics", "jobs"}, {"since", "-1"}},
  };
  for (const auto& params : bad) {
    WsSubscription sub;
    EXPECT_NE(ParseWsSubscription(params, &sub), "");
  }
}

}  // namespace
}  // namespace server
