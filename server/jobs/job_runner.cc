// JobRunner (job_runner.h): children started with fork + execv, one job thread per child that
// reads its stdout, one supervisor thread that starts queued jobs, watches heartbeats and cancel
// deadlines and reaps children.
//
// Threads:
// - The supervisor starts jobs (FIFO while fewer than max_jobs hold a slot), detects a child's
//   exit with waitid(WNOWAIT), kills whatever is left of its process group while the zombie still
//   pins the group id, then reaps it with waitpid. It is the only thread that waits for
//   children, and only for the pids it started (other children of the server are not touched).
// - One job thread per started child: on_started, every stdout line to on_line, then, once the
//   supervisor has reaped the child, on_finished. A job keeps its slot until on_finished has
//   returned, so with max_jobs 1 the next on_started always follows the previous on_finished.
// - Callbacks never run under mu_, so they may call Submit, Cancel and SendCommand.
// The child's stdin is one end of a socketpair: SendCommand uses send(MSG_NOSIGNAL), so a child
// that died or closed its stdin can never raise SIGPIPE in the server.
#include "server/jobs/job_runner.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>
#include <utility>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "engine/blob.h"
#include "server/jobs/job_protocol.h"

namespace server {
namespace {

using Clock = std::chrono::steady_clock;

constexpr size_t kMaxLineBytes = size_t{16} << 20;  // a longer event line fails the job
constexpr int kTickMs = 100;                        // supervisor and reader poll period
// How long a reaped child's stdout may stay open (held by a process that left its group)
// before the job thread stops reading.
constexpr auto kDrainAfterExit = std::chrono::seconds(2);
constexpr auto kSendTimeout = std::chrono::seconds(1);
using job_protocol::JobStatus;
using job_protocol::kExitCancelled;
constexpr int kNoExitCode = -1;  // the job never ran (cancelled while queued, start failure)

std::string FormatSeconds(double seconds) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", seconds);
  return text;
}

const char* SignalName(int sig) {
  switch (sig) {
    case SIGHUP:
      return "SIGHUP";
    case SIGINT:
      return "SIGINT";
    case SIGQUIT:
      return "SIGQUIT";
    case SIGILL:
      return "SIGILL";
    case SIGTRAP:
      return "SIGTRAP";
    case SIGABRT:
      return "SIGABRT";
    case SIGBUS:
      return "SIGBUS";
    case SIGFPE:
      return "SIGFPE";
    case SIGKILL:
      return "SIGKILL";
    case SIGUSR1:
      return "SIGUSR1";
    case SIGSEGV:
      return "SIGSEGV";
    case SIGUSR2:
      return "SIGUSR2";
    case SIGPIPE:
      return "SIGPIPE";
    case SIGALRM:
      return "SIGALRM";
    case SIGTERM:
      return "SIGTERM";
    case SIGXCPU:
      return "SIGXCPU";
    case SIGXFSZ:
      return "SIGXFSZ";
    case SIGSYS:
      return "SIGSYS";
    default:
      return nullptr;
  }
}

// The last non-empty line of a (possibly large) text file, at most 500 characters; "" if none.
std::string LastLineOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return "";
  const std::streamoff size = in.tellg();
  if (size <= 0) return "";
  const std::streamoff tail = std::min<std::streamoff>(size, 4096);
  std::string text(static_cast<size_t>(tail), '\0');
  in.seekg(size - tail);
  in.read(text.data(), tail);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' '))
    text.pop_back();
  const size_t start = text.find_last_of('\n');
  std::string line = start == std::string::npos ? text : text.substr(start + 1);
  if (line.size() > 500) line = line.substr(0, 500) + "...";
  return line;
}

void CloseFd(int* fd) {
  if (*fd >= 0) {
    close(*fd);
    *fd = -1;
  }
}

// Between fork and exec: async-signal-safe calls only. Never returns.
[[noreturn]] void ExecChild(char* const* argv, int stdin_fd, int stdout_fd, int stderr_fd,
                            int error_fd, int max_fd) {
  setpgid(0, 0);  // own process group: signals to -pid reach the job and its children
  // Default dispositions and an empty mask: the server may ignore SIGPIPE or block signals.
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  sigemptyset(&default_action.sa_mask);
  for (int sig = 1; sig < NSIG; ++sig) {
    if (sig != SIGKILL && sig != SIGSTOP) sigaction(sig, &default_action, nullptr);
  }
  sigset_t none;
  sigemptyset(&none);
  sigprocmask(SIG_SETMASK, &none, nullptr);
  // Move the three ends above 2 first, so none is clobbered when the server had 0..2 closed.
  const int in = fcntl(stdin_fd, F_DUPFD, 3);
  const int out = fcntl(stdout_fd, F_DUPFD, 3);
  const int err = fcntl(stderr_fd, F_DUPFD, 3);
  if (in < 0 || out < 0 || err < 0 || dup2(in, 0) < 0 || dup2(out, 1) < 0 || dup2(err, 2) < 0) {
    const int e = errno;
    [[maybe_unused]] const ssize_t n = write(error_fd, &e, sizeof(e));
    _exit(127);
  }
  // Close every other descriptor except the exec-error pipe (close-on-exec).
  bool closed = false;
#ifdef SYS_close_range
  closed = (error_fd <= 3 ||
            syscall(SYS_close_range, 3u, static_cast<unsigned>(error_fd - 1), 0u) == 0) &&
           syscall(SYS_close_range, static_cast<unsigned>(error_fd + 1), ~0u, 0u) == 0;
#endif
  if (!closed) {
    for (int fd = 3; fd < max_fd; ++fd) {
      if (fd != error_fd) close(fd);
    }
  }
  execv(argv[0], argv);
  const int e = errno;
  [[maybe_unused]] const ssize_t n = write(error_fd, &e, sizeof(e));
  _exit(127);
}

struct Child {
  pid_t pid = -1;
  int stdin_fd = -1;   // our end of the child's stdin (a socket)
  int stdout_fd = -1;  // read end of the child's stdout pipe
};

// One submitted job from the moment it takes a slot until its on_finished has returned.
struct Job {
  explicit Job(JobLaunch l) : launch(std::move(l)) {}
  const JobLaunch launch;
  std::string stderr_path;
  // Set by the supervisor under Impl::mu before the job thread starts; constant afterwards.
  pid_t pid = -1;
  int stdout_fd = -1;  // then owned by the job thread
  std::thread thread;  // guarded by Impl::mu

  std::mutex stdin_mu;
  int stdin_fd = -1;  // guarded by stdin_mu

  std::atomic<int64_t> last_line_ns{0};  // steady clock at the last stdout line (or the start)

  // Guarded by Impl::mu; all stable once `reaped` is true.
  bool cancel_requested = false;
  Clock::time_point cancel_deadline;
  bool grace_killed = false;
  bool heartbeat_killed = false;
  std::string line_error;  // set by the job thread when a line is too long
  bool reaped = false;
  bool status_lost = false;  // reaped by someone else: exit status unknown
  Clock::time_point reaped_at;
  int wait_status = 0;
};

}  // namespace

struct JobRunner::Impl {
  struct Report {
    int64_t job_id;
    JobStatus status;
    int exit_code;
    std::string error;
  };

  Impl(const JobRunnerOptions& o, JobCallbacks c) : options(o), callbacks(std::move(c)) {
    if (options.max_jobs < 1) options.max_jobs = 1;
    max_fd = static_cast<int>(std::min<long>(sysconf(_SC_OPEN_MAX), 1 << 20));
    if (max_fd < 256) max_fd = 256;
    supervisor = std::thread(&Impl::Supervise, this);
  }

  JobRunnerOptions options;
  JobCallbacks callbacks;
  int max_fd = 1024;

  mutable std::mutex mu;
  std::condition_variable cv;  // every state change: wakes supervisor, job threads, Shutdown
  std::deque<JobLaunch> queue;
  std::map<int64_t, std::shared_ptr<Job>> running;  // slot holders, until on_finished returned
  std::vector<Report> pending;                      // reports the supervisor delivers
  std::vector<std::thread> done_threads;            // job threads past their last callback
  bool wake = false;
  bool stopping = false;         // Shutdown began: nothing new starts
  bool stop_supervisor = false;  // Shutdown is done with the supervisor
  std::thread supervisor;
  std::mutex shutdown_mu;  // serializes Shutdown callers
  bool shut_down = false;  // guarded by shutdown_mu

  std::string JobDir(int64_t job_id) const {
    return options.work_dir + "/job-" + std::to_string(job_id);
  }

  void Notify() {  // REQUIRES: mu held
    wake = true;
    cv.notify_all();
  }

  void Finish(int64_t job_id, JobStatus status, int exit_code, const std::string& error) {
    if (callbacks.on_finished) callbacks.on_finished(job_id, status, exit_code, error);
  }

  // REQUIRES: mu held.
  void RequestCancel(Job* job) {
    if (job->cancel_requested || job->reaped) return;
    job->cancel_requested = true;
    job->cancel_deadline =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(options.cancel_grace_s));
    if (job->pid > 0) kill(-job->pid, SIGTERM);
  }

  // Writes the spec, creates the pipes and starts the child. Runs without mu.
  engine::StatusOr<Child> Spawn(const Job& job) {
    const std::string dir = JobDir(job.launch.job_id);
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return engine::Status::IoError("cannot create " + dir + ": " + ec.message());
    const std::string spec_path = dir + "/spec.json";
    const std::vector<uint8_t> spec(job.launch.spec_json.begin(), job.launch.spec_json.end());
    ENGINE_RETURN_IF_ERROR(engine::WriteFileAtomic(spec_path, spec));

    std::vector<std::string> args = {options.binary, "run-job", "--spec", spec_path};
    args.insert(args.end(), options.extra_args.begin(), options.extra_args.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);

    int err_fd = open(job.stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (err_fd < 0) {
      return engine::Status::IoError("cannot open " + job.stderr_path + ": " +
                                     std::strerror(errno));
    }
    int out_pipe[2] = {-1, -1}, in_pair[2] = {-1, -1}, exec_pipe[2] = {-1, -1};
    auto close_all = [&] {
      for (int* fd : {&err_fd, &out_pipe[0], &out_pipe[1], &in_pair[0], &in_pair[1], &exec_pipe[0],
                      &exec_pipe[1]})
        CloseFd(fd);
    };
    if (pipe2(out_pipe, O_CLOEXEC) != 0 ||
        socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, in_pair) != 0 ||
        pipe2(exec_pipe, O_CLOEXEC) != 0) {
      const std::string why = std::strerror(errno);
      close_all();
      return engine::Status::IoError("cannot create pipes: " + why);
    }
    const pid_t pid = fork();
    if (pid < 0) {
      const std::string why = std::strerror(errno);
      close_all();
      return engine::Status::IoError("fork: " + why);
    }
    if (pid == 0) ExecChild(argv.data(), in_pair[1], out_pipe[1], err_fd, exec_pipe[1], max_fd);
    setpgid(pid, pid);  // also here, so a signal sent right away already reaches the group
    Child child;
    child.pid = pid;
    child.stdout_fd = out_pipe[0];
    child.stdin_fd = in_pair[0];
    int exec_read = exec_pipe[0];
    out_pipe[0] = in_pair[0] = exec_pipe[0] = -1;
    close_all();  // the child's ends, the exec pipe's write end and the stderr file
    // The exec pipe closes on a successful exec; otherwise the child reports errno and exits.
    int exec_errno = 0;
    ssize_t n;
    do {
      n = read(exec_read, &exec_errno, sizeof(exec_errno));
    } while (n < 0 && errno == EINTR);
    CloseFd(&exec_read);
    if (n == static_cast<ssize_t>(sizeof(exec_errno))) {
      int status = 0;
      while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      CloseFd(&child.stdout_fd);
      CloseFd(&child.stdin_fd);
      return engine::Status::IoError("cannot execute " + options.binary + ": " +
                                     std::strerror(exec_errno));
    }
    return child;
  }

  void Start(const std::shared_ptr<Job>& job) {
    const int64_t id = job->launch.job_id;
    engine::StatusOr<Child> child = Spawn(*job);
    std::unique_lock<std::mutex> lock(mu);
    if (!child.ok()) {
      lock.unlock();
      Finish(id, JobStatus::kFailed, kNoExitCode, "cannot start job: " + child.status().message());
      lock.lock();
      running.erase(id);
      Notify();
      return;
    }
    job->pid = child->pid;
    job->stdout_fd = child->stdout_fd;
    {
      std::lock_guard<std::mutex> stdin_lock(job->stdin_mu);
      job->stdin_fd = child->stdin_fd;
    }
    job->last_line_ns = Clock::now().time_since_epoch().count();
    if (job->cancel_requested) {  // cancelled (or shut down) while it was being started
      job->cancel_deadline =
          Clock::now() + std::chrono::duration_cast<Clock::duration>(
                             std::chrono::duration<double>(options.cancel_grace_s));
      kill(-job->pid, SIGTERM);
    }
    job->thread = std::thread(&Impl::JobThread, this, job);
  }

  // Delivers every complete stdout line; returns at EOF, on a read error, on a too long line, or
  // when the reaped child's stdout stays open past kDrainAfterExit.
  void ReadLines(Job* job) {
    const int64_t id = job->launch.job_id;
    std::string buffer;
    std::vector<char> chunk(size_t{1} << 16);
    size_t scan_from = 0;  // buffer[0, scan_from) holds no '\n'
    bool eof = false;
    bool too_long = false;
    auto deliver = [&](size_t begin, size_t end) {
      job->last_line_ns = Clock::now().time_since_epoch().count();
      if (end > begin && buffer[end - 1] == '\r') --end;
      if (end > begin && callbacks.on_line)
        callbacks.on_line(id, buffer.substr(begin, end - begin));
    };
    while (true) {
      pollfd p{job->stdout_fd, POLLIN, 0};
      const int r = poll(&p, 1, kTickMs);
      if (r < 0) {
        if (errno == EINTR) continue;
        break;
      }
      if (r == 0) {
        std::lock_guard<std::mutex> lock(mu);
        if (job->reaped && Clock::now() - job->reaped_at > kDrainAfterExit) break;
        continue;
      }
      const ssize_t n = read(job->stdout_fd, chunk.data(), chunk.size());
      if (n < 0) {
        if (errno == EINTR || errno == EAGAIN) continue;
        break;
      }
      if (n == 0) {
        eof = true;
        break;
      }
      buffer.append(chunk.data(), static_cast<size_t>(n));
      size_t start = 0;
      for (size_t pos = buffer.find('\n', scan_from); pos != std::string::npos;
           pos = buffer.find('\n', start)) {
        if (pos - start > kMaxLineBytes) {
          too_long = true;
          break;
        }
        deliver(start, pos);
        start = pos + 1;
      }
      if (too_long) break;
      buffer.erase(0, start);
      scan_from = buffer.size();
      if (buffer.size() > kMaxLineBytes) {
        too_long = true;
        break;
      }
    }
    if (too_long) {
      std::lock_guard<std::mutex> lock(mu);
      job->line_error =
          "an event line is longer than " + std::to_string(kMaxLineBytes >> 20) + " MiB";
      if (!job->reaped) kill(-job->pid, SIGKILL);
      return;
    }
    if (eof && !buffer.empty()) deliver(0, buffer.size());  // a last line without '\n'
  }

  struct Outcome {
    JobStatus status;
    int exit_code;
    std::string error;
  };

  // REQUIRES: job->reaped (its fields no longer change).
  Outcome FinalOutcome(const Job& job) const {
    if (job.status_lost)
      return {JobStatus::kFailed, kNoExitCode, "exit status lost (reaped elsewhere)"};
    const int st = job.wait_status;
    if (WIFEXITED(st)) {
      const int code = WEXITSTATUS(st);
      if (!job.line_error.empty()) return {JobStatus::kFailed, code, job.line_error};
      if (job.cancel_requested) return {JobStatus::kCancelled, code, "cancelled by request"};
      if (code == 0) return {JobStatus::kSucceeded, 0, ""};
      if (code == kExitCancelled)
        return {JobStatus::kCancelled, code, "cancelled by the job (exit code 3)"};
      std::string error = "exit code " + std::to_string(code);
      const std::string last = LastLineOf(job.stderr_path);
      if (!last.empty()) error += ": " + last;
      return {JobStatus::kFailed, code, error};
    }
    const int sig = WIFSIGNALED(st) ? WTERMSIG(st) : 0;
    const int code = 128 + sig;
    if (!job.line_error.empty()) return {JobStatus::kFailed, code, job.line_error};
    if (job.heartbeat_killed) {
      return {JobStatus::kFailed, code,
              "no heartbeat for " + FormatSeconds(options.heartbeat_timeout_s) + "s"};
    }
    if (job.cancel_requested) {
      return {JobStatus::kCancelled, code,
              job.grace_killed
                  ? "killed after " + FormatSeconds(options.cancel_grace_s) + " s grace"
                  : "cancelled by request"};
    }
    std::string error = "killed by signal " + std::to_string(sig);
    if (const char* name = SignalName(sig)) error += std::string(" (") + name + ")";
    return {JobStatus::kFailed, code, error};
  }

  void JobThread(std::shared_ptr<Job> job) {
    const int64_t id = job->launch.job_id;
    if (callbacks.on_started) callbacks.on_started(id, job->pid);
    ReadLines(job.get());
    std::unique_lock<std::mutex> lock(mu);
    Notify();  // the child is probably gone: let the supervisor look now
    cv.wait(lock, [&] { return job->reaped; });
    lock.unlock();
    CloseFd(&job->stdout_fd);
    {
      std::lock_guard<std::mutex> stdin_lock(job->stdin_mu);
      CloseFd(&job->stdin_fd);
    }
    const Outcome outcome = FinalOutcome(*job);
    Finish(id, outcome.status, outcome.exit_code, outcome.error);
    lock.lock();
    running.erase(id);
    done_threads.push_back(std::move(job->thread));
    Notify();
  }

  // Reaps exited children, enforces heartbeats and cancel deadlines. REQUIRES: mu held.
  void CheckChildren() {
    const Clock::time_point now = Clock::now();
    const auto heartbeat = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(options.heartbeat_timeout_s));
    bool changed = false;
    for (auto& [id, job] : running) {
      if (job->pid <= 0 || job->reaped) continue;
      siginfo_t info{};
      const int r = waitid(P_PID, static_cast<id_t>(job->pid), &info, WEXITED | WNOHANG | WNOWAIT);
      if ((r == 0 && info.si_pid == job->pid) || (r < 0 && errno == ECHILD)) {
        if (r == 0) {
          // The zombie still holds the group id: nothing can reuse it before waitpid below.
          kill(-job->pid, SIGKILL);
          int status = 0;
          while (waitpid(job->pid, &status, 0) < 0 && errno == EINTR) {
          }
          job->wait_status = status;
        } else {
          job->status_lost = true;
        }
        job->reaped = true;
        job->reaped_at = now;
        changed = true;
        continue;
      }
      if (job->cancel_requested) {
        if (!job->grace_killed && now >= job->cancel_deadline) {
          kill(-job->pid, SIGKILL);
          job->grace_killed = true;
        }
      } else if (!job->heartbeat_killed && job->line_error.empty() &&
                 now.time_since_epoch().count() - job->last_line_ns.load() > heartbeat.count()) {
        kill(-job->pid, SIGKILL);
        job->heartbeat_killed = true;
      }
    }
    if (changed) cv.notify_all();
  }

  void Supervise() {
    std::unique_lock<std::mutex> lock(mu);
    while (true) {
      cv.wait_for(lock, std::chrono::milliseconds(kTickMs),
                  [&] { return wake || stop_supervisor; });
      wake = false;
      if (stop_supervisor) break;
      CheckChildren();
      std::vector<std::shared_ptr<Job>> to_start;
      while (!stopping && !queue.empty() && static_cast<int>(running.size()) < options.max_jobs) {
        auto job = std::make_shared<Job>(std::move(queue.front()));
        queue.pop_front();
        job->stderr_path = JobDir(job->launch.job_id) + "/stderr.log";
        running.emplace(job->launch.job_id, job);
        to_start.push_back(std::move(job));
      }
      std::vector<Report> reports;
      reports.swap(pending);
      std::vector<std::thread> finished_threads;
      finished_threads.swap(done_threads);
      lock.unlock();
      for (std::thread& t : finished_threads) t.join();
      for (const Report& r : reports) Finish(r.job_id, r.status, r.exit_code, r.error);
      for (const std::shared_ptr<Job>& job : to_start) Start(job);
      lock.lock();
      if (!reports.empty() || !finished_threads.empty()) cv.notify_all();
    }
  }

  bool Known(int64_t job_id) const {  // REQUIRES: mu held
    if (running.count(job_id)) return true;
    return std::any_of(queue.begin(), queue.end(),
                       [&](const JobLaunch& l) { return l.job_id == job_id; });
  }
};

JobRunner::JobRunner(const JobRunnerOptions& options, JobCallbacks callbacks)
    : impl_(std::make_unique<Impl>(options, std::move(callbacks))) {}

JobRunner::~JobRunner() { Shutdown(); }

void JobRunner::Submit(const JobLaunch& launch) {
  std::unique_lock<std::mutex> lock(impl_->mu);
  if (impl_->stop_supervisor) {  // after Shutdown: nobody else would report it
    lock.unlock();
    impl_->Finish(launch.job_id, JobStatus::kCancelled, kNoExitCode, "job runner is shut down");
    return;
  }
  if (impl_->stopping) {
    impl_->pending.push_back(
        {launch.job_id, JobStatus::kCancelled, kNoExitCode, "job runner is shutting down"});
  } else if (impl_->Known(launch.job_id)) {
    impl_->pending.push_back({launch.job_id, JobStatus::kFailed, kNoExitCode,
                              "duplicate job id " + std::to_string(launch.job_id)});
  } else {
    impl_->queue.push_back(launch);
  }
  impl_->Notify();
}

bool JobRunner::Cancel(int64_t job_id) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  auto& queue = impl_->queue;
  auto queued = std::find_if(queue.begin(), queue.end(),
                             [&](const JobLaunch& l) { return l.job_id == job_id; });
  if (queued != queue.end()) {
    queue.erase(queued);
    impl_->pending.push_back(
        {job_id, JobStatus::kCancelled, kNoExitCode, "cancelled before start"});
    impl_->Notify();
    return true;
  }
  auto it = impl_->running.find(job_id);
  if (it == impl_->running.end() || it->second->reaped) return false;
  impl_->RequestCancel(it->second.get());
  impl_->Notify();
  return true;
}

bool JobRunner::SendCommand(int64_t job_id, const std::string& json_line) {
  if (json_line.find('\n') != std::string::npos) return false;  // one line is one command
  std::shared_ptr<Job> job;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    auto it = impl_->running.find(job_id);
    if (it == impl_->running.end() || it->second->pid <= 0 || it->second->reaped) return false;
    job = it->second;
  }
  const std::string data = json_line + "\n";
  std::lock_guard<std::mutex> stdin_lock(job->stdin_mu);
  if (job->stdin_fd < 0) return false;
  const Clock::time_point deadline = Clock::now() + kSendTimeout;
  size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n =
        send(job->stdin_fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      sent += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) return false;
      pollfd p{job->stdin_fd, POLLOUT, 0};
      poll(&p, 1, static_cast<int>(left));
      continue;
    }
    return false;  // EPIPE, ECONNRESET: the child is gone or closed its stdin
  }
  return true;
}

int JobRunner::running_count() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return static_cast<int>(impl_->running.size());
}

int JobRunner::queued_count() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return static_cast<int>(impl_->queue.size());
}

std::string JobRunner::JobDir(int64_t job_id) const { return impl_->JobDir(job_id); }

void JobRunner::Shutdown() {
  std::lock_guard<std::mutex> shutdown_lock(impl_->shutdown_mu);
  if (impl_->shut_down) return;
  {
    std::unique_lock<std::mutex> lock(impl_->mu);
    impl_->stopping = true;
    for (const JobLaunch& l : impl_->queue) {
      impl_->pending.push_back(
          {l.job_id, JobStatus::kCancelled, kNoExitCode, "cancelled: job runner shutting down"});
    }
    impl_->queue.clear();
    for (auto& [id, job] : impl_->running) impl_->RequestCancel(job.get());
    impl_->Notify();
    // The supervisor kills what outlives the grace; each job thread then reports and leaves.
    impl_->cv.wait(lock, [&] { return impl_->running.empty() && impl_->pending.empty(); });
    impl_->stop_supervisor = true;
    impl_->cv.notify_all();
  }
  impl_->supervisor.join();
  // The supervisor has delivered its last reports; join the job threads it did not get to.
  std::vector<std::thread> threads;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    threads.swap(impl_->done_threads);
  }
  for (std::thread& t : threads) t.join();
  impl_->shut_down = true;
}

}  // namespace server
