// Comma-separated list flags ("2,6,12", "0.5,1,2"), refused with the flag named.
#pragma once

#include <string>
#include <vector>

#include "engine/status.h"

namespace cli {

// Integers in [0, 64] (obstacle counts).
engine::StatusOr<std::vector<int>> ParseIntList(const std::string& text, const std::string& field);
// Finite decimal numbers, each kept once (in the order first given).
engine::StatusOr<std::vector<float>> ParseFloatList(const std::string& text,
                                                    const std::string& field);

}  // namespace cli
