// POST /api/v1/jobs bodies (server/api/job_spec.h): the first reader of anything a client sends
// to start a job, and the worker configs an accepted request becomes.
#include <cstddef>
#include <cstdint>

#include "server/api/job_spec.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  engine::StatusOr<server::JobRequest> request = server::ParseJobRequest(fuzz::Text(data, size));
  if (!request.ok()) {
    FUZZ_CHECK(!request.status().field().empty(), "a refusal names its field");
    return 0;
  }
  if (request->kind == "eval") {
    (void)server::EvalWorkerConfig(*request, "models/iqn.model", "models/dqn.model").dump();
  } else if (request->kind == "flight") {
    (void)server::FlightWorkerConfig(*request, "models/iqn.model").dump();
  }
  return 0;
}
