// POST /api/v1/sweeps bodies (server/api/sweep_spec.h): a grid is expanded and every point read
// as a single job before anything is queued. An accepted sweep stays within the limit, and each
// point's config carries its grid values.
#include <cstddef>
#include <cstdint>

#include "server/api/sweep_spec.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  constexpr size_t kMaxPoints = 16;
  engine::StatusOr<server::SweepPlan> plan = server::PlanSweep(fuzz::Text(data, size), kMaxPoints);
  if (!plan.ok()) {
    FUZZ_CHECK(!plan.status().field().empty(), "a refusal names its field");
    return 0;
  }
  FUZZ_CHECK(!plan->points.empty() && plan->points.size() <= kMaxPoints, "within the limit");
  for (const server::SweepPoint& p : plan->points) {
    FUZZ_CHECK(p.values.size() == plan->grid.size(), "one value per grid key");
    FUZZ_CHECK(p.request.kind == plan->kind, "the sweep's kind");
  }
  return 0;
}
