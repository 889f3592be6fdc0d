-- A run's event log is bounded (runs::model::MAX_RUN_EVENTS): the events
-- of a run beyond it are counted here, not stored.
ALTER TABLE runs ADD COLUMN events_folded BIGINT NOT NULL DEFAULT 0;
