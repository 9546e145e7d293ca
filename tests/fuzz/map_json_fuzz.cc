// The map JSON reader (engine/env/scenario.h): maps drawn in the dashboard, saved in the
// library and sent in eval and flight jobs. A map that reads must survive the flyability check
// and write out (every obstacle as a polyline) and read back to the same segments.
#include <cstddef>
#include <cstdint>
#include <string>

#include "engine/env/env_config.h"
#include "engine/env/scenario.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  engine::StatusOr<engine::World> world = engine::ParseMapJson(fuzz::Text(data, size));
  if (!world.ok()) return 0;
  (void)engine::CheckMapFlyable(*world, engine::PresetPaper());
  const std::string written = engine::WorldToJson(*world);
  engine::StatusOr<engine::World> again = engine::ParseMapJson(written);
  FUZZ_CHECK(again.ok(), again.status().ToString().c_str());
  FUZZ_CHECK(engine::WorldToJson(*again) == written, written.c_str());
  return 0;
}
