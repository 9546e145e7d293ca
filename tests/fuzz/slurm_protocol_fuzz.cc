// What the server reads of Slurm and of its executor config (server/jobs/slurm_protocol.h):
// the config file and a job's "resources", and the output of sbatch, squeue and scontrol. The
// first byte picks the reader. A refused config names its field; an accepted one writes an
// sbatch line and script without a stray newline; whatever Slurm printed maps onto a run's
// status without a crash, and a failed end always says why.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "server/jobs/slurm_protocol.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

void CheckVerdicts(const server::SlurmJobState& s) {
  for (const bool cancel : {false, true}) {
    for (const std::optional<server::RelayExit>& relay :
         {std::optional<server::RelayExit>(), std::optional<server::RelayExit>({1, ""})}) {
      if (server::PhaseOf(s.state) != server::SlurmPhase::kEnded) continue;
      const server::SlurmVerdict v = server::VerdictOf(s, relay, cancel);
      FUZZ_CHECK(v.status != server::job_protocol::JobStatus::kFailed || !v.error.empty(),
                 "a failed end says why");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string text = fuzz::Text(data + 1, size - 1);
  switch (data[0] % 5) {
    case 0: {
      engine::StatusOr<server::SlurmConfig> c = server::ParseExecutorConfig(text);
      if (!c.ok()) {
        FUZZ_CHECK(!c.status().field().empty(), "a refused config names its field");
        return 0;
      }
      server::SlurmSubmission job;
      job.job_id = 3;
      job.run_id = 2;
      job.spec_json = "{}";
      job.token = "t";
      job.artiqn_binary = "/usr/bin/artiqn";
      for (const std::string& arg : server::SbatchArgv(*c, job))
        FUZZ_CHECK(arg.find('\n') == std::string::npos, "no newline in an sbatch argument");
      (void)server::BatchScript(*c, job);
      break;
    }
    case 1: {
      engine::StatusOr<server::SlurmResources> r = server::ParseSlurmResources(text);
      if (!r.ok()) {
        FUZZ_CHECK(r.status().field().rfind("resources", 0) == 0, "a refusal names resources.*");
      } else if (r->cpus) {
        FUZZ_CHECK(*r->cpus >= 1 && *r->cpus <= server::kMaxSlurmCpus, "cpus within limits");
      }
      break;
    }
    case 2:
      for (const server::SlurmJobState& s : server::ParseSqueue(text)) {
        FUZZ_CHECK(!s.id.empty() && !s.state.empty(), "a read line has an id and a state");
        CheckVerdicts(s);
      }
      break;
    case 3: {
      engine::StatusOr<server::SlurmJobState> s = server::ParseScontrolJob(text);
      if (s.ok()) CheckVerdicts(*s);
      break;
    }
    default: {
      engine::StatusOr<std::string> id = server::ParseSbatchOutput(text);
      if (id.ok())
        FUZZ_CHECK(!id->empty() && id->find_first_not_of("0123456789") == std::string::npos,
                   "a job id is digits");
    }
  }
  return 0;
}
