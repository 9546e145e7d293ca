// ForEachServedConnection: the TCP connections this process has accepted on a local port, found
// from /proc/self/fd, because httplib 0.11.4 keeps its connections' descriptors to itself and
// the connection reaper has to judge and shut them down.
//
// Why a reused descriptor number is never mistaken for the connection it used to be: a number
// listed in /proc/self/fd may be closed by its owning thread and handed to a new accept or file
// open at any moment. So nothing is judged or shut down through the listed number: each socket
// is duplicated first (F_DUPFD_CLOEXEC), and every check and the shutdown go through that
// duplicate. A duplicate names one open socket for as long as it lives, whatever happens to the
// number it was made from, and shutdown() acts on the socket, not on a descriptor, so the owner
// sees it at once (its read returns end of file) and closes its own descriptor as usual.
// Only numbers fstat calls sockets are duplicated. Should the number become a file between that
// fstat and the dup, the duplicate is left open rather than closed: closing any descriptor of a
// file drops this process's POSIX record locks on it, and SQLite relies on those.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace server {

struct ServedConnection {
  int fd = -1;       // the scan's own duplicate: valid during the visit only; the scan closes it
  std::string peer;  // "address:port", spelled as httplib's remote_addr and remote_port
  int64_t ms_since_sent = 0;  // since the server last sent data on it, or since it was accepted
};

// Visits each established TCP connection of this process whose local port is local_port.
// Cheap enough for a scan a second: a few syscalls per socket.
void ForEachServedConnection(int local_port,
                             const std::function<void(const ServedConnection&)>& visit);

}  // namespace server
