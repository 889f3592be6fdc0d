//! # ankle-profile — bench profiles and trajectories
//!
//! A bench profile is a TOML file in `bench-configs/` (`s-pma.toml`,
//! `d-pma.toml`, `multi-pma-2.toml`, `multi-pma-4.toml`) holding every
//! parameter of `docs/model.md` (§2.8, §3) with its unit in its key: `[bench]`,
//! `[pma]` + `[pma.force]` (eq 13, Table 1), `[valve]`, `[air]`, `[ankle]`,
//! `[sensors]`, `[control]` + `[control.gains.experiment|simulation]`,
//! `[limits]`, `[physics]`, and the optional `[twin]`.
//!
//! Loading is strict: every key is required (no defaults), unknown keys are
//! refused, values are range-checked, and each error names the file, the
//! dotted key and the reason ([`ProfileError::Invalid`]).
//!
//! ```no_run
//! use ankle_profile::{BenchProfile, GainSet, TrajectorySpec};
//!
//! let profile = BenchProfile::load("bench-configs/multi-pma-4.toml")?;
//! assert_eq!(profile.name(), "multi-pma-4");
//! let configure = profile.to_configure(GainSet::Experiment); // → HostToMcu::Configure
//! let trajectory = TrajectorySpec::parse("sine:20:1")?.to_trajectory(10.0)?;
//! # let _ = (configure, trajectory);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The plant parameters (`ankle_model::PlantParams`) are built from the
//! profile by the emulator; the field names match key for key
//! (`[pma] d0_mm` → `pma_geometry.d0_mm`, `[pma] hysteresis_n` →
//! `pma_hysteresis_n`, `[air] supply_mpa` → `supply_mpa`, `[ankle] *` →
//! `ankle.*`, `[sensors] *` → `sensors.*`, `[physics] step_s` →
//! `physics_step_s`).

mod error;
mod names;
mod profile;
mod trajectory;
mod validate;

pub use error::ProfileError;
pub use names::{
    CONTROLLER_NAMES, MODE_NAMES, controller_name, controller_serde, mode_from_name, mode_name,
    mode_serde, parse_controller,
};
pub use profile::{
    AirSection, AnkleSection, BenchProfile, BenchSection, ControlSection, ForceCoefficients,
    GAIN_SET_NAMES, GainSet, Gains, GainsSection, LimitsSection, PhysicsSection, PmaSection,
    SensorsSection, TwinSection, ValveSection,
};
pub use trajectory::{MAX_DURATION_S, TrajectoryError, TrajectorySpec};
