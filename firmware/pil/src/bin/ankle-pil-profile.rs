//! `ankle-pil-profile`: where the control core's instructions go on the
//! Cortex-M3 — a per-part instruction profile under QEMU (`lm3s6965evb`,
//! `-icount shift=0`, SysTick at 5 instructions per count, as `ankle-pil`).
//!
//! 1. The soft-float primitives and `libm` functions the core calls.
//! 2. The parts of the model-based law (`ankle_firmware::law::model_based`)
//!    with the readings of a tracking ankle.
//! 3. `Controller::step` for 12 s of θd = 20 sin t (multi-pma-4, both laws)
//!    in open loop: the encoder follows θd with a 50 ms lag, force and
//!    pressures vary smoothly (the criterion bench's synthetic board) —
//!    median / p99 / max per kind of period, without the daemon and the
//!    plant (the telemetry encoding of `Mcu::step` is not in it: `pil-bench`
//!    gives the figures of record).
//!
//! Run (after `scripts/cross-build.sh`):
//! `qemu-system-arm -machine lm3s6965evb -cpu cortex-m3 -nographic
//! -semihosting-config enable=on,target=native -icount shift=0 -kernel
//! firmware/target/thumbv7m-none-eabi/release/ankle-pil-profile`
//! (`docs/firmware.md`, "Where the instructions go").

#![no_std]
#![no_main]

#[path = "../hw.rs"]
#[allow(dead_code)]
mod hw;

use core::hint::black_box;

use ankle_firmware::law::model_based::{Drive, feedforward_torque_nm};
use ankle_firmware::{
    Board, ControlConfig, ControlLaw, Controller, ControllerKind, HoldingDutyTable, LawInput,
    LoadEstimator, Mode, ModelLaw, Parametric, Side, Trajectory,
};
use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use lm3s6965 as _;

/// Instructions `f` takes (SysTick around it, less the empty measurement).
fn cost<R>(mut f: impl FnMut() -> R) -> u32 {
    let measure = |f: &mut dyn FnMut()| {
        let t0 = hw::cycle_counter_now();
        f();
        t0.wrapping_sub(hw::cycle_counter_now()) & 0x00FF_FFFF
    };
    let empty = measure(&mut || {});
    let ticks = measure(&mut || {
        black_box(f());
    });
    ticks.saturating_sub(empty) * hw::INSTRUCTIONS_PER_TICK
}

fn line(label: &str, instructions: u32) {
    hprintln!("  {:<44} {:>6}", label, instructions);
}

fn primitives() {
    hprintln!("soft-float and libm (instructions per call)");
    let (a, b) = (black_box(0.731_f32), black_box(1.913_f32));
    let (x, y) = (black_box(0.731_f64), black_box(1.913_f64));
    line("f32 add", cost(|| black_box(a) + black_box(b)));
    line("f32 mul", cost(|| black_box(a) * black_box(b)));
    line("f32 div", cost(|| black_box(a) / black_box(b)));
    line("f64 add", cost(|| black_box(x) + black_box(y)));
    line("f64 mul", cost(|| black_box(x) * black_box(y)));
    line("f32 → u16 (as)", cost(|| black_box(b * 100.0) as u16));
    line("roundf", cost(|| libm::roundf(black_box(b))));
    line("sqrtf", cost(|| libm::sqrtf(black_box(b))));
    line("powf", cost(|| libm::powf(black_box(a), black_box(1.4286))));
    for arg in [0.3_f32, 1.0, 3.0, 8.0] {
        let v = black_box(arg);
        hprintln!("  x = {}", arg);
        line("  libm::sinf", cost(|| libm::sinf(black_box(v))));
        line("  libm::cosf", cost(|| libm::cosf(black_box(v))));
        line("  libm::sincosf", cost(|| libm::sincosf(black_box(v))));
        line("  trig::sin", cost(|| ankle_firmware::trig::sin(black_box(v))));
        line("  trig::sincos", cost(|| ankle_firmware::trig::sincos(black_box(v))));
    }
}

fn tracking_input<'a>(
    cfg: &'a ControlConfig,
    trajectory: &'a Trajectory,
    t_s: f32,
    period_start: bool,
) -> LawInput<'a> {
    let reference = trajectory.reference(t_s);
    LawInput {
        config: cfg,
        trajectory,
        t_s,
        reference,
        stopping: false,
        angle_deg: reference.angle_deg - 0.3,
        velocity_deg_s: reference.velocity_deg_s,
        force_n: 40.0,
        pressure_a_mpa: 0.25,
        pressure_b_mpa: 0.0,
        pwm_period_start: period_start,
    }
}

fn sine_12s() -> Trajectory {
    Trajectory::Parametric(Parametric::Sine {
        amplitude_deg: 20.0,
        omega_rad_s: 1.0,
        offset_deg: 0.0,
        duration_s: 12.0,
    })
}

fn model_parts() {
    hprintln!("model-based law, its parts (θd = 20 sin t at t = 8 s)");
    let mut cfg = ControlConfig::paper(Mode::MultiPma, 4);
    cfg.controller = ControllerKind::ModelBased;
    let trajectory = sine_12s();
    let t = black_box(8.0_f32);
    line(
        "trajectory.reference (sine)",
        cost(|| trajectory.reference(black_box(t))),
    );
    let input = tracking_input(&cfg, &trajectory, t, false);
    let mut est = LoadEstimator::new(cfg.load_model, 2.0, 1e-3, 5.0);
    line(
        "LoadEstimator::update",
        cost(|| est.update(input.angle_deg, input.velocity_deg_s, 40.0, -3.0, 0.045)),
    );
    line("LoadEstimator::load_model", cost(|| est.load_model()));
    let load = est.load_model();
    let reference = input.reference;
    line(
        "feedforward_torque_nm",
        cost(|| feedforward_torque_nm(&load, black_box(&reference))),
    );
    line(
        "LoadEstimator::required_torque_nm",
        cost(|| est.required_torque_nm(black_box(reference.angle_deg), 3.0, -5.0)),
    );
    let drive = Drive::new(&cfg.actuator, &cfg.model_tuning);
    line(
        "Drive::allocate",
        cost(|| drive.allocate(black_box(1.2), 15.0, [2, 1], [0.25, 0.0])),
    );
    let table = HoldingDutyTable::new(0.4);
    line(
        "HoldingDutyTable::duty",
        cost(|| table.duty(black_box(0.23))),
    );
    let mut law = ModelLaw::new(&cfg);
    law.update(&tracking_input(&cfg, &trajectory, 7.9, true));
    line(
        "ModelLaw::update, control period",
        cost(|| law.update(&tracking_input(&cfg, &trajectory, 8.0, false))),
    );
    line(
        "ModelLaw::update, recruitment period",
        cost(|| law.update(&tracking_input(&cfg, &trajectory, 8.05, true))),
    );
    line(
        "  tracking_input itself (reference)",
        cost(|| tracking_input(&cfg, &trajectory, black_box(8.0), false)),
    );
}

/// The criterion bench's synthetic board: θ follows 19 sin(t − 0.05).
struct SyntheticBoard {
    now_us: u64,
    counts: i32,
    force_n: f32,
    pressure_mpa: [f32; 2],
}

impl SyntheticBoard {
    fn advance(&mut self) {
        self.now_us += 1_000;
        let t = self.now_us as f32 * 1e-6;
        self.counts = (19.0 * libm::sinf(t - 0.05) / 0.036) as i32;
        let s = libm::sinf(t);
        self.force_n = 40.0 * s;
        self.pressure_mpa = [0.2 + 0.1 * s, 0.2 - 0.1 * s];
    }
}

impl Board for SyntheticBoard {
    fn set_valves(&mut self, mask_a: u8, mask_b: u8) {
        black_box((mask_a, mask_b));
    }
    fn encoder_counts(&mut self) -> i32 {
        self.counts
    }
    fn force_n(&mut self) -> f32 {
        self.force_n
    }
    fn pressure_mpa(&mut self, side: Side) -> f32 {
        match side {
            Side::A => self.pressure_mpa[0],
            Side::B => self.pressure_mpa[1],
        }
    }
    fn now_us(&self) -> u64 {
        self.now_us
    }
}

/// Median, p99 (nearest rank) and max of `v`, in place.
fn summary(v: &mut [u32]) -> (u32, u32, u32) {
    v.sort_unstable();
    let n = v.len();
    if n == 0 {
        return (0, 0, 0);
    }
    let rank = |p: usize| v[(n * p).div_ceil(100).clamp(1, n) - 1];
    (rank(50), rank(99), v[n - 1])
}

static mut CONTROL: [u32; 12_000] = [0; 12_000];
static mut RECRUIT: [u32; 300] = [0; 300];

fn controller_run(kind: ControllerKind, label: &str) {
    let mut cfg = ControlConfig::paper(Mode::MultiPma, 4);
    cfg.controller = kind;
    cfg.heartbeat_timeout_ms = 0;
    let Ok(mut ctl) = Controller::with_config(cfg) else {
        hprintln!("bad config");
        return;
    };
    if ctl.set_trajectory(sine_12s()).is_err() || ctl.arm().is_err() || ctl.start().is_err() {
        hprintln!("cannot start");
        return;
    }
    let mut board = SyntheticBoard {
        now_us: 999_000,
        counts: 0,
        force_n: 0.0,
        pressure_mpa: [0.0; 2],
    };
    // SAFETY-free access: the two buffers are used by this function only,
    // one call at a time (single-threaded, no interrupts).
    let control = unsafe_buffers::control();
    let recruit = unsafe_buffers::recruit();
    let (mut nc, mut nr) = (0usize, 0usize);
    let mut phase_max = [0u32; 50];
    for period in 0..12_000u32 {
        board.advance();
        let t0 = hw::cycle_counter_now();
        let out = ctl.step(&mut board);
        let ins = (t0.wrapping_sub(hw::cycle_counter_now()) & 0x00FF_FFFF)
            * hw::INSTRUCTIONS_PER_TICK;
        black_box(&out);
        if !out.sample.state.is_controlling() {
            break;
        }
        let phase = (period % 50) as usize;
        phase_max[phase] = phase_max[phase].max(ins);
        if period % 50 == 0 {
            if nr < recruit.len() {
                recruit[nr] = ins;
                nr += 1;
            }
        } else if nc < control.len() {
            control[nc] = ins;
            nc += 1;
        }
    }
    let (cm, cp, cx) = summary(&mut control[..nc]);
    let (rm, rp, rx) = summary(&mut recruit[..nr]);
    hprintln!(
        "  {:<12} control {:>6} / {:>6} / {:>6} ({} periods)   recruitment {:>6} / {:>6} / {:>6} ({})",
        label,
        cm,
        cp,
        cx,
        nc,
        rm,
        rp,
        rx,
        nr
    );
    hprintln!("    most per phase of the PWM period (0 = recruitment): {:?}", phase_max);
}

/// The two sample buffers, handed out as `&mut` (the only `unsafe` here).
mod unsafe_buffers {
    #![allow(unsafe_code)]
    pub fn control() -> &'static mut [u32; 12_000] {
        // SAFETY: called once per `controller_run`, whose borrow ends before
        // the next call; no interrupt handler touches it.
        unsafe { &mut *(&raw mut super::CONTROL) }
    }
    pub fn recruit() -> &'static mut [u32; 300] {
        // SAFETY: as `control`.
        unsafe { &mut *(&raw mut super::RECRUIT) }
    }
}

#[entry]
fn main() -> ! {
    let mut core = cortex_m::Peripherals::take().unwrap_or_else(|| hw::exit_plant_gone());
    hw::init_clocks();
    hw::start_cycle_counter(&mut core.SYST);
    primitives();
    model_parts();
    hprintln!("Controller::step, 12 s of 20 sin t, open loop (median / p99 / max)");
    controller_run(ControllerKind::Paper, "paper");
    controller_run(ControllerKind::ModelBased, "model-based");
    cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_SUCCESS);
    #[allow(clippy::empty_loop)]
    loop {}
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    hw::exit_plant_gone()
}
