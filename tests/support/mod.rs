//! Helpers shared by the integration tests (one folder, included by each
//! test crate as `mod support;`): a deterministic random number generator,
//! the chi-square goodness-of-fit harness ([`chi2`]), the binary's runner ([`cli`]), small analytic
//! scenes ([`scenes`]) and the third-party data folder ([`data`]).

// Each test crate uses a subset of these helpers.
#![allow(dead_code)]

pub mod chi2;
pub mod cli;
pub mod data;
pub mod scenes;

/// PCG32 (XSH-RR, 64-bit state; M. E. O'Neill, "PCG: A Family of Simple Fast
/// Space-Efficient Statistically Good Algorithms for Random Number
/// Generation", HMC-CS-2014-0905). Independent uniform numbers with a fixed
/// seed: the chi-square test assumes i.i.d. samples, which a stratified or
/// low-discrepancy stream (the renderer's `Sampler`) is not — it would make
/// the statistic too small and the test blind.
#[derive(Clone, Debug)]
pub struct Pcg32 {
    state: u64,
    increment: u64,
}

impl Pcg32 {
    const MULTIPLIER: u64 = 6_364_136_223_846_793_005;

    /// Generator for `seed` on stream `stream` (the reference `pcg32_srandom_r`).
    pub fn new(seed: u64, stream: u64) -> Pcg32 {
        let mut rng = Pcg32 {
            state: 0,
            increment: (stream << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(seed);
        rng.next_u32();
        rng
    }

    /// Next 32 uniformly distributed bits.
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(Self::MULTIPLIER)
            .wrapping_add(self.increment);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in [0, 1) with 24 random bits (every value exactly representable).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }

    /// Uniform in [0, 1)².
    pub fn next_vec2(&mut self) -> glam::Vec2 {
        let x = self.next_f32();
        glam::Vec2::new(x, self.next_f32())
    }
}
