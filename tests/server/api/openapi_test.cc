// The OpenAPI document and the real route table describe the same API: every route is
// documented with its method, and every documented operation is served.
#include <regex>
#include <set>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "server/app/server_app.h"
#include "tests/testutil/read_file.h"

namespace server {
namespace {

TEST(OpenApi, DocumentMatchesTheRouteTable) {
  const std::string text =
      testutil::ReadFile(std::string(ARTIQN_SOURCE_DIR) + "/server/api/openapi.json");
  ASSERT_FALSE(text.empty());
  const nlohmann::json doc = nlohmann::json::parse(text);
  EXPECT_EQ(doc["openapi"].get<std::string>().substr(0, 2), "3.");

  std::set<std::string> documented;
  for (const auto& [path, ops] : doc["paths"].items())
    for (const auto& [method, op] : ops.items()) {
      std::string upper = method;
      for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      documented.insert(upper + " " + path);
      EXPECT_TRUE(op.contains("summary")) << path;
      // Path parameters in the pattern are declared as parameters.
      std::smatch m;
      std::string rest = path;
      while (std::regex_search(rest, m, std::regex(R"(\{([a-z_]+)\})"))) {
        bool declared = false;
        for (const auto& p : op.value("parameters", nlohmann::json::array()))
          declared |= p["in"] == "path" && p["name"] == m[1].str();
        EXPECT_TRUE(declared) << method << " " << path << " lacks path parameter " << m[1];
        rest = m.suffix();
      }
    }

  ServerApp app{ServerOptions{}};  // never started: only the table is read
  std::set<std::string> served;
  for (const Route& r : ApiRoutes(&app)) {
    served.insert(r.method + " " + r.pattern);
    // Every mutating call is a POST/PUT/DELETE, and every POST/DELETE is mutating.
    EXPECT_EQ(r.mutating, r.method != "GET") << r.method << " " << r.pattern;
  }
  EXPECT_EQ(documented, served);
}

}  // namespace
}  // namespace server
