-- The records of one bench: runs and their event logs. `{{ID}}` is the
-- auto-numbered id column, the one piece of DDL the backends spell
-- differently (store/schema.rs). Written with IF NOT EXISTS: a database
-- made before migrations were tracked already has these tables.
CREATE TABLE IF NOT EXISTS runs (
    {{ID}},
    state TEXT NOT NULL,
    request TEXT NOT NULL,
    created_at TEXT NOT NULL,
    started_at TEXT,
    finished_at TEXT,
    metrics TEXT,
    measurements TEXT,
    verdict TEXT,
    reason TEXT
);
CREATE TABLE IF NOT EXISTS run_events (
    {{ID}},
    run_id BIGINT NOT NULL REFERENCES runs(id),
    at TEXT NOT NULL,
    bench_time_us BIGINT,
    kind TEXT NOT NULL,
    text TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS run_events_by_run ON run_events(run_id, id);
