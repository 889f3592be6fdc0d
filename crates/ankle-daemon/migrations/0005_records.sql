-- Records kept within bounds (--keep-days, --keep-gb): retention removes a
-- finished run's files and keeps its row; each file it removed is a row
-- here, so the run view and GET /retention say what is gone, when and why.
CREATE TABLE IF NOT EXISTS pruned_files (
    {{ID}},
    run_id BIGINT NOT NULL,
    kind TEXT NOT NULL,
    path TEXT NOT NULL,
    bytes BIGINT NOT NULL,
    pruned_at TEXT NOT NULL,
    rule TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS pruned_files_by_run ON pruned_files(run_id);
