#include "engine/version.h"

namespace engine {

const char* BuildRevision() { return ARTIQN_GIT_REV; }
const char* Version() { return "0.1.0"; }

}  // namespace engine
