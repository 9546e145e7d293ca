#include "cli/job_relay.h"

#include <fstream>
#include <vector>

#include <httplib.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "engine/blob.h"
#include "server/jobs/job_token.h"

namespace cli {
namespace {

using nlohmann::json;

// Cheap tests before any JSON is parsed: the job writes compact JSON.
bool IsHeartbeat(const std::string& line) {
  return line.find("\"type\":\"heartbeat\"") != std::string::npos && line.size() < 200;
}
bool MayNameFile(const std::string& line) {
  return line.find("\"path\"") != std::string::npos &&
         (line.find("\"type\":\"checkpoint\"") != std::string::npos ||
          line.find("\"type\":\"model\"") != std::string::npos);
}

std::string BaseName(const std::string& path) { return path.substr(path.find_last_of('/') + 1); }

// A 4xx means the server refuses this job for good; anything else may pass.
bool Refusal(int status) {
  return status == 401 || status == 403 || status == 404 || status == 409;
}

std::string ErrorText(const httplib::Result& r) {
  if (!r) return "no answer from the server (" + httplib::to_string(r.error()) + ")";
  const json body = json::parse(r->body, nullptr, false);
  if (body.is_object() && body.contains("error") && body["error"].is_object())
    return "HTTP " + std::to_string(r->status) + ": " + body["error"].value("message", "");
  return "HTTP " + std::to_string(r->status);
}

}  // namespace

JobRelay::JobRelay(RelayOptions options)
    : options_(std::move(options)),
      client_(std::make_unique<httplib::Client>(options_.server_url)),
      last_contact_(std::chrono::steady_clock::now()) {
  client_->set_connection_timeout(5, 0);
  client_->set_read_timeout(30, 0);
  client_->set_write_timeout(30, 0);
  client_->set_bearer_token_auth(options_.token);
  client_->set_keep_alive(true);
}

JobRelay::~JobRelay() = default;

void JobRelay::Add(const std::string& line) {
  if (IsHeartbeat(line)) return;
  Pending p{line, ""};
  std::lock_guard<std::mutex> lock(mu_);
  if (MayNameFile(line)) {
    const json event = json::parse(line, nullptr, false);
    if (event.is_object() && event.value("path", json()).is_string()) {
      // Staged now: the job writes the next checkpoint over the same path.
      const std::string from = event["path"].get<std::string>();
      const std::string to =
          options_.stage_dir + "/l" + std::to_string(added_) + "-" + BaseName(from);
      if (link(from.c_str(), to.c_str()) == 0) {
        p.staged_path = to;
      } else {
        engine::StatusOr<std::vector<uint8_t>> bytes = engine::ReadFileBytes(from);
        if (bytes.ok() && engine::WriteFileAtomic(to, *bytes).ok()) p.staged_path = to;
      }
      // The job writes each checkpoint under a new name and never reads one back: the staged
      // copy is the only one needed (a long training would otherwise fill the node's disk).
      if (!p.staged_path.empty()) std::remove(from.c_str());
    }
  }
  pending_.push_back(std::move(p));
  ++added_;
  added_cv_.notify_one();
}

void JobRelay::WaitForLines(double max_s) {
  std::unique_lock<std::mutex> lock(mu_);
  added_cv_.wait_for(lock, std::chrono::duration<double>(max_s),
                     [this] { return !pending_.empty(); });
}

engine::Status JobRelay::Download(const std::string& name, const std::string& path) {
  const std::string url = "/api/v1/jobs/" + std::to_string(options_.job_id) + "/inputs/" + name;
  httplib::Result r = client_->Get(url);
  if (!r || r->status != 200)
    return engine::Status::IoError("cannot download input " + name + ": " + ErrorText(r));
  const std::string sha = r->get_header_value("X-Content-SHA256");
  if (!server::SameDigest(server::Sha256Hex(r->body), sha))
    return engine::Status::Corrupt("input " + name + " arrived with a different SHA-256");
  return engine::WriteFileAtomic(path, std::vector<uint8_t>(r->body.begin(), r->body.end()));
}

// Uploads the staged file in chunks (resuming where the server's copy ends) and returns the
// line rewritten to name the upload.
engine::StatusOr<std::string> JobRelay::Upload(int64_t line_no, Pending* p, std::string* why,
                                               bool* refused) {
  engine::StatusOr<std::vector<uint8_t>> bytes = engine::ReadFileBytes(p->staged_path);
  json event = json::parse(p->line, nullptr, false);
  const std::string name = BaseName(p->staged_path);  // "l<line>-<file>": one per line
  if (!bytes.ok() || !event.is_object()) {
    *why = "the staged file of line " + std::to_string(line_no) + " cannot be read";
    return engine::Status::IoError(*why);
  }
  const std::string url = "/api/v1/jobs/" + std::to_string(options_.job_id) + "/uploads/" + name;
  size_t offset = 0;
  while (offset < bytes->size() || (bytes->empty() && offset == 0)) {
    const size_t n = std::min(options_.chunk_bytes, bytes->size() - offset);
    const std::string chunk(reinterpret_cast<const char*>(bytes->data()) + offset, n);
    httplib::Result r =
        client_->Put(url + "?offset=" + std::to_string(offset), chunk, "application/octet-stream");
    if (r && r->status == 200) {
      offset += n;
      if (bytes->empty()) break;
      continue;
    }
    // 409 with the size the server holds: an earlier attempt got further than it heard.
    const json body = r ? json::parse(r->body, nullptr, false) : json();
    if (r && r->status == 409 && body.is_object() &&
        body.value("size", json()).is_number_integer()) {
      const auto held = body["size"].get<int64_t>();
      if (held >= 0 && static_cast<size_t>(held) <= bytes->size()) {
        offset = static_cast<size_t>(held);
        if (offset == bytes->size()) break;
        continue;
      }
    }
    *why = "upload " + name + ": " + ErrorText(r);
    *refused = r && Refusal(r->status) && r->status != 409;
    return engine::Status::IoError(*why);
  }
  event.erase("path");
  event["upload"] = name;
  event["size"] = bytes->size();
  event["sha256"] = server::Sha256Hex(bytes->data(), bytes->size());
  return event.dump();
}

JobRelay::Sent JobRelay::SendOnce(const std::optional<server::RelayExit>& exit, std::string* why) {
  std::vector<Pending*> batch;
  size_t bytes = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (Pending& p : pending_) {
      if (!batch.empty() && bytes + p.line.size() > options_.batch_bytes) break;
      batch.push_back(&p);  // deque elements stay put while only the back grows
      bytes += p.line.size();
    }
  }
  const bool last = exit && !exit_delivered_ && batch.size() == [this] {
    std::lock_guard<std::mutex> lock(mu_);
    return pending_.size();
  }();
  if (batch.empty() && !last && seconds_since_contact() < options_.heartbeat_s)
    return Sent::kNothing;
  json lines = json::array();
  for (size_t i = 0; i < batch.size(); ++i) {
    Pending* p = batch[i];
    if (!p->staged_path.empty()) {
      bool refused = false;
      engine::StatusOr<std::string> line =
          Upload(acked_ + static_cast<int64_t>(i), p, why, &refused);
      if (!line.ok()) return refused ? Sent::kRefused : Sent::kRetry;
      std::remove(p->staged_path.c_str());
      p->line = *line;
      p->staged_path.clear();
    }
    lines.push_back(p->line);
  }
  json body = {{"first", acked_}, {"lines", lines}};
  if (last) body["exit"] = {{"code", exit->exit_code}, {"error", exit->error}};
  httplib::Result r = client_->Post("/api/v1/jobs/" + std::to_string(options_.job_id) + "/lines",
                                    body.dump(), "application/json");
  if (!r || r->status != 200) {
    *why = ErrorText(r);
    return r && Refusal(r->status) ? Sent::kRefused : Sent::kRetry;
  }
  const json answer = json::parse(r->body, nullptr, false);
  const int64_t taken = answer.is_object() ? answer.value("lines_received", acked_) : acked_;
  last_contact_ = std::chrono::steady_clock::now();
  {
    std::lock_guard<std::mutex> lock(mu_);
    while (acked_ < taken && !pending_.empty()) {
      pending_.pop_front();
      ++acked_;
    }
  }
  if (last) exit_delivered_ = true;
  return Sent::kSent;
}

bool JobRelay::all_sent() const {
  std::lock_guard<std::mutex> lock(mu_);
  return pending_.empty();
}

double JobRelay::seconds_since_contact() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - last_contact_).count();
}

}  // namespace cli
