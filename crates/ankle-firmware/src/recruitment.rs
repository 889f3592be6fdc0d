//! Force-matching recruitment of the paper's Fig. 5, decided once per PWM
//! period (50 ms) from the means of the period just ended.
//!
//! The recruited count n of the agonist is *state*: it persists from one
//! period to the next, and Fig. 5's rules move it.
//! 1. **Agonist** = the side that bears the load: with
//!    [`LoadForceSource::Transducer`] the sign of the mean net force F_A − F_B
//!    (> 0 → A), with [`LoadForceSource::Model`] the sign of the required
//!    torque T_m(θ) + J θ̈d + c θ̇d (eq 9–12); a tie keeps the previous
//!    agonist. When the roles swap, the new agonist starts from the count it
//!    had as antagonist.
//! 2. **Error band** δ on the agonist-signed error e_ag = e · dir(agonist),
//!    dir(A) = +1, dir(B) = −1, e = θd − θ: e_ag > δ means the ankle lags
//!    behind θd in the direction the agonist pulls (its force is not enough)
//!    → n + 1; e_ag < −δ means it overshoots in that direction (too much
//!    force) → n − 1; within ±δ n is kept ("the output force is optimal").
//! 3. **Force matching**: raise n until F_o(n) ≥ (1 + margin) · F_l(n), with
//!    F_o(n) = n · F(ε_ag, p_supply) (eq 13, 16, 17) and F_l(n) the net load
//!    plus the resistance of the max(1, ⌈n/2⌉) antagonists the agonist will
//!    face, each F(ε_ant, p_ant) at the antagonist's contraction and measured
//!    pressure (a vented, stretched PMA still pulls with b(ε)). Net load:
//!    transducer |F_A − F_B|, model |T_m(θ) + J θ̈d + c θ̇d| / r. Applied
//!    after the band, this makes force matching a floor: a band decrease never
//!    leaves the agonist unable to carry the load (the "too much force"
//!    premise of n − 1 is false then). With the transducer the margin is what
//!    fires recruitment before a stall: the agonist cannot deliver more than
//!    F_o, so a measured load above F_o / (1 + margin) means "near saturation".
//! 4. **Clamp** n to [1, N]; the antagonist recruits max(1, ⌈n/2⌉).
//!
//! S-PMA recruits 1 + 1 and D-PMA 2 + 2 always (all-or-nothing).
//!
//! On the reference plant of docs/model.md §2.8 (θd = 20 sin t, 3 kg, simulation gains, N = 4,
//! transducer source) this recruits 1 until 1.0 s, 2 until 2.35 s, the
//! antagonist staying at 1 — the paper's Fig. 10 (1.0–2.4 s). Measured in
//! closed loop against `ankle-model` at 1 kHz; this crate's own tests check
//! the rules, the closed loop belongs to `ankle-emulator`'s tests.

use crate::board::Side;
use crate::config::{ControlConfig, LoadForceSource, Mode};
use crate::pma::{LoadTorque, PmaForce};
use crate::trajectory::Reference;

/// PMAs recruited on each side and which side is the agonist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Recruitment {
    /// The side bearing the load.
    pub agonist: Side,
    /// PMAs recruited on the agonist side, n.
    pub agonist_count: u8,
    /// PMAs recruited on the antagonist side.
    pub antagonist_count: u8,
}

impl Recruitment {
    /// What `mode` recruits before its first decision: S-PMA 1 + 1,
    /// D-PMA 2 + 2, Multi-PMA 1 + 1 (agonist A).
    pub fn initial(mode: Mode) -> Self {
        let n = fixed_count(mode).unwrap_or(1);
        Self {
            agonist: Side::A,
            agonist_count: n,
            antagonist_count: n,
        }
    }

    /// PMAs recruited on `side`.
    pub fn count(&self, side: Side) -> u8 {
        if side == self.agonist {
            self.agonist_count
        } else {
            self.antagonist_count
        }
    }
}

/// The all-or-nothing count of S-PMA (1) and D-PMA (2); `None` for Multi-PMA.
pub fn fixed_count(mode: Mode) -> Option<u8> {
    match mode {
        Mode::SPma => Some(1),
        Mode::DPma => Some(2),
        Mode::MultiPma => None,
    }
}

/// Antagonist count for an agonist count n: max(1, ⌈n / 2⌉) (2 → 1, 4 → 2).
pub const fn antagonist_count(agonist_count: u8) -> u8 {
    let half = agonist_count.div_ceil(2);
    if half < 1 { 1 } else { half }
}

/// The numbers one force-matching decision needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceMatch {
    /// Net load force on the agonist, antagonists excluded, N
    /// (|F_A − F_B| from the transducer, or |T| / r from the model).
    pub net_load_n: f32,
    /// Resistance of one recruited antagonist PMA, F(ε_ant, p_ant), N.
    pub antagonist_force_n: f32,
    /// Force one agonist PMA gives at supply pressure, F(ε_ag, p_supply), N.
    pub single_force_n: f32,
    /// Agonist-signed angle error e_ag = (θd − θ) · dir(agonist), degrees.
    pub agonist_error_deg: f32,
}

impl ForceMatch {
    /// F_l(n): the net load plus the max(1, ⌈n/2⌉) antagonists' resistance, N.
    pub fn load_force_n(&self, agonist_count: u8) -> f32 {
        self.net_load_n + f32::from(antagonist_count(agonist_count)) * self.antagonist_force_n
    }

    /// F_o(n) = n · F(ε_ag, p_supply) (eq 16), N.
    pub fn output_force_n(&self, agonist_count: u8) -> f32 {
        f32::from(agonist_count) * self.single_force_n
    }
}

/// Step 3 alone: the least n in [1, `max_count`] with
/// F_o(n) ≥ (1 + margin) F_l(n) (`max_count` if none is enough).
pub fn force_matched_count(fm: &ForceMatch, max_count: u8, margin: f32) -> u8 {
    let max_count = max_count.max(1);
    let mut n: u8 = 1;
    while n < max_count && fm.output_force_n(n) < (1.0 + margin) * fm.load_force_n(n) {
        n += 1;
    }
    n
}

/// Step 2 alone: n + 1 if e_ag > δ, n − 1 if e_ag < −δ, else n (not clamped).
pub fn band_step(count: u8, agonist_error_deg: f32, band_deg: f32) -> u8 {
    if agonist_error_deg > band_deg {
        count.saturating_add(1)
    } else if agonist_error_deg < -band_deg {
        count.saturating_sub(1)
    } else {
        count
    }
}

/// Steps 2–4: the agonist's next count from its `previous_count`: error
/// band, then raised to the force-matched count, then clamped to [1, `max_count`].
pub fn next_agonist_count(
    previous_count: u8,
    fm: &ForceMatch,
    max_count: u8,
    margin: f32,
    band_deg: f32,
) -> u8 {
    let banded = band_step(previous_count, fm.agonist_error_deg, band_deg);
    banded
        .max(force_matched_count(fm, max_count, margin))
        .clamp(1, max_count.max(1))
}

/// Means of the readings over one PWM period.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PeriodMeans {
    /// Mean measured angle θ, degrees.
    pub angle_deg: f32,
    /// Mean angle error e = θd − θ, degrees.
    pub error_deg: f32,
    /// Mean net force F_A − F_B, N.
    pub force_n: f32,
    /// Mean side A pressure, MPa gauge.
    pub pressure_a_mpa: f32,
    /// Mean side B pressure, MPa gauge.
    pub pressure_b_mpa: f32,
}

impl PeriodMeans {
    fn pressure_mpa(&self, side: Side) -> f32 {
        match side {
            Side::A => self.pressure_a_mpa,
            Side::B => self.pressure_b_mpa,
        }
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Accumulator {
    sum: PeriodMeans,
    count: u32,
}

impl Accumulator {
    fn add(&mut self, s: &PeriodMeans) {
        self.sum.angle_deg += s.angle_deg;
        self.sum.error_deg += s.error_deg;
        self.sum.force_n += s.force_n;
        self.sum.pressure_a_mpa += s.pressure_a_mpa;
        self.sum.pressure_b_mpa += s.pressure_b_mpa;
        self.count += 1;
    }

    fn means(&self) -> Option<PeriodMeans> {
        if self.count == 0 {
            return None;
        }
        let k = 1.0 / self.count as f32;
        Some(PeriodMeans {
            angle_deg: self.sum.angle_deg * k,
            error_deg: self.sum.error_deg * k,
            force_n: self.sum.force_n * k,
            pressure_a_mpa: self.sum.pressure_a_mpa * k,
            pressure_b_mpa: self.sum.pressure_b_mpa * k,
        })
    }
}

/// The recruitment state machine: accumulates every control period, decides
/// at the start of every PWM period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recruiter {
    current: Recruitment,
    acc: Accumulator,
}

impl Recruiter {
    /// A recruiter holding `mode`'s initial recruitment.
    pub fn new(mode: Mode) -> Self {
        Self {
            current: Recruitment::initial(mode),
            acc: Accumulator::default(),
        }
    }

    /// The recruitment in force.
    pub fn current(&self) -> Recruitment {
        self.current
    }

    /// One control period. `sample` holds this period's readings (not means).
    /// When `period_start`, first decide from the means of the period that
    /// just ended (or from `sample` if none), then start a new period.
    pub fn step(
        &mut self,
        cfg: &ControlConfig,
        reference: &Reference,
        sample: &PeriodMeans,
        period_start: bool,
    ) -> Recruitment {
        if period_start {
            let means = self.acc.means().unwrap_or(*sample);
            self.current = decide(cfg, reference, &means, &self.current);
            self.acc = Accumulator::default();
        }
        self.acc.add(sample);
        self.current
    }
}

/// One decision of Fig. 5 (see the module docs) from a period's means and
/// the recruitment in force.
pub fn decide(
    cfg: &ControlConfig,
    reference: &Reference,
    means: &PeriodMeans,
    previous: &Recruitment,
) -> Recruitment {
    let agonist = load_side(cfg, reference, means, previous.agonist);
    if let Some(n) = fixed_count(cfg.mode) {
        return Recruitment {
            agonist,
            agonist_count: n,
            antagonist_count: n,
        };
    }
    let fm = force_match(cfg, reference, means, agonist);
    let n = next_agonist_count(
        previous.count(agonist),
        &fm,
        cfg.pmas_per_side,
        cfg.recruitment_margin,
        cfg.error_band_deg,
    );
    Recruitment {
        agonist,
        agonist_count: n,
        antagonist_count: antagonist_count(n).min(cfg.pmas_per_side),
    }
}

/// Step 1: the side bearing the load (tie → `previous`).
pub fn load_side(
    cfg: &ControlConfig,
    reference: &Reference,
    means: &PeriodMeans,
    previous: Side,
) -> Side {
    let signed = match cfg.load_force_source {
        LoadForceSource::Transducer => means.force_n,
        LoadForceSource::Model => required_torque_nm(cfg, reference, means),
    };
    if signed > 0.0 {
        Side::A
    } else if signed < 0.0 {
        Side::B
    } else {
        previous
    }
}

fn required_torque_nm(cfg: &ControlConfig, reference: &Reference, means: &PeriodMeans) -> f32 {
    cfg.load_model.required_torque_nm(
        means.angle_deg,
        reference.velocity_deg_s,
        reference.accel_deg_s2,
    )
}

/// Inputs of steps 2–3: the net load, one antagonist's resistance, F(ε_ag, p_supply) and
/// e_ag for `agonist`.
pub fn force_match(
    cfg: &ControlConfig,
    reference: &Reference,
    means: &PeriodMeans,
    agonist: Side,
) -> ForceMatch {
    let act = &cfg.actuator;
    let antagonist = agonist.other();
    let eps_ant = act.contraction_mm(antagonist, means.angle_deg);
    let net_load_n = match cfg.load_force_source {
        LoadForceSource::Transducer => means.force_n.abs(),
        LoadForceSource::Model => {
            required_torque_nm(cfg, reference, means).abs() / act.pulley_radius_m
        }
    };
    ForceMatch {
        net_load_n,
        antagonist_force_n: act.force_n(eps_ant, means.pressure_mpa(antagonist)),
        single_force_n: act.max_force_n(agonist, means.angle_deg),
        agonist_error_deg: means.error_deg * agonist.direction(),
    }
}
