//! The plant: ankle, PMAs, valves and air, integrated with a fixed-step RK4.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::ankle::{Mechanics, Side, contraction_mm, contraction_rate_mm_per_s, pma_torque_nm};
use crate::consts::{ATMOSPHERIC_PRESSURE_PA, MM_PER_M, PA_PER_MPA};
use crate::flow::{Orifice, pressure_rate_from_inverse_volume};
use crate::params::{MAX_PMAS_PER_SIDE, ParamsError, PlantParams, ValveFault};
use crate::pma::ChamberVolume;

/// PMA slots: 4 on side A (bits 0..3), 4 on side B (bits 4..7).
const PMA_SLOTS: usize = 2 * MAX_PMAS_PER_SIDE;
const ANGLE: usize = 0;
const VELOCITY: usize = 1;
const PRESSURE0: usize = 2;
const SUPPLY_MASS: usize = PRESSURE0 + PMA_SLOTS;
/// Effective opening x ∈ [0, 1] of each valve (its first-order lag,
/// docs/model.md §2.10); constant and unused without a lag.
const OPENING0: usize = SUPPLY_MASS + 1;
const STATE_LEN: usize = OPENING0 + PMA_SLOTS;

/// A lagging valve this close to its switched position is there
/// (dimensionless opening; a numerical tolerance, not a physical parameter).
const OPENING_SNAP_TOLERANCE: f64 = 1.0e-9;

/// A slack, exhausted PMA this close to the atmosphere has finished venting
/// and is set to exactly atmospheric pressure, Pa (0.01 kPa, below any
/// sensor's resolution; a numerical tolerance, not a physical parameter).
const VENTED_SNAP_TOLERANCE_PA: f64 = 10.0;

/// Largest h · |λ|max the integrator allows for the mechanics
/// (dimensionless; RK4 is stable up to 2.78 on the real axis and 2.83 on
/// the imaginary one, and at 1 its damping error is below 2 %).
const STABILITY_STEP_RATE: f64 = 1.0;

/// A valve switching this close to a step boundary (in steps) happens at
/// the boundary: clock rounding must not split a step into a sliver.
const EVENT_TOLERANCE_STEPS: f64 = 1.0e-6;

/// Contraction samples of the PMA stiffness bound over the reachable range.
const STIFFNESS_SAMPLES: usize = 16;

type StateVec = [f64; STATE_LEN];

/// Upper bound of the mechanical modes' rate |λ|, 1/s, for the step bound
/// of [`Plant::integration_step_s`]. θ̈ = −(a θ̇ + b θ) linearised has
/// |λ| ≤ max(a, √b), with a J = c + end-stop damping + T_f/ω_s (friction's
/// tanh slope) + every PMA's hysteresis slope (h/2) r/ω_s, and b J = end-stop
/// stiffness + gravity amplitude + every PMA's stiffness r² |dF/dε| (eq 13 at
/// 0 and supply pressure, sampled over the contractions the end stops allow).
pub fn mechanical_rate_bound_per_s(params: &PlantParams) -> f64 {
    let ankle = &params.ankle;
    let inertia = ankle.total_inertia_kg_m2();
    let r = ankle.pulley_radius_m;
    let pmas = 2.0 * params.pmas_per_side as f64;
    let damping = ankle.damping_nms_per_rad
        + ankle.end_stop_damping_nms_per_rad
        + ankle.friction_nm / ankle.coulomb_smoothing_rad_s
        + pmas * 0.5 * params.pma_hysteresis_n * r / ankle.coulomb_smoothing_rad_s;
    let reach_mm = r * ankle.end_stop_deg.to_radians() * MM_PER_M;
    let f = &params.pma_force;
    let scale = params.pma_force_scale;
    let slope_n_per_mm = |eps: f64, p_mpa: f64| {
        let da = f.a1 + 2.0 * f.a0 * eps;
        let db = f.b3 + eps * (2.0 * f.b2 + eps * (3.0 * f.b1 + eps * 4.0 * f.b0));
        (scale * (da * p_mpa + db)).abs()
    };
    let pma_slope_n_per_mm = (0..=STIFFNESS_SAMPLES)
        .map(|i| {
            let eps = ankle.pretension_mm - reach_mm
                + 2.0 * reach_mm * i as f64 / STIFFNESS_SAMPLES as f64;
            slope_n_per_mm(eps, 0.0).max(slope_n_per_mm(eps, params.supply_mpa))
        })
        .fold(0.0, f64::max);
    let stiffness = ankle.end_stop_stiffness_nm_per_rad
        + ankle.gravity_torque_amplitude_nm()
        + pmas * pma_slope_n_per_mm * MM_PER_M * r * r;
    (damping / inertia).max((stiffness / inertia).sqrt())
}

/// Bit of PMA `pma` (0..4) of `side` in a valve or recruitment mask: bit i =
/// PMA i of side A, bit 4 + i = PMA i of side B (the protocol's convention);
/// 0 for an index ≥ 4.
pub fn pma_bit(side: Side, pma: usize) -> u8 {
    if pma >= MAX_PMAS_PER_SIDE {
        return 0;
    }
    1u8 << slot(side, pma)
}

fn slot(side: Side, pma: usize) -> usize {
    side.index() * MAX_PMAS_PER_SIDE + pma
}

/// What the controller applies to the plant for one interval.
///
/// Masks use bit i = PMA i of side A, bit 4 + i = PMA i of side B.
/// An open valve connects its PMA to the supply; a closed one exhausts it.
/// A recruited PMA's tendon is engaged on the pulley; a non-recruited PMA
/// is slack: it gives no force and its chamber keeps its rest volume, but its
/// pressure still follows its valve (opening the valve of a non-recruited
/// PMA just inflates it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ValveInputs {
    /// Valve command, bit set = open (to the supply).
    pub open_mask: u8,
    /// Recruited PMAs, bit set = engaged.
    pub recruited_mask: u8,
}

impl ValveInputs {
    /// Inputs from the two masks.
    pub fn new(open_mask: u8, recruited_mask: u8) -> Self {
        Self {
            open_mask,
            recruited_mask,
        }
    }

    /// The first `n_a` PMAs of side A and the first `n_b` of side B
    /// recruited, every valve closed.
    pub fn recruit_first(n_a: usize, n_b: usize) -> Self {
        let side_mask = |n: usize| ((1u16 << n.min(MAX_PMAS_PER_SIDE)) - 1) as u8;
        Self {
            open_mask: 0,
            recruited_mask: side_mask(n_a) | (side_mask(n_b) << MAX_PMAS_PER_SIDE),
        }
    }

    /// The same inputs with the valve of one PMA opened or closed.
    pub fn with_valve(mut self, side: Side, pma: usize, open: bool) -> Self {
        let bit = pma_bit(side, pma);
        if open {
            self.open_mask |= bit;
        } else {
            self.open_mask &= !bit;
        }
        self
    }

    /// True if the valve of this PMA is commanded open.
    pub fn is_open(&self, side: Side, pma: usize) -> bool {
        self.open_mask & pma_bit(side, pma) != 0
    }

    /// True if this PMA is recruited.
    pub fn is_recruited(&self, side: Side, pma: usize) -> bool {
        self.recruited_mask & pma_bit(side, pma) != 0
    }
}

/// Everything observable of the plant at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantSnapshot {
    /// Plant time since the last reset, s.
    pub time_s: f64,
    /// Ankle angle θ, rad (positive = counter-clockwise = contracts side A).
    pub angle_rad: f64,
    /// Angular velocity θ̇, rad/s.
    pub angular_velocity_rad_s: f64,
    /// Contraction of side A and B, mm (eq 17).
    pub contraction_mm: [f64; 2],
    /// Gauge pressure of every PMA `[side][pma]`, MPa.
    pub pressure_mpa: [[f64; MAX_PMAS_PER_SIDE]; 2],
    /// Tendon force of side A and B (sum over recruited PMAs), N (eq 16).
    pub tendon_force_n: [f64; 2],
    /// Valves actually open (after dead time and faults), mask.
    pub valve_open_mask: u8,
    /// Recruited PMAs, mask.
    pub recruited_mask: u8,
    /// Air drawn from the supply since the last reset, g.
    pub supply_air_used_g: f64,
    /// Valve switchings (open↔closed) since the last reset.
    pub valve_switch_count: u64,
}

/// MPa per Pa (a multiplication instead of a division by [`PA_PER_MPA`]).
const MPA_PER_PA: f64 = 1.0e-6;

/// Quantities derived once from the parameters.
#[derive(Debug, Clone)]
struct Derived {
    chamber: ChamberVolume,
    mechanics: Mechanics,
    rest_inverse_volume_per_m3: f64,
    no_leak_mask: u8,
    valve: Orifice,
    leaks: [Orifice; PMA_SLOTS],
    supply_pa: f64,
    inertia_kg_m2: f64,
    hysteresis_half_n: f64,
    hysteresis_inverse_smoothing_s_per_mm: f64,
    dead_time_s: f64,
    /// 1 / τ_v of the valves' opening lag, 1/s (0: no lag).
    valve_lag_rate_per_s: f64,
    integration_step_s: f64,
    stuck_open_mask: u8,
    stuck_closed_mask: u8,
    mounted_mask: u8,
}

impl Derived {
    fn new(params: &PlantParams) -> Self {
        let chamber = ChamberVolume::new(&params.pma_geometry);
        let valve_lag_rate_per_s = if params.valve.time_constant_ms > 0.0 {
            1.0e3 / params.valve.time_constant_ms
        } else {
            0.0
        };
        let mut integration_step_s = params
            .physics_step_s
            .min(STABILITY_STEP_RATE / mechanical_rate_bound_per_s(params));
        if valve_lag_rate_per_s > 0.0 {
            // The lag is a linear mode of rate 1/τ_v: the same RK4 bound.
            integration_step_s = integration_step_s.min(STABILITY_STEP_RATE / valve_lag_rate_per_s);
        }
        let mut leaks = [Orifice::new(0.0, 0.0); PMA_SLOTS];
        let mut stuck_open_mask = 0u8;
        let mut stuck_closed_mask = 0u8;
        let mut mounted_mask = 0u8;
        for side in Side::BOTH {
            for pma in 0..MAX_PMAS_PER_SIDE {
                let (s, p) = (side.index(), pma);
                leaks[slot(side, pma)] = Orifice::new(
                    params.faults.leak_diameter_mm[s][p],
                    params.valve.discharge_coefficient,
                );
                match params.faults.valve_faults[s][p] {
                    ValveFault::None => {}
                    ValveFault::StuckOpen => stuck_open_mask |= pma_bit(side, pma),
                    ValveFault::StuckClosed => stuck_closed_mask |= pma_bit(side, pma),
                }
                if pma < params.pmas_per_side {
                    mounted_mask |= pma_bit(side, pma);
                }
            }
        }
        let no_leak_mask = (0..PMA_SLOTS)
            .filter(|&s| leaks[s].is_closed())
            .fold(0u8, |mask, s| mask | (1 << s));
        Self {
            rest_inverse_volume_per_m3: 1.0 / chamber.volume_m3(0.0),
            no_leak_mask,
            chamber,
            valve: Orifice::new(
                params.valve.port_diameter_mm,
                params.valve.discharge_coefficient,
            ),
            leaks,
            supply_pa: ATMOSPHERIC_PRESSURE_PA + params.supply_mpa * PA_PER_MPA,
            inertia_kg_m2: params.ankle.total_inertia_kg_m2(),
            mechanics: Mechanics::new(&params.ankle, params.ankle.total_inertia_kg_m2()),
            hysteresis_half_n: params.pma_hysteresis_n / 2.0,
            hysteresis_inverse_smoothing_s_per_mm: 1.0
                / (params.ankle.coulomb_smoothing_rad_s * params.ankle.pulley_radius_m * 1.0e3),
            dead_time_s: params.valve.dead_time_ms * 1.0e-3,
            valve_lag_rate_per_s,
            integration_step_s,
            stuck_open_mask: stuck_open_mask & mounted_mask,
            stuck_closed_mask: stuck_closed_mask & mounted_mask,
            mounted_mask,
        }
    }
}

/// A valve command waiting out the valves' dead time.
#[derive(Debug, Clone, Copy)]
struct PendingCommand {
    effective_time_s: f64,
    open_mask: u8,
}

/// One PMA's part of the state derivative, with the inputs it depends on
/// besides what its side shares.
#[derive(Debug, Clone, Copy, Default)]
struct PmaRate {
    pressure_pa: f64,
    recruited: bool,
    open: bool,
    /// Effective valve opening (0 or 1 without a lag).
    opening: f64,
    /// Filling flow drawn from the supply, kg/s (≥ 0).
    supply_draw_kg_per_s: f64,
    /// ṗ of eq 20, Pa/s.
    pressure_rate_pa_per_s: f64,
    /// Eq 13 force (0 when not recruited), N.
    force_n: f64,
}

/// Eq 13 at one contraction, for the recruited PMAs of one side.
#[derive(Debug, Clone, Copy, Default)]
struct SideForceModel {
    /// a(ε), N/MPa.
    pressure_gain_n_per_mpa: f64,
    /// b(ε), N.
    elastic_force_n: f64,
    /// h/2 · tanh(ε̇ / smoothing), N (0 without hysteresis).
    hysteresis_offset_n: f64,
}

impl SideForceModel {
    /// F = max(0, a(ε) p + b(ε)) at absolute pressure `pressure_pa`, then
    /// (if non-zero) the hysteresis offset, again never below 0, N.
    #[inline]
    fn force_n(&self, pressure_pa: f64) -> f64 {
        let gauge_mpa = (pressure_pa - ATMOSPHERIC_PRESSURE_PA) * MPA_PER_PA;
        let static_n = (self.pressure_gain_n_per_mpa * gauge_mpa + self.elastic_force_n).max(0.0);
        if self.hysteresis_offset_n == 0.0 || static_n == 0.0 {
            return static_n;
        }
        (static_n - self.hysteresis_offset_n).max(0.0)
    }
}

/// The ankle plant: state, parameters and the RK4 integrator.
///
/// State: θ, θ̇, the absolute pressure of each of the 8 PMA slots, and the
/// mass drawn from the supply. Call [`Plant::advance`] once per control
/// period with the valve inputs held over that period; it sub-steps with
/// RK4 at `physics_step_s`.
#[derive(Debug, Clone)]
pub struct Plant {
    params: PlantParams,
    derived: Derived,
    state: StateVec,
    time_s: f64,
    commanded_open_mask: u8,
    pending: VecDeque<PendingCommand>,
    latched_open_mask: u8,
    valve_open_mask: u8,
    recruited_mask: u8,
    valve_switch_count: u64,
}

impl Plant {
    /// A plant at rest at θ = 0, every PMA at atmospheric pressure, every
    /// valve closed and nothing recruited.
    pub fn new(params: PlantParams) -> Result<Self, ParamsError> {
        params.validate()?;
        let derived = Derived::new(&params);
        let mut plant = Self {
            params,
            derived,
            state: [0.0; STATE_LEN],
            time_s: 0.0,
            commanded_open_mask: 0,
            pending: VecDeque::new(),
            latched_open_mask: 0,
            valve_open_mask: 0,
            recruited_mask: 0,
            valve_switch_count: 0,
        };
        plant.reset(0.0);
        Ok(plant)
    }

    /// Back to rest at `angle_rad`: θ̇ = 0, every PMA vented to the
    /// atmosphere, valves closed (faults still apply), nothing recruited,
    /// time, air and switch counters zeroed.
    pub fn reset(&mut self, angle_rad: f64) {
        self.state = [0.0; STATE_LEN];
        self.state[ANGLE] = angle_rad;
        for p in &mut self.state[PRESSURE0..PRESSURE0 + PMA_SLOTS] {
            *p = ATMOSPHERIC_PRESSURE_PA;
        }
        self.time_s = 0.0;
        self.commanded_open_mask = 0;
        self.pending.clear();
        self.latched_open_mask = 0;
        self.recruited_mask = 0;
        self.valve_open_mask = self.physical_valves(0);
        self.valve_switch_count = 0;
        for s in 0..PMA_SLOTS {
            self.state[OPENING0 + s] = f64::from((self.valve_open_mask >> s) & 1);
        }
    }

    /// Replaces the parameters (load, disturbance, faults, …) and keeps the
    /// state; PMAs no longer mounted are vented.
    pub fn set_params(&mut self, params: PlantParams) -> Result<(), ParamsError> {
        params.validate()?;
        self.derived = Derived::new(&params);
        self.params = params;
        let mounted = self.derived.mounted_mask;
        for s in 0..PMA_SLOTS {
            if mounted & (1 << s) == 0 {
                self.state[PRESSURE0 + s] = ATMOSPHERIC_PRESSURE_PA;
            }
        }
        self.recruited_mask &= mounted;
        self.commanded_open_mask &= mounted;
        self.latched_open_mask &= mounted;
        self.update_valves(self.latched_open_mask);
        Ok(())
    }

    /// The parameters in force.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// Sets the ankle's angle and angular velocity (tests, scenario set-up).
    pub fn set_motion(&mut self, angle_rad: f64, angular_velocity_rad_s: f64) {
        self.state[ANGLE] = angle_rad;
        self.state[VELOCITY] = angular_velocity_rad_s;
    }

    /// Advances the plant by `dt_s` seconds with `inputs` held constant:
    /// ⌈dt / h⌉ equal RK4 steps with h = [`Self::integration_step_s`]
    /// (normally `physics_step_s`: a 1 ms control period is 1 step at the
    /// profiles' 1 ms, 10 at 0.1 ms). Valve commands take effect after the
    /// valves' dead time, exactly: the period is split at a switching
    /// instant that falls inside it. Stuck valves ignore commands. A
    /// non-positive or non-finite `dt_s` does nothing.
    pub fn advance(&mut self, dt_s: f64, inputs: &ValveInputs) {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        let mounted = self.derived.mounted_mask;
        self.recruited_mask = inputs.recruited_mask & mounted;
        let open = inputs.open_mask & mounted;
        if open != self.commanded_open_mask {
            self.commanded_open_mask = open;
            self.pending.push_back(PendingCommand {
                effective_time_s: self.time_s + self.derived.dead_time_s,
                open_mask: open,
            });
        }
        let end_s = self.time_s + dt_s;
        let step_s = self.derived.integration_step_s;
        let tolerance_s = EVENT_TOLERANCE_STEPS * step_s;
        // Commands are latched at the start of a segment (a switching due
        // exactly at the end of the period shows from the next period on).
        loop {
            self.apply_due_commands(tolerance_s);
            let segment_end_s = match self.pending.front() {
                Some(cmd) if cmd.effective_time_s < end_s - tolerance_s => cmd.effective_time_s,
                _ => end_s,
            };
            self.integrate(segment_end_s - self.time_s, step_s);
            if end_s - self.time_s <= tolerance_s {
                break;
            }
        }
    }

    /// ⌈`duration_s` / `max_step_s`⌉ equal RK4 steps with the valves as they
    /// are; a slack, exhausted PMA that reaches the atmosphere is settled
    /// there after each step.
    fn integrate(&mut self, duration_s: f64, max_step_s: f64) {
        let steps = (duration_s / max_step_s - 1.0e-9).ceil().max(1.0) as u64;
        let step_s = duration_s / steps as f64;
        for _ in 0..steps {
            self.rk4_step(step_s);
            self.time_s += step_s;
            if self.derived.valve_lag_rate_per_s > 0.0 {
                self.settle_valve_openings();
            }
            self.settle_vented_slack_pmas();
        }
    }

    /// The RK4 step the plant takes, s: `physics_step_s`, or less where the
    /// mechanics would be too stiff for it (see [`mechanical_rate_bound_per_s`]:
    /// h · |λ|max ≤ 1, well inside RK4's stability limit of 2.78). With the
    /// bench profiles' 3 kg load the bound is ≈ 4 ms, above every allowed
    /// `physics_step_s`; a light load with stiff end stops or friction
    /// lowers it. A control period is split at every valve switching
    /// instant (dead time), so switchings are exact at any step.
    pub fn integration_step_s(&self) -> f64 {
        self.derived.integration_step_s
    }

    /// Latches every pending command effective by now (within `tolerance_s`).
    fn apply_due_commands(&mut self, tolerance_s: f64) {
        let horizon_s = self.time_s + tolerance_s;
        let mut latched = self.latched_open_mask;
        while let Some(cmd) = self.pending.front().copied() {
            if cmd.effective_time_s > horizon_s {
                break;
            }
            latched = cmd.open_mask;
            self.pending.pop_front();
        }
        self.latched_open_mask = latched;
        self.update_valves(latched);
    }

    fn physical_valves(&self, latched: u8) -> u8 {
        ((latched & !self.derived.stuck_closed_mask) | self.derived.stuck_open_mask)
            & self.derived.mounted_mask
    }

    fn update_valves(&mut self, latched: u8) {
        let physical = self.physical_valves(latched);
        self.valve_switch_count += u64::from((physical ^ self.valve_open_mask).count_ones());
        self.valve_open_mask = physical;
        if self.derived.valve_lag_rate_per_s == 0.0 {
            // Without a lag the opening is the valve's position.
            for slot in 0..PMA_SLOTS {
                self.state[OPENING0 + slot] = f64::from((physical >> slot) & 1);
            }
        }
    }

    fn rk4_step(&mut self, h: f64) {
        let x = self.state;
        let active = self.active_pma_mask();
        let k1 = self.derivative(&x, active);
        let k2 = self.derivative(&axpy(&x, 0.5 * h, &k1), active);
        let k3 = self.derivative(&axpy(&x, 0.5 * h, &k2), active);
        let k4 = self.derivative(&axpy(&x, h, &k3), active);
        let sixth_h = h / 6.0;
        for i in 0..STATE_LEN {
            self.state[i] = x[i] + sixth_h * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }

    /// PMAs whose pressure can change during the next step. A slack PMA
    /// with its valve closed, no leak and exactly atmospheric pressure has
    /// ṗ = 0 exactly (no flow, no volume change), and so in every RK4 stage:
    /// leaving it out changes nothing but the cost.
    fn active_pma_mask(&self) -> u8 {
        let d = &self.derived;
        let mut resting = 0u8;
        let mut idle =
            d.mounted_mask & !self.recruited_mask & !self.valve_open_mask & d.no_leak_mask;
        if d.valve_lag_rate_per_s > 0.0 {
            idle &= !self.opening_mask();
        }
        for s in 0..PMA_SLOTS {
            if idle & (1 << s) != 0 && self.state[PRESSURE0 + s] == ATMOSPHERIC_PRESSURE_PA {
                resting |= 1 << s;
            }
        }
        d.mounted_mask & !resting
    }

    /// A lagging valve within [`OPENING_SNAP_TOLERANCE`] of its switched
    /// position is set there (so a closed valve's PMA can rest exactly).
    fn settle_valve_openings(&mut self) {
        for s in 0..PMA_SLOTS {
            let target = f64::from((self.valve_open_mask >> s) & 1);
            let x = &mut self.state[OPENING0 + s];
            if (*x - target).abs() < OPENING_SNAP_TOLERANCE {
                *x = target;
            }
        }
    }

    /// Valves whose effective opening is not exactly 0 (mask).
    fn opening_mask(&self) -> u8 {
        (0..PMA_SLOTS)
            .filter(|&s| self.state[OPENING0 + s] != 0.0)
            .fold(0u8, |mask, s| mask | (1 << s))
    }

    /// A slack PMA with its valve closed and no leak vents to exactly the
    /// atmosphere once within [`VENTED_SNAP_TOLERANCE_PA`].
    fn settle_vented_slack_pmas(&mut self) {
        let mut idle = self.derived.mounted_mask
            & !self.recruited_mask
            & !self.valve_open_mask
            & self.derived.no_leak_mask;
        if self.derived.valve_lag_rate_per_s > 0.0 {
            idle &= !self.opening_mask();
        }
        for s in 0..PMA_SLOTS {
            let p = &mut self.state[PRESSURE0 + s];
            if idle & (1 << s) != 0
                && (*p - ATMOSPHERIC_PRESSURE_PA).abs() < VENTED_SNAP_TOLERANCE_PA
            {
                *p = ATMOSPHERIC_PRESSURE_PA;
            }
        }
    }

    /// Time derivative of the state: eq 9–12 for θ, eq 20–23 for each PMA,
    /// the filling flow for the supply mass.
    ///
    /// Per side, what all its PMAs share is computed once: the contraction
    /// and its rate (eq 17), the engaged chamber's volume, 1/V and V̇
    /// (eq 21), a(ε) and b(ε) of eq 13 and the hysteresis offset.
    fn derivative(&self, x: &StateVec, active_mask: u8) -> StateVec {
        let ankle = &self.params.ankle;
        let d = &self.derived;
        let (angle, velocity) = (x[ANGLE], x[VELOCITY]);
        let mut dx = [0.0; STATE_LEN];
        dx[ANGLE] = velocity;
        let mut side_force_n = [0.0; 2];
        let side_mask = (1u8 << MAX_PMAS_PER_SIDE) - 1;
        for side in Side::BOTH {
            let shift = side.index() * MAX_PMAS_PER_SIDE;
            let side_active = (active_mask >> shift) & side_mask;
            if side_active == 0 {
                continue;
            }
            let side_recruited = (self.recruited_mask >> shift) & side_active;
            let eps_mm = contraction_mm(ankle, side, angle);
            let eps_rate = contraction_rate_mm_per_s(ankle, side, velocity);
            let (engaged_inverse_volume, engaged_rate_m3_s, force) = if side_recruited != 0 {
                let (volume_m3, rate_m3_s) = d.chamber.volume_and_rate(eps_mm, eps_rate);
                (
                    1.0 / volume_m3,
                    rate_m3_s,
                    self.side_force_model(eps_mm, eps_rate),
                )
            } else {
                (0.0, 0.0, SideForceModel::default())
            };
            let mut force_n = 0.0;
            // Leak-free PMAs of this side already evaluated: a twin (same
            // pressure, valve and recruitment — PMAs recruited together and
            // driven by one command stay bit-identical) reuses the result.
            let mut evaluated = [PmaRate::default(); MAX_PMAS_PER_SIDE];
            let mut n_evaluated = 0;
            for pma in 0..self.params.pmas_per_side {
                if side_active & (1 << pma) == 0 {
                    continue;
                }
                let s = shift + pma;
                let bit = 1u8 << s;
                let p_pa = x[PRESSURE0 + s];
                let recruited = side_recruited & (1 << pma) != 0;
                let open = self.valve_open_mask & bit != 0;
                let lag = d.valve_lag_rate_per_s > 0.0;
                let opening = if lag {
                    x[OPENING0 + s]
                } else {
                    f64::from(u8::from(open))
                };
                if lag {
                    dx[OPENING0 + s] =
                        (f64::from(u8::from(open)) - opening) * d.valve_lag_rate_per_s;
                }
                let leak_free = d.no_leak_mask & bit != 0;
                let twin = if leak_free {
                    evaluated[..n_evaluated]
                        .iter()
                        .find(|e| {
                            e.pressure_pa == p_pa
                                && e.recruited == recruited
                                && e.open == open
                                && e.opening == opening
                        })
                        .copied()
                } else {
                    None
                };
                let rate = match twin {
                    Some(rate) => rate,
                    None => {
                        let (inverse_volume, volume_rate) = if recruited {
                            (engaged_inverse_volume, engaged_rate_m3_s)
                        } else {
                            (d.rest_inverse_volume_per_m3, 0.0)
                        };
                        let (valve_inflow, supply_draw) = if lag {
                            // A valve between its positions: x of the
                            // filling port, 1 − x of the venting one.
                            let fill = d.valve.net_inflow_kg_per_s(d.supply_pa, p_pa);
                            let vent = d.valve.net_inflow_kg_per_s(ATMOSPHERIC_PRESSURE_PA, p_pa);
                            (
                                opening * fill + (1.0 - opening) * vent,
                                opening * fill.max(0.0),
                            )
                        } else {
                            let reservoir_pa = if open {
                                d.supply_pa
                            } else {
                                ATMOSPHERIC_PRESSURE_PA
                            };
                            let inflow = d.valve.net_inflow_kg_per_s(reservoir_pa, p_pa);
                            (inflow, if open && inflow > 0.0 { inflow } else { 0.0 })
                        };
                        let leak_inflow = if leak_free {
                            0.0
                        } else {
                            d.leaks[s].net_inflow_kg_per_s(ATMOSPHERIC_PRESSURE_PA, p_pa)
                        };
                        let rate = PmaRate {
                            pressure_pa: p_pa,
                            recruited,
                            open,
                            opening,
                            supply_draw_kg_per_s: supply_draw,
                            pressure_rate_pa_per_s: pressure_rate_from_inverse_volume(
                                p_pa,
                                inverse_volume,
                                volume_rate,
                                valve_inflow + leak_inflow,
                            ),
                            force_n: if recruited { force.force_n(p_pa) } else { 0.0 },
                        };
                        if leak_free {
                            evaluated[n_evaluated] = rate;
                            n_evaluated += 1;
                        }
                        rate
                    }
                };
                dx[PRESSURE0 + s] = rate.pressure_rate_pa_per_s;
                if rate.supply_draw_kg_per_s > 0.0 {
                    dx[SUPPLY_MASS] += rate.supply_draw_kg_per_s;
                }
                if recruited {
                    force_n += rate.force_n;
                }
            }
            side_force_n[side.index()] = force_n;
        }
        let torque = pma_torque_nm(ankle, side_force_n[0], side_force_n[1]);
        dx[VELOCITY] = d
            .mechanics
            .angular_acceleration_rad_s2(torque, angle, velocity);
        dx
    }

    /// What eq 13 and the hysteresis share among the recruited PMAs of one
    /// side at contraction `contraction_mm` moving at `contraction_rate_mm_per_s`.
    fn side_force_model(
        &self,
        contraction_mm: f64,
        contraction_rate_mm_per_s: f64,
    ) -> SideForceModel {
        let coefficients = &self.params.pma_force;
        let half = self.derived.hysteresis_half_n;
        let hysteresis_offset_n = if half == 0.0 {
            0.0
        } else {
            half * (contraction_rate_mm_per_s * self.derived.hysteresis_inverse_smoothing_s_per_mm)
                .tanh()
        };
        // s · (a p + b) as (s a) p + s b: with s = 1 bit for bit eq 13.
        let scale = self.params.pma_force_scale;
        SideForceModel {
            pressure_gain_n_per_mpa: scale * coefficients.pressure_gain_n_per_mpa(contraction_mm),
            elastic_force_n: scale * coefficients.elastic_force_n(contraction_mm),
            hysteresis_offset_n,
        }
    }

    /// Plant time since the last reset, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Ankle angle θ, rad.
    pub fn angle_rad(&self) -> f64 {
        self.state[ANGLE]
    }

    /// Angular velocity θ̇, rad/s.
    pub fn angular_velocity_rad_s(&self) -> f64 {
        self.state[VELOCITY]
    }

    /// Contraction of one side's PMAs, mm (eq 17).
    pub fn contraction_mm(&self, side: Side) -> f64 {
        contraction_mm(&self.params.ankle, side, self.angle_rad())
    }

    /// Gauge pressure of one PMA, MPa (0 for a PMA that is not mounted).
    pub fn pma_pressure_mpa(&self, side: Side, pma: usize) -> f64 {
        if pma >= self.params.pmas_per_side {
            return 0.0;
        }
        (self.state[PRESSURE0 + slot(side, pma)] - ATMOSPHERIC_PRESSURE_PA) / PA_PER_MPA
    }

    /// Mean gauge pressure of one side's recruited PMAs, MPa (0 when none is
    /// recruited): what the side's pressure sensor reports.
    pub fn side_pressure_mpa(&self, side: Side) -> f64 {
        let (sum, count) = (0..self.params.pmas_per_side)
            .filter(|&pma| self.recruited_mask & pma_bit(side, pma) != 0)
            .fold((0.0, 0u32), |(sum, n), pma| {
                (sum + self.pma_pressure_mpa(side, pma), n + 1)
            });
        if count == 0 {
            0.0
        } else {
            sum / f64::from(count)
        }
    }

    /// Tendon force of one side, N: the sum of eq 13 over its recruited
    /// PMAs (eq 16).
    pub fn tendon_force_n(&self, side: Side) -> f64 {
        let eps_mm = self.contraction_mm(side);
        let eps_rate =
            contraction_rate_mm_per_s(&self.params.ankle, side, self.angular_velocity_rad_s());
        let force = self.side_force_model(eps_mm, eps_rate);
        (0..self.params.pmas_per_side)
            .filter(|&pma| self.recruited_mask & pma_bit(side, pma) != 0)
            .map(|pma| force.force_n(self.state[PRESSURE0 + slot(side, pma)]))
            .sum()
    }

    /// F_A − F_B, N: what the force transducer measures.
    pub fn net_tendon_force_n(&self) -> f64 {
        self.tendon_force_n(Side::A) - self.tendon_force_n(Side::B)
    }

    /// Torque of the PMAs on the shaft, N m (eq 18).
    pub fn pma_torque_nm(&self) -> f64 {
        pma_torque_nm(
            &self.params.ankle,
            self.tendon_force_n(Side::A),
            self.tendon_force_n(Side::B),
        )
    }

    /// Total inertia J about the shaft, kg m² (eq 10–11).
    pub fn inertia_kg_m2(&self) -> f64 {
        self.derived.inertia_kg_m2
    }

    /// Mechanical energy, J: ½ J θ̇² + ((m1 + 2 m2)/2) g d1 (1 − cos θ), the
    /// potential of T_m (eq 10) with its zero at the bottom θ = 0.
    pub fn mechanical_energy_j(&self) -> f64 {
        let amplitude_nm = self.params.ankle.gravity_torque_amplitude_nm();
        0.5 * self.derived.inertia_kg_m2 * self.angular_velocity_rad_s().powi(2)
            + amplitude_nm * (1.0 - self.angle_rad().cos())
    }

    /// Valves actually open now (after dead time and faults), mask.
    pub fn valve_open_mask(&self) -> u8 {
        self.valve_open_mask
    }

    /// Recruited PMAs, mask.
    pub fn recruited_mask(&self) -> u8 {
        self.recruited_mask
    }

    /// Air drawn from the supply since the last reset, g (the integral of
    /// the filling flow q_m of eq 22).
    pub fn supply_air_used_g(&self) -> f64 {
        self.state[SUPPLY_MASS] * 1.0e3
    }

    /// Valve switchings (each valve open↔closed counts one) since the last reset.
    pub fn valve_switch_count(&self) -> u64 {
        self.valve_switch_count
    }

    /// Everything observable, at once.
    pub fn snapshot(&self) -> PlantSnapshot {
        let mut pressure_mpa = [[0.0; MAX_PMAS_PER_SIDE]; 2];
        for side in Side::BOTH {
            for (pma, p) in pressure_mpa[side.index()].iter_mut().enumerate() {
                *p = self.pma_pressure_mpa(side, pma);
            }
        }
        PlantSnapshot {
            time_s: self.time_s,
            angle_rad: self.angle_rad(),
            angular_velocity_rad_s: self.angular_velocity_rad_s(),
            contraction_mm: [self.contraction_mm(Side::A), self.contraction_mm(Side::B)],
            pressure_mpa,
            tendon_force_n: [self.tendon_force_n(Side::A), self.tendon_force_n(Side::B)],
            valve_open_mask: self.valve_open_mask,
            recruited_mask: self.recruited_mask,
            supply_air_used_g: self.supply_air_used_g(),
            valve_switch_count: self.valve_switch_count,
        }
    }
}

/// x + a·y, element-wise.
fn axpy(x: &StateVec, a: f64, y: &StateVec) -> StateVec {
    let mut out = *x;
    for (o, yi) in out.iter_mut().zip(y) {
        *o += a * yi;
    }
    out
}
