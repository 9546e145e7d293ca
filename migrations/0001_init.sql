-- 0001: the first schema. Append-only: never edit a shipped migration; add 0002_*.sql instead.
CREATE TABLE schema_migrations (
  version    INTEGER PRIMARY KEY,
  name       TEXT NOT NULL,
  applied_at TEXT NOT NULL
);

-- A run is one training, evaluation or flight with its config and results.
CREATE TABLE runs (
  id           INTEGER PRIMARY KEY,
  kind         TEXT NOT NULL CHECK (kind IN ('train', 'eval', 'flight')),
  name         TEXT NOT NULL,
  status       TEXT NOT NULL CHECK (status IN ('queued', 'running', 'succeeded', 'failed',
                                               'cancelled', 'interrupted')),
  outcome      TEXT,                       -- flights: reached | landed | collision | timeout | aborted
  config_json  TEXT NOT NULL,
  summary_json TEXT NOT NULL DEFAULT '{}', -- latest figures (progress, success rate, ...)
  error        TEXT,                       -- why it failed or was interrupted
  exit_code    INTEGER,
  parent_run   INTEGER REFERENCES runs(id) ON DELETE SET NULL,
  build_rev    TEXT,
  progress     REAL NOT NULL DEFAULT 0,    -- 0..1
  created_at   TEXT NOT NULL,
  started_at   TEXT,
  finished_at  TEXT
);
CREATE INDEX runs_by_kind_status ON runs (kind, status);

-- A job is one execution of a run by a child process (a resume is a new job of the same run).
CREATE TABLE jobs (
  id          INTEGER PRIMARY KEY,
  run_id      INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  status      TEXT NOT NULL CHECK (status IN ('queued', 'running', 'succeeded', 'failed',
                                              'cancelled', 'interrupted')),
  resume      INTEGER NOT NULL DEFAULT 0,  -- 1: continues the run's last checkpoint
  pid         INTEGER,
  exit_code   INTEGER,
  error       TEXT,
  created_at  TEXT NOT NULL,
  started_at  TEXT,
  finished_at TEXT
);
CREATE INDEX jobs_by_run ON jobs (run_id);

-- Every event a job emitted, in order; seq is the run topic's WebSocket sequence number.
CREATE TABLE events (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  seq    INTEGER NOT NULL,
  type   TEXT NOT NULL,
  t      REAL NOT NULL,   -- unix seconds when stored
  data   TEXT NOT NULL,   -- JSON object
  PRIMARY KEY (run_id, seq)
) WITHOUT ROWID;

-- Numeric series for plots (training curves), keyed by step (episode index).
CREATE TABLE metrics (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  key    TEXT NOT NULL,
  step   INTEGER NOT NULL,
  value  REAL,
  PRIMARY KEY (run_id, key, step)
) WITHOUT ROWID;

-- Finished episodes of training and evaluation runs (and flights: one per session).
-- idx: training, the episode number; evaluation, a running 1-based index over the run (episode
-- numbers repeat per agent and n_obs). episode: the number the job gave the episode.
CREATE TABLE episodes (
  run_id     INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  idx        INTEGER NOT NULL,
  agent      TEXT NOT NULL DEFAULT '',
  n_obs      INTEGER,
  episode    INTEGER,
  ret        REAL,
  outcome    TEXT,
  steps      INTEGER,
  nav_time_s REAL,
  mean_alpha REAL,
  data       TEXT NOT NULL DEFAULT '{}',  -- the event's data object as received
  PRIMARY KEY (run_id, idx)
) WITHOUT ROWID;
-- Finds an evaluation episode's idx for its trajectory.
CREATE INDEX episodes_by_agent ON episodes (run_id, agent, n_obs, episode);

-- Per-step trajectory of one episode (JSON array), for replays.
CREATE TABLE trajectories (
  run_id  INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  episode INTEGER NOT NULL,
  data    TEXT NOT NULL,
  PRIMARY KEY (run_id, episode)
) WITHOUT ROWID;

-- Training checkpoints and trained models, as the engine writes them (header JSON kept apart).
CREATE TABLE checkpoints (
  run_id     INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  frames     INTEGER NOT NULL,
  header     TEXT NOT NULL,
  bytes      BLOB NOT NULL,
  created_at TEXT NOT NULL,
  PRIMARY KEY (run_id, frames)
);
CREATE TABLE models (
  run_id     INTEGER PRIMARY KEY REFERENCES runs(id) ON DELETE CASCADE,
  header     TEXT NOT NULL,
  bytes      BLOB NOT NULL,
  created_at TEXT NOT NULL
);

-- Evaluation tables: one row per (agent, n_obs). ord: 1-based order of first insertion within
-- the run (kept when a row is replaced), so tables list agents in the order the job gave them.
CREATE TABLE eval_rows (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  agent  TEXT NOT NULL,
  n_obs  INTEGER NOT NULL,
  ord    INTEGER NOT NULL,
  data   TEXT NOT NULL,
  PRIMARY KEY (run_id, agent, n_obs)
) WITHOUT ROWID;

-- The "jobs" WebSocket topic: job and run status changes, replayable by seq.
CREATE TABLE job_events (
  seq    INTEGER PRIMARY KEY AUTOINCREMENT,
  job_id INTEGER,
  run_id INTEGER,
  type   TEXT NOT NULL,
  t      REAL NOT NULL,
  data   TEXT NOT NULL
);
