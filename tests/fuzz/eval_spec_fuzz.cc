// The evaluation spec reader (engine/rl/eval_spec.h) that `artiqn eval`, the API's eval jobs
// and the run-job child share. A spec that reads must pass its own Validate() and write out and
// read back to itself.
#include <cstddef>
#include <cstdint>
#include <string>

#include "engine/rl/eval_spec.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  engine::StatusOr<engine::EvalSpec> spec = engine::EvalSpecFromJson(fuzz::Text(data, size));
  if (!spec.ok()) return 0;
  const engine::Status valid = spec->Validate();
  FUZZ_CHECK(valid.ok(), valid.ToString().c_str());
  const std::string written = engine::EvalSpecToJson(*spec);
  engine::StatusOr<engine::EvalSpec> again = engine::EvalSpecFromJson(written);
  FUZZ_CHECK(again.ok(), again.status().ToString().c_str());
  FUZZ_CHECK(engine::EvalSpecToJson(*again) == written, written.c_str());
  return 0;
}
