#include "bench/ws_bench.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "server/ws/ws_hub.h"
#include "server/ws/ws_server.h"

namespace bench {

using server::WsClient;
using server::WsHub;
using server::WsHubOptions;
using server::WsMessage;
using server::WsServer;
using server::WsServerOptions;

namespace {

constexpr double kTargetP99Ms = 20.0;
constexpr const char* kTopic = "run:1";

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double Quantile(std::vector<double>* samples, double q) {
  if (samples->empty()) return 0.0;
  std::sort(samples->begin(), samples->end());
  const size_t i = std::min(
      samples->size() - 1, static_cast<size_t>(q * static_cast<double>(samples->size() - 1) + 0.5));
  return (*samples)[i];
}

// A flight frame as the pilot sends it (t, position, lasers, action, velocity, alpha, rtv and
// 32 return quantiles), ~900 bytes, with the send time first.
std::string FrameData(int64_t i, double sent_s) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), "{\"sent\":%.9f,\"t\":%.1f,\"position\":[%.3f,%.3f],\"lasers\":[",
                sent_s, static_cast<double>(i) * 0.1, 1.0 + 0.01 * static_cast<double>(i % 300),
                2.5);
  std::string out = buf;
  for (int k = 0; k < 7; ++k) {
    std::snprintf(buf, sizeof(buf), "%s%.4f", k ? "," : "", 0.5 + 0.07 * k);
    out += buf;
  }
  std::snprintf(buf, sizeof(buf),
                "],\"action\":%d,\"velocity\":[%.4f,%.4f],\"alpha\":0.25,\"rtv\":0.125,"
                "\"quantiles\":[",
                static_cast<int>(i % 12), 0.3, -0.1);
  out += buf;
  for (int k = 0; k < 32; ++k) {
    std::snprintf(buf, sizeof(buf), "%s%.5f", k ? "," : "", -1.0 + 0.0625 * k);
    out += buf;
  }
  out += "]}";
  return out;
}

// The send time spliced in by FrameData, read back without parsing the whole message.
bool SentTime(const std::string& message, double* sent_s) {
  const size_t at = message.find("\"sent\":");
  if (at == std::string::npos) return false;
  *sent_s = std::strtod(message.c_str() + at + 7, nullptr);
  return true;
}

struct Run {
  std::vector<double> latencies_ms;
  int64_t frames = 0;
  int64_t expected = 0;
  int64_t lagged = 0;
  double publish_max_ms = 0.0;
  std::string error;
};

Run RunFanout(int clients, double hz, double seconds) {
  Run run;
  WsHub hub(WsHubOptions{}, nullptr);
  WsServerOptions options;
  options.host = "127.0.0.1";
  options.port = 0;
  WsServer server(options, &hub);
  const engine::Status started = server.Start();
  if (!started.ok()) {
    run.error = started.ToString();
    return run;
  }
  const int port = server.port();
  std::vector<std::vector<double>> latencies(static_cast<size_t>(clients));
  std::vector<int64_t> lagged(static_cast<size_t>(clients), 0);
  std::atomic<int> connected{0}, failed{0}, finished{0};
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      WsClient client;
      if (!client.Connect("127.0.0.1", port, std::string("/ws?topics=") + kTopic).ok()) {
        ++failed;
        ++finished;
        return;
      }
      ++connected;  // registered in the hub before the upgrade completes
      std::string message;
      while (client.Read(&message).ok()) {
        const double now = NowS();
        if (message.find("\"type\":\"end\"") != std::string::npos) break;
        if (message.find("\"type\":\"lagged\"") != std::string::npos) {
          ++lagged[static_cast<size_t>(c)];
          continue;
        }
        double sent = 0.0;
        if (SentTime(message, &sent)) {
          latencies[static_cast<size_t>(c)].push_back((now - sent) * 1e3);
        }
      }
      client.Close();
      ++finished;
    });
  }
  const double connect_deadline = NowS() + 30.0;
  while (connected + failed < clients && NowS() < connect_deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  run.frames = std::max<int64_t>(1, std::llround(hz * seconds));
  run.expected = run.frames * connected.load();
  const auto period = std::chrono::duration<double>(1.0 / hz);
  const auto t0 = std::chrono::steady_clock::now();
  for (int64_t i = 1; i <= run.frames; ++i) {
    std::this_thread::sleep_until(t0 +
                                  std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      period * static_cast<double>(i - 1)));
    const double begin = NowS();
    hub.Publish(WsMessage{kTopic, i, "frame", FrameData(i, begin)});
    run.publish_max_ms = std::max(run.publish_max_ms, (NowS() - begin) * 1e3);
  }
  hub.Publish(WsMessage{kTopic, run.frames + 1, "end", "{}"});
  const double end_deadline = NowS() + 10.0;
  while (finished < clients && NowS() < end_deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  server.Stop();  // frees any client still reading
  for (std::thread& t : threads) t.join();
  for (int c = 0; c < clients; ++c) {
    const auto& l = latencies[static_cast<size_t>(c)];
    run.latencies_ms.insert(run.latencies_ms.end(), l.begin(), l.end());
    run.lagged += lagged[static_cast<size_t>(c)];
  }
  if (failed > 0) run.error = std::to_string(failed.load()) + " clients could not connect";
  return run;
}

}  // namespace

nlohmann::json BenchWsFanout(int clients, double hz, double seconds) {
  clients = std::max(1, clients);
  hz = std::max(0.1, hz);
  Run baseline = RunFanout(1, hz, seconds);
  if (!baseline.error.empty()) return {{"ws_fanout_error", baseline.error}};
  Run fanout = RunFanout(clients, hz, seconds);
  const double base_p50 = Quantile(&baseline.latencies_ms, 0.5);
  const double base_p99 = Quantile(&baseline.latencies_ms, 0.99);
  const double p50 = Quantile(&fanout.latencies_ms, 0.5);
  const double p99 = Quantile(&fanout.latencies_ms, 0.99);
  // Quantile() sorted the samples.
  const double max = fanout.latencies_ms.empty() ? 0.0 : fanout.latencies_ms.back();
  const auto deliveries = static_cast<int64_t>(fanout.latencies_ms.size());
  nlohmann::json out = {
      {"ws_fanout_clients", clients},
      {"ws_fanout_hz", hz},
      {"ws_fanout_frames", fanout.frames},
      {"ws_fanout_deliveries", deliveries},
      {"ws_fanout_expected", fanout.expected},
      {"ws_fanout_lagged", fanout.lagged},
      {"ws_fanout_p50_ms", p50},
      {"ws_fanout_p99_ms", p99},
      {"ws_fanout_max_ms", max},
      {"ws_fanout_publish_max_ms", fanout.publish_max_ms},
      {"ws_baseline_p50_ms", base_p50},
      {"ws_baseline_p99_ms", base_p99},
      {"ws_fanout_p99_vs_baseline", base_p99 > 0.0 ? p99 / base_p99 : 0.0},
      {"ws_fanout_target_p99_ms", kTargetP99Ms},
      {"ws_fanout_ok", fanout.error.empty() && deliveries == fanout.expected &&
                           fanout.expected == fanout.frames * clients && p99 <= kTargetP99Ms}};
  if (!fanout.error.empty()) out["ws_fanout_error"] = fanout.error;
  return out;
}

}  // namespace bench
