-- 0003: the scenario library. A scenario is a map document in the engine's map JSON (start, goal,
-- obstacles; engine/env/scenario.h), stored as the engine would load it and validated by the
-- engine's own reader before it lands here. Jobs copy the map into their config at launch, so a
-- run stays reproducible after its scenario is renamed, edited or deleted.
CREATE TABLE scenarios (
  id         INTEGER PRIMARY KEY,
  name       TEXT NOT NULL UNIQUE,
  map_json   TEXT NOT NULL,
  created_at TEXT NOT NULL,
  updated_at TEXT NOT NULL
);
