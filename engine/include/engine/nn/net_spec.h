// NetSpec: the shape of the IQN and DQN networks (paper Section III-D and the reference model).
#pragma once

#include "engine/status.h"

namespace engine {

struct NetSpec {
  int obs_dim = 7;     // [px, py, d_g, 4 lasers]
  int hidden = 512;    // width of every hidden layer
  int n_cos = 64;      // cosine features of the tau embedding: cos(pi * i * tau), i = 0..n_cos-1
  int n_actions = 12;  // 4 directions x 3 speeds
  Status Validate() const;
};

}  // namespace engine
