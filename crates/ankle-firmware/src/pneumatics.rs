//! The valve relations the model-based law ([`crate::law::model_based`]) needs to
//! turn a pressure target into a PWM duty (eq 20, 22–23).
//!
//! # Holding duty
//! A 3/2 on-off valve (docs/model.md §1: "a closed valve exhausts its
//! PMA") driven at duty d connects the PMA to the supply p_s for a fraction d
//! of each PWM period and to the atmosphere p_a for the rest. Over a period
//! at (nearly) constant pressure p and volume, the mass balance of eq 20 is
//!
//! d · q_m(p_s → p) = (1 − d) · q_m(p → p_a),
//!
//! with q_m of eq 22–23: q_m(p_u → p_d) = C_d S / √(RT) · ψ(p_u, p_d), where
//! ψ(p_u, p_d) = p_u · √(2k/(k−1) [(p_d/p_u)^(2/k) − (p_d/p_u)^((k+1)/k)])
//! for p_d/p_u ≥ 0.528 (subsonic) and p_u · √(2k/(k+1) (2/(k+1))^(2/(k−1)))
//! below (choked). The orifice constant C_d S / √(RT) cancels:
//!
//! d_hold(p) = ψ(p, p_a) / (ψ(p_s, p) + ψ(p, p_a)),
//!
//! which depends only on k, the supply and the atmosphere — no valve or PMA
//! parameter the firmware does not know. It runs from 0 (p = p_a) to 1
//! (p = p_s). [`HoldingDutyTable`] tabulates it once per configuration
//! (`powf` is too dear for every period on a Cortex-M3 without FPU) and
//! interpolates linearly.
//!
//! # Air
//! The same balance says what holding a pressure costs: the supply flow is
//! d_hold · q_m(p_s → p), zero at both ends (vented, or open to the supply
//! all the time) and largest in between (≈ 0.26 g/s per PMA near 0.3 MPa
//! with the bench's 1 mm port). Force per PMA grows linearly with p (eq 13),
//! so the air per newton falls as p rises: few PMAs near the supply
//! pressure carry a load with less air than many at a low pressure. The
//! law's recruitment uses this.

/// Atmospheric pressure, MPa absolute (101 325 Pa).
pub const ATMOSPHERE_MPA: f32 = 0.101_325;

/// Heat capacity ratio k of air (eq 20–23).
pub const HEAT_CAPACITY_RATIO: f32 = 1.4;

/// Critical pressure ratio p_cr of eq 22–23 (Sanville).
pub const CRITICAL_PRESSURE_RATIO: f32 = 0.528;

/// Intervals of the holding-duty table over [0, supply].
pub const HOLDING_TABLE_INTERVALS: usize = 32;

/// ψ(p_u, p_d) of eq 22–23 without the orifice constant C_d S / √(RT), in
/// MPa (absolute pressures in MPa); 0 when p_u ≤ p_d.
pub fn flow_function_mpa(upstream_abs_mpa: f32, downstream_abs_mpa: f32) -> f32 {
    if upstream_abs_mpa <= downstream_abs_mpa || upstream_abs_mpa <= 0.0 {
        return 0.0;
    }
    let k = HEAT_CAPACITY_RATIO;
    let ratio = downstream_abs_mpa / upstream_abs_mpa;
    let shape = if ratio >= CRITICAL_PRESSURE_RATIO {
        let radicand =
            2.0 * k / (k - 1.0) * (libm::powf(ratio, 2.0 / k) - libm::powf(ratio, (k + 1.0) / k));
        libm::sqrtf(radicand.max(0.0))
    } else {
        libm::sqrtf(2.0 * k / (k + 1.0) * libm::powf(2.0 / (k + 1.0), 2.0 / (k - 1.0)))
    };
    upstream_abs_mpa * shape
}

/// d_hold(p) (module docs) for a gauge pressure `pressure_mpa` behind a
/// supply of `supply_mpa` gauge: the fraction of each PWM period the valve
/// must be open to hold p. 0 at or below atmospheric, 1 at or above supply.
pub fn holding_duty(pressure_mpa: f32, supply_mpa: f32) -> f32 {
    if pressure_mpa <= 0.0 {
        return 0.0;
    }
    if pressure_mpa >= supply_mpa {
        return 1.0;
    }
    let p = ATMOSPHERE_MPA + pressure_mpa;
    let inflow = flow_function_mpa(ATMOSPHERE_MPA + supply_mpa, p);
    let outflow = flow_function_mpa(p, ATMOSPHERE_MPA);
    let total = inflow + outflow;
    if total > 0.0 { outflow / total } else { 0.0 }
}

/// [`holding_duty`] tabulated at [`HOLDING_TABLE_INTERVALS`] + 1 equally
/// spaced pressures from 0 to the supply; read with linear interpolation
/// (a few flops instead of four `powf`): within 0.5 % duty of the formula
/// from 0.02 to 0.375 MPa (at 0.4 MPa supply), 8 % in the end intervals, where d_hold
/// is steep (the subsonic flows there go like √Δp).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldingDutyTable {
    supply_mpa: f32,
    /// 1 / the table's pressure step, per MPa (a multiplication per look-up, not a division).
    inv_step_per_mpa: f32,
    duty: [f32; HOLDING_TABLE_INTERVALS + 1],
}

impl HoldingDutyTable {
    /// The table for a supply of `supply_mpa` gauge (> 0).
    pub fn new(supply_mpa: f32) -> Self {
        let step_mpa = supply_mpa / HOLDING_TABLE_INTERVALS as f32;
        let mut duty = [0.0; HOLDING_TABLE_INTERVALS + 1];
        for (i, d) in duty.iter_mut().enumerate() {
            *d = holding_duty(i as f32 * step_mpa, supply_mpa);
        }
        Self {
            supply_mpa,
            inv_step_per_mpa: HOLDING_TABLE_INTERVALS as f32 / supply_mpa,
            duty,
        }
    }

    /// The supply pressure the table was built for, MPa gauge.
    pub fn supply_mpa(&self) -> f32 {
        self.supply_mpa
    }

    /// d_hold(p) by linear interpolation, 0..=1.
    pub fn duty(&self, pressure_mpa: f32) -> f32 {
        if pressure_mpa.is_nan() || pressure_mpa <= 0.0 {
            return 0.0;
        }
        if pressure_mpa >= self.supply_mpa {
            return 1.0;
        }
        let x = pressure_mpa * self.inv_step_per_mpa;
        let i = (x as usize).min(HOLDING_TABLE_INTERVALS - 1);
        let frac = x - i as f32;
        self.duty[i] + frac * (self.duty[i + 1] - self.duty[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Choked flow (p_d / p_u = 0.2 < 0.528): ψ = p_u √(2k/(k+1) (2/(k+1))^(2/(k−1)))
    /// = 0.5 × 0.68473 MPa; subsonic at ratio 0.8: 0.5 √(7 (0.8^1.4286 − 0.8^1.7143))
    /// = 0.5 √(7 (0.72699 − 0.68212)) = 0.5 × 0.56044 (by hand).
    #[test]
    fn flow_function_is_eq_22_23_without_the_orifice_constant() {
        assert!((flow_function_mpa(0.5, 0.1) - 0.5 * 0.684_73).abs() < 1e-4);
        assert!((flow_function_mpa(0.5, 0.4) - 0.5 * 0.560_44).abs() < 1e-3);
        assert_eq!(flow_function_mpa(0.3, 0.3), 0.0);
        assert_eq!(flow_function_mpa(0.2, 0.3), 0.0);
    }

    /// d_hold runs 0 → 1 and rises; at 0.2 MPa gauge behind 0.4 MPa it is
    /// ψ(0.301, 0.101) / (ψ(0.501, 0.301) + ψ(0.301, 0.101)) = 0.378 (by hand,
    /// the same numbers as the module docs' air estimate).
    #[test]
    fn holding_duty_balances_filling_and_venting() {
        assert_eq!(holding_duty(0.0, 0.4), 0.0);
        assert_eq!(holding_duty(0.4, 0.4), 1.0);
        assert!((holding_duty(0.2, 0.4) - 0.378).abs() < 0.002);
        let mut last = 0.0;
        for i in 1..40 {
            let d = holding_duty(i as f32 * 0.01, 0.4);
            assert!(d > last, "not rising at {} MPa", i as f32 * 0.01);
            last = d;
        }
    }

    /// Within 0.5 % duty from 0.02 to 0.375 MPa; at both ends d_hold is steep
    /// (the subsonic flows near the atmosphere and near the supply go like
    /// √Δp) and the end intervals' chords are off by up to 8 % — a few
    /// thousandths of an MPa, which the pressure feedback takes up.
    #[test]
    fn table_interpolates_the_holding_duty_closely() {
        let table = HoldingDutyTable::new(0.4);
        for i in 0..=400 {
            let p = i as f32 * 0.001;
            let err = (table.duty(p) - holding_duty(p, 0.4)).abs();
            let tolerance = if (0.02..=0.375).contains(&p) {
                0.005
            } else {
                0.085
            };
            assert!(err < tolerance, "{p} MPa: table off by {err}");
        }
        assert_eq!(table.duty(-0.1), 0.0);
        assert_eq!(table.duty(f32::NAN), 0.0);
        assert_eq!(table.duty(0.5), 1.0);
    }
}
