#include "server/http/http_server.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include <httplib.h>

#include <nlohmann/json.hpp>

#include "server/http/connection_reaper.h"
#include "server/http/elastic_pool.h"

namespace server {
namespace {

// "/api/v1/runs/{id}/metrics" -> "/api/v1/runs/([^/]+)/metrics"
std::string PatternToRegex(const std::string& pattern) {
  static const std::regex param(R"(\{[a-z_]+\})");
  return std::regex_replace(pattern, param, "([^/]+)");
}

int LatencyBucket(double seconds) {
  static const double kBounds[HttpStats::kBuckets - 1] = {0.001, 0.005, 0.01, 0.05, 0.1, 0.5, 1.0};
  for (int i = 0; i < HttpStats::kBuckets - 1; ++i)
    if (seconds <= kBounds[i]) return i;
  return HttpStats::kBuckets - 1;
}

}  // namespace

void WriteJson(HttpResponse* res, int http_status, const std::string& json_text) {
  res->status = http_status;
  res->content_type = "application/json";
  res->body = json_text;
}

void WriteError(HttpResponse* res, int http_status, const std::string& code,
                const std::string& message, const std::string& field) {
  nlohmann::json error = {{"code", code}, {"message", message}};
  error["field"] = field.empty() ? nlohmann::json(nullptr) : nlohmann::json(field);
  WriteJson(res, http_status, nlohmann::json{{"error", error}}.dump());
}

void WriteStatus(HttpResponse* res, const engine::Status& status) {
  int http = 500;
  switch (status.code()) {
    case engine::StatusCode::kOk:
      http = 200;
      break;
    case engine::StatusCode::kInvalidArgument:
      http = 400;
      break;
    case engine::StatusCode::kNotFound:
      http = 404;
      break;
    case engine::StatusCode::kFailedPrecondition:
      http = 409;
      break;
    case engine::StatusCode::kCorrupt:
      http = 422;
      break;
    case engine::StatusCode::kCancelled:
      http = 409;
      break;
    case engine::StatusCode::kIoError:
    case engine::StatusCode::kInternal:
      http = 500;
      break;
  }
  WriteError(res, http, engine::StatusCodeName(status.code()), status.message(), status.field());
}

namespace {

// httplib's task queue over the elastic pool: one thread per held connection, never a queue
// behind idle ones.
class PoolTaskQueue : public httplib::TaskQueue {
 public:
  explicit PoolTaskQueue(ElasticPool* pool) : pool_(pool) {}
  void enqueue(std::function<void()> fn) override { pool_->Submit(std::move(fn)); }
  void shutdown() override { pool_->Shutdown(); }

 private:
  ElasticPool* pool_;
};

// httplib 0.11.4 listens with a backlog of 5, fixed when libcpp-httplib was compiled. Linux
// takes a second listen() on a listening socket as a new backlog, and the socket is a protected
// member, so this is the one reason to subclass.
class BackloggedServer : public httplib::Server {
 public:
  bool SetListenBacklog(int backlog) { return ::listen(svr_sock_, backlog) == 0; }
};

std::string PeerKey(const httplib::Request& req) {
  return req.remote_addr + ":" + std::to_string(req.remote_port);
}

// What the dashboard loads, as (URL prefix, folder under web_dir). web_dir also holds
// package.json, the README and the dev-only npm packages (playwright-core, the browser tests'
// driver): mounting the whole folder served all of them.
struct DashboardMount {
  const char* url_prefix;
  const char* sub_dir;
};
constexpr DashboardMount kDashboardMounts[] = {
    {"/css/", "/css"},
    {"/js/", "/js"},
    {"/node_modules/uplot/dist/", "/node_modules/uplot/dist"},
};

bool ReadWholeFile(const std::string& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in.is_open()) return false;
  std::stringstream ss;
  ss << in.rdbuf();
  *out = ss.str();
  return true;
}

engine::Status MountDashboard(httplib::Server* svr, const std::string& web_dir) {
  if (!std::filesystem::is_directory(web_dir))
    return engine::Status::InvalidArgument("web_dir", "cannot serve " + web_dir);
  for (const DashboardMount& m : kDashboardMounts) {
    const std::string dir = web_dir + m.sub_dir;
    // A checkout without `npm ci` in web/ still serves the API; the plots alone are missing.
    if (!svr->set_mount_point(m.url_prefix, dir))
      std::fprintf(stderr, "artiqn serve: %s is missing; the dashboard will not load fully\n",
                   dir.c_str());
  }
  // Read per request, so an edited page shows on reload, as the mounted folders do.
  const std::string index = web_dir + "/index.html";
  svr->Get(R"(/(index\.html)?)", [index](const httplib::Request&, httplib::Response& res) {
    std::string body;
    if (!ReadWholeFile(index, &body)) {
      res.status = 404;
      return;
    }
    res.set_content(body, "text/html");
  });
  return engine::Status::Ok();
}

}  // namespace

struct HttpServer::Impl {
  HttpServerOptions options;
  ElasticPool pool{ElasticPoolOptions{}};
  std::vector<Route> routes;
  BackloggedServer server;
  std::unique_ptr<ConnectionReaper> reaper;  // when request_head_timeout_s > 0
  std::thread thread;
  int port = 0;
  HttpStats stats;
};

HttpServer::HttpServer(const HttpServerOptions& options, std::vector<Route> routes)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->routes = std::move(routes);
}

HttpServer::~HttpServer() { Stop(); }

const HttpStats& HttpServer::stats() const { return impl_->stats; }
int HttpServer::port() const { return impl_->port; }

engine::Status HttpServer::Start() {
  Impl* impl = impl_.get();
  BackloggedServer& svr = impl->server;
  // Each connection holds a worker while it lives (keep-alive waits, long polls on
  // GET /jobs/{id}?wait=): a fixed pool of 32 let 32 idle clients stall every new request for
  // the 5 s keep-alive timeout. The elastic pool gives each connection a thread (up to 1024).
  svr.new_task_queue = [impl] { return new PoolTaskQueue(&impl->pool); };
  svr.set_payload_max_length(impl->options.max_body_bytes);
  svr.set_keep_alive_max_count(10000);
  svr.set_keep_alive_timeout(impl->options.keep_alive_timeout_s);
  // Headers and body leave in separate writes: without TCP_NODELAY, Nagle and delayed ACKs
  // add ~40 ms to every keep-alive response.
  svr.set_tcp_nodelay(true);

  for (const Route& route : impl->routes) {
    const Route* r = &route;
    auto handler = [impl, r](const httplib::Request& hreq, httplib::Response& hres) {
      const auto t0 = std::chrono::steady_clock::now();
      HttpRequest req;
      req.method = hreq.method;
      req.path = hreq.path;
      for (const auto& [k, v] : hreq.params) req.query[k] = v;
      for (const auto& [k, v] : hreq.headers) {
        std::string lower = k;
        for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        req.headers[lower] = v;
      }
      for (size_t i = 1; i < hreq.matches.size(); ++i) req.path_params.push_back(hreq.matches[i]);
      req.body = hreq.body;
      req.remote_addr = hreq.remote_addr;
      HttpResponse res;
      if (r->mutating && !r->job_token && !impl->options.token.empty() &&
          req.Header("authorization") != "Bearer " + impl->options.token) {
        WriteError(&res, 401, "unauthorized", "this call needs Authorization: Bearer <token>");
      } else {
        try {
          r->handler(req, &res);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "artiqn serve: %s %s: unhandled exception: %s\n", req.method.c_str(),
                       req.path.c_str(), e.what());
          WriteError(&res, 500, "internal", "internal error");
        }
      }
      hres.status = res.status;
      for (const auto& [k, v] : res.headers) hres.set_header(k.c_str(), v);
      hres.set_content(res.body, res.content_type.c_str());
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      impl->stats.requests.fetch_add(1, std::memory_order_relaxed);
      if (res.status >= 500) {
        impl->stats.errors_5xx.fetch_add(1, std::memory_order_relaxed);
      } else if (res.status >= 400) {
        impl->stats.errors_4xx.fetch_add(1, std::memory_order_relaxed);
      }
      impl->stats.latency_buckets[LatencyBucket(seconds)].fetch_add(1, std::memory_order_relaxed);
      impl->stats.latency_sum_us.fetch_add(static_cast<int64_t>(seconds * 1e6),
                                           std::memory_order_relaxed);
    };
    const std::string regex = PatternToRegex(route.pattern);
    if (route.method == "GET") {
      svr.Get(regex, handler);
    } else if (route.method == "POST") {
      svr.Post(regex, handler);
    } else if (route.method == "DELETE") {
      svr.Delete(regex, handler);
    } else if (route.method == "PUT") {
      svr.Put(regex, handler);
    } else if (route.method == "PATCH") {
      svr.Patch(regex, handler);
    }
  }
  if (!impl->options.web_dir.empty()) {
    const engine::Status mounted = MountDashboard(&svr, impl->options.web_dir);
    if (!mounted.ok()) return mounted;
  }
  // Unknown paths and methods, and httplib's own refusals (413, 400), get the JSON error shape.
  svr.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    const char* code = res.status == 404   ? "not_found"
                       : res.status == 413 ? "payload_too_large"
                       : res.status == 405 ? "method_not_allowed"
                                           : "bad_request";
    std::string message = res.status == 404   ? "no such path: " + req.path
                          : res.status == 413 ? "request body too large"
                                              : "bad request";
    HttpResponse out;
    WriteError(&out, res.status, code, message);
    res.set_content(out.body, "application/json");
  });

  impl->port =
      impl->options.port == 0
          ? svr.bind_to_any_port(impl->options.host)
          : (svr.bind_to_port(impl->options.host, impl->options.port) ? impl->options.port : -1);
  if (impl->port <= 0)
    return engine::Status::IoError("cannot listen on " + impl->options.host + ":" +
                                   std::to_string(impl->options.port));
  if (!svr.SetListenBacklog(impl->options.listen_backlog))
    std::fprintf(stderr, "artiqn serve: cannot raise the listen backlog to %d\n",
                 impl->options.listen_backlog);
  if (impl->options.request_head_timeout_s > 0) {
    ConnectionReaperOptions ro;
    ro.local_port = impl->port;
    ro.request_head_timeout_s = impl->options.request_head_timeout_s;
    impl->reaper = std::make_unique<ConnectionReaper>(ro, &impl->stats.closed_request_head_timeout);
    ConnectionReaper* reaper = impl->reaper.get();
    // Both run on the connection's thread: a complete head (before any body) and the end of
    // its response, whatever the status, so a request being handled is never reaped.
    svr.set_pre_routing_handler([reaper](const httplib::Request& req, httplib::Response&) {
      reaper->RequestStarted(PeerKey(req));
      return httplib::Server::HandlerResponse::Unhandled;
    });
    svr.set_logger([reaper](const httplib::Request& req, const httplib::Response&) {
      reaper->RequestFinished(PeerKey(req));
    });
    reaper->Start();
  }
  impl->thread = std::thread([impl] { impl->server.listen_after_bind(); });
  for (int i = 0; i < 500 && !svr.is_running(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  return engine::Status::Ok();
}

void HttpServer::Stop() {
  if (!impl_) return;
  if (impl_->reaper) impl_->reaper->Stop();
  impl_->server.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace server
