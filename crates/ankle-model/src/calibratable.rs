//! The plant parameters a calibration may fit (docs/model.md §5): each by
//! its profile key, with its unit, its physical bounds and its place in
//! [`PlantParams`].

use crate::params::PlantParams;

/// One calibratable parameter.
#[derive(Debug, Clone, Copy)]
pub struct CalibratableParam {
    /// The profile key (`valve.dead_time_ms`), as in a plant file.
    pub key: &'static str,
    /// Unit of the value.
    pub unit: &'static str,
    /// Lowest physically meaningful value.
    pub min: f64,
    /// Highest physically meaningful value.
    pub max: f64,
    /// What it is, in a few words (with the equation it enters).
    pub meaning: &'static str,
    get: fn(&PlantParams) -> f64,
    set: fn(&mut PlantParams, f64),
}

impl CalibratableParam {
    /// Its value in `params`.
    pub fn get(&self, params: &PlantParams) -> f64 {
        (self.get)(params)
    }

    /// Sets it in `params`.
    pub fn set(&self, params: &mut PlantParams, value: f64) {
        (self.set)(params, value);
    }

    /// Whether `value` lies within the physical bounds.
    pub fn in_bounds(&self, value: f64) -> bool {
        value.is_finite() && value >= self.min && value <= self.max
    }
}

/// Every calibratable parameter, in the order `calibrate --list-params`
/// prints them.
pub const CALIBRATABLE: [CalibratableParam; 11] = [
    CalibratableParam {
        key: "pma.force_scale",
        unit: "1",
        min: 0.5,
        max: 1.5,
        meaning: "scale of the static force law (eq 13)",
        get: |p| p.pma_force_scale,
        set: |p, v| p.pma_force_scale = v,
    },
    CalibratableParam {
        key: "pma.hysteresis_n",
        unit: "N",
        min: 0.0,
        max: 30.0,
        meaning: "width of the PMA force hysteresis loop (§2.10)",
        get: |p| p.pma_hysteresis_n,
        set: |p, v| p.pma_hysteresis_n = v,
    },
    CalibratableParam {
        key: "valve.dead_time_ms",
        unit: "ms",
        min: 0.0,
        max: 50.0,
        meaning: "valve switching dead time (§2.10)",
        get: |p| p.valve.dead_time_ms,
        set: |p, v| p.valve.dead_time_ms = v,
    },
    CalibratableParam {
        key: "valve.time_constant_ms",
        unit: "ms",
        min: 0.0,
        max: 100.0,
        meaning: "first-order opening lag of the valve (§2.10)",
        get: |p| p.valve.time_constant_ms,
        set: |p, v| p.valve.time_constant_ms = v,
    },
    CalibratableParam {
        key: "valve.discharge_coefficient",
        unit: "1",
        min: 0.2,
        max: 1.0,
        meaning: "discharge coefficient C_d of the valve port (eq 22-23)",
        get: |p| p.valve.discharge_coefficient,
        set: |p, v| p.valve.discharge_coefficient = v,
    },
    CalibratableParam {
        key: "valve.port_diameter_mm",
        unit: "mm",
        min: 0.3,
        max: 3.0,
        meaning: "port diameter D of the valve (eq 22-23; only C_d D^2 enters the flow)",
        get: |p| p.valve.port_diameter_mm,
        set: |p, v| p.valve.port_diameter_mm = v,
    },
    CalibratableParam {
        key: "air.supply_mpa",
        unit: "MPa",
        min: 0.1,
        max: 0.8,
        meaning: "supply pressure behind the valves, gauge (eq 22-23)",
        get: |p| p.supply_mpa,
        set: |p, v| p.supply_mpa = v,
    },
    CalibratableParam {
        key: "ankle.damping_nms_per_rad",
        unit: "N m s/rad",
        min: 0.0,
        max: 20.0,
        meaning: "viscous damping c of the joint (eq 12)",
        get: |p| p.ankle.damping_nms_per_rad,
        set: |p, v| p.ankle.damping_nms_per_rad = v,
    },
    CalibratableParam {
        key: "ankle.friction_nm",
        unit: "N m",
        min: 0.0,
        max: 5.0,
        meaning: "Coulomb friction of the joint (§2.10)",
        get: |p| p.ankle.friction_nm,
        set: |p, v| p.ankle.friction_nm = v,
    },
    CalibratableParam {
        key: "ankle.pretension_mm",
        unit: "mm",
        min: -10.0,
        max: 15.0,
        meaning: "pretension contraction eps0 of every PMA at theta = 0 (eq 17)",
        get: |p| p.ankle.pretension_mm,
        set: |p, v| p.ankle.pretension_mm = v,
    },
    CalibratableParam {
        key: "ankle.load_mass_kg",
        unit: "kg",
        min: 0.0,
        max: 20.0,
        meaning: "load mass m2 at the end of the sole (eq 9-10)",
        get: |p| p.ankle.load_mass_kg,
        set: |p, v| p.ankle.load_mass_kg = v,
    },
];

/// The calibratable parameter with profile key `key`.
pub fn calibratable(key: &str) -> Option<&'static CalibratableParam> {
    CALIBRATABLE.iter().find(|p| p.key == key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_reads_back_what_it_sets_and_the_reference_is_in_bounds() {
        let reference = PlantParams::bench_model_reference(4);
        for param in &CALIBRATABLE {
            let value = param.get(&reference);
            assert!(param.in_bounds(value), "{}: {value}", param.key);
            let mut p = reference;
            let other = 0.5 * (param.min + param.max) + 0.01;
            param.set(&mut p, other);
            assert_eq!(param.get(&p), other, "{}", param.key);
            assert!(p.validate().is_ok(), "{}", param.key);
        }
        assert!(calibratable("valve.dead_time_ms").is_some());
        assert!(calibratable("valve.dead_time").is_none());
    }
}
