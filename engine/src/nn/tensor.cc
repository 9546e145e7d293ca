#include "engine/nn/tensor.h"

namespace engine {

int64_t ParamCount(const ParamList& params) {
  int64_t total = 0;
  for (const ParamSpan& span : params) total += span.size;
  return total;
}

}  // namespace engine
