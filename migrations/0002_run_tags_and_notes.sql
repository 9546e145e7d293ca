-- 0002: what researchers write on their runs. Tags group and filter the runs list; the note is
-- free text (why the run was made, what it showed). Both change at any time, even while the run
-- is live, so they live beside the run rather than in its config.
ALTER TABLE runs ADD COLUMN note TEXT NOT NULL DEFAULT '';

CREATE TABLE run_tags (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  tag    TEXT NOT NULL,
  PRIMARY KEY (run_id, tag)
) WITHOUT ROWID;
-- The runs list filtered by a tag, and the tag list with counts.
CREATE INDEX run_tags_by_tag ON run_tags (tag, run_id);
