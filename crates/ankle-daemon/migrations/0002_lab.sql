-- A lab of benches sharing one database: every run names its bench and
-- where its files are; benches report themselves with a heartbeat that
-- expires; leases reserve a bench; suites group runs.
ALTER TABLE runs ADD COLUMN bench_id TEXT;
ALTER TABLE runs ADD COLUMN profile TEXT;
ALTER TABLE runs ADD COLUMN submitted_by TEXT NOT NULL DEFAULT 'anonymous';
ALTER TABLE runs ADD COLUMN suite_id BIGINT;
ALTER TABLE runs ADD COLUMN samples_path TEXT;
ALTER TABLE runs ADD COLUMN recording_path TEXT;
CREATE INDEX runs_by_state ON runs(state, id);
CREATE TABLE benches (
    id TEXT PRIMARY KEY,
    profile TEXT NOT NULL,
    firmware TEXT,
    state TEXT NOT NULL,
    link TEXT NOT NULL,
    api_url TEXT NOT NULL,
    current_run BIGINT,
    last_seen TEXT NOT NULL,
    expires_at_ms BIGINT NOT NULL
);
CREATE TABLE leases (
    bench_id TEXT PRIMARY KEY,
    holder TEXT NOT NULL,
    why TEXT NOT NULL,
    until_ms BIGINT NOT NULL,
    until_at TEXT NOT NULL
);
CREATE TABLE suites (
    {{ID}},
    name TEXT NOT NULL,
    on_interrupt TEXT NOT NULL,
    created_at TEXT NOT NULL
);
CREATE TABLE suite_runs (
    {{ID}},
    suite_id BIGINT NOT NULL REFERENCES suites(id),
    position BIGINT NOT NULL,
    name TEXT NOT NULL,
    run_id BIGINT NOT NULL,
    attempt BIGINT NOT NULL
);
CREATE INDEX suite_runs_by_suite ON suite_runs(suite_id, position);
CREATE INDEX suite_runs_by_run ON suite_runs(run_id);
