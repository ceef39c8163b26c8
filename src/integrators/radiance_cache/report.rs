//! What a radiance-cache render reports: its cache, per-material decisions,
//! lookups and time per phase (stats JSON, the record-placement view).

use super::band_pilot::PilotEstimate;
use super::vertex_sample_pilot::{VertexSampleEstimate, VertexSamplePrediction};
use crate::cache::overture::FinalPassStats;
use crate::cache::radiance::{MaterialShading, RadianceCache, RadianceFillReport, ShadingMode};
use crate::cache::temporal::TemporalReport;

/// What the radiance cache did during a render (stats JSON, debug view).
#[derive(Debug)]
pub struct RadianceCacheReport {
    pub cache: RadianceCache,
    pub fill: RadianceFillReport,
    pub materials: Vec<(String, MaterialShadingSummary)>,
    pub lookups: u64,
    pub hits: u64,
    pub negative_clamps: u64,
    /// Mean (Σw)²/Σw² of camera-vertex Table lookups per band count.
    pub effective_records: Vec<(usize, f64)>,
    pub bake_seconds: f64,
    pub pilot_seconds: f64,
    pub overture_seconds: f64,
    /// The vertex-sample pilot's (`vertex_sample_pilot.rs`).
    pub vertex_sample_seconds: f64,
    /// Its model's prediction (`--vertex-samples auto`).
    pub vertex_sample_prediction: Option<VertexSamplePrediction>,
    pub final_seconds: f64,
    /// Rays spent filling, cumulated over the cache files it started from.
    pub fill_rays: u64,
    /// Whether every overture pass of this view is merged.
    pub overture_complete: bool,
    /// The temporal update of a carried cache (`cache/temporal.rs`).
    pub temporal: Option<Box<TemporalReport>>,
    /// Each material's shading (what a carried cache is rendered with next).
    pub shading: Vec<MaterialShading>,
}

/// Per-material summary for the stats.
#[derive(Clone, Debug, serde::Serialize)]
pub struct MaterialShadingSummary {
    pub mode: ShadingMode,
    /// 0: path traced.
    pub bands: usize,
    pub projection_error: f64,
    /// π c(0) / albedo(0) of the lower envelope a Lambertian split caches
    /// (absent: no envelope; an analytic part or none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub envelope_albedo_fraction: Option<f32>,
    /// The band pilot's measurement (candidates with pilot sites only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pilot: Option<PilotEstimate>,
    /// Estimates per camera vertex the cache does not serve (k).
    pub vertex_samples: u32,
    /// The vertex-sample pilot's measurement (materials it estimated k for).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vertex_sample_pilot: Option<VertexSampleEstimate>,
    /// Fingerprint of its HSH table(s) (cache files; empty: none).
    #[serde(skip)]
    pub table_hash: String,
}

impl RadianceCacheReport {
    pub fn to_json(&self) -> serde_json::Value {
        let last = FinalPassStats {
            lookups: self.lookups,
            hits: self.hits,
            seconds: self.final_seconds,
        };
        let mut map = self.fill.stats_json(
            self.cache.records.len(),
            self.cache.memory_bytes(),
            self.overture_seconds,
            last,
        );
        let per_bands: serde_json::Map<String, serde_json::Value> = self
            .cache
            .records_per_bands()
            .iter()
            .enumerate()
            .filter(|(_, &c)| c > 0)
            .map(|(b, &c)| (b.to_string(), c.into()))
            .collect();
        let depth2 = self.cache.records.iter().filter(|r| r.depth == 2).count();
        let own = serde_json::json!({
            "rotation": self.cache.rotation,
            "records_per_bands": per_bands,
            "records_depth_2": depth2,
            "negative_radiance_clamps": self.negative_clamps,
            "lookup_effective_records": self
                .effective_records
                .iter()
                .map(|(b, n)| (b.to_string(), serde_json::Value::from(*n)))
                .collect::<serde_json::Map<_, _>>(),
            "seconds_bake": self.bake_seconds,
            "seconds_pilot": self.pilot_seconds,
            "seconds_vertex_sample_pilot": self.vertex_sample_seconds,
            "vertex_sample_prediction": self.vertex_sample_prediction,
            "materials": self.materials.iter().map(|(n, s)| {
                let mut m = serde_json::json!({ "name": n });
                if let (Some(m), serde_json::Value::Object(s)) = (m.as_object_mut(), serde_json::json!(s)) {
                    m.extend(s);
                }
                m
            }).collect::<Vec<_>>(),
        });
        if let serde_json::Value::Object(own) = own {
            map.extend(own);
        }
        if let Some(t) = &self.temporal {
            map.insert("temporal".into(), t.to_json());
        }
        serde_json::Value::Object(map)
    }
}
