-- The twin (docs/model.md §5): each run's comparison with its model, and
-- the calibrations of each bench's model, versioned per bench.
CREATE TABLE run_twins (
    run_id BIGINT PRIMARY KEY REFERENCES runs(id),
    state TEXT NOT NULL,
    params_version BIGINT NOT NULL,
    comparison TEXT,
    error TEXT,
    twin_csv_path TEXT,
    updated_at TEXT NOT NULL
);
CREATE TABLE bench_calibrations (
    {{ID}},
    bench_id TEXT NOT NULL,
    profile TEXT NOT NULL,
    version BIGINT,
    state TEXT NOT NULL,
    request TEXT NOT NULL,
    progress TEXT,
    report TEXT,
    plant_toml TEXT,
    error TEXT,
    created_at TEXT NOT NULL,
    finished_at TEXT
);
CREATE INDEX bench_calibrations_by_bench ON bench_calibrations(bench_id, version);
