// HTTP held-connections benchmark (behind `artiqn bench --only http`): what clients that hold
// connections cost everyone else. The load figures (p50/p99 under wrk) come from
// scripts/bench-api, which also runs this.
#pragma once

#include <nlohmann/json.hpp>

namespace bench {

// Starts an HttpServer (the server's own HTTP stack, one small JSON route) on 127.0.0.1 port 0
// with request_head_timeout_s = deadline_s, holds `idle` keep-alive connections (one request
// each, then nothing) and `slowloris` ones (a partial head, then a header byte every 250 ms),
// times 20 new requests on fresh connections, then waits for the server to close the held
// ones. Returns a flat object: http_held_{idle, slowloris, deadline_s, new_request_p50_ms,
// new_request_max_ms, closed_min_s, closed_max_s, left_open, closed_by_deadline,
// rss_growth_mb}, http_held_target_ms (100) and http_held_ok (new requests p50 within the
// target, all held closed within the deadline plus 1 s); http_held_error when it cannot run.
nlohmann::json BenchHeldConnections(int idle, int slowloris, double deadline_s);

}  // namespace bench
