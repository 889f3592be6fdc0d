//! The paper's seven closed-loop cases (those of `ankle-emulator
//! reproduce`), shared by the end-to-end tests that run them on a bench —
//! the virtual bench (`e2e_paper_cases`) and the processor-in-the-loop bench
//! (`e2e_pil_paper_cases`) — and the check that a run through the daemon
//! gives the metrics of the offline `simulate` of the same case.

use std::path::Path;

use serde_json::{Value, json};

use crate::simulate_to;

/// One case: a profile, its gain set, and the sine θd = A sin(ω t).
#[derive(Debug, Clone, Copy)]
pub struct PaperCase {
    /// Bench profile name (`bench-configs/<profile>.toml`).
    pub profile: &'static str,
    /// Gain set: `simulation` or `experiment`.
    pub gains: &'static str,
    /// Amplitude A, degrees.
    pub amplitude_deg: f64,
    /// Angular frequency ω, rad/s.
    pub omega_rad_s: f64,
}

/// Length of every case, s.
pub const DURATION_S: f64 = 12.0;
/// Load mass m2 of every case, kg.
pub const LOAD_KG: f64 = 3.0;

/// Simulation section (Kp = 50 %/deg, Kd = 5 %/(deg/s)) and experiment
/// section (Kp = 1000 %/rad, Kd = 50 %/(rad/s)) of the paper.
pub const PAPER_CASES: &[PaperCase] = &[
    PaperCase {
        profile: "s-pma",
        gains: "simulation",
        amplitude_deg: 20.0,
        omega_rad_s: 1.0,
    },
    PaperCase {
        profile: "d-pma",
        gains: "simulation",
        amplitude_deg: 20.0,
        omega_rad_s: 1.0,
    },
    PaperCase {
        profile: "multi-pma-4",
        gains: "simulation",
        amplitude_deg: 20.0,
        omega_rad_s: 1.0,
    },
    PaperCase {
        profile: "multi-pma-2",
        gains: "experiment",
        amplitude_deg: 20.0,
        omega_rad_s: 1.0,
    },
    PaperCase {
        profile: "multi-pma-2",
        gains: "experiment",
        amplitude_deg: 20.0,
        omega_rad_s: 2.0,
    },
    PaperCase {
        profile: "multi-pma-4",
        gains: "experiment",
        amplitude_deg: 20.0,
        omega_rad_s: 1.0,
    },
    PaperCase {
        profile: "multi-pma-4",
        gains: "experiment",
        amplitude_deg: 20.0,
        omega_rad_s: 2.0,
    },
];

/// The cases of `profile`, in table order.
pub fn cases_of(profile: &str) -> impl Iterator<Item = &'static PaperCase> + '_ {
    PAPER_CASES.iter().filter(move |c| c.profile == profile)
}

impl PaperCase {
    /// E.g. `multi-pma-4 experiment 20·sin(2 t)`.
    pub fn label(&self) -> String {
        format!(
            "{} {} {}·sin({} t)",
            self.profile, self.gains, self.amplitude_deg, self.omega_rad_s
        )
    }

    /// The `POST /runs` body of this case with `seed`.
    pub fn request(&self, seed: u64) -> Value {
        json!({
            "profile": self.profile,
            "trajectory": {"kind": "sine", "amplitude_deg": self.amplitude_deg,
                           "omega_rad_s": self.omega_rad_s, "duration_s": DURATION_S},
            "load_kg": LOAD_KG,
            "seed": seed,
            "gains": self.gains,
        })
    }

    /// `ankle-emulator simulate` of this case with `seed`: its JSON summary.
    pub fn simulate(&self, seed: u64) -> Value {
        self.simulate_to(seed, None)
    }

    /// [`PaperCase::simulate`], also writing the per-sample CSV to `csv`.
    pub fn simulate_to(&self, seed: u64, csv: Option<&Path>) -> Value {
        let spec = format!("sine:{}:{}", self.amplitude_deg, self.omega_rad_s);
        simulate_to(
            self.profile,
            &spec,
            DURATION_S,
            LOAD_KG,
            seed,
            self.gains,
            csv,
        )
    }

    /// Assert that `run` (as `GET /runs/{id}` shows it) completed and passed
    /// with the metrics of `offline` (this case's [`PaperCase::simulate`]):
    /// the same sample count (the daemon's and the MCU's own), angle RMSE,
    /// error range and stall time within `tolerance_deg`, the same
    /// recruitment histogram, no sample lost or reordered, no corrupted
    /// frame. `bench` names the bench in the messages. Returns the largest
    /// difference of the four metrics.
    pub fn assert_matches(
        &self,
        bench: &str,
        run: &Value,
        offline: &Value,
        tolerance_deg: f64,
    ) -> f64 {
        let label = format!("{bench} {}", self.label());
        assert_eq!(run["state"], "completed", "{label}: {run}");
        assert_eq!(run["verdict"], "pass", "{label}: {run}");
        let m = &run["metrics"];
        assert_eq!(m["samples"], offline["samples"], "{label}: sample count");
        assert_eq!(
            m["mcu_reported_samples"], offline["mcu_reported_samples"],
            "{label}: the MCU's own count"
        );
        let mut worst = 0.0_f64;
        for key in ["rmse_deg", "err_min_deg", "err_max_deg", "stall_time_s"] {
            let (Some(a), Some(b)) = (m[key].as_f64(), offline[key].as_f64()) else {
                panic!(
                    "{label}: {key} missing: bench {:?} offline {:?}",
                    m[key], offline[key]
                );
            };
            assert!(
                (a - b).abs() <= tolerance_deg,
                "{label}: {key} bench {a} offline {b}"
            );
            worst = worst.max((a - b).abs());
        }
        assert_eq!(
            m["recruitment_histogram"], offline["recruitment_histogram"],
            "{label}: recruitment"
        );
        assert_eq!(m["sequence"]["missing_samples"], 0, "{label}: lost samples");
        assert_eq!(
            m["sequence"]["out_of_order_samples"], 0,
            "{label}: reordered samples"
        );
        assert_eq!(m["corrupted_frames"], 0, "{label}");
        worst
    }
}
