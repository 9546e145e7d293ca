// A one-line progress display for long CLI work: redrawn in place on a terminal (stderr), at
// most a few times a second; silent when stderr is not a terminal (logs, CI).
#pragma once

#include <chrono>
#include <string>

namespace cli {

class ProgressLine {
 public:
  explicit ProgressLine(bool enabled);
  ~ProgressLine();
  // Shows `text` unless the previous redraw was less than 200 ms ago (force ignores that).
  void Show(const std::string& text, bool force = false);
  void Finish();  // ends the line so later output starts clean

 private:
  bool enabled_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point last_{};
};

bool StderrIsTerminal();
std::string FormatDuration(double seconds);  // "1h02m", "3m05s", "12s"

}  // namespace cli
