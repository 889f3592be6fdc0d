//! `recording.mcap` of a run: its samples file and its event log.

use std::collections::BTreeMap;
use std::path::PathBuf;

use ankle_records::RecordError;
use ankle_records::mcap::{EventMessage, McapRun};

use super::{BodyWriter, read_rows};
use crate::record::{Run, RunEvent};

/// The run's MCAP: every sample on the four sample channels, then the
/// event log on `/ankle/events`. An event without MCU time (a host-side
/// one: queued, an operator's abort) takes the MCU time of the event before
/// it, or of the run's first sample.
pub fn write_run(
    out: &mut BodyWriter,
    run: Run,
    events: Vec<RunEvent>,
    samples: PathBuf,
) -> Result<(), RecordError> {
    let mut metadata = BTreeMap::from([
        ("run_id".to_owned(), run.id.to_string()),
        ("profile".to_owned(), run.request.profile.clone()),
        ("state".to_owned(), run.state.as_str().to_owned()),
        ("created_at".to_owned(), run.created_at.clone()),
    ]);
    if let Some(bench) = &run.bench_id {
        metadata.insert("bench_id".into(), bench.clone());
    }
    if let Some(verdict) = &run.verdict {
        metadata.insert("verdict".into(), verdict.as_str().to_owned());
    }
    let running = run.state == crate::record::RunState::Running;
    let mut mcap = McapRun::streaming(out, &metadata)?;
    let mut first_us = None;
    for row in read_rows(&samples, running)? {
        let row = row?;
        first_us.get_or_insert(row.mcu_time_us);
        mcap.push(&row)?;
    }
    let mut last_us = first_us.unwrap_or(0);
    for e in &events {
        let at_us = e.bench_time_us.unwrap_or(last_us);
        last_us = at_us;
        mcap.event(&EventMessage {
            mcu_time_us: at_us,
            kind: e.kind.as_str(),
            text: &e.text,
            at: Some(&e.at),
        })?;
    }
    mcap.finish()?;
    Ok(())
}
