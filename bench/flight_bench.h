// Control-loop timing benchmark (behind `artiqn bench --only flight`): a real FlightSession
// flying a SimDrone in real time with a paper-sized IQN pilot (K = 64 + RTV), first on a quiet
// machine (the baseline), then with `load_threads` threads running float GEMMs beside it. Reports
// the tick period's deviation from 100 ms (p50, p99, max) and the decision time for both.
#pragma once

#include <nlohmann/json.hpp>

namespace bench {

// Flat object: flight_period_{quiet,loaded}_{p50,p99,max}_jitter_ms,
// flight_decide_{quiet,loaded}_p99_ms, flight_ticks, flight_load_threads,
// flight_loaded_vs_quiet_p99 and flight_safety_trips (flights that ended by a trip rather than
// their step limit: 0 unless the load made a tick overrun or stall).
nlohmann::json BenchFlightLoop(int ticks, int load_threads);

}  // namespace bench
