-- The runs list (GET /runs, the console's history) answered from indexes:
-- a run row is wide (request, metrics, measurements: ~2 KB, about one row
-- per SQLite page), so counting or skipping runs by reading their rows
-- costs a page read per run. These two indexes hold the id and every
-- column a filter names (bench_id, profile, state, verdict): the count and
-- the ids of any page are index-only scans (store/run_filter.rs).
-- `runs_page` serves no filter or filters without `state` (in id order);
-- `runs_state_page` the filters with `state`.
CREATE INDEX IF NOT EXISTS runs_page ON runs(id, state, profile, verdict, bench_id);
CREATE INDEX IF NOT EXISTS runs_state_page ON runs(state, id, profile, verdict, bench_id);
