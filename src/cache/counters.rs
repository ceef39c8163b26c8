//! Lookup counters of both caches' final passes. Atomic, because every
//! render thread counts; sums commute, so the totals do not depend on the
//! thread count (pbrt-v4's `STAT_COUNTER`, without the globals).

use std::sync::atomic::{AtomicU64, Ordering};

use crate::hsh::MAX_BANDS;

/// What a final pass's lookups found.
#[derive(Debug, Default)]
pub struct LookupCounters {
    pub lookups: AtomicU64,
    pub hits: AtomicU64,
    /// Shaded values clamped at zero in some channel (HSH ringing).
    pub negative_clamps: AtomicU64,
    /// Per band count, camera-vertex (depth 1) hits of Table materials and
    /// the sum of their effective record counts (Σw)²/Σw² in 1/1024 units
    /// (integers, so the sum commutes). Radiance cache only.
    pub effective: [(AtomicU64, AtomicU64); MAX_BANDS + 1],
}

impl LookupCounters {
    /// Count a lookup outcome.
    #[inline]
    pub fn count(&self, hit: bool) {
        self.lookups.fetch_add(1, Ordering::Relaxed);
        if hit {
            self.hits.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Count a camera-vertex lookup of `bands`-band records that hit.
    #[inline]
    pub fn count_effective(&self, bands: usize, effective_records: f32) {
        let (hits, sum) = &self.effective[bands.min(MAX_BANDS)];
        hits.fetch_add(1, Ordering::Relaxed);
        sum.fetch_add((effective_records * 1024.0) as u64, Ordering::Relaxed);
    }

    /// Mean effective record count per band count (those with lookups).
    pub fn mean_effective(&self) -> Vec<(usize, f64)> {
        self.effective
            .iter()
            .enumerate()
            .filter_map(|(bands, (hits, sum))| {
                let n = hits.load(Ordering::Relaxed);
                (n > 0).then(|| {
                    (
                        bands,
                        sum.load(Ordering::Relaxed) as f64 / 1024.0 / n as f64,
                    )
                })
            })
            .collect()
    }

    /// (lookups, hits) so far.
    pub fn totals(&self) -> (u64, u64) {
        (
            self.lookups.load(Ordering::Relaxed),
            self.hits.load(Ordering::Relaxed),
        )
    }
}
