// Build identity stamped into model files and reports.
#pragma once

namespace engine {

const char* BuildRevision();  // git revision of the source tree at configure time, or "unknown"
const char* Version();        // the project's version

}  // namespace engine
