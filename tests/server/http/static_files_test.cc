// The dashboard's files over a real socket: what index.html and its modules load is served, and
// nothing else of the web folder (its package files, README and dev-only npm packages).
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <httplib.h>

#include <nlohmann/json.hpp>

#include "server/http/http_server.h"
#include "tests/testutil/temp_dir.h"

namespace server {
namespace {

void WriteFile(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

// A web folder laid out as after `npm ci` in web/: the dashboard beside what must stay private.
void MakeWebDir(const std::string& root) {
  WriteFile(root + "/index.html", "<html>dashboard</html>");
  WriteFile(root + "/css/app.css", "body {}");
  WriteFile(root + "/js/main.js", "// main");
  WriteFile(root + "/js/views/runs.js", "// runs view");
  WriteFile(root + "/node_modules/uplot/dist/uPlot.esm.js", "// uplot");
  WriteFile(root + "/node_modules/uplot/dist/uPlot.min.css", ".u-wrap {}");
  WriteFile(root + "/node_modules/uplot/package.json", "{}");
  WriteFile(root + "/node_modules/playwright-core/package.json", "{}");
  WriteFile(root + "/node_modules/playwright-core/index.mjs", "// driver");
  WriteFile(root + "/package.json", "{}");
  WriteFile(root + "/package-lock.json", "{}");
  WriteFile(root + "/README.md", "# web");
}

class StaticFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    MakeWebDir(web_.path());
    HttpServerOptions options;
    options.port = 0;
    options.web_dir = web_.path();
    Route health;
    health.method = "GET";
    health.pattern = "/api/v1/health";
    health.handler = [](const HttpRequest&, HttpResponse* res) {
      WriteJson(res, 200, R"({"status": "ok"})");
    };
    server_ = std::make_unique<HttpServer>(options, std::vector<Route>{health});
    ASSERT_TRUE(server_->Start().ok());
    client_ = std::make_unique<httplib::Client>("127.0.0.1", server_->port());
  }

  testutil::TempDir web_{"artiqn_web"};
  std::unique_ptr<HttpServer> server_;
  std::unique_ptr<httplib::Client> client_;
};

TEST_F(StaticFiles, WhatTheDashboardLoadsIsServed) {
  const std::pair<const char*, const char*> served[] = {
      {"/", "<html>dashboard</html>"},
      {"/index.html", "<html>dashboard</html>"},
      {"/css/app.css", "body {}"},
      {"/js/main.js", "// main"},
      {"/js/views/runs.js", "// runs view"},
      {"/node_modules/uplot/dist/uPlot.esm.js", "// uplot"},
      {"/node_modules/uplot/dist/uPlot.min.css", ".u-wrap {}"},
  };
  for (const auto& [path, body] : served) {
    httplib::Result r = client_->Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 200) << path;
    EXPECT_EQ(r->body, body) << path;
  }
  httplib::Result page = client_->Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->get_header_value("Content-Type"), "text/html");
  httplib::Result health = client_->Get("/api/v1/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

TEST_F(StaticFiles, NothingElseOfTheWebFolderIsServed) {
  for (const char* path :
       {"/package.json", "/package-lock.json", "/README.md",
        "/node_modules/playwright-core/package.json", "/node_modules/playwright-core/index.mjs",
        "/node_modules/uplot/package.json", "/node_modules/", "/css/../package.json",
        "/js/%2e%2e/package.json", "/node_modules/uplot/dist/../package.json", "/cssx/app.css"}) {
    httplib::Result r = client_->Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 404) << path;
    const nlohmann::json body = nlohmann::json::parse(r->body, nullptr, false);
    ASSERT_TRUE(body.is_object() && body.contains("error")) << path << ": " << r->body;
    EXPECT_EQ(body["error"].value("code", ""), "not_found") << path;
  }
}

TEST(StaticFilesStart, AMissingWebFolderIsRefusedAndMissingNpmPackagesAreNot) {
  HttpServerOptions options;
  options.port = 0;
  options.web_dir = "/nonexistent/artiqn-web";
  HttpServer missing(options, {});
  EXPECT_EQ(missing.Start().code(), engine::StatusCode::kInvalidArgument);

  // A checkout before `npm ci`: the page is served, uPlot is not there to serve.
  testutil::TempDir web("artiqn_web");
  WriteFile(web.path() + "/index.html", "<html></html>");
  WriteFile(web.path() + "/js/main.js", "// main");
  options.web_dir = web.path();
  HttpServer bare(options, {});
  ASSERT_TRUE(bare.Start().ok());
  httplib::Client client("127.0.0.1", bare.port());
  httplib::Result page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  httplib::Result plots = client.Get("/node_modules/uplot/dist/uPlot.esm.js");
  ASSERT_TRUE(plots);
  EXPECT_EQ(plots->status, 404);
}

}  // namespace
}  // namespace server
