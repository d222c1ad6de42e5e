//! Sensor models for ATLAS_STATE: per channel white noise, a constant bias
//! and a delay (DESIGN §6), from the scenario's [`scenario::SensorNoise`].
//! The random stream comes from the scenario seed, so runs repeat exactly.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scenario::{Channel, SensorNoise};

/// One channel of `n` values delayed by a whole number of ticks, with noise
/// and bias added on read. Storage is allocated once.
#[derive(Clone, Debug)]
pub struct SensorChannel {
    channel: Channel,
    delay_ticks: usize,
    ring: Vec<Vec<f64>>,
    head: usize,
    filled: usize,
}

impl SensorChannel {
    pub fn new(channel: Channel, enabled: bool, n: usize, dt: f64) -> Self {
        let channel = if enabled {
            channel
        } else {
            Channel::new(0.0, 0.0, 0.0)
        };
        let delay_ticks = (channel.delay / dt).round().max(0.0) as usize;
        SensorChannel {
            channel,
            delay_ticks,
            ring: vec![vec![0.0; n]; delay_ticks + 1],
            head: 0,
            filled: 0,
        }
    }

    /// Pushes this tick's true values and writes the sensed ones into `out`.
    /// Until the delay line has filled, the oldest sample is repeated.
    pub fn sense(&mut self, truth: &[f64], rng: &mut ChaCha8Rng, out: &mut [f64]) {
        let len = self.ring.len();
        self.head = (self.head + 1) % len;
        self.ring[self.head].copy_from_slice(truth);
        self.filled = (self.filled + 1).min(len);
        let back = self.delay_ticks.min(self.filled - 1);
        let read = &self.ring[(self.head + len - back) % len];
        for (o, v) in out.iter_mut().zip(read) {
            *o = v + self.channel.bias + gaussian(rng) * self.channel.std;
        }
    }

    pub fn reset(&mut self) {
        self.filled = 0;
    }
}

/// A standard normal sample (Box-Muller; one of the pair is dropped, which
/// keeps the stream simple and deterministic).
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// All ATLAS_STATE sensor channels.
#[derive(Clone, Debug)]
pub struct Sensors {
    pub joint_position: SensorChannel,
    pub joint_velocity: SensorChannel,
    pub joint_effort: SensorChannel,
    /// Orientation error as a small rotation vector, per axis (no delay).
    pub imu_orientation: SensorChannel,
    /// The orientation's delay line, on the quaternion (w, x, y, z).
    pub imu_orientation_delay: SensorChannel,
    pub imu_angular_velocity: SensorChannel,
    pub imu_linear_acceleration: SensorChannel,
    /// Force then torque per foot: [LEFT, RIGHT].
    pub foot_force: [SensorChannel; 2],
    pub foot_torque: [SensorChannel; 2],
    pub rng: ChaCha8Rng,
}

impl Sensors {
    pub fn new(noise: &SensorNoise, joints: usize, dt: f64, seed: u64) -> Self {
        let on = noise.enabled;
        let ch = |c: Channel, n: usize| SensorChannel::new(c, on, n, dt);
        Sensors {
            joint_position: ch(noise.joint_position, joints),
            joint_velocity: ch(noise.joint_velocity, joints),
            joint_effort: ch(noise.joint_effort, joints),
            imu_orientation: ch(
                Channel {
                    delay: 0.0,
                    ..noise.imu_orientation
                },
                3,
            ),
            imu_orientation_delay: ch(Channel::new(0.0, 0.0, noise.imu_orientation.delay), 4),
            imu_angular_velocity: ch(noise.imu_angular_velocity, 3),
            imu_linear_acceleration: ch(noise.imu_linear_acceleration, 3),
            foot_force: [ch(noise.foot_force, 3), ch(noise.foot_force, 3)],
            foot_torque: [ch(noise.foot_torque, 3), ch(noise.foot_torque, 3)],
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5e45_0e55),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_bias_and_noise_statistics() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut c = SensorChannel::new(Channel::new(0.0, 0.5, 0.003), true, 1, 1e-3);
        let mut out = [0.0];
        let mut seen = Vec::new();
        for k in 0..6 {
            c.sense(&[k as f64], &mut rng, &mut out);
            seen.push(out[0]);
        }
        // 3 ticks late (the first sample repeated until then), plus the bias.
        assert_eq!(seen, vec![0.5, 0.5, 0.5, 0.5, 1.5, 2.5]);

        let mut c = SensorChannel::new(Channel::new(2.0, 0.0, 0.0), true, 1, 1e-3);
        let n = 20000;
        let (mut sum, mut sq) = (0.0, 0.0);
        for _ in 0..n {
            c.sense(&[0.0], &mut rng, &mut out);
            sum += out[0];
            sq += out[0] * out[0];
        }
        let mean = sum / n as f64;
        let std = (sq / n as f64 - mean * mean).sqrt();
        assert!(mean.abs() < 0.05, "mean {mean}");
        assert!((std - 2.0).abs() < 0.05, "std {std}");
    }

    #[test]
    fn disabled_noise_passes_the_truth() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut c = SensorChannel::new(Channel::new(1.0, 1.0, 0.01), false, 2, 1e-3);
        let mut out = [0.0; 2];
        c.sense(&[3.0, 4.0], &mut rng, &mut out);
        assert_eq!(out, [3.0, 4.0]);
    }
}
