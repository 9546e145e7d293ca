// SIGINT/SIGTERM as a polite stop request: long jobs poll StopRequested() at safe points
// (episode ends) and finish with a checkpoint. The flag is process-wide because a signal
// handler can reach nothing else.
#pragma once

namespace cli {

void InstallStopSignals();
bool StopRequested();

}  // namespace cli
