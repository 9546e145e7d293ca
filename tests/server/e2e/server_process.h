// A real `artiqn serve` child process on ephemeral loopback ports, for end-to-end tests.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <httplib.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "tests/testutil/read_file.h"
#include "tests/testutil/temp_dir.h"
#include "tests/testutil/wait_until.h"

namespace e2e {

using ::testutil::MakeTempDir;

class ServerProcess {
 public:
  explicit ServerProcess(std::string data_dir, std::vector<std::string> extra_args = {})
      : data_dir_(std::move(data_dir)), extra_(std::move(extra_args)) {}
  ~ServerProcess() { Stop(SIGKILL); }

  bool Start() {
    const std::string port_file = data_dir_ + "/ports.json";
    std::remove(port_file.c_str());
    std::vector<std::string> args = {ARTIQN_BINARY, "serve",
                                     "--port",      std::to_string(fixed_http_port_),
                                     "--ws-port",   std::to_string(fixed_ws_port_),
                                     "--data",      data_dir_,
                                     "--port-file", port_file};
    args.insert(args.end(), extra_.begin(), extra_.end());
    pid_ = fork();
    if (pid_ == 0) {
      const std::string log = data_dir_ + "/server.log";
      FILE* f = std::freopen(log.c_str(), "a", stderr);
      (void)f;
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    bool ready = false;
    testutil::WaitUntil(
        [&] {
          const nlohmann::json ports =
              nlohmann::json::parse(testutil::ReadFile(port_file), nullptr, false);
          if (ports.is_object()) {
            http_port_ = ports["http_port"];
            ws_port_ = ports["ws_port"];
            ready = true;
            return true;
          }
          int status = 0;
          if (waitpid(pid_, &status, WNOHANG) != pid_) return false;
          pid_ = -1;  // it died before it was ready
          return true;
        },
        /*timeout_s=*/20.0, /*poll_ms=*/100);  // a cold start migrates the database
    return ready;
  }

  // Sends `sig` and waits for the process (SIGTERM: a clean stop; SIGKILL: a crash).
  void Stop(int sig = SIGTERM) {
    if (pid_ <= 0) return;
    kill(pid_, sig);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }

  // Ports to listen on (0: any free one), e.g. to restart on the same address.
  void set_ports(int http_port, int ws_port) {
    fixed_http_port_ = http_port;
    fixed_ws_port_ = ws_port;
  }
  bool Alive() const { return pid_ > 0 && kill(pid_, 0) == 0; }
  int http_port() const { return http_port_; }
  int ws_port() const { return ws_port_; }
  const std::string& data_dir() const { return data_dir_; }
  pid_t pid() const { return pid_; }
  std::unique_ptr<httplib::Client> Client() const {
    auto c = std::make_unique<httplib::Client>("127.0.0.1", http_port_);
    c->set_read_timeout(120, 0);
    return c;
  }

 private:
  std::string data_dir_;
  std::vector<std::string> extra_;
  pid_t pid_ = -1;
  int http_port_ = 0, ws_port_ = 0;
  int fixed_http_port_ = 0, fixed_ws_port_ = 0;
};

}  // namespace e2e
