#include "server/jobs/slurm_protocol.h"

#include <cctype>
#include <map>
#include <regex>
#include <sstream>

#include <nlohmann/json.hpp>

namespace server {
namespace {

using engine::Status;
using engine::StatusOr;
using job_protocol::JobStatus;
using nlohmann::json;

Status Bad(const std::string& field, const std::string& message) {
  return Status::InvalidArgument(field, message);
}

// Slurm names (partitions, accounts): what sbatch takes without quoting surprises.
bool SlurmName(const std::string& s) {
  static const std::regex pattern("^[A-Za-z0-9_.-]{1,64}$");
  return std::regex_match(s, pattern);
}

Status ReadInt(const json& v, const std::string& field, int lo, int hi, int* out) {
  if (!v.is_number_integer()) return Bad(field, "must be an integer");
  const auto x = v.get<int64_t>();
  if (x < lo || x > hi)
    return Bad(field, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  *out = static_cast<int>(x);
  return Status::Ok();
}

Status ReadName(const json& v, const std::string& field, std::string* out) {
  if (!v.is_string()) return Bad(field, "must be a string");
  const std::string s = v.get<std::string>();
  if (!SlurmName(s)) return Bad(field, "must be 1 to 64 of the characters A-Z a-z 0-9 _ . -");
  *out = s;
  return Status::Ok();
}

Status ReadPath(const json& v, const std::string& field, std::string* out) {
  if (!v.is_string()) return Bad(field, "must be a string");
  const std::string s = v.get<std::string>();
  if (s.empty() || s[0] != '/') return Bad(field, "must be an absolute path");
  if (s.find_first_of("\n\r'") != std::string::npos)
    return Bad(field, "must not hold a newline or a single quote");
  *out = s;
  return Status::Ok();
}

Status ReadServerUrl(const json& v, std::string* out) {
  static const std::regex pattern(R"(^https?://[A-Za-z0-9.\-\[\]:]+(:[0-9]{1,5})?/?$)");
  if (!v.is_string()) return Bad("slurm.server_url", "must be a string");
  const std::string s = v.get<std::string>();
  if (!std::regex_match(s, pattern))
    return Bad("slurm.server_url", "must be http://HOST:PORT (how a node reaches this server)");
  *out = s.back() == '/' ? s.substr(0, s.size() - 1) : s;
  return Status::Ok();
}

// 'text' for /bin/sh: single quotes, each ' written as '\''.
std::string ShellQuote(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::optional<int> IntField(const std::string& text) {
  if (text.empty()) return std::nullopt;
  for (char c : text)
    if (!std::isdigit(static_cast<unsigned char>(c))) return std::nullopt;
  try {
    return std::stoi(text);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// "1" or "1-00:30:00" or "00:30:00" or "30:00" or "UNLIMITED" as minutes.
std::optional<int> TimeLimitMinutes(const std::string& text) {
  int days = 0;
  std::string rest = text;
  const size_t dash = text.find('-');
  if (dash != std::string::npos) {
    const std::optional<int> d = IntField(text.substr(0, dash));
    if (!d) return std::nullopt;
    days = *d;
    rest = text.substr(dash + 1);
  }
  std::vector<int> parts;
  std::stringstream ss(rest);
  for (std::string p; std::getline(ss, p, ':');) {
    const std::optional<int> v = IntField(p);
    if (!v) return std::nullopt;
    parts.push_back(*v);
  }
  if (parts.empty() || parts.size() > 3) return std::nullopt;
  // Slurm prints H:M:S (or M:S); a bare number is minutes.
  int minutes = 0;
  if (parts.size() == 1) minutes = parts[0];
  if (parts.size() == 2) minutes = parts[0] + (parts[1] > 0 ? 1 : 0);
  if (parts.size() == 3) minutes = parts[0] * 60 + parts[1] + (parts[2] > 0 ? 1 : 0);
  return days * 24 * 60 + minutes;
}

}  // namespace

StatusOr<SlurmConfig> ParseExecutorConfig(const std::string& json_text) {
  const json doc = json::parse(json_text, nullptr, false);
  if (doc.is_discarded()) return Bad("executor_config", "is not valid JSON");
  if (!doc.is_object()) return Bad("executor_config", "must be a JSON object");
  SlurmConfig c;
  bool have_slurm = false;
  for (const auto& [key, v] : doc.items()) {
    if (key.empty()) return Bad("executor_config", "has an empty key");
    if (key != "slurm") return Bad(key, "unknown executor (the one there is: slurm)");
    have_slurm = true;
    if (!v.is_object()) return Bad("slurm", "must be a JSON object");
    bool have_url = false;
    for (const auto& [k, x] : v.items()) {
      const std::string field = "slurm." + k;
      Status s = Status::Ok();
      if (k == "bin_dir") {
        s = ReadPath(x, field, &c.bin_dir);
      } else if (k == "server_url") {
        s = ReadServerUrl(x, &c.server_url);
        have_url = true;
      } else if (k == "partition") {
        s = ReadName(x, field, &c.partition);
      } else if (k == "account") {
        s = ReadName(x, field, &c.account);
      } else if (k == "cpus_per_task") {
        s = ReadInt(x, field, 1, kMaxSlurmCpus, &c.cpus_per_task);
      } else if (k == "mem_mb") {
        s = ReadInt(x, field, 0, kMaxSlurmMemMb, &c.mem_mb);
      } else if (k == "time_limit_min") {
        s = ReadInt(x, field, 0, kMaxSlurmTimeMin, &c.time_limit_min);
      } else if (k == "artiqn_binary") {
        s = ReadPath(x, field, &c.artiqn_binary);
      } else if (k == "node_tmp_dir") {
        s = ReadPath(x, field, &c.node_tmp_dir);
      } else if (k == "sbatch_args") {
        if (!x.is_array()) return Bad(field, "must be an array of strings");
        for (size_t i = 0; i < x.size(); ++i) {
          const std::string f = field + "[" + std::to_string(i) + "]";
          if (!x[i].is_string() || x[i].get<std::string>().rfind("--", 0) != 0)
            return Bad(f,
                       "must be a string starting with -- (one sbatch option, e.g. --qos=short)");
          c.sbatch_args.push_back(x[i].get<std::string>());
        }
      } else if (k == "poll_s") {
        if (!x.is_number()) return Bad(field, "must be a number");
        c.poll_s = x.get<double>();
        if (!(c.poll_s >= 0.05 && c.poll_s <= 60.0)) return Bad(field, "must be in [0.05, 60]");
      } else {
        return Bad(field, "unknown field");
      }
      ENGINE_RETURN_IF_ERROR(s);
    }
    if (!have_url) return Bad("slurm.server_url", "is required (how a node reaches this server)");
  }
  if (!have_slurm) return Bad("slurm", "is required");
  return c;
}

StatusOr<SlurmResources> ParseSlurmResources(const std::string& json_text) {
  const json doc = json::parse(json_text, nullptr, false);
  if (!doc.is_object()) return Bad("resources", "must be a JSON object");
  SlurmResources r;
  for (const auto& [k, x] : doc.items()) {
    const std::string field = "resources." + k;
    int value = 0;
    std::string name;
    if (k == "cpus") {
      ENGINE_RETURN_IF_ERROR(ReadInt(x, field, 1, kMaxSlurmCpus, &value));
      r.cpus = value;
    } else if (k == "mem_mb") {
      ENGINE_RETURN_IF_ERROR(ReadInt(x, field, 1, kMaxSlurmMemMb, &value));
      r.mem_mb = value;
    } else if (k == "time_limit_min") {
      ENGINE_RETURN_IF_ERROR(ReadInt(x, field, 1, kMaxSlurmTimeMin, &value));
      r.time_limit_min = value;
    } else if (k == "partition") {
      ENGINE_RETURN_IF_ERROR(ReadName(x, field, &name));
      r.partition = name;
    } else if (k == "account") {
      ENGINE_RETURN_IF_ERROR(ReadName(x, field, &name));
      r.account = name;
    } else {
      return Bad(field, "unknown field (cpus, mem_mb, time_limit_min, partition, account)");
    }
  }
  return r;
}

std::string SlurmJobName(int64_t run_id, int64_t job_id) {
  return "artiqn-run-" + std::to_string(run_id) + "-job-" + std::to_string(job_id);
}

std::vector<std::string> SbatchArgv(const SlurmConfig& config, const SlurmSubmission& job) {
  const SlurmResources& r = job.resources;
  const std::string partition = r.partition.value_or(config.partition);
  const std::string account = r.account.value_or(config.account);
  const int cpus = r.cpus.value_or(config.cpus_per_task);
  const int mem_mb = r.mem_mb.value_or(config.mem_mb);
  const int time_min = r.time_limit_min.value_or(config.time_limit_min);
  std::vector<std::string> argv = {
      config.bin_dir + "/sbatch",
      "--parsable",
      // A requeued job would start over under the same token and replay its lines; the server
      // submits a new job instead (resume).
      "--no-requeue",
      "--job-name=" + SlurmJobName(job.run_id, job.job_id),
      // The job gets sbatch's environment, which SlurmEnvironment() scrubbed.
      "--export=ALL",
      "--chdir=" + config.node_tmp_dir,
      "--output=" + config.node_tmp_dir + "/artiqn-job-" + std::to_string(job.job_id) + "-%j.log",
      "--cpus-per-task=" + std::to_string(cpus),
  };
  if (!partition.empty()) argv.push_back("--partition=" + partition);
  if (!account.empty()) argv.push_back("--account=" + account);
  if (mem_mb > 0) argv.push_back("--mem=" + std::to_string(mem_mb));
  if (time_min > 0) argv.push_back("--time=" + std::to_string(time_min));
  for (const std::string& a : config.sbatch_args) argv.push_back(a);
  return argv;
}

std::string BatchScript(const SlurmConfig& config, const SlurmSubmission& job) {
  const std::string id = std::to_string(job.job_id);
  std::ostringstream s;
  s << "#!/bin/sh\n"
    << "# artiqn run " << job.run_id << ", job " << id << " (written by artiqn serve)\n"
    << "set -eu\n"
    << "dir=$(mktemp -d " << ShellQuote(config.node_tmp_dir + "/artiqn-job-" + id + ".XXXXXX")
    << ")\n"
    // The spec is one line of JSON, so it can never hold the terminator line.
    << "cat > \"$dir/spec.json\" <<'ARTIQN_SPEC_END'\n"
    << job.spec_json << "\n"
    << "ARTIQN_SPEC_END\n"
    << "ARTIQN_JOB_TOKEN=" << ShellQuote(job.token) << " exec " << ShellQuote(job.artiqn_binary)
    << " remote-job --server " << ShellQuote(config.server_url) << " --job " << id
    << " --spec \"$dir/spec.json\" --work-dir \"$dir\" --remove-work-dir\n";
  return s.str();
}

std::vector<std::string> SlurmEnvironment(const char* const* environ_entries) {
  static const char* kKept[] = {"PATH", "HOME", "USER", "LOGNAME", "SHELL", "LANG", "TZ", "TMPDIR"};
  std::vector<std::string> out;
  for (const char* const* e = environ_entries; e && *e; ++e) {
    const std::string entry = *e;
    const std::string name = entry.substr(0, entry.find('='));
    bool keep = name.rfind("SLURM_", 0) == 0 || name.rfind("LC_", 0) == 0;
    for (const char* k : kKept) keep = keep || name == k;
    if (keep) out.push_back(entry);
  }
  return out;
}

StatusOr<std::string> ParseSbatchOutput(const std::string& stdout_text) {
  std::string line = stdout_text.substr(0, stdout_text.find('\n'));
  line = line.substr(0, line.find(';'));
  if (!IntField(line)) return Status::Internal("sbatch printed no job id: " + stdout_text);
  return line;
}

std::vector<SlurmJobState> ParseSqueue(const std::string& stdout_text) {
  std::vector<SlurmJobState> out;
  std::stringstream ss(stdout_text);
  for (std::string line; std::getline(ss, line);) {
    const size_t a = line.find('|');
    const size_t b = a == std::string::npos ? a : line.find('|', a + 1);
    if (b == std::string::npos) continue;
    SlurmJobState s;
    s.id = line.substr(0, a);
    s.state = line.substr(a + 1, b - a - 1);
    s.reason = line.substr(b + 1);
    // A state with flags reads "CANCELLED by 0" in some versions; the word is the state.
    s.state = s.state.substr(0, s.state.find(' '));
    if (!IntField(s.id) || s.state.empty()) continue;
    out.push_back(std::move(s));
  }
  return out;
}

StatusOr<SlurmJobState> ParseScontrolJob(const std::string& stdout_text) {
  std::map<std::string, std::string> fields;
  std::stringstream ss(stdout_text);
  for (std::string token; ss >> token;) {
    const size_t eq = token.find('=');
    if (eq != std::string::npos && eq > 0)
      fields.emplace(token.substr(0, eq), token.substr(eq + 1));
  }
  if (!fields.count("JobId") || !fields.count("JobState"))
    return Status::NotFound("Slurm does not know the job: " + stdout_text.substr(0, 200));
  SlurmJobState s;
  s.id = fields["JobId"];
  s.state = fields["JobState"];
  s.reason = fields.count("Reason") ? fields["Reason"] : "";
  if (fields.count("ExitCode")) {
    const std::string& e = fields["ExitCode"];
    const size_t colon = e.find(':');
    s.exit_status = IntField(e.substr(0, colon));
    if (colon != std::string::npos) s.exit_signal = IntField(e.substr(colon + 1));
  }
  if (fields.count("TimeLimit")) s.time_limit_min = TimeLimitMinutes(fields["TimeLimit"]);
  return s;
}

SlurmPhase PhaseOf(const std::string& state) {
  static const char* kPending[] = {"PENDING",     "REQUEUED",      "REQUEUE_HOLD",
                                   "REQUEUE_FED", "RESV_DEL_HOLD", "CONFIGURING"};
  static const char* kEnded[] = {"COMPLETED", "CANCELLED",     "FAILED",      "TIMEOUT",
                                 "NODE_FAIL", "OUT_OF_MEMORY", "BOOT_FAIL",   "DEADLINE",
                                 "PREEMPTED", "REVOKED",       "SPECIAL_EXIT"};
  for (const char* p : kPending)
    if (state == p) return SlurmPhase::kPending;
  for (const char* e : kEnded)
    if (state == e) return SlurmPhase::kEnded;
  return SlurmPhase::kRunning;  // RUNNING, COMPLETING, SUSPENDED, STOPPED, SIGNALING, ...
}

SlurmVerdict VerdictOf(const SlurmJobState& state, const std::optional<RelayExit>& relay,
                       bool cancel_requested) {
  SlurmVerdict v;
  const int status = state.exit_status.value_or(0);
  const int signal = state.exit_signal.value_or(0);
  v.exit_code = relay ? relay->exit_code : signal > 0 ? 128 + signal : status;
  const std::string why =
      state.reason.empty() || state.reason == "None" ? std::string() : " (" + state.reason + ")";
  if (state.state == "COMPLETED") {
    if (!relay || relay->exit_code == job_protocol::kExitOk) {
      v.status = JobStatus::kSucceeded;
    } else if (relay->exit_code == job_protocol::kExitCancelled) {
      v.status = JobStatus::kCancelled;
      v.error = relay->error.empty() ? "cancelled" : relay->error;
    } else {
      v.error =
          relay->error.empty() ? "exit code " + std::to_string(relay->exit_code) : relay->error;
    }
    return v;
  }
  if (state.state == "CANCELLED") {
    v.status = JobStatus::kCancelled;
    v.error = cancel_requested ? "cancelled" : "cancelled in Slurm (not by this server)";
    return v;
  }
  if (state.state == "FAILED" && relay) {
    // The job said why it ended; Slurm only adds that the exit was not 0.
    const bool cancelled = relay->exit_code == job_protocol::kExitCancelled;
    v.status = cancelled ? JobStatus::kCancelled : JobStatus::kFailed;
    v.error = !relay->error.empty() ? relay->error
              : cancelled           ? "cancelled"
                                    : "exit code " + std::to_string(relay->exit_code);
    return v;
  }
  v.status = JobStatus::kFailed;
  if (state.state == "TIMEOUT") {
    v.error = "Slurm: TIMEOUT (the time limit" +
              (state.time_limit_min ? " of " + std::to_string(*state.time_limit_min) + " min"
                                    : std::string()) +
              " was reached)";
  } else if (state.state == "NODE_FAIL") {
    v.error = "Slurm: NODE_FAIL (the node running the job failed" +
              (why.empty() ? std::string() : ": " + why.substr(2, why.size() - 3)) + ")";
  } else if (state.state == "FAILED") {
    v.error = "Slurm: FAILED" + why +
              (signal > 0 ? ", killed by signal " + std::to_string(signal)
                          : ", exit code " + std::to_string(status));
  } else {
    v.error = "Slurm: " + state.state + why;
  }
  return v;
}

}  // namespace server
