//! Force-matching recruitment of the paper's Fig. 5, decided once per PWM
//! period (50 ms).
//!
//! Each period, from the averages of the period just ended:
//! 1. **Agonist** = the side that bears the load: with
//!    [`LoadForceSource::Transducer`] the sign of the mean net force F_A − F_B
//!    (> 0 → A), with [`LoadForceSource::Model`] the sign of the required
//!    torque T_m(θ) + J θ̈d + c θ̇d (eq 9–12). A tie keeps the previous agonist.
//! 2. **Load force** F_l the agonist must carry, counting the antagonists'
//!    resistance F_ant = n_ant · F(ε_ant, p_ant) (eq 13, 17 at the antagonist's
//!    measured pressure; a vented, stretched PMA still resists with b(ε)):
//!    transducer: F_l = |F_A − F_B| + F_ant (the agonist's actual force);
//!    model: F_l = |T| / r + F_ant.
//! 3. **Raise until matched**: starting from n = 1, n += 1 while
//!    n · F(ε_ag, p_supply) < (1 + margin) · F_l and n < N (eq 16: F_o = n F).
//!    The flow chart starts each pass at n = 1, so n also falls when the load
//!    falls. With the transducer the margin is what makes recruitment fire
//!    before a stall: the agonist cannot deliver more than F_o, so a measured
//!    F_l above F_o / (1 + margin) means "near saturation".
//! 4. **Error band** δ on the agonist-signed error e_ag = e · dir(agonist),
//!    dir(A) = +1, dir(B) = −1 (e = θd − θ). e_ag > δ means the ankle lags
//!    behind θd in the direction the agonist pulls: not enough force → n + 1;
//!    e_ag < −δ means it overshoots in that direction: too much → n − 1.
//! 5. **Clamp** n to [1, N]; the antagonist recruits max(1, ⌈n / 2⌉).
//!
//! S-PMA recruits 1 + 1 and D-PMA 2 + 2 always (all-or-nothing).

use crate::board::Side;
use crate::config::{ControlConfig, LoadForceSource, Mode};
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
    /// Load force the agonist must carry F_l, N (antagonists' resistance included).
    pub load_force_n: f32,
    /// Force one agonist PMA gives at supply pressure, F(ε_ag, p_supply), N.
    pub single_force_n: f32,
    /// Agonist-signed angle error e_ag = (θd − θ) · dir(agonist), degrees.
    pub agonist_error_deg: f32,
}

/// Steps 3–5 of Fig. 5: raise n from 1 until n · F ≥ (1 + margin) F_l, then
/// the error band ±δ, then clamp to [1, `max_count`].
pub fn force_matched_count(fm: &ForceMatch, max_count: u8, margin: f32, band_deg: f32) -> u8 {
    let max_count = max_count.max(1);
    let required_n = (1.0 + margin) * fm.load_force_n;
    let mut n: u8 = 1;
    while n < max_count && f32::from(n) * fm.single_force_n < required_n {
        n += 1;
    }
    let n = if fm.agonist_error_deg > band_deg {
        n.saturating_add(1)
    } else if fm.agonist_error_deg < -band_deg {
        n.saturating_sub(1)
    } else {
        n
    };
    n.clamp(1, max_count)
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

/// One decision of Fig. 5 (see the module docs) from a period's means.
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
    let fm = force_match(cfg, reference, means, agonist, previous);
    let n = force_matched_count(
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

/// Step 2: F_l, F(ε_ag, p_supply) and e_ag for `agonist`.
pub fn force_match(
    cfg: &ControlConfig,
    reference: &Reference,
    means: &PeriodMeans,
    agonist: Side,
    previous: &Recruitment,
) -> ForceMatch {
    let act = &cfg.actuator;
    let antagonist = agonist.other();
    let eps_ant = act.contraction_mm(antagonist, means.angle_deg);
    let resistance_n = f32::from(previous.count(antagonist))
        * act.force_n(eps_ant, means.pressure_mpa(antagonist));
    let carried_n = match cfg.load_force_source {
        LoadForceSource::Transducer => means.force_n.abs(),
        LoadForceSource::Model => {
            required_torque_nm(cfg, reference, means).abs() / act.pulley_radius_m
        }
    };
    ForceMatch {
        load_force_n: carried_n + resistance_n,
        single_force_n: act.max_force_n(agonist, means.angle_deg),
        agonist_error_deg: means.error_deg * agonist.direction(),
    }
}
