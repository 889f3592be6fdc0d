//! [`ModelLaw`]: model-based feed-forward with pressure feedback, look-ahead
//! recruitment and an online load estimate — the second control law of the
//! core ([`crate::ControllerKind::ModelBased`]).
//!
//! The paper's law (PID → duty, section 3.1) needs an angle error to make
//! any force: with the experiment gains, a steady lag of ≈ 2° while |θd|
//! grows. It also recruits by the error band, which over-recruits (4 + 2 PMAs
//! at N = 4, each at a low pressure, the most expensive way to hold a force,
//! see [`crate::pneumatics`]). This law computes the force the trajectory
//! needs from the model and asks the valves for it directly; feedback only
//! corrects what the model misses.
//!
//! # One control period (1 ms)
//! 1. **Load estimate** ([`LoadEstimator`]): Ĝ and Ĵ of eq 9–12 from the
//!    force transducer, so the law needs no load mass in advance (the
//!    configured one is only the prior).
//! 2. **Recruitment** (every PWM period, module section below).
//! 3. **Torque demand**, eq 9 solved for T with the estimated load, taken
//!    `pressure_lead_s` ahead (the time the valves need to build the
//!    pressure), plus a PID on the angle error in N·m:
//!
//!    T* = Ĝ sin θd(t+τ) + Ĵ θ̈d(t+τ) + c θ̇d(t+τ) + Kp e + Kd (θ̇d − θ̇) + Ki ∫ e dt.
//! 4. **Force per side** (eq 16–18): the net force F* = T* / r is pulled by
//!    the *active* side (A if F* ≥ 0), whose n_act PMAs must also overcome
//!    the n_pas PMAs of the other side, which are vented but resist with
//!    eq 13 at their stretch and measured pressure:
//!
//!    F_act = |F*| + n_pas · F(ε_pas, p_pas),  per PMA F_act / n_act.
//! 5. **Pressure from the inverse of eq 13**: p* = (F_act / n_act − b(ε_act))
//!    / a(ε_act), ε from eq 17 at the angle predicted τ ahead, clamped to
//!    [0, p_supply]; the passive side's target is 0 (vented: no air).
//! 6. **Duty from the valve model** (eq 20, 22–23) and the side's pressure
//!    sensor: duty = d_hold(p*) + K_p (p* − p_meas), where d_hold is the duty
//!    that holds p* ([`crate::pneumatics`]) and the proportional term moves
//!    the pressure there and rejects the chamber's volume change (the
//!    −k p V̇ / V term of eq 20).
//!
//! # Recruitment: by the coming force demand
//! At every PWM period start the law looks `recruit_horizon_s` (0.1 s: the
//! time a PMA takes to fill) ahead along the trajectory, at
//! `recruit_samples` plus one points (now, +50 ms, +100 ms), and for each side finds
//! the fewest PMAs that can give the largest demand in that window with a
//! margin, at `usable_supply_fraction` of the supply (headroom for the
//! feedback):
//!
//! n_s = min n ∈ [1, N] with n · F(ε_s(θd), p_use) ≥ (1 + margin) · D_s,
//! D_s = max over the window of (dir_s · T_ff / r)⁺ + F(ε_other(θd), 0)
//!
//! (one vented antagonist's resistance). Fewest PMAs at the highest
//! pressure is also the least air (holding cost per newton falls with p,
//! [`crate::pneumatics`]). A count rises as soon as the window needs it (the
//! new PMA fills before the demand arrives) and falls by one per PWM period
//! once the window no longer needs it. Each side keeps at least one PMA
//! engaged (as the paper's antagonist rule max(1, ⌈n/2⌉)), so either side
//! can take over at once. S-PMA and D-PMA keep their fixed 1 + 1 and 2 + 2.
//!
//! # Gains and units
//! The law does not use the configuration's PID gains (those are % duty per
//! degree for the paper's law); its own are in [`ModelTuning`], with units
//! in the names. It uses the configuration's PMA model (eq 13), geometry
//! (eq 17), supply, and load model (as the estimator's prior and for c).
//!
//! # Cost (Cortex-M3, soft float; instructions measured under QEMU)
//! Per part (`firmware/pil/src/bin/ankle-pil-profile.rs`, docs/firmware.md
//! "Where the instructions go"): the look-ahead reference θd(t+τ) 720 (the
//! sine in fixed point, [`crate::trig`]), the load estimate 1 525, T_ff 505,
//! the allocation 2 195, holding duty and feedback ≈ 900: ≈ 6 400 for the
//! law in a control period. The recruitment look-ahead is spread over the
//! last [`STAGES_PER_POINT`] × (samples + 1) periods before each decision
//! (one stage a period: reference ≈ 900, torque ≈ 500, stretch ≈ 700,
//! count ≈ 500), so no period carries it whole. `Controller::step` with this
//! law, 12 s of 20 sin t in open loop: 9 745 / 11 055 / 11 205 (median /
//! p99 / max) in control periods, 9 255 / 10 115 / 11 630 in recruitment
//! periods (before: 21 295 / 24 615 / 24 745 and 47 420 / 55 740 / 55 820);
//! through the daemon on the PIL bench see docs/firmware.md. The
//! holding-duty table (33 × 4 `powf`) and the drive's constants are built
//! at configuration, outside the control loop. RAM: [`ModelLaw`] is
//! ≈ 600 bytes (the 33-entry table 132 of them, the drive's constants and
//! the estimator's starting copy most of the rest).

use crate::board::{MAX_PMAS_PER_SIDE, Side};
use crate::config::{ActuatorModel, ControlConfig, ModelTuning};
use crate::law::interface::{ControlLaw, LawInput, LawOutput};
use crate::load_estimator::LoadEstimator;
use crate::pma::{LoadTorque, PmaForce};
use crate::pneumatics::HoldingDutyTable;
use crate::recruitment::fixed_count;
use crate::trajectory::Reference;

/// Pressure targets of both sides for one period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocation {
    /// Target pressure of side A and B, MPa gauge (0 = vent).
    pub pressure_mpa: [f32; 2],
    /// The active side (the one pulling).
    pub active: Side,
    /// Whether the active side's target exceeded the supply (clamped).
    pub saturated: bool,
}

/// The drive's constants (eq 13, 17, 18) as the law evaluates them every
/// period, computed once per configuration: reciprocals instead of
/// divisions, and eq 13's polynomials re-expanded around the pretension
/// ε0 in u = r θ, so that both sides' a(ε) and b(ε) (ε = ε0 ± u, eq 17)
/// come from one even and one odd part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    act: ActuatorModel,
    tuning: ModelTuning,
    /// 1 / r, 1/m.
    inv_radius_per_m: f32,
    /// r · 1000 · π / 180: u = r θ in mm per degree of θ.
    mm_per_deg: f32,
    /// a(ε0 + u) = α0 + α1 u + α2 u².
    alpha: [f32; 3],
    /// b(ε0 + u) = β0 + β1 u + … + β4 u⁴.
    beta: [f32; 5],
    /// 1 / n for n = 0..=N (index 0 unused: at least one PMA pulls).
    inv_count: [f32; MAX_PMAS_PER_SIDE as usize + 1],
    /// Pressure recruitment plans with, MPa.
    usable_mpa: f32,
    /// 1 + the recruitment margin.
    margin_factor: f32,
}

/// 1 / n (exact constants: the same bits as a division at run time).
const INV_COUNT: [f32; MAX_PMAS_PER_SIDE as usize + 1] =
    [1.0, 1.0, 1.0 / 2.0, 1.0 / 3.0, 1.0 / 4.0];

/// a(ε) and b(ε) of eq 13 for both sides at one angle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Stretch {
    a_n_per_mpa: [f32; 2],
    b_n: [f32; 2],
}

impl Drive {
    /// The constants for `act` with the recruitment's `tuning`.
    pub fn new(act: &ActuatorModel, tuning: &ModelTuning) -> Self {
        // Taylor coefficients at ε0, in f64 (once per configuration).
        let e0 = f64::from(act.pretension_mm);
        let [a0, a1, a2] = act.a.map(f64::from);
        let [b0, b1, b2, b3, b4] = act.b.map(f64::from);
        // a(ε) = a2 + a1 ε + a0 ε²; b(ε) = b4 + b3 ε + b2 ε² + b1 ε³ + b0 ε⁴.
        let alpha = [a2 + e0 * (a1 + e0 * a0), a1 + 2.0 * a0 * e0, a0];
        let beta = [
            b4 + e0 * (b3 + e0 * (b2 + e0 * (b1 + e0 * b0))),
            b3 + e0 * (2.0 * b2 + e0 * (3.0 * b1 + e0 * 4.0 * b0)),
            b2 + e0 * (3.0 * b1 + e0 * 6.0 * b0),
            b1 + e0 * 4.0 * b0,
            b0,
        ];
        Self {
            act: *act,
            tuning: *tuning,
            inv_radius_per_m: 1.0 / act.pulley_radius_m,
            mm_per_deg: act.pulley_radius_m * 1000.0 * core::f32::consts::PI / 180.0,
            alpha: alpha.map(|c| c as f32),
            beta: beta.map(|c| c as f32),
            inv_count: INV_COUNT,
            usable_mpa: tuning.usable_supply_fraction * act.supply_mpa,
            margin_factor: 1.0 + tuning.recruit_margin,
        }
    }

    /// Whether these are the constants of `act` and `tuning`.
    fn is_for(&self, act: &ActuatorModel, tuning: &ModelTuning) -> bool {
        self.act == *act && self.tuning == *tuning
    }

    /// a(ε) and b(ε) of both sides at θ (eq 13, 17: ε_A = ε0 + u, ε_B = ε0 − u).
    fn stretch(&self, angle_deg: f32) -> Stretch {
        let u = self.mm_per_deg * angle_deg;
        let u2 = u * u;
        let [a0, a1, a2] = self.alpha;
        let [b0, b1, b2, b3, b4] = self.beta;
        let a_even = a0 + a2 * u2;
        let a_odd = a1 * u;
        let b_even = b0 + u2 * (b2 + u2 * b4);
        let b_odd = u * (b1 + u2 * b3);
        Stretch {
            a_n_per_mpa: [a_even + a_odd, a_even - a_odd],
            b_n: [b_even + b_odd, b_even - b_odd],
        }
    }

    /// Steps 4–5 of the module docs: the net torque `torque_nm` at angle θ
    /// (deg) with `counts` PMAs per side and the sides' measured pressures →
    /// the target pressure of each side.
    pub fn allocate(
        &self,
        torque_nm: f32,
        angle_deg: f32,
        counts: [u8; 2],
        measured_mpa: [f32; 2],
    ) -> Allocation {
        let supply_mpa = self.act.supply_mpa;
        let net_n = torque_nm * self.inv_radius_per_m;
        let active = if net_n >= 0.0 { Side::A } else { Side::B };
        let (a, p) = (index(active), index(active.other()));
        let stretch = self.stretch(angle_deg);
        let n_pas = f32::from(counts[p]);
        let n_act = usize::from(counts[a].clamp(1, MAX_PMAS_PER_SIDE));
        let p_pas = measured_mpa[p].max(0.0);
        let f_pas = stretch.a_n_per_mpa[p] * p_pas + stretch.b_n[p];
        let resistance_n = n_pas * if f_pas > 0.0 { f_pas } else { 0.0 };
        let per_pma_n = (net_n.abs() + resistance_n) * self.inv_count[n_act];
        let a_act = stretch.a_n_per_mpa[a];
        let wanted = if a_act <= 0.0 {
            f32::INFINITY
        } else {
            (per_pma_n - stretch.b_n[a]) / a_act
        };
        let mut pressure_mpa = [0.0; 2];
        pressure_mpa[a] = wanted.clamp(0.0, supply_mpa);
        Allocation {
            pressure_mpa,
            active,
            saturated: wanted > supply_mpa,
        }
    }

    /// The fewest PMAs (1..=`max_count`) of each side that give the
    /// feed-forward torque `torque_nm` against one vented antagonist, with
    /// the margin at the usable pressure (module docs, recruitment), at the
    /// stretch of one angle.
    fn needed_counts(&self, torque_nm: f32, stretch: &Stretch, max_count: u8) -> [u8; 2] {
        let mut need = [1u8; 2];
        for side in [Side::A, Side::B] {
            let pull_n = side.direction() * torque_nm * self.inv_radius_per_m;
            if pull_n <= 0.0 {
                continue;
            }
            let (s, o) = (index(side), index(side.other()));
            let b_other = stretch.b_n[o];
            let resistance_n = if b_other > 0.0 { b_other } else { 0.0 };
            let demand_n = self.margin_factor * (pull_n + resistance_n);
            let per_pma = stretch.a_n_per_mpa[s] * self.usable_mpa + stretch.b_n[s];
            let per_pma_n = if per_pma > 0.0 { per_pma } else { 0.0 };
            let mut n = 1u8;
            while n < max_count && f32::from(n) * per_pma_n < demand_n {
                n += 1;
            }
            need[s] = n;
        }
        need
    }
}

/// One look-ahead point of the next recruitment decision, computed over
/// four control periods ([`PlanStage`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct PlannedPoint {
    reference: Reference,
    torque_nm: f32,
    stretch: Stretch,
}

/// What the recruitment planner does in one control period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PlanStage {
    /// θd and its rates at the point.
    Reference,
    /// The feed-forward torque there, with the load estimated now.
    Torque,
    /// a(ε) and b(ε) of both sides there.
    Stretch,
    /// The count each side needs there (folded into the plan's maximum).
    Count,
}

/// Control periods one planned point takes (one per [`PlanStage`]).
const STAGES_PER_POINT: u32 = 4;

/// The next decision's look-ahead, spread over the last periods of the PWM
/// period before it (module docs, "Cost").
#[derive(Debug, Clone, Copy, PartialEq)]
struct RecruitPlan {
    point: PlannedPoint,
    /// Points fully counted so far.
    done: u8,
    /// The largest count each side needs over the counted points.
    need: [u8; 2],
}

impl RecruitPlan {
    const EMPTY: Self = Self {
        point: PlannedPoint {
            reference: Reference {
                angle_deg: 0.0,
                velocity_deg_s: 0.0,
                accel_deg_s2: 0.0,
            },
            torque_nm: 0.0,
            stretch: Stretch {
                a_n_per_mpa: [0.0; 2],
                b_n: [0.0; 2],
            },
        },
        done: 0,
        need: [1, 1],
    };
}

/// The model-based law (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelLaw {
    tuning: ModelTuning,
    holding: HoldingDutyTable,
    drive: Drive,
    /// The estimator as a run starts (kept: a run's reset copies it).
    initial_estimator: LoadEstimator,
    /// The load model and control period `initial_estimator` was made for.
    estimator_for: (crate::config::LoadModel, u32),
    estimator: LoadEstimator,
    integral_nm: f32,
    counts: [u8; 2],
    recruited_once: bool,
    last_torque_nm: f32,
    /// Control periods per PWM period (the PWM generator's count).
    periods_per_pwm: u32,
    /// The control period, s.
    dt_s: f32,
    /// Spacing of the recruitment window's points, s.
    window_step_s: f32,
    /// Control periods since the last PWM period start.
    phase: u32,
    plan: RecruitPlan,
}

fn index(side: Side) -> usize {
    match side {
        Side::A => 0,
        Side::B => 1,
    }
}

impl ModelLaw {
    /// A fresh law for `config` (its `model_tuning`).
    pub fn new(config: &ControlConfig) -> Self {
        Self::with_table(
            config,
            config.model_tuning,
            HoldingDutyTable::new(config.actuator.supply_mpa),
        )
    }

    fn with_table(config: &ControlConfig, tuning: ModelTuning, holding: HoldingDutyTable) -> Self {
        let estimator = LoadEstimator::new(
            config.load_model,
            tuning.estimator_memory_s,
            config.control_period_s(),
            tuning.estimator_prior_weight,
        );
        Self::with_constants(
            config,
            holding,
            Drive::new(&config.actuator, &tuning),
            estimator,
        )
    }

    /// A fresh law from constants already computed for `config`.
    fn with_constants(
        config: &ControlConfig,
        holding: HoldingDutyTable,
        drive: Drive,
        estimator: LoadEstimator,
    ) -> Self {
        let n = fixed_count(config.mode).unwrap_or(1);
        let periods_per_pwm = config
            .pwm_period_us
            .div_ceil(config.control_period_us.max(1))
            .max(1);
        Self {
            tuning: drive.tuning,
            holding,
            drive,
            initial_estimator: estimator,
            estimator_for: (config.load_model, config.control_period_us),
            estimator,
            integral_nm: 0.0,
            counts: [n, n],
            recruited_once: false,
            last_torque_nm: 0.0,
            periods_per_pwm,
            dt_s: config.control_period_s(),
            window_step_s: drive.tuning.recruit_horizon_s
                / f32::from(drive.tuning.recruit_samples.max(1)),
            phase: 0,
            plan: RecruitPlan::EMPTY,
        }
    }

    /// The tuning in use.
    pub fn tuning(&self) -> &ModelTuning {
        &self.tuning
    }

    /// The load estimate so far.
    pub fn estimator(&self) -> &LoadEstimator {
        &self.estimator
    }

    /// The last torque demand T*, N·m.
    pub fn last_torque_nm(&self) -> f32 {
        self.last_torque_nm
    }

    /// PMAs recruited on `side`.
    pub fn count(&self, side: Side) -> u8 {
        self.counts[index(side)]
    }

    /// θd and derivatives `ahead_s` after now: the trajectory's own (it may
    /// be looked ahead without changing it), or, during a controlled stop,
    /// the stop ramp extrapolated (it ends at 0°: not past it).
    fn reference_ahead(input: &LawInput<'_>, ahead_s: f32) -> Reference {
        if input.stopping {
            let r = input.reference;
            let ahead_deg = r.angle_deg + r.velocity_deg_s * ahead_s;
            if ahead_deg * r.angle_deg <= 0.0 {
                return Reference::hold(0.0);
            }
            return Reference {
                angle_deg: ahead_deg,
                ..r
            };
        }
        input.trajectory.reference(input.t_s + ahead_s)
    }

    /// Look-ahead points of one decision (the recruitment window's samples + 1).
    fn points(&self) -> u32 {
        u32::from(self.tuning.recruit_samples.max(1)) + 1
    }

    /// Offset of point `j` in the recruitment window, s.
    fn window_offset_s(&self, j: u32) -> f32 {
        self.window_step_s * j as f32
    }

    /// The phase (periods since the PWM period start) at which planning the
    /// next decision begins: one stage per period, in the PWM period's last
    /// periods. `None` when the PWM period is too short for that (the
    /// decision then samples the whole window itself, in one period).
    fn plan_start_phase(&self) -> Option<u32> {
        let stages = STAGES_PER_POINT * self.points();
        (self.periods_per_pwm > stages).then(|| self.periods_per_pwm - stages)
    }

    /// One stage of the plan for the next decision (if this period has one).
    fn plan_step(&mut self, input: &LawInput<'_>, max_count: u8) {
        let Some(start) = self.plan_start_phase() else {
            return;
        };
        if self.phase < start {
            return;
        }
        let k = self.phase - start;
        let (j, stage) = (
            k / STAGES_PER_POINT,
            match k % STAGES_PER_POINT {
                0 => PlanStage::Reference,
                1 => PlanStage::Torque,
                2 => PlanStage::Stretch,
                _ => PlanStage::Count,
            },
        );
        if j >= self.points() || u32::from(self.plan.done) != j {
            return;
        }
        let mut point = self.plan.point;
        match stage {
            PlanStage::Reference => {
                // The decision is `periods_per_pwm − phase` periods from now.
                let to_decision_s = (self.periods_per_pwm - self.phase) as f32 * self.dt_s;
                point.reference =
                    Self::reference_ahead(input, to_decision_s + self.window_offset_s(j));
            }
            PlanStage::Torque => {
                let r = point.reference;
                point.torque_nm = self.estimator.required_torque_nm(
                    r.angle_deg,
                    r.velocity_deg_s,
                    r.accel_deg_s2,
                );
            }
            PlanStage::Stretch => point.stretch = self.drive.stretch(point.reference.angle_deg),
            PlanStage::Count => {
                let need = self
                    .drive
                    .needed_counts(point.torque_nm, &point.stretch, max_count);
                for (plan, n) in self.plan.need.iter_mut().zip(need) {
                    *plan = (*plan).max(n);
                }
                self.plan.done += 1;
            }
        }
        self.plan.point = point;
    }

    /// The need of the whole window sampled now, in one period (when the
    /// plan is not complete: a PWM period too short to plan in, or a
    /// decision the planning periods did not precede).
    fn need_now(&self, input: &LawInput<'_>, max_count: u8) -> [u8; 2] {
        let mut need = [1u8; 2];
        for j in 0..self.points() {
            let reference = Self::reference_ahead(input, self.window_offset_s(j));
            let torque_nm = self.estimator.required_torque_nm(
                reference.angle_deg,
                reference.velocity_deg_s,
                reference.accel_deg_s2,
            );
            let stretch = self.drive.stretch(reference.angle_deg);
            let n = self.drive.needed_counts(torque_nm, &stretch, max_count);
            for (need, n) in need.iter_mut().zip(n) {
                *need = (*need).max(n);
            }
        }
        need
    }

    /// The recruitment decision at a PWM period start (module docs). The
    /// first PWM period of a run keeps the initial one PMA a side (a run
    /// starts from rest) while the next decision is planned.
    fn recruit(&mut self, input: &LawInput<'_>, max_count: u8) {
        if !self.recruited_once {
            self.recruited_once = true;
            self.plan = RecruitPlan::EMPTY;
            return;
        }
        let planned =
            self.plan_start_phase().is_some() && u32::from(self.plan.done) == self.points();
        let need = if planned {
            self.plan.need
        } else {
            self.need_now(input, max_count)
        };
        self.plan = RecruitPlan::EMPTY;
        for (count, need) in self.counts.iter_mut().zip(need) {
            *count = if need > *count {
                need
            } else if need < *count {
                *count - 1
            } else {
                *count
            };
        }
    }

    fn duty(&self, target_mpa: f32, measured_mpa: f32) -> f32 {
        if target_mpa <= 0.0 {
            return 0.0;
        }
        let feedback = self.tuning.pressure_gain_per_mpa * (target_mpa - measured_mpa);
        (self.holding.duty(target_mpa) + feedback).clamp(0.0, 1.0)
    }
}

/// Eq 9 solved for the drive torque with τ_d = 0 along a reference:
/// T_ff = T_m(θd) + J θ̈d + c θ̇d, N·m (`load` gives G, J and c).
pub fn feedforward_torque_nm(load: &crate::config::LoadModel, reference: &Reference) -> f32 {
    load.required_torque_nm(
        reference.angle_deg,
        reference.velocity_deg_s,
        reference.accel_deg_s2,
    )
}

/// Inverse of eq 13: the gauge pressure at which one PMA at contraction
/// `contraction_mm` pulls `force_n`, p = (F − b(ε)) / a(ε), MPa; not
/// clamped (negative: even vented it pulls more; `f32::INFINITY` when
/// a(ε) ≤ 0, past the contraction where pressure adds no force).
pub fn pressure_for_force_mpa(act: &ActuatorModel, contraction_mm: f32, force_n: f32) -> f32 {
    let a = act.a_n_per_mpa(contraction_mm);
    if a <= 0.0 {
        return f32::INFINITY;
    }
    (force_n - act.b_n(contraction_mm)) / a
}

/// [`Drive::allocate`] for `act` (builds the constants: for tests and tools).
pub fn allocate(
    act: &ActuatorModel,
    torque_nm: f32,
    angle_deg: f32,
    counts: [u8; 2],
    measured_mpa: [f32; 2],
) -> Allocation {
    Drive::new(act, &ModelTuning::DEFAULT).allocate(torque_nm, angle_deg, counts, measured_mpa)
}

/// The fewest PMAs (1..=`max_count`) of `side` that give the feed-forward
/// torque `torque_nm` at angle θ (deg) against one vented antagonist, with
/// the tuning's margin at its usable pressure (module docs, recruitment).
pub fn needed_count(
    act: &ActuatorModel,
    side: Side,
    torque_nm: f32,
    angle_deg: f32,
    tuning: &ModelTuning,
    max_count: u8,
) -> u8 {
    let drive = Drive::new(act, tuning);
    drive.needed_counts(torque_nm, &drive.stretch(angle_deg), max_count)[index(side)]
}

fn permille(duty: f32) -> u16 {
    let p = libm::roundf(duty * 1000.0);
    if p >= 1000.0 {
        1000
    } else if p > 0.0 {
        p as u16
    } else {
        0
    }
}

impl ControlLaw for ModelLaw {
    /// At the start of every run: the constants (holding-duty table, drive,
    /// estimator prior) are kept when the configuration they were made for
    /// is the one in force, so a run's first period only copies them.
    fn reset(&mut self, config: &ControlConfig) {
        let holding = if self.holding.supply_mpa() == config.actuator.supply_mpa {
            self.holding
        } else {
            HoldingDutyTable::new(config.actuator.supply_mpa)
        };
        let same_constants = self.drive.is_for(&config.actuator, &config.model_tuning)
            && self.estimator_for == (config.load_model, config.control_period_us);
        *self = if same_constants {
            Self::with_constants(config, holding, self.drive, self.initial_estimator)
        } else {
            Self::with_table(config, config.model_tuning, holding)
        };
    }

    fn update(&mut self, input: &LawInput<'_>) -> LawOutput {
        let cfg = input.config;
        let act = &cfg.actuator;
        self.estimator.update(
            input.angle_deg,
            input.velocity_deg_s,
            input.force_n,
            input.reference.accel_deg_s2,
            act.pulley_radius_m,
        );
        if input.pwm_period_start {
            self.phase = 0;
        }
        match fixed_count(cfg.mode) {
            Some(n) => {
                self.counts = [n, n];
                self.recruited_once = true;
            }
            None => {
                let max_count = cfg.pmas_per_side.clamp(1, MAX_PMAS_PER_SIDE);
                if input.pwm_period_start || !self.recruited_once {
                    self.recruit(input, max_count);
                } else {
                    self.plan_step(input, max_count);
                }
            }
        }
        self.phase = self.phase.saturating_add(1);
        let t = &self.tuning;
        let lead = Self::reference_ahead(input, t.pressure_lead_s);
        let error_deg = input.error_deg();
        let rate_error_deg_s = input.reference.velocity_deg_s - input.velocity_deg_s;
        let torque_nm = self.estimator.required_torque_nm(
            lead.angle_deg,
            lead.velocity_deg_s,
            lead.accel_deg_s2,
        ) + t.kp_nm_per_deg * error_deg
            + t.kd_nm_s_per_deg * rate_error_deg_s
            + self.integral_nm;
        self.last_torque_nm = torque_nm;
        let predicted_angle_deg = input.angle_deg + (lead.angle_deg - input.reference.angle_deg);
        let measured = [input.pressure_a_mpa, input.pressure_b_mpa];
        let alloc = self
            .drive
            .allocate(torque_nm, predicted_angle_deg, self.counts, measured);
        // Anti-windup: no integration that pushes a saturated side further.
        let pushes_saturated = alloc.saturated && error_deg * alloc.active.direction() > 0.0;
        if !pushes_saturated {
            self.integral_nm = (self.integral_nm + t.ki_nm_per_deg_s * error_deg * self.dt_s)
                .clamp(-t.integral_limit_nm, t.integral_limit_nm);
        }
        // Only the active side has a target; the other is vented (duty 0).
        let a = index(alloc.active);
        let mut duty_permille = [0u16; 2];
        duty_permille[a] = permille(self.duty(alloc.pressure_mpa[a], measured[a]));
        LawOutput {
            duty_a_permille: duty_permille[0],
            duty_b_permille: duty_permille[1],
            recruited_a: self.counts[0],
            recruited_b: self.counts[1],
            saturated: alloc.saturated,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{LoadModel, Mode};

    const ACT: ActuatorModel = ActuatorModel::PAPER;

    #[test]
    fn pressure_for_force_inverts_eq_13() {
        for (eps, f) in [(0.0, 60.0), (10.0, 40.0), (17.7, 50.0)] {
            let p = pressure_for_force_mpa(&ACT, eps, f);
            assert!((ACT.force_n(eps, p) - f).abs() < 1e-3, "ε {eps}: p {p}");
        }
        // F(0, 0.4) = 133.088 N (sanity value of docs/model.md §2.2).
        assert!((pressure_for_force_mpa(&ACT, 0.0, 133.088) - 0.4).abs() < 1e-5);
        assert_eq!(pressure_for_force_mpa(&ACT, 45.0, 10.0), f32::INFINITY);
    }

    /// 1 N·m at θ = 10° with one PMA a side, B vented: A pulls 1 / 0.045 =
    /// 22.2 N net plus B's stretch resistance F(ε_B, 0); the target makes
    /// F_A − F_B = T / r exactly. A negative torque makes B active.
    #[test]
    fn allocation_gives_the_net_force_against_the_antagonist() {
        let a = allocate(&ACT, 1.0, 10.0, [1, 1], [0.0, 0.0]);
        assert_eq!(a.active, Side::A);
        assert_eq!(a.pressure_mpa[1], 0.0);
        assert!(!a.saturated);
        let f_a = ACT.force_n(ACT.contraction_mm(Side::A, 10.0), a.pressure_mpa[0]);
        let f_b = ACT.force_n(ACT.contraction_mm(Side::B, 10.0), 0.0);
        assert!(f_b > 5.0, "B is stretched: {f_b} N");
        assert!((f_a - f_b - 1.0 / 0.045).abs() < 1e-2);
        let b = allocate(&ACT, -1.0, -10.0, [1, 2], [0.0, 0.0]);
        assert_eq!(b.active, Side::B);
        assert_eq!(b.pressure_mpa[0], 0.0);
        let sat = allocate(&ACT, 5.0, 20.0, [1, 1], [0.0, 0.0]);
        assert!(sat.saturated && sat.pressure_mpa[0] == ACT.supply_mpa);
    }

    /// 3 kg at θ = 20° (at rest): G sin 20° / r = 41.7 N plus one vented
    /// antagonist at ε_B = −13.7 mm (55.6 N) is 97.3 N; with the 15 % margin
    /// 111.9 N; one PMA at ε_A = 17.7 mm and 0.38 MPa gives 57.7 N → 2.
    /// At 5° one is enough; a side that does not pull keeps 1; N caps it.
    #[test]
    fn recruitment_counts_the_coming_demand() {
        let load = LoadModel::paper(3.0);
        let t = ModelTuning::DEFAULT;
        let torque = |deg: f32| feedforward_torque_nm(&load, &Reference::hold(deg));
        assert_eq!(needed_count(&ACT, Side::A, torque(20.0), 20.0, &t, 4), 2);
        assert_eq!(needed_count(&ACT, Side::A, torque(5.0), 5.0, &t, 4), 1);
        assert_eq!(needed_count(&ACT, Side::B, torque(20.0), 20.0, &t, 4), 1);
        assert_eq!(needed_count(&ACT, Side::B, torque(-20.0), -20.0, &t, 4), 2);
        assert_eq!(needed_count(&ACT, Side::A, 10.0, 20.0, &t, 4), 4);
        assert_eq!(needed_count(&ACT, Side::A, 10.0, 20.0, &t, 2), 2);
    }

    /// The law in the controller: it recruits ahead of the demand (20 sin t
    /// reaches 2 PMAs' worth before its peak), drives only the pulling side,
    /// and S-PMA / D-PMA keep their fixed counts.
    #[test]
    fn law_recruits_ahead_and_drives_the_pulling_side() {
        let mut cfg = ControlConfig::paper(Mode::MultiPma, 4);
        cfg.controller = crate::ControllerKind::ModelBased;
        let mut law = ModelLaw::new(&cfg);
        let trajectory = crate::Trajectory::Parametric(crate::Parametric::Sine {
            amplitude_deg: 20.0,
            omega_rad_s: 1.0,
            offset_deg: 0.0,
            duration_s: 10.0,
        });
        let input = |t_s: f32, angle_deg: f32, period_start: bool| LawInput {
            config: &cfg,
            trajectory: &trajectory,
            t_s,
            reference: trajectory.reference(t_s),
            stopping: false,
            angle_deg,
            velocity_deg_s: 0.0,
            force_n: 0.0,
            pressure_a_mpa: 0.0,
            pressure_b_mpa: 0.0,
            pwm_period_start: period_start,
        };
        let out = law.update(&input(0.1, 0.0, true));
        assert_eq!((out.recruited_a, out.recruited_b), (1, 1));
        assert!(out.duty_a_permille > 0 && out.duty_b_permille == 0);
        // 1.0 s: θd = 16.8°, within 0.1 s of needing 2 on side A.
        let out = law.update(&input(1.0, 16.8, true));
        assert_eq!((out.recruited_a, out.recruited_b), (2, 1));
        // Far below the reference on the way down to −20°: B pulls.
        let out = law.update(&input(4.5, 10.0, false));
        assert!(out.duty_b_permille > 0 && out.duty_a_permille == 0);

        for (mode, n) in [(Mode::SPma, 1), (Mode::DPma, 2)] {
            let mut cfg = ControlConfig::paper(mode, n);
            cfg.controller = crate::ControllerKind::ModelBased;
            let mut law = ModelLaw::new(&cfg);
            let input = LawInput {
                config: &cfg,
                ..input(1.5, 18.0, true)
            };
            let out = law.update(&input);
            assert_eq!((out.recruited_a, out.recruited_b), (n, n));
        }
    }
}
