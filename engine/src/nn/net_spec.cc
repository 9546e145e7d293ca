#include "engine/nn/net_spec.h"

namespace engine {

Status NetSpec::Validate() const {
  if (obs_dim < 1 || obs_dim > 1024) return Status::InvalidArgument("obs_dim", "must be in [1, 1024]");
  if (hidden < 1 || hidden > 8192) return Status::InvalidArgument("hidden", "must be in [1, 8192]");
  if (n_cos < 1 || n_cos > 1024) return Status::InvalidArgument("n_cos", "must be in [1, 1024]");
  if (n_actions < 1 || n_actions > 1024)
    return Status::InvalidArgument("n_actions", "must be in [1, 1024]");
  return Status::Ok();
}

}  // namespace engine
