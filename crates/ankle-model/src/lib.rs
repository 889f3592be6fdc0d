//! # ankle-model — the physics of the multi-PMA bionic ankle
//!
//! The plant of Fang et al., *A bionic robotic ankle driven by multiple
//! pneumatic muscle actuators* (2024), as the project reads it in `docs/model.md` §2.
//! Equation numbers are the paper's. Units are in every name; inside the
//! model angles are in rad, contractions in mm (eq 13, 17), pressures in Pa
//! absolute for the gas dynamics (eq 20) and MPa gauge at the API.
//!
//! | module | equations |
//! |---|---|
//! | [`pma`] | static force F(ε, p) eq 13 with Table 1; chamber volume and rate eq 21 |
//! | [`flow`] | valve mass flow eq 22–23 (subsonic / choked); pressure dynamics eq 20 |
//! | [`ankle`] | contraction eq 17, torque eq 16–18, dynamics eq 9–12, end stops, friction |
//! | [`calibratable`] | the parameters a calibration may fit: profile key, unit, bounds |
//! | [`params`] | [`PlantParams`]: every parameter, with units, and its validation |
//! | [`plant`] | [`Plant`]: state and fixed-step RK4 integrator |
//! | [`sensors`] | [`Encoder`] (10 000 counts/rev), [`ForceSensor`] (bias, seeded noise) |
//!
//! ## Using the plant (the contract with `ankle-emulator`)
//!
//! ```
//! use ankle_model::{Plant, PlantParams, Sensors, Side, ValveInputs};
//!
//! let params = PlantParams::bench_model_reference(4); // or built from a bench profile
//! let mut plant = Plant::new(params)?;
//! let mut sensors = Sensors::new(&params.sensors, 42)?;
//! // Recruit 1 PMA per side and open the valve of PMA 0 of side A.
//! let inputs = ValveInputs::recruit_first(1, 1).with_valve(Side::A, 0, true);
//! for _ in 0..300 {
//!     plant.advance(1.0e-3, &inputs); // one 1 ms control period = 10 RK4 steps at 0.1 ms
//! }
//! let counts = sensors.encoder.counts(plant.angle_rad());
//! let force_n = sensors.force.read_n(plant.net_tendon_force_n());
//! assert!(counts > 0 && force_n > 0.0); // inflating side A rotates positive
//! # Ok::<(), ankle_model::ParamsError>(())
//! ```
//!
//! - [`Plant::new`] validates the parameters; [`Plant::reset`] returns to rest
//!   (vented, θ̇ = 0) at a given angle; [`Plant::set_params`] changes load,
//!   disturbance, faults etc. keeping the state.
//! - [`Plant::advance`]`(dt_s, &ValveInputs)` holds the inputs for `dt_s` and
//!   sub-steps with RK4 at `physics_step_s`, independent of the control
//!   period (the bench profiles use 1 ms, whose accuracy against 0.1 ms is
//!   tested in `tests/step_accuracy.rs` and in the emulator's
//!   `tests/physics_step.rs`; [`PlantParams::bench_model_reference`] keeps
//!   the 0.1 ms reference). A valve switching inside a period splits it,
//!   and the step is lowered where the mechanics are too stiff for it
//!   ([`Plant::integration_step_s`]). Valve masks: bit i = PMA i of side A, bit 4 + i =
//!   PMA i of side B; an open valve connects its PMA to the supply, a closed
//!   one exhausts it. Recruited PMAs are engaged on the pulley; the others
//!   are slack (no force, rest volume) but their pressure still follows
//!   their valve.
//! - Observables: [`Plant::angle_rad`], [`Plant::pma_pressure_mpa`],
//!   [`Plant::side_pressure_mpa`], [`Plant::tendon_force_n`],
//!   [`Plant::net_tendon_force_n`], [`Plant::supply_air_used_g`],
//!   [`Plant::valve_switch_count`], [`Plant::snapshot`].
//! - Optional effects (profile parameters, default off): valve dead time,
//!   valve opening lag, a scale of eq 13, PMA hysteresis, joint Coulomb friction; faults: a leak orifice per PMA,
//!   a stuck valve ([`FaultParams`]), a frozen force sensor, an encoder
//!   glitch offset.

//!
//! ## Modelling choices where the paper is silent
//!
//! - **Valve port both ways.** Eq 23's φ_m(p_i, p_o) is zero when upstream ≤
//!   downstream; the port's net inflow is φ_m(reservoir, chamber) −
//!   φ_m(chamber, reservoir), so a chamber compressed above the supply
//!   relieves into the supply line and one expanded below the atmosphere
//!   draws air in. Supply air counts only the filling flow.
//! - **Slack PMAs.** A non-recruited PMA gives no force and keeps its rest
//!   volume V(0) (its tendon does not follow the pulley); its pressure
//!   follows its valve. Once vented to within 10 Pa of the atmosphere it is
//!   set to exactly atmospheric and skipped by the integrator (exactly
//!   ṗ = 0 there).
//! - **Chamber volume floor.** Eq 21 reaches zero when the braid is
//!   stretched straight (ε ≈ −20 mm at α0 = 25°); the volume is held at
//!   `min_chamber_volume_cm3` (fittings and hose) below that, with V̇ = 0.
//! - **Smooth signs.** Coulomb friction and PMA hysteresis use
//!   tanh(θ̇ / `coulomb_smoothing_rad_s`) so the fixed-step RK4 sees no
//!   discontinuity.
//! - **Disturbance sign.** τ_d enters as in eq 12: a positive τ_d resists
//!   positive rotation.

pub mod ankle;
pub mod calibratable;
pub mod consts;
pub mod flow;
pub mod params;
pub mod plant;
pub mod pma;
pub mod sensors;
mod subsonic;

pub use ankle::Side;
pub use calibratable::{CALIBRATABLE, CalibratableParam, calibratable};
pub use flow::Orifice;
pub use params::{
    AnkleParams, FaultParams, MAX_PMAS_PER_SIDE, ParamsError, PlantParams, SensorParams,
    ValveFault, ValveParams,
};
pub use plant::{Plant, PlantSnapshot, ValveInputs, mechanical_rate_bound_per_s, pma_bit};
pub use pma::{ChamberVolume, PmaForceCoefficients, PmaGeometry};
pub use sensors::{Encoder, ForceSensor, Sensors};
