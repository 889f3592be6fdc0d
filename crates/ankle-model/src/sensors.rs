//! Sensor models: the quadrature encoder and the force transducer.

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64Mcg;

use crate::params::{ParamsError, SensorParams};

/// Incremental encoder (GTH08: 2500 lines, quadrature → 10 000 counts per
/// revolution), zeroed at θ = 0.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Encoder {
    counts_per_rev: u32,
    glitch_offset_counts: i32,
}

impl Encoder {
    /// An encoder with `counts_per_rev` counts per revolution and no glitch.
    pub fn new(counts_per_rev: u32) -> Self {
        Self {
            counts_per_rev,
            glitch_offset_counts: 0,
        }
    }

    /// Counts per revolution.
    pub fn counts_per_rev(&self) -> u32 {
        self.counts_per_rev
    }

    /// Counts for the angle: round(θ / 2π · counts_per_rev) + glitch offset
    /// (saturating at the i32 range).
    pub fn counts(&self, angle_rad: f64) -> i32 {
        let ideal = (angle_rad / core::f64::consts::TAU * f64::from(self.counts_per_rev)).round();
        // `as` saturates for out-of-range floats and maps NaN to 0.
        (ideal as i32).saturating_add(self.glitch_offset_counts)
    }

    /// The angle a count stands for, rad.
    pub fn angle_rad(&self, counts: i32) -> f64 {
        f64::from(counts) / f64::from(self.counts_per_rev) * core::f64::consts::TAU
    }

    /// Adds a constant offset to every reading (fault injection: lost counts).
    pub fn set_glitch_offset_counts(&mut self, offset_counts: i32) {
        self.glitch_offset_counts = offset_counts;
    }

    /// The glitch offset in force, counts.
    pub fn glitch_offset_counts(&self) -> i32 {
        self.glitch_offset_counts
    }
}

/// Force transducer on the drive: reads the net tendon force F_A − F_B plus
/// a bias and Gaussian noise from a seeded PCG generator, so that a run is
/// reproducible from its seed. It can be frozen (fault injection): it then
/// repeats its last reading.
#[derive(Debug, Clone)]
pub struct ForceSensor {
    bias_n: f64,
    noise: Normal<f64>,
    rng: Pcg64Mcg,
    frozen: bool,
    last_reading_n: f64,
}

impl ForceSensor {
    /// A sensor with the given bias (N), noise standard deviation (N) and seed.
    pub fn new(bias_n: f64, noise_std_n: f64, seed: u64) -> Result<Self, ParamsError> {
        let bad_noise = ParamsError {
            field: "sensors.force_noise_std_n",
            value: noise_std_n,
            reason: "must be finite and >= 0",
        };
        if !(noise_std_n.is_finite() && noise_std_n >= 0.0) {
            return Err(bad_noise);
        }
        let noise = Normal::new(0.0, noise_std_n).map_err(|_| bad_noise)?;
        if !bias_n.is_finite() {
            return Err(ParamsError {
                field: "sensors.force_bias_n",
                value: bias_n,
                reason: "must be finite",
            });
        }
        Ok(Self {
            bias_n,
            noise,
            rng: Pcg64Mcg::seed_from_u64(seed),
            frozen: false,
            last_reading_n: bias_n,
        })
    }

    /// One reading of the true net force `net_force_n` (F_A − F_B), N.
    pub fn read_n(&mut self, net_force_n: f64) -> f64 {
        if !self.frozen {
            self.last_reading_n = net_force_n + self.bias_n + self.noise.sample(&mut self.rng);
        }
        self.last_reading_n
    }

    /// Freezes (`true`) or releases (`false`) the output.
    pub fn set_frozen(&mut self, frozen: bool) {
        self.frozen = frozen;
    }

    /// True while frozen.
    pub fn is_frozen(&self) -> bool {
        self.frozen
    }

    /// Restarts the noise sequence from `seed`.
    pub fn reseed(&mut self, seed: u64) {
        self.rng = Pcg64Mcg::seed_from_u64(seed);
    }
}

/// Both sensors, built from the profile's [`SensorParams`].
#[derive(Debug, Clone)]
pub struct Sensors {
    /// The ankle encoder.
    pub encoder: Encoder,
    /// The force transducer.
    pub force: ForceSensor,
}

impl Sensors {
    /// Sensors for `params`, the force noise seeded with `seed`.
    pub fn new(params: &SensorParams, seed: u64) -> Result<Self, ParamsError> {
        Ok(Self {
            encoder: Encoder::new(params.encoder_counts_per_rev),
            force: ForceSensor::new(params.force_bias_n, params.force_noise_std_n, seed)?,
        })
    }
}
