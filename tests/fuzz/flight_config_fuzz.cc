// The flight job's config reader (lab/flight/flight_config.h), shared by the API and the run-job
// child, and the world it flies in (a saved map, a training world from the config's seed or a
// built-in one).
#include <cstddef>
#include <cstdint>

#include <nlohmann/json.hpp>

#include "lab/flight/flight_config.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const nlohmann::json config = nlohmann::json::parse(data, data + size, nullptr, false);
  if (config.is_discarded()) return 0;
  engine::StatusOr<flight::FlightJobConfig> parsed =
      flight::ParseFlightJobConfig(config, "config.");
  if (!parsed.ok()) return 0;
  engine::StatusOr<engine::World> world = flight::FlightWorld(*parsed);
  FUZZ_CHECK(world.ok(), world.status().ToString().c_str());
  return 0;
}
