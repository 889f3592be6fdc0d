//! Core unit tests: recruitment.

use super::*;

// ------------------------------------------------------------ recruitment

fn fm(net_load_n: f32, antagonist_force_n: f32, single_force_n: f32) -> ForceMatch {
    ForceMatch {
        net_load_n,
        antagonist_force_n,
        single_force_n,
        agonist_error_deg: 0.0,
    }
}

fn with_error(f: ForceMatch, agonist_error_deg: f32) -> ForceMatch {
    ForceMatch {
        agonist_error_deg,
        ..f
    }
}

#[test]
fn recruitment_raises_until_output_covers_load_with_margin() {
    // 1.2 · 90 N = 108 N: 2 · 50 = 100 < 108 ≤ 3 · 50.
    assert_eq!(force_matched_count(&fm(90.0, 0.0, 50.0), 4, 0.2), 3);
    // 1.2 · 80 = 96 ≤ 100: two suffice.
    assert_eq!(force_matched_count(&fm(80.0, 0.0, 50.0), 4, 0.2), 2);
    // Light load: one.
    assert_eq!(force_matched_count(&fm(10.0, 0.0, 50.0), 4, 0.2), 1);
    // Beyond what N can give, or a PMA past its stroke: N.
    assert_eq!(force_matched_count(&fm(500.0, 0.0, 50.0), 4, 0.2), 4);
    assert_eq!(force_matched_count(&fm(5.0, 0.0, 0.0), 2, 0.2), 2);
}

#[test]
fn recruitment_counts_the_antagonists_it_will_face() {
    // Net 100 N, 40 N per antagonist, 60 N per agonist PMA, margin 0.2.
    // n = 3 would face ⌈3/2⌉ = 2 antagonists: 1.2 · (100 + 80) = 216 > 180,
    // so 4 (216 ≤ 240). Counting one antagonist only would have stopped at 3.
    let f = fm(100.0, 40.0, 60.0);
    assert_eq!(f.load_force_n(3), 180.0);
    assert_eq!(f.load_force_n(2), 140.0);
    assert_eq!(force_matched_count(&f, 4, 0.2), 4);
    // The same load with one antagonist's resistance folded in as if constant: 3.
    assert_eq!(force_matched_count(&fm(140.0, 0.0, 60.0), 4, 0.2), 3);
}

#[test]
fn recruitment_error_band_moves_the_persistent_count_and_clamps() {
    let light = fm(10.0, 0.0, 50.0); // force-matched count 1
    // From 2: lagging by more than δ → 3; overshooting → 1; within ±δ → kept.
    assert_eq!(
        next_agonist_count(2, &with_error(light, 1.5), 4, 0.2, 1.0),
        3
    );
    assert_eq!(
        next_agonist_count(2, &with_error(light, -1.5), 4, 0.2, 1.0),
        1
    );
    assert_eq!(
        next_agonist_count(2, &with_error(light, 0.9), 4, 0.2, 1.0),
        2
    );
    assert_eq!(
        next_agonist_count(3, &with_error(light, -0.9), 4, 0.2, 1.0),
        3
    );
    // A decrease never undercuts the force match: at 80 N two are needed.
    let heavy = fm(80.0, 0.0, 50.0);
    assert_eq!(
        next_agonist_count(2, &with_error(heavy, -1.5), 4, 0.2, 1.0),
        2
    );
    // The force match raises from below whatever the band says.
    assert_eq!(
        next_agonist_count(1, &with_error(heavy, 0.0), 4, 0.2, 1.0),
        2
    );
    // Clamp: never above N, never below 1.
    assert_eq!(
        next_agonist_count(4, &with_error(light, 5.0), 4, 0.2, 1.0),
        4
    );
    assert_eq!(
        next_agonist_count(2, &with_error(light, 5.0), 2, 0.2, 1.0),
        2
    );
    assert_eq!(
        next_agonist_count(1, &with_error(light, -5.0), 4, 0.2, 1.0),
        1
    );
}

#[test]
fn antagonist_recruits_half_rounded_up_at_least_one() {
    assert_eq!(
        [1, 2, 3, 4].map(antagonist_count),
        [1, 1, 2, 2],
        "2 → 1 and 4 → 2 as in the paper"
    );
}

fn means(angle_deg: f32, error_deg: f32, force_n: f32) -> PeriodMeans {
    PeriodMeans {
        angle_deg,
        error_deg,
        force_n,
        pressure_a_mpa: 0.0,
        pressure_b_mpa: 0.0,
    }
}

#[test]
fn s_pma_and_d_pma_recruit_all_or_nothing() {
    let heavy = means(18.0, 5.0, 200.0);
    let prev = Recruitment::initial(Mode::DPma);
    for (mode, n, count) in [(Mode::SPma, 1, 1), (Mode::DPma, 2, 2)] {
        let cfg = config(mode, n);
        for m in [heavy, means(0.0, 0.0, 0.0), means(-18.0, -5.0, -200.0)] {
            let r = decide(&cfg, &Reference::default(), &m, &prev);
            assert_eq!((r.count(Side::A), r.count(Side::B)), (count, count));
        }
    }
}

#[test]
fn multi_pma_agonist_follows_the_load_and_the_band_is_signed_by_it() {
    let cfg = config(Mode::MultiPma, 4);
    let prev = Recruitment::initial(Mode::MultiPma);
    let r0 = Reference::default();
    // Side B bears the load (net force < 0). It lags in its own direction:
    // θ above θd, e = θd − θ = −1.5° → e_ag = +1.5° > δ → one more PMA on B.
    let light_b = means(-2.0, 0.0, -10.0);
    let base = decide(&cfg, &r0, &light_b, &prev);
    assert_eq!(base.agonist, Side::B);
    let lagging = decide(&cfg, &r0, &means(-2.0, -1.5, -10.0), &prev);
    assert_eq!(lagging.agonist_count, base.agonist_count + 1);
    // The same −1.5° error with A as agonist is an overshoot: no increase.
    let a_overshoot = decide(&cfg, &r0, &means(2.0, -1.5, 10.0), &prev);
    assert_eq!(a_overshoot.agonist, Side::A);
    assert_eq!(a_overshoot.agonist_count, 1);
}

#[test]
fn multi_pma_counts_the_antagonists_resistance_in_the_load() {
    let cfg = config(Mode::MultiPma, 4);
    let act = cfg.actuator;
    let prev = Recruitment::initial(Mode::MultiPma);
    // θ = 20°: one A PMA gives F(17.71 mm, 0.4) ≈ 62 N; the vented B PMA is
    // stretched to ε = −13.7 mm and resists with b(ε) ≈ 56 N.
    let single = act.max_force_n(Side::A, 20.0);
    let resist = act.force_n(act.contraction_mm(Side::B, 20.0), 0.0);
    assert!(single > 55.0 && single < 70.0, "{single}");
    assert!(resist > 45.0, "{resist}");
    // A net transducer force of 10 N alone would need one PMA; with the
    // antagonist's resistance F_l = 10 + resist → (1.2 F_l) > F → two.
    let r = decide(&cfg, &Reference::default(), &means(20.0, 0.0, 10.0), &prev);
    assert_eq!(
        (r.agonist, r.agonist_count, r.antagonist_count),
        (Side::A, 2, 1)
    );
}

#[test]
fn model_source_uses_gravity_and_dynamics() {
    let mut cfg = config(Mode::MultiPma, 4);
    cfg.load_force_source = LoadForceSource::Model;
    let prev = Recruitment::initial(Mode::MultiPma);
    // θ = −18°: gravity pulls towards 0 from below → B bears it, whatever the
    // transducer says (here 0).
    let r = decide(&cfg, &Reference::default(), &means(-18.0, 0.0, 0.0), &prev);
    assert_eq!(r.agonist, Side::B);
    assert_eq!(r.agonist_count, 2);
    // At 5° the load is light: one.
    let r = decide(&cfg, &Reference::default(), &means(5.0, 0.0, 0.0), &prev);
    assert_eq!((r.agonist, r.agonist_count), (Side::A, 1));
    // Zero load mass and no dynamics at θ = 0 → the tie keeps the previous agonist.
    cfg.load_model.load_mass_kg = 0.0;
    let prev_b = Recruitment {
        agonist: Side::B,
        ..prev
    };
    let r = decide(&cfg, &Reference::default(), &means(0.0, 0.0, 0.0), &prev_b);
    assert_eq!(r.agonist, Side::B);
}

#[test]
fn recruiter_decides_only_at_pwm_period_starts_from_the_period_means() {
    let cfg = config(Mode::MultiPma, 4);
    let mut rec = Recruiter::new(cfg.mode);
    let r0 = Reference::default();
    // Period 1: heavy load on A in every sample but the decision is made at
    // its start (from the first sample only, which is light).
    let light = means(0.0, 0.0, 5.0);
    let heavy = means(20.0, 0.0, 100.0);
    assert_eq!(rec.step(&cfg, &r0, &light, true).agonist_count, 1);
    for _ in 0..49 {
        assert_eq!(rec.step(&cfg, &r0, &heavy, false).agonist_count, 1);
    }
    // Period 2 starts: means of period 1 (49 heavy + 1 light) → recruit more.
    let n = rec.step(&cfg, &r0, &light, true).agonist_count;
    assert!(n >= 2, "{n}");
    let run_period = |rec: &mut Recruiter, m: &PeriodMeans| {
        for _ in 0..49 {
            rec.step(&cfg, &r0, m, false);
        }
        rec.step(&cfg, &r0, m, true)
    };
    // The count persists while the error stays within ±δ, even at a light load…
    let kept = run_period(&mut rec, &light);
    assert_eq!(kept.agonist_count, n, "persistent within the band");
    // …and falls by one per period while the agonist overshoots (e_ag < −δ).
    let overshoot = means(0.0, -1.5, 5.0);
    assert_eq!(run_period(&mut rec, &overshoot).agonist_count, n - 1);
    // Roles swap when the load does: B starts from the count it had as antagonist.
    let before = rec.current();
    let swapped = run_period(&mut rec, &means(-2.0, 0.0, -5.0));
    assert_eq!(swapped.agonist, Side::B);
    assert_eq!(swapped.agonist_count, before.count(Side::B));
    assert_eq!(
        swapped.count(Side::A),
        antagonist_count(swapped.agonist_count)
    );
}
