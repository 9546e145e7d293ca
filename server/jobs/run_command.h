// RunCommand: one short external command (sbatch, squeue, scontrol, scancel) run to its end,
// with text on its stdin, its stdout and stderr captured and a deadline after which it is
// killed. No shell is involved: argv[0] is the program's path.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "engine/status.h"

namespace server {

struct CommandResult {
  int exit_code = -1;  // 128 + N when signal N ended it
  std::string out, err;
  bool timed_out = false;
};

// IoError when the program cannot be started; a program that runs and fails is a result.
// `env` ("NAME=value" entries): the command's whole environment; null: the server's.
engine::StatusOr<CommandResult> RunCommand(const std::vector<std::string>& argv,
                                           const std::string& stdin_text, double timeout_s,
                                           const std::vector<std::string>* env = nullptr);

// The seam the Slurm executor is given (tests give it a scripted one).
using CommandRunner = std::function<engine::StatusOr<CommandResult>(
    const std::vector<std::string>& argv, const std::string& stdin_text)>;

}  // namespace server
