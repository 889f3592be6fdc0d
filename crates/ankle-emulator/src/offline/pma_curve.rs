//! `pma-curve`: the static force of one PMA against its contraction at
//! several pressures (eq 13 with Table 1, as the paper's Fig. 3(b)).

use std::io::Write;

use ankle_model::PmaForceCoefficients;

/// Contractions of the table: 0, step, 2·step, … up to `max_mm` (each
/// computed as i · step, not by accumulation).
pub fn contractions_mm(step_mm: f64, max_mm: f64) -> Vec<f64> {
    if !(step_mm.is_finite() && step_mm > 0.0 && max_mm.is_finite() && max_mm >= 0.0) {
        return Vec::new();
    }
    let n = (max_mm / step_mm + 1e-9).floor() as u64;
    (0..=n).map(|i| i as f64 * step_mm).collect()
}

/// Write the CSV: header `contraction_mm,force_n_at_<p>mpa,…`, one row per
/// contraction, F(ε, p) = a(ε) p + b(ε) clamped at ≥ 0 (eq 13), values in
/// Rust's shortest round-trip form.
pub fn write_pma_curve(
    sink: impl Write,
    force: &PmaForceCoefficients,
    pressures_mpa: &[f64],
    contractions_mm: &[f64],
) -> csv::Result<()> {
    let mut w = csv::Writer::from_writer(sink);
    let mut header = vec!["contraction_mm".to_owned()];
    header.extend(pressures_mpa.iter().map(|p| format!("force_n_at_{p}mpa")));
    w.write_record(&header)?;
    for &eps in contractions_mm {
        let mut row = vec![eps.to_string()];
        row.extend(
            pressures_mpa
                .iter()
                .map(|&p| force.force_n(eps, p).to_string()),
        );
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}
