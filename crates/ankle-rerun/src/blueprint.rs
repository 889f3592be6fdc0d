//! The default viewer layout, built with rerun 0.36's Rust blueprint API and
//! sent with every recording (so the `.rrd` opens with it too).
//!
//! ```text
//! ┌──────────── angle (deg) ───────────┬─ ankle schematic ─┐
//! ├──── force (N) ────┬ recruitment ───┤                   │
//! ├── pressure (MPa) ─┬─ duty (%) ─────┼─ events / valves  │
//! └────────────────── link health (tab) ───────────────────┘
//! ```
//!
//! The angle and pressure plots also show the run's twin (`twin/…`,
//! [`crate::twin`]) once it has been written into the recording.

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

use rerun::blueprint::components::PlayState;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial2DView, Tabs, TextLogView,
    TimePanel, TimeSeriesView, Vertical,
};

use ankle_protocol::{MAX_PMAS_PER_SIDE, Side};

use crate::entities::{self as ent, SIDES};

fn series<S: AsRef<str>>(name: &str, contents: &[S]) -> ContainerLike {
    TimeSeriesView::new(name)
        .with_origin("/")
        .with_contents(contents.iter().map(|c| format!("/{}", c.as_ref())))
        .into()
}

fn per_pma(pmas_per_side: u8, path: fn(Side, u8) -> String) -> Vec<String> {
    SIDES
        .into_iter()
        .flat_map(|side| (0..pmas_per_side).map(move |i| path(side, i)))
        .collect()
}

/// The default layout: angle, force, recruitment, pressure and duty plots on
/// the left, the animated schematic and the event log on the right, link
/// health and valves in tabs; the time panel follows `bench_time`.
/// `pmas_per_side` selects the per-PMA series (1..=4).
pub fn default_blueprint(pmas_per_side: u8) -> Blueprint {
    let n = pmas_per_side.clamp(1, MAX_PMAS_PER_SIDE);
    let mut pressures = per_pma(n, ent::pma_pressure);
    // The twin's (docs/model.md §5.1), written after the run: beside the bench's.
    pressures.extend(SIDES.into_iter().map(crate::twin::twin_pressure));
    let valves = per_pma(n, ent::pma_valve);
    let plots = Vertical::new([
        series("Angle (deg)", &["ankle/angle/**", "twin/angle/**"]),
        Horizontal::new([
            series(
                "Force (N)",
                &["pma/a/force_n", "pma/b/force_n", ent::NET_FORCE],
            ),
            series("Recruited PMAs", &["pma/a/recruited", "pma/b/recruited"]),
        ])
        .into(),
        Horizontal::new([
            series("Pressure (MPa)", &pressures),
            series("Duty (%)", &["pma/a/duty", "pma/b/duty"]),
        ])
        .into(),
    ])
    .with_row_shares([1.2, 1.0, 1.0]);
    let side = Vertical::new([
        Spatial2DView::new("Ankle schematic")
            .with_origin(format!("/{}", ent::SCHEMATIC))
            .into(),
        Tabs::new([
            TextLogView::new("Events")
                .with_origin(format!("/{}", ent::EVENTS))
                .into(),
            series("Valves (open = 1)", &valves),
            series("Link health", &["link/**"]),
            series("State flags", &["mcu/**"]),
        ])
        .into(),
    ])
    .with_row_shares([1.4, 1.0]);
    Blueprint::new(Horizontal::new([plots.into(), side.into()]).with_column_shares([1.6, 1.0]))
        .with_time_panel(
            TimePanel::new()
                .with_timeline(ent::BENCH_TIME)
                // Live: the cursor follows the newest sample; a past run
                // opens at its end.
                .with_play_state(PlayState::Following),
        )
}

/// The messages of [`default_blueprint`]`(pmas_per_side)` as a recording
/// receives them (the blueprint store, then its activation: active and
/// default), made once per PMA count and process; a run's recording replays
/// them ([`rerun::RecordingStream::record_msg`]).
///
/// Why not `RecordingStreamBuilder::with_blueprint` per run: rerun 0.36's
/// `Blueprint::send` builds the messages in a memory recording whose sink
/// holds a handle on that recording itself, so the recording and its two
/// threads (chunk batcher, batcher-to-sink) are never freed — two threads
/// per run. Made once here they leak once, and the capture recording of our
/// own has its cycle broken.
pub(crate) fn blueprint_msgs(
    app_id: &'static str,
    pmas_per_side: u8,
) -> Result<Vec<rerun::log::LogMsg>, crate::RecorderError> {
    static CACHE: OnceLock<Mutex<HashMap<u8, Vec<rerun::log::LogMsg>>>> = OnceLock::new();
    let n = pmas_per_side.clamp(1, MAX_PMAS_PER_SIDE);
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(msgs) = cache.lock().unwrap_or_else(|e| e.into_inner()).get(&n) {
        return Ok(msgs.clone());
    }
    let (rec, storage) = rerun::RecordingStreamBuilder::new(app_id).memory()?;
    let own = rec.store_info().map(|info| info.store_id.clone());
    default_blueprint(n).send(
        &rec,
        BlueprintActivation {
            make_active: true,
            make_default: true,
        },
    )?;
    rec.flush_blocking()
        .map_err(|e| crate::RecorderError::Flush(e.to_string()))?;
    let msgs: Vec<_> = storage
        .take()
        .into_iter()
        .filter(|m| Some(m.store_id()) != own.as_ref())
        .collect();
    // Break the capture recording's own cycle (its sink held a handle on it).
    rec.set_sink(Box::new(rerun::sink::BufferedSink::new()));
    drop(storage);
    cache
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(n, msgs.clone());
    Ok(msgs)
}
