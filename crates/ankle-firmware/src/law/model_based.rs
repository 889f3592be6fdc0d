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
//! # Cost (Cortex-M3, 72 MHz, soft float; counts as in the crate docs)
//! | part | work | cycles |
//! |---|---|---|
//! | look-ahead reference θd(t+τ) | `sinf` + `cosf` + 5 flops | 2 300–3 200 |
//! | load estimate | `sinf`, 10 flops, 1 div | 1 500–2 000 |
//! | T_ff, PID, anti-windup | `sinf`, ≈ 15 flops | 1 600–2 200 |
//! | allocation: eq 13 ×2, eq 17 ×2, inverse (1 div) | ≈ 40 flops, 2 div | 2 000–2 800 |
//! | 2 × (table look-up + pressure feedback), 2 × `roundf` | ≈ 20 flops | 1 000–1 400 |
//! | **every period** (law only) | | **≈ 8 400–11 600** |
//! | recruitment (every 50th period) | 3 points × (`sinf` + `cosf` + `sinf` + 2 × (eq 17 + 2 × eq 13)) | + 16 000–20 000 |
//!
//! With the rest of [`crate::Controller::step`] (≈ 3 400–4 900 without the
//! paper's PID and recruitment) that is ≈ 12 000–17 000 cycles (17–24 % of
//! the 72 000-cycle period) in a typical period and under 37 000 (52 %) in a
//! recruitment period. The holding-duty table (33 × 4 `powf`) is built once
//! at configuration, outside the control loop. RAM: [`ModelLaw`] is
//! ≈ 250 bytes (the 33-entry table is 132 of them). Host figures
//! (criterion, `cargo bench -p ankle-firmware --bench step`, medians on the
//! shared 2-core x86 machine): one `Controller::step` with this law ≈ 209 ns
//! (the paper's law: ≈ 113 ns), a recruitment period ≈ 453 ns (≈ 221 ns) —
//! the same ≈ 2× ratio as the cycle counts above.

use crate::board::{MAX_PMAS_PER_SIDE, Side};
use crate::config::{ActuatorModel, ControlConfig, LoadModel, ModelTuning};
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

/// The model-based law (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelLaw {
    tuning: ModelTuning,
    holding: HoldingDutyTable,
    estimator: LoadEstimator,
    integral_nm: f32,
    counts: [u8; 2],
    recruited_once: bool,
    last_torque_nm: f32,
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
        let n = fixed_count(config.mode).unwrap_or(1);
        Self {
            tuning,
            holding,
            estimator: LoadEstimator::new(
                config.load_model,
                tuning.estimator_memory_s,
                config.control_period_s(),
                tuning.estimator_prior_weight,
            ),
            integral_nm: 0.0,
            counts: [n, n],
            recruited_once: false,
            last_torque_nm: 0.0,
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

    fn recruit(&mut self, input: &LawInput<'_>, load: &LoadModel) {
        let cfg = input.config;
        if let Some(n) = fixed_count(cfg.mode) {
            self.counts = [n, n];
            return;
        }
        let max_count = cfg.pmas_per_side.clamp(1, MAX_PMAS_PER_SIDE);
        let samples = self.tuning.recruit_samples.max(1);
        let mut need = [1u8; 2];
        for j in 0..=samples {
            let ahead_s = self.tuning.recruit_horizon_s * f32::from(j) / f32::from(samples);
            let reference = Self::reference_ahead(input, ahead_s);
            let torque_nm = feedforward_torque_nm(load, &reference);
            for side in [Side::A, Side::B] {
                let n = needed_count(
                    &cfg.actuator,
                    side,
                    torque_nm,
                    reference.angle_deg,
                    &self.tuning,
                    max_count,
                );
                need[index(side)] = need[index(side)].max(n);
            }
        }
        for (count, need) in self.counts.iter_mut().zip(need) {
            *count = if need > *count || !self.recruited_once {
                need
            } else if need < *count {
                *count - 1
            } else {
                *count
            };
        }
        self.recruited_once = true;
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
pub fn feedforward_torque_nm(load: &LoadModel, reference: &Reference) -> f32 {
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

/// Steps 4–5 of the module docs: the net torque `torque_nm` at angle θ
/// (deg) with `counts` PMAs per side and the sides' measured pressures →
/// the target pressure of each side.
pub fn allocate(
    act: &ActuatorModel,
    torque_nm: f32,
    angle_deg: f32,
    counts: [u8; 2],
    measured_mpa: [f32; 2],
) -> Allocation {
    let net_n = torque_nm / act.pulley_radius_m;
    let active = if net_n >= 0.0 { Side::A } else { Side::B };
    let passive = active.other();
    let n_pas = f32::from(counts[index(passive)]);
    let n_act = f32::from(counts[index(active)].max(1));
    let resistance_n = n_pas
        * act.force_n(
            act.contraction_mm(passive, angle_deg),
            measured_mpa[index(passive)].max(0.0),
        );
    let per_pma_n = (net_n.abs() + resistance_n) / n_act;
    let wanted = pressure_for_force_mpa(act, act.contraction_mm(active, angle_deg), per_pma_n);
    let mut pressure_mpa = [0.0; 2];
    pressure_mpa[index(active)] = wanted.clamp(0.0, act.supply_mpa);
    Allocation {
        pressure_mpa,
        active,
        saturated: wanted > act.supply_mpa,
    }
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
    let pull_n = side.direction() * torque_nm / act.pulley_radius_m;
    if pull_n <= 0.0 {
        return 1;
    }
    let resistance_n = act.force_n(act.contraction_mm(side.other(), angle_deg), 0.0);
    let demand_n = (1.0 + tuning.recruit_margin) * (pull_n + resistance_n);
    let per_pma_n = act.force_n(
        act.contraction_mm(side, angle_deg),
        tuning.usable_supply_fraction * act.supply_mpa,
    );
    let mut n = 1u8;
    while n < max_count && f32::from(n) * per_pma_n < demand_n {
        n += 1;
    }
    n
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
    fn reset(&mut self, config: &ControlConfig) {
        let holding = if self.holding.supply_mpa() == config.actuator.supply_mpa {
            self.holding
        } else {
            HoldingDutyTable::new(config.actuator.supply_mpa)
        };
        *self = Self::with_table(config, config.model_tuning, holding);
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
        let load = self.estimator.load_model();
        if input.pwm_period_start || !self.recruited_once {
            self.recruit(input, &load);
        }
        let t = &self.tuning;
        let lead = Self::reference_ahead(input, t.pressure_lead_s);
        let error_deg = input.error_deg();
        let rate_error_deg_s = input.reference.velocity_deg_s - input.velocity_deg_s;
        let torque_nm = feedforward_torque_nm(&load, &lead)
            + t.kp_nm_per_deg * error_deg
            + t.kd_nm_s_per_deg * rate_error_deg_s
            + self.integral_nm;
        self.last_torque_nm = torque_nm;
        let predicted_angle_deg = input.angle_deg + (lead.angle_deg - input.reference.angle_deg);
        let measured = [input.pressure_a_mpa, input.pressure_b_mpa];
        let alloc = allocate(act, torque_nm, predicted_angle_deg, self.counts, measured);
        // Anti-windup: no integration that pushes a saturated side further.
        let pushes_saturated = alloc.saturated && error_deg * alloc.active.direction() > 0.0;
        if !pushes_saturated {
            let dt_s = cfg.control_period_s();
            self.integral_nm = (self.integral_nm + t.ki_nm_per_deg_s * error_deg * dt_s)
                .clamp(-t.integral_limit_nm, t.integral_limit_nm);
        }
        LawOutput {
            duty_a_permille: permille(self.duty(alloc.pressure_mpa[0], measured[0])),
            duty_b_permille: permille(self.duty(alloc.pressure_mpa[1], measured[1])),
            recruited_a: self.counts[0],
            recruited_b: self.counts[1],
            saturated: alloc.saturated,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Mode;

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
