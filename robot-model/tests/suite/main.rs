//! The crate's test suite, one binary: kinematics, derivatives, grip, geometry, loading.

mod convex;
mod derivatives;
mod geometry;
mod grip;
mod kinematics;
mod loading;
mod solids;

/// A small deterministic generator (splitmix64), so that "random postures" are reproducible.
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }

    /// A posture uniform within the arm's limits.
    pub fn posture(&mut self, arm: &robot_model::ArmModel) -> [f64; 11] {
        let (lo, up) = (arm.lower(), arm.upper());
        std::array::from_fn(|i| self.uniform(lo[i], up[i]))
    }
}

/// `|a - b|` in the max norm.
pub fn max_diff(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

/// Degrees to radians, element-wise.
pub fn rad<const N: usize>(deg: [f64; N]) -> [f64; N] {
    deg.map(f64::to_radians)
}
