// A TCP connection to 127.0.0.1:port for the benchmarks that talk to a server over raw sockets
// (http_bench, remote_bench): a receive timeout, so a broken server cannot hang a benchmark.
#pragma once

namespace bench {

// The connected socket, or -1.
int ConnectLoopback(int port, int receive_timeout_s);

}  // namespace bench
