#include "server/http/served_connections.h"

#include <cstdlib>

#include <dirent.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

namespace server {
namespace {

bool IsSocket(int fd) {
  struct stat st {};
  return fstat(fd, &st) == 0 && S_ISSOCK(st.st_mode);
}

int LocalPort(int fd) {
  sockaddr_storage addr{};
  socklen_t len = sizeof(addr);
  if (getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) return -1;
  if (addr.ss_family == AF_INET) return ntohs(reinterpret_cast<sockaddr_in*>(&addr)->sin_port);
  if (addr.ss_family == AF_INET6) return ntohs(reinterpret_cast<sockaddr_in6*>(&addr)->sin6_port);
  return -1;
}

bool IsListening(int fd) {
  int on = 0;
  socklen_t len = sizeof(on);
  return getsockopt(fd, SOL_SOCKET, SO_ACCEPTCONN, &on, &len) != 0 || on != 0;
}

bool Peer(int fd, std::string* out) {
  sockaddr_storage addr{};
  socklen_t len = sizeof(addr);
  if (getpeername(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) return false;
  char host[NI_MAXHOST], port[NI_MAXSERV];
  if (getnameinfo(reinterpret_cast<sockaddr*>(&addr), len, host, sizeof(host), port, sizeof(port),
                  NI_NUMERICHOST | NI_NUMERICSERV) != 0)
    return false;
  *out = std::string(host) + ":" + port;
  return true;
}

// Visits the socket behind `dup` if it is an established connection on local_port.
void VisitIfServed(int dup, int local_port,
                   const std::function<void(const ServedConnection&)>& visit) {
  if (LocalPort(dup) != local_port || IsListening(dup)) return;
  tcp_info info{};
  socklen_t len = sizeof(info);
  if (getsockopt(dup, IPPROTO_TCP, TCP_INFO, &info, &len) != 0) return;
  // Only established ones: a socket already shut down (ours in FIN_WAIT, awaiting its owner's
  // close) or half-closed by its client (CLOSE_WAIT: its owner is about to read the end) needs
  // nothing more, and must not be counted twice.
  if (info.tcpi_state != TCP_ESTABLISHED) return;
  ServedConnection c;
  c.fd = dup;
  if (!Peer(dup, &c.peer)) return;
  c.ms_since_sent = info.tcpi_last_data_sent;
  visit(c);
}

}  // namespace

void ForEachServedConnection(int local_port,
                             const std::function<void(const ServedConnection&)>& visit) {
  DIR* dir = opendir("/proc/self/fd");
  if (dir == nullptr) return;
  const int dir_fd = dirfd(dir);
  while (const dirent* entry = readdir(dir)) {
    char* end = nullptr;
    const long n = std::strtol(entry->d_name, &end, 10);
    if (end == entry->d_name || *end != '\0' || n == dir_fd) continue;
    const int fd = static_cast<int>(n);
    // A cheap look at the listed number keeps the duplicates to our own port's sockets (the
    // WebSocket server's and SQLite's descriptors are left alone); the duplicate decides.
    if (!IsSocket(fd) || LocalPort(fd) != local_port) continue;
    const int dup = fcntl(fd, F_DUPFD_CLOEXEC, 0);
    if (dup < 0) continue;
    if (!IsSocket(dup)) continue;  // reused by a file since the look: leave it open (see header)
    VisitIfServed(dup, local_port, visit);
    close(dup);  // a socket: no record locks to lose; the owner's descriptor keeps it open
  }
  closedir(dir);
}

}  // namespace server
