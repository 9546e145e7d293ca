-- 0004: sweeps. A sweep is one job per point of a grid over a base config (server/api/
-- sweep_spec.h); its row keeps the request as given, each point its grid values and the run it
-- launched. A run deleted later leaves its point with no run (the sweep's history stays).
CREATE TABLE sweeps (
  id         INTEGER PRIMARY KEY,
  name       TEXT NOT NULL,
  kind       TEXT NOT NULL CHECK (kind IN ('train', 'eval')),
  executor   TEXT NOT NULL CHECK (executor IN ('local', 'slurm')),
  base_json  TEXT NOT NULL,
  grid_json  TEXT NOT NULL,
  created_at TEXT NOT NULL
);

CREATE TABLE sweep_points (
  sweep_id    INTEGER NOT NULL REFERENCES sweeps(id) ON DELETE CASCADE,
  idx         INTEGER NOT NULL,  -- 0-based, in the grid's product order
  values_json TEXT NOT NULL,     -- {"seed": 2, "env.far_start": true}
  run_id      INTEGER REFERENCES runs(id) ON DELETE SET NULL,
  PRIMARY KEY (sweep_id, idx)
);
CREATE INDEX sweep_points_by_run ON sweep_points (run_id);
