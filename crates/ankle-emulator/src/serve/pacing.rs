//! How far the virtual clock may advance: the pacing policy of `serve`.
//!
//! * `--speed realtime`: bench time follows the wall clock from an anchor.
//! * `--speed max`, during a run: bench time may run up to [`WINDOW_US`]
//!   ahead of the newest MCU time the host acknowledged in a `Heartbeat`
//!   (flow control: nothing is lost, the host sets the pace). When the
//!   acknowledgements stop advancing for [`HOST_SILENT_AFTER`] of wall time
//!   (a dead or stalled host), bench time falls back to the wall clock, so
//!   the bench-time watchdog fires as it would on hardware.
//! * Idle (no run in progress), in either mode: the wall clock.

use std::time::{Duration, Instant};

/// Largest lead of bench time over the host's acknowledgement, µs.
///
/// Must stay below the heartbeat watchdog the host configures (the daemon
/// uses 90 ms): the bench waits at this lead, so the bench time since the
/// last heartbeat never exceeds it while the host is alive.
pub const WINDOW_US: u64 = 80_000;

/// Wall time without a new acknowledgement after which the host counts as
/// silent and the clock falls back to the wall.
pub const HOST_SILENT_AFTER: Duration = Duration::from_millis(250);

/// Lag behind the wall clock beyond which the clock is re-anchored instead
/// of caught up. A lag that long means this process was not scheduled (a
/// real MCU never stalls): catching it up in a burst would run that much
/// bench time without the heartbeats the host sent in the meantime and trip
/// the watchdog for the emulator's own stall, so the virtual clock pauses
/// instead.
pub const MAX_CATCH_UP: Duration = Duration::from_millis(20);

/// The two speeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Speed {
    /// Bench time follows the wall clock.
    Realtime,
    /// As fast as the host acknowledges.
    Max,
}

/// What the clock policy says about the next control period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pace {
    /// Step now; `lossless` is true when the step is paced by the host's
    /// acknowledgements (telemetry must not be dropped: wait for the link).
    Step {
        /// Whether the host sets the pace (flow-controlled).
        lossless: bool,
    },
    /// Not yet: wait at most this long (or until a host message).
    Wait(Duration),
}

/// The pacing state.
#[derive(Debug, Clone)]
pub struct Pacer {
    speed: Speed,
    anchor_wall: Instant,
    anchor_bench_us: u64,
    last_ack_us: u64,
    last_ack_change: Instant,
    host_pacing: bool,
}

impl Pacer {
    /// A pacer at bench time `bench_us`, now.
    pub fn new(speed: Speed, bench_us: u64, now: Instant) -> Self {
        Self {
            speed,
            anchor_wall: now,
            anchor_bench_us: bench_us,
            last_ack_us: 0,
            last_ack_change: now,
            host_pacing: false,
        }
    }

    /// Whether the host's acknowledgements set the pace at the moment.
    pub fn host_pacing(&self) -> bool {
        self.host_pacing
    }

    /// Take note of the host's newest acknowledgement (MCU time, µs).
    pub fn on_ack(&mut self, ack_mcu_us: u64, now: Instant) {
        if ack_mcu_us != self.last_ack_us {
            self.last_ack_us = ack_mcu_us;
            self.last_ack_change = now;
        }
    }

    /// Decide about the next period of `period_us`, at bench time
    /// `bench_us` / MCU time `mcu_us`, with `running` telling whether a run
    /// is in progress.
    pub fn next(
        &mut self,
        now: Instant,
        bench_us: u64,
        mcu_us: u64,
        period_us: u64,
        running: bool,
    ) -> Pace {
        let host_alive = now.saturating_duration_since(self.last_ack_change) < HOST_SILENT_AFTER;
        let flow_controlled = self.speed == Speed::Max && running && host_alive;
        if flow_controlled {
            self.host_pacing = true;
            return if mcu_us < self.last_ack_us.saturating_add(WINDOW_US) {
                // Keep the wall anchor here so that a fall-back to the wall
                // clock continues from the present bench time.
                self.anchor_wall = now;
                self.anchor_bench_us = bench_us;
                Pace::Step { lossless: true }
            } else {
                Pace::Wait(Duration::from_micros(500))
            };
        }
        if self.host_pacing {
            // Host pacing just ended: continue from here at the wall's pace.
            self.host_pacing = false;
            self.anchor_wall = now;
            self.anchor_bench_us = bench_us;
        }
        let mut elapsed = now.saturating_duration_since(self.anchor_wall);
        if elapsed > MAX_CATCH_UP + Duration::from_micros(period_us) {
            self.anchor_wall = now;
            self.anchor_bench_us = bench_us;
            elapsed = Duration::ZERO;
        }
        let wall_bench_us = self.anchor_bench_us + elapsed.as_micros() as u64;
        if bench_us + period_us <= wall_bench_us {
            Pace::Step { lossless: false }
        } else {
            Pace::Wait(Duration::from_micros(
                (bench_us + period_us - wall_bench_us).min(period_us),
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: u64 = 1_000;

    #[test]
    fn realtime_steps_once_per_period_of_wall_time() {
        let t0 = Instant::now();
        let mut p = Pacer::new(Speed::Realtime, 0, t0);
        assert!(matches!(p.next(t0, 0, 0, P, true), Pace::Wait(_)));
        let t1 = t0 + Duration::from_micros(1_000);
        assert_eq!(p.next(t1, 0, 0, P, true), Pace::Step { lossless: false });
        assert!(matches!(p.next(t1, 1_000, 1_000, P, true), Pace::Wait(_)));
        // 3 ms later: catch up three periods.
        let t4 = t0 + Duration::from_micros(4_000);
        for b in [1_000, 2_000, 3_000] {
            assert_eq!(p.next(t4, b, b, P, true), Pace::Step { lossless: false });
        }
        assert!(matches!(p.next(t4, 4_000, 4_000, P, true), Pace::Wait(_)));
    }

    #[test]
    fn max_runs_one_window_ahead_of_the_acknowledgement() {
        let t0 = Instant::now();
        let mut p = Pacer::new(Speed::Max, 0, t0);
        let ack = 10_000;
        let edge = ack + WINDOW_US;
        p.on_ack(ack, t0);
        assert_eq!(
            p.next(t0, edge - P, edge - P, P, true),
            Pace::Step { lossless: true }
        );
        assert!(matches!(p.next(t0, edge, edge, P, true), Pace::Wait(_)));
        p.on_ack(ack + P, t0);
        assert_eq!(
            p.next(t0, edge, edge, P, true),
            Pace::Step { lossless: true }
        );
    }

    #[test]
    fn a_silent_host_falls_back_to_the_wall_clock() {
        let t0 = Instant::now();
        let mut p = Pacer::new(Speed::Max, 0, t0);
        let edge = 10_000 + WINDOW_US;
        p.on_ack(10_000, t0);
        assert!(matches!(p.next(t0, edge, edge, P, true), Pace::Wait(_)));
        let later = t0 + HOST_SILENT_AFTER + Duration::from_millis(1);
        // First call after the silence re-anchors at the present bench time.
        assert!(matches!(p.next(later, edge, edge, P, true), Pace::Wait(_)));
        assert!(!p.host_pacing());
        let one_ms = later + Duration::from_micros(1_000);
        assert_eq!(
            p.next(one_ms, edge, edge, P, true),
            Pace::Step { lossless: false }
        );
    }

    #[test]
    fn idle_max_is_paced_by_the_wall() {
        let t0 = Instant::now();
        let mut p = Pacer::new(Speed::Max, 0, t0);
        p.on_ack(10_000, t0);
        assert!(matches!(p.next(t0, 0, 0, P, false), Pace::Wait(_)));
    }
}
