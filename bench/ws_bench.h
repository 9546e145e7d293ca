// WebSocket fan-out benchmark (behind `artiqn bench`): how long a published flight frame takes
// to reach every subscribed browser-like client, against a 1-client baseline of the same frames.
#pragma once

#include <nlohmann/json.hpp>

namespace bench {

// Starts a WsServer on 127.0.0.1 port 0 and connects `clients` WsClients (one thread each) to
// topic run:1, then publishes "frame" messages (flight-frame sized, stamped with the send time)
// at `hz` for `seconds` and measures each delivery, send -> client read. A 1-client run of the
// same frames comes first as the baseline. Returns a flat object: ws_fanout_{clients, hz,
// frames, deliveries, expected, lagged, p50_ms, p99_ms, max_ms, publish_max_ms},
// ws_baseline_{p50_ms, p99_ms}, ws_fanout_p99_vs_baseline, ws_fanout_target_p99_ms (20) and
// ws_fanout_ok (p99 within the target and nothing lost); ws_fanout_error when it cannot run.
nlohmann::json BenchWsFanout(int clients, double hz, double seconds);

}  // namespace bench
