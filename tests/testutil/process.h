// Whether another process is still there, for tests that wait for one to end.
#pragma once

#include <fstream>
#include <string>

#include <sys/types.h>

namespace testutil {

// True when the process is gone or a zombie: a dead child nobody has reaped yet (an orphan
// waiting for init, say) has ended all the same.
inline bool ProcessGone(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  if (!in) return true;
  std::string pid_field, comm, state;
  in >> pid_field >> comm >> state;
  return state.empty() || state == "Z" || state == "X";
}

}  // namespace testutil
