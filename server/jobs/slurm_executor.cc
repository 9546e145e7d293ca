#include "server/jobs/slurm_executor.h"

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

extern char** environ;

namespace server {
namespace {

using Clock = std::chrono::steady_clock;
using job_protocol::JobStatus;

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The first line of what a command said, for an error message.
std::string FirstLine(const CommandResult& r) {
  const std::string& text = r.err.empty() ? r.out : r.err;
  std::string line = text.substr(0, text.find('\n'));
  return line.size() > 300 ? line.substr(0, 300) + "..." : line;
}

}  // namespace

struct SlurmExecutor::Impl {
  struct Tracked {
    std::string slurm_id;
    SlurmPhase phase = SlurmPhase::kPending;
    std::string pending_reason;
    Clock::time_point running_since, last_heard, ended_at;
    bool ended_seen = false;
    bool cancel_requested = false;
    std::optional<RelayExit> relay_exit;
  };
  struct Finished {
    int64_t job_id;
    SlurmVerdict verdict;
  };

  SlurmExecutorOptions options;
  SlurmCallbacks callbacks;
  CommandRunner run;
  mutable std::mutex mu;
  std::condition_variable wake;
  std::map<int64_t, Tracked> jobs;  // guarded by mu
  bool stop = false;
  bool controller_down_reported = false;
  std::thread watcher;

  std::string Bin(const char* name) const { return options.config.bin_dir + "/" + name; }

  void Watch() {
    std::unique_lock<std::mutex> lock(mu);
    while (!stop) {
      wake.wait_for(lock, std::chrono::duration<double>(options.config.poll_s));
      if (stop) break;
      lock.unlock();
      PollOnce();
      lock.lock();
    }
  }

  // One round: squeue for every tracked job, scontrol for the ended and the vanished.
  void PollOnce() {
    std::vector<std::pair<int64_t, std::string>> ids;
    {
      std::lock_guard<std::mutex> lock(mu);
      for (const auto& [job_id, t] : jobs) ids.emplace_back(job_id, t.slurm_id);
    }
    if (ids.empty()) return;
    std::string list;
    for (const auto& [job_id, slurm_id] : ids) list += (list.empty() ? "" : ",") + slurm_id;
    engine::StatusOr<CommandResult> q =
        run({Bin("squeue"), "-h", "-t", "all", "-o", "%i|%T|%r", "-j", list}, "");
    std::map<std::string, SlurmJobState> seen;
    if (q.ok()) {
      for (SlurmJobState& s : ParseSqueue(q->out)) seen[s.id] = std::move(s);
      // squeue fails when none of the ids is known any more ("Invalid job id"); a controller
      // that does not answer is only a reason to ask again next round.
      if (q->exit_code != 0 && seen.empty() && q->err.find("Invalid job id") == std::string::npos) {
        ReportControllerDown(FirstLine(*q));
        return;
      }
    } else {
      ReportControllerDown(q.status().message());
      return;
    }
    controller_down_reported = false;
    std::vector<Finished> finished;
    std::vector<std::pair<int64_t, std::string>> started, pending;
    for (const auto& [job_id, slurm_id] : ids) {
      auto it = seen.find(slurm_id);
      const bool known = it != seen.end();
      if (known && PhaseOf(it->second.state) != SlurmPhase::kEnded) {
        Advance(job_id, it->second, &started, &pending, &finished);
      } else {
        Ended(job_id, slurm_id, &finished);
      }
    }
    for (const auto& [job_id, reason] : pending)
      if (callbacks.on_pending) callbacks.on_pending(job_id, reason);
    for (const auto& [job_id, slurm_id] : started)
      if (callbacks.on_running) callbacks.on_running(job_id, slurm_id);
    for (const Finished& f : finished)
      callbacks.on_finished(f.job_id, f.verdict.status, f.verdict.exit_code, f.verdict.error);
  }

  void ReportControllerDown(const std::string& why) {
    if (controller_down_reported) return;
    controller_down_reported = true;
    std::fprintf(stderr, "artiqn serve: squeue failed (%s); asking again every %.1f s\n",
                 why.c_str(), options.config.poll_s);
  }

  // A job Slurm still lists as pending or running.
  void Advance(int64_t job_id, const SlurmJobState& s,
               std::vector<std::pair<int64_t, std::string>>* started,
               std::vector<std::pair<int64_t, std::string>>* pending,
               std::vector<Finished>* finished) {
    std::string cancel_id;
    {
      std::lock_guard<std::mutex> lock(mu);
      auto it = jobs.find(job_id);
      if (it == jobs.end()) return;
      Tracked& t = it->second;
      const SlurmPhase phase = PhaseOf(s.state);
      if (phase == SlurmPhase::kPending) {
        if (s.reason != t.pending_reason) pending->emplace_back(job_id, s.reason);
        t.pending_reason = s.reason;
        return;
      }
      if (t.phase != SlurmPhase::kRunning) {
        t.phase = SlurmPhase::kRunning;
        t.running_since = Clock::now();
        started->emplace_back(job_id, t.slurm_id);
      }
      const double quiet_s = std::min(SecondsSince(t.running_since), SecondsSince(t.last_heard));
      if (quiet_s <= options.heartbeat_timeout_s) return;
      cancel_id = t.slurm_id;
      SlurmVerdict v;
      v.status = JobStatus::kFailed;
      char why[160];
      std::snprintf(why, sizeof(why), "no heartbeat for %g s; Slurm job %s was cancelled",
                    options.heartbeat_timeout_s, t.slurm_id.c_str());
      v.error = why;
      finished->push_back({job_id, v});
      jobs.erase(it);
    }
    (void)run({Bin("scancel"), cancel_id}, "");
  }

  // A job Slurm lists as ended, or no longer lists at all.
  void Ended(int64_t job_id, const std::string& slurm_id, std::vector<Finished>* finished) {
    engine::StatusOr<CommandResult> r = run({Bin("scontrol"), "-o", "show", "job", slurm_id}, "");
    std::optional<SlurmJobState> state;
    if (r.ok()) {
      engine::StatusOr<SlurmJobState> parsed = ParseScontrolJob(r->out);
      if (parsed.ok()) state = *parsed;
      // A running state here means squeue and scontrol crossed; look again next round.
      if (state && PhaseOf(state->state) != SlurmPhase::kEnded) return;
    }
    std::lock_guard<std::mutex> lock(mu);
    auto it = jobs.find(job_id);
    if (it == jobs.end()) return;
    Tracked& t = it->second;
    if (!t.ended_seen) {
      t.ended_seen = true;
      t.ended_at = Clock::now();
    }
    // The relay sends its last lines before it exits; allow them a moment to land.
    if (!t.relay_exit && SecondsSince(t.ended_at) < options.end_grace_s) return;
    SlurmVerdict v;
    if (state) {
      v = VerdictOf(*state, t.relay_exit, t.cancel_requested);
    } else if (t.relay_exit) {
      const int code = t.relay_exit->exit_code;
      v.exit_code = code;
      v.status = code == job_protocol::kExitOk          ? JobStatus::kSucceeded
                 : code == job_protocol::kExitCancelled ? JobStatus::kCancelled
                                                        : JobStatus::kFailed;
      v.error = t.relay_exit->error;
    } else {
      v.status = JobStatus::kFailed;
      v.error = "Slurm no longer knows job " + slurm_id + " and the job sent no end of its own";
    }
    finished->push_back({job_id, v});
    jobs.erase(it);
  }
};

SlurmExecutor::SlurmExecutor(SlurmExecutorOptions options, SlurmCallbacks callbacks,
                             CommandRunner run)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  impl_->callbacks = std::move(callbacks);
  const double timeout_s = impl_->options.command_timeout_s;
  auto env = std::make_shared<std::vector<std::string>>(SlurmEnvironment(environ));
  impl_->run = run ? std::move(run)
                   : CommandRunner([timeout_s, env](const std::vector<std::string>& argv,
                                                    const std::string& in) {
                       return RunCommand(argv, in, timeout_s, env.get());
                     });
  impl_->watcher = std::thread([this] { impl_->Watch(); });
}

SlurmExecutor::~SlurmExecutor() { Shutdown(); }

engine::StatusOr<std::string> SlurmExecutor::Submit(const SlurmSubmission& job) {
  const SlurmConfig& c = impl_->options.config;
  engine::StatusOr<CommandResult> r = impl_->run(SbatchArgv(c, job), BatchScript(c, job));
  if (!r.ok()) return r.status();
  if (r->exit_code != 0)
    return engine::Status::FailedPrecondition("sbatch refused the job: " + FirstLine(*r));
  engine::StatusOr<std::string> id = ParseSbatchOutput(r->out);
  if (!id.ok()) return id.status();
  Attach(job.job_id, *id, /*running=*/false);
  return *id;
}

void SlurmExecutor::Attach(int64_t job_id, const std::string& slurm_id, bool running) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  Impl::Tracked& t = impl_->jobs[job_id];
  t.slurm_id = slurm_id;
  t.last_heard = t.running_since = Clock::now();
  // A job found running after a restart counts from now: its heartbeats could not land while
  // the server was down.
  t.phase = running ? SlurmPhase::kRunning : SlurmPhase::kPending;
  impl_->wake.notify_all();
}

bool SlurmExecutor::Cancel(int64_t job_id) {
  std::string slurm_id;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    auto it = impl_->jobs.find(job_id);
    if (it == impl_->jobs.end()) return false;
    it->second.cancel_requested = true;
    slurm_id = it->second.slurm_id;
  }
  // Slurm sends the job SIGTERM (it checkpoints and sends its last lines), SIGKILL after its
  // KillWait; the watcher reports the end.
  (void)impl_->run({impl_->Bin("scancel"), slurm_id}, "");
  impl_->wake.notify_all();
  return true;
}

void SlurmExecutor::Heard(int64_t job_id) {
  std::string started;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    auto it = impl_->jobs.find(job_id);
    if (it == impl_->jobs.end()) return;
    Impl::Tracked& t = it->second;
    t.last_heard = Clock::now();
    // Its lines arrived before squeue was asked again: it runs.
    if (t.phase == SlurmPhase::kPending) {
      t.phase = SlurmPhase::kRunning;
      t.running_since = t.last_heard;
      started = t.slurm_id;
    }
  }
  if (!started.empty() && impl_->callbacks.on_running) impl_->callbacks.on_running(job_id, started);
}

void SlurmExecutor::RelayEnded(int64_t job_id, const RelayExit& exit) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  auto it = impl_->jobs.find(job_id);
  if (it == impl_->jobs.end()) return;
  it->second.relay_exit = exit;
  impl_->wake.notify_all();
}

bool SlurmExecutor::Tracks(int64_t job_id) const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->jobs.count(job_id) > 0;
}

int SlurmExecutor::running_count() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  int n = 0;
  for (const auto& [id, t] : impl_->jobs) n += t.phase == SlurmPhase::kRunning ? 1 : 0;
  return n;
}

int SlurmExecutor::queued_count() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  int n = 0;
  for (const auto& [id, t] : impl_->jobs) n += t.phase == SlurmPhase::kPending ? 1 : 0;
  return n;
}

const SlurmConfig& SlurmExecutor::config() const { return impl_->options.config; }

void SlurmExecutor::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    impl_->stop = true;
  }
  impl_->wake.notify_all();
  if (impl_->watcher.joinable()) impl_->watcher.join();
}

}  // namespace server
