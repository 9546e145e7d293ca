-- 0005: jobs that run elsewhere (a Slurm cluster) and report over HTTP. A job names its
-- executor; a Slurm job keeps its Slurm id (so a restarted server re-attaches to it instead of
-- marking it interrupted), the SHA-256 of its bearer token (the token itself is never stored),
-- and how many of its lines the server has taken (a resent batch is not stored twice).
ALTER TABLE jobs ADD COLUMN executor TEXT NOT NULL DEFAULT 'local'
  CHECK (executor IN ('local', 'slurm'));
ALTER TABLE jobs ADD COLUMN external_id TEXT;
ALTER TABLE jobs ADD COLUMN token_sha256 TEXT;
ALTER TABLE jobs ADD COLUMN lines_received INTEGER NOT NULL DEFAULT 0;
