#include "server/app/server_options.h"

#include <climits>

#include <unistd.h>

namespace server {

bool IsLoopbackHost(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

engine::Status ServerOptions::Finalize() {
  if (port < 0 || port > 65535)
    return engine::Status::InvalidArgument("--port", "must be in [0, 65535]");
  if (ws_port < 0 || ws_port > 65535)
    return engine::Status::InvalidArgument("--ws-port", "must be in [0, 65535]");
  if (port != 0 && port == ws_port)
    return engine::Status::InvalidArgument("--ws-port", "must differ from --port");
  if (max_jobs < 1 || max_jobs > 64)
    return engine::Status::InvalidArgument("--max-jobs", "must be in [1, 64]");
  if (max_sweep_points < 1 || max_sweep_points > 1000)
    return engine::Status::InvalidArgument("--max-sweep-points", "must be in [1, 1000]");
  if (request_head_timeout_s < 0 || request_head_timeout_s > 3600)
    return engine::Status::InvalidArgument("--request-head-timeout-s", "must be in [0, 3600]");
  if (keep_alive_timeout_s < 1 || keep_alive_timeout_s > 3600)
    return engine::Status::InvalidArgument("--keep-alive-timeout-s", "must be in [1, 3600]");
  if (!IsLoopbackHost(host) && token.empty())
    return engine::Status::InvalidArgument(
        "--token",
        "listening on " + host + " (beyond loopback) needs a token (--token or ARTIQN_TOKEN)");
  if (data_dir.empty()) return engine::Status::InvalidArgument("--data", "must not be empty");
  if (db_path.empty()) db_path = data_dir + "/artiqn.db";
  const std::string source = ARTIQN_SOURCE_DIR;
  if (web_dir.empty()) web_dir = source + "/web";
  if (migrations_dir.empty()) migrations_dir = source + "/migrations";
  if (models_dir.empty()) models_dir = source + "/models";
  if (binary.empty()) {
    char buf[PATH_MAX];
    const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
    if (n <= 0)
      return engine::Status::Internal("cannot find the artiqn executable (/proc/self/exe)");
    binary.assign(buf, static_cast<size_t>(n));
  }
  return engine::Status::Ok();
}

}  // namespace server
