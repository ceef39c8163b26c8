//! Deterministic per-pixel sample streams.
//!
//! A [`Sampler`] is a padded Owen-scrambled Sobol sequence (Burley, "Practical
//! Hash-based Owen Scrambling", JCGT 9(4), 2020; the padding as in pbrt-v4's
//! `PaddedSobolSampler`): each request uses the first Sobol dimensions (one
//! SIMD evaluation of dimensions 0–3 for [`Sampler::next_4d`]) with its own seed
//! hashed from (render seed, pixel, request index). The first two dimensions of
//! every request are therefore a well-stratified 2D point set over the pixel's
//! samples, requests are mutually independent, and there is no limit on path
//! depth. Put the most important 2D sample of a request in its components 0 and 1. The value depends only on (seed, pixel, sample index, request
//! index) — never on the thread or tile that draws it — which makes images
//! reproducible for any thread count.

use glam::Vec2;

/// Sobol samples per scramble seed supported by `sobol_burley` (2^16).
const SOBOL_MAX_INDEX: u32 = 1 << 16;
/// Separates [`Sampler::fork`]'s streams from the parent's requests.
const FORK_SALT: u32 = 0x666f_726b;

/// 32-bit integer hash (Wellons' `lowbias32`, 2018): full avalanche, cheap.
#[inline]
pub fn hash_u32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

/// Hash combining two words.
#[inline]
pub fn hash2(a: u32, b: u32) -> u32 {
    hash_u32(a ^ hash_u32(b).wrapping_add(0x9e37_79b9))
}

/// `sobol_burley::sample_4d(index, 0, seed)`, composed from the crate's
/// `parts` with the Sobol matrix product by table: Sobol points are linear
/// over GF(2) in the index bits, so the direction-vector XOR over the 16
/// bits the crate uses (the top ones of the reversed, shuffled index) is
/// the XOR of two 256-entry tables, one per byte, made once with
/// `parts::sobol_int4_rev` — instead of a loop over the set bits. Same
/// values bit for bit (test `four_d_matches_scalar_dimensions`).
#[inline]
fn sobol_4d(index: u32, seed: u32) -> [f32; 4] {
    use sobol_burley::parts::{hash, hash_int4, owen_scramble_int4_rev, owen_scramble_rev, Int4};
    // The shuffle and the per-lane scramble keys of `sample_4d` (dimension set 0).
    let shuffled = owen_scramble_rev(index.reverse_bits(), hash(seed ^ 0x79c6_8e4a));
    let tables = sobol_tables();
    let sobol: Int4 = Int4::from(tables[0][(shuffled >> 24) as usize])
        ^ Int4::from(tables[1][((shuffled >> 16) & 0xff) as usize]);
    let scramble = Int4::from([seed.wrapping_mul(0x9c8f_2d3b); 4])
        ^ Int4::from([0x912f_69ba, 0x174f_18ab, 0x691e_72ca, 0xb40c_c1b8]);
    owen_scramble_int4_rev(sobol, hash_int4(scramble))
        .reverse_bits()
        .to_f32_norm()
}

/// The byte tables of [`sobol_4d`]: entry b of table k is the Sobol point
/// (dimensions 0–3, reversed bits) of the reversed index with byte b at
/// bits 24 − 8k … 31 − 8k and zeros elsewhere.
fn sobol_tables() -> &'static [[[u32; 4]; 256]; 2] {
    static TABLES: std::sync::OnceLock<Box<[[[u32; 4]; 256]; 2]>> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let mut t = Box::new([[[0u32; 4]; 256]; 2]);
        for (k, table) in t.iter_mut().enumerate() {
            for (b, entry) in table.iter_mut().enumerate() {
                *entry = sobol_burley::parts::sobol_int4_rev((b as u32) << (24 - 8 * k), 0).into();
            }
        }
        t
    })
}

/// Sample stream of one pixel sample (one camera path).
#[derive(Clone, Copy, Debug)]
pub struct Sampler {
    pixel_seed: u32,
    index: u32,
    request: u32,
}

impl Sampler {
    /// Stream for sample `sample_index` of the pixel with linear index `pixel`
    /// under render seed `seed`. `domain` separates independent uses of the same
    /// pixel (e.g. the camera pass and a cache's gather rays).
    #[inline]
    pub fn new(seed: u64, domain: u32, pixel: u32, sample_index: u32) -> Sampler {
        let s = hash2(seed as u32, (seed >> 32) as u32);
        let block = sample_index / SOBOL_MAX_INDEX;
        let pixel_seed = hash2(hash2(hash2(s, domain), pixel), block);
        Sampler {
            pixel_seed,
            index: sample_index % SOBOL_MAX_INDEX,
            request: 0,
        }
    }

    #[inline]
    fn next_seed(&mut self) -> u32 {
        let r = self.request;
        self.request += 1;
        hash2(self.pixel_seed, r)
    }

    /// One number in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        let seed = self.next_seed();
        sobol_burley::sample(self.index, 0, seed)
    }

    /// Four numbers in [0, 1)⁴ (Sobol dimensions 0–3 of one scrambled sequence);
    /// components (0, 1) are stratified together like [`Sampler::next_2d`].
    #[inline]
    pub fn next_4d(&mut self) -> [f32; 4] {
        let seed = self.next_seed();
        sobol_4d(self.index, seed)
    }

    /// Stream `stream` of this sample, independent of this one and of the
    /// other streams, for a sub-path whose request count varies (a split
    /// vertex's extra estimates, `integrators::radiance_cache`). Its requests
    /// are numbered from 0 and its scrambles depend on the pixel and `stream`
    /// alone, so request r of stream j is stratified across the pixel's
    /// samples however many requests the parent or earlier streams used
    /// (drawn from the parent, an estimate would start at a request that
    /// varies per sample and lose the stratification).
    #[inline]
    pub fn fork(&self, stream: u32) -> Sampler {
        Sampler {
            pixel_seed: hash2(hash2(self.pixel_seed, FORK_SALT), stream),
            index: self.index,
            request: 0,
        }
    }

    /// Two numbers in [0, 1)², stratified together across the pixel's samples.
    /// (Dimensions 0 and 1 of one 4D evaluation: the values `sample` gives
    /// per dimension, at half the cost of two scalar evaluations.)
    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let [x, y, ..] = self.next_4d();
        Vec2::new(x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_in_range() {
        let mut a = Sampler::new(7, 0, 123, 5);
        let mut b = Sampler::new(7, 0, 123, 5);
        for _ in 0..100 {
            let (x, y) = (a.next_2d(), b.next_2d());
            assert_eq!(x, y);
            assert!(x.x >= 0.0 && x.x < 1.0 && x.y >= 0.0 && x.y < 1.0);
        }
        let mut c = Sampler::new(8, 0, 123, 5);
        assert_ne!(Sampler::new(7, 0, 123, 5).next_1d(), c.next_1d());
    }

    /// The table-based 4D evaluation `next_2d` and `next_4d` use gives
    /// exactly the crate's `sample_4d`, and per dimension its scalar `sample`
    /// (so `next_2d`, two lanes of it, draws what two scalar calls would).
    #[test]
    fn four_d_matches_scalar_dimensions() {
        // Every index the sampler uses, each under its own seed.
        for index in 0..SOBOL_MAX_INDEX {
            let seed = hash_u32(index.wrapping_mul(7919));
            let four = sobol_4d(index, seed);
            assert_eq!(
                four,
                sobol_burley::sample_4d(index, 0, seed),
                "index {index}"
            );
            for (d, v) in four.iter().enumerate() {
                assert_eq!(*v, sobol_burley::sample(index, d as u32, seed));
            }
        }
        let a = Sampler::new(3, 1, 9, 17).next_4d();
        let b = Sampler::new(3, 1, 9, 17).next_2d();
        assert_eq!((a[0], a[1]), (b.x, b.y));
    }

    /// A fork's requests keep the stratification whatever the parent drew
    /// before forking (here a per-sample varying count), and forks differ
    /// from each other and from the parent.
    #[test]
    fn forks_are_stratified_and_independent() {
        let mut seen = [false; 16];
        for i in 0..16 {
            let mut parent = Sampler::new(1, 0, 42, i);
            for _ in 0..(i % 5) {
                parent.next_4d();
            }
            let u = parent.fork(3).next_2d();
            let cell = (u.x * 4.0) as usize + 4 * (u.y * 4.0) as usize;
            assert!(!seen[cell], "cell {cell} hit twice");
            seen[cell] = true;
        }
        let parent = Sampler::new(1, 0, 42, 0);
        let a = parent.fork(0).next_1d();
        assert_ne!(a, parent.fork(1).next_1d());
        assert_ne!(a, Sampler::new(1, 0, 42, 0).next_1d());
    }

    #[test]
    fn two_d_is_stratified() {
        let mut seen = [false; 16];
        for i in 0..16 {
            let u = Sampler::new(1, 0, 42, i).next_2d();
            let cell = (u.x * 4.0) as usize + 4 * (u.y * 4.0) as usize;
            assert!(!seen[cell], "cell {cell} hit twice");
            seen[cell] = true;
        }
    }
}
