//! `pma-curve` against eq 13 with Table 1, computed here independently, and
//! against the sanity values of docs/model.md §2.2.

use std::process::Command;

/// Table 1: a0, a1, a2, b0, b1, b2, b3, b4.
const A: [f64; 3] = [-0.057, -7.247, 355.3];
const B: [f64; 5] = [1.75e-5, -0.00231, 0.132, -2.428, -9.032];

/// F(ε, p) = a(ε) p + b(ε), a = a2 + a1 ε + a0 ε², b = b4 + b3 ε + b2 ε² +
/// b1 ε³ + b0 ε⁴, clamped at 0 (eq 13), written with plain powers.
fn eq13(eps: f64, p: f64) -> f64 {
    let a = A[2] + A[1] * eps + A[0] * eps.powi(2);
    let b = B[4] + B[3] * eps + B[2] * eps.powi(2) + B[1] * eps.powi(3) + B[0] * eps.powi(4);
    (a * p + b).max(0.0)
}

fn pma_curve(args: &[&str]) -> String {
    let profile = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../bench-configs/multi-pma-4.toml"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_ankle-emulator"))
        .args(["pma-curve", "--profile", profile])
        .args(args)
        .output()
        .expect("binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

#[test]
fn table_matches_eq_13_to_printing_precision() {
    let text = pma_curve(&["--pressures", "0.1,0.2,0.3,0.4"]);
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            "contraction_mm,force_n_at_0.1mpa,force_n_at_0.2mpa,force_n_at_0.3mpa,force_n_at_0.4mpa"
        )
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    assert_eq!(rows.len(), 41, "0..=40 mm in 1 mm steps");
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row[0], i as f64);
        for (j, p) in [0.1, 0.2, 0.3, 0.4].into_iter().enumerate() {
            let want = eq13(row[0], p);
            assert!(
                (row[j + 1] - want).abs() <= 1e-9 * want.abs().max(1.0),
                "ε = {} mm, p = {p} MPa: table {} N, eq 13 {want} N",
                row[0],
                row[j + 1]
            );
        }
    }
}

#[test]
fn sanity_values_of_bench_model() {
    // docs/model.md §2.2: F(0, 0.4) = 133.088 N, F(10, 0.4) = 88.605 N,
    // F(20, 0.4) = 54.552 N, F(30, 0.4) = 23.369 N, F ≈ 0 near 37 mm.
    let text = pma_curve(&["--pressures", "0.4", "--step-mm", "10", "--max-mm", "30"]);
    let values: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .nth(1)
                .expect("column")
                .parse()
                .expect("number")
        })
        .collect();
    for (got, want) in values.iter().zip([133.088, 88.605, 54.552, 23.369]) {
        assert!((got - want).abs() < 5e-4, "{got} N vs {want} N");
    }
    let at = |eps: f64| eq13(eps, 0.4);
    assert!(
        at(36.0) > 0.0 && at(38.0) == 0.0,
        "F(36) = {}, F(38) = {}",
        at(36.0),
        at(38.0)
    );
}

#[test]
fn bad_pressures_are_refused() {
    let profile = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../bench-configs/multi-pma-4.toml"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_ankle-emulator"))
        .args(["pma-curve", "--profile", profile, "--pressures", "0.1,-2"])
        .output()
        .expect("binary runs");
    assert!(!out.status.success());
}
