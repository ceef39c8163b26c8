//! glTF 2.0 node animations (translation, rotation, scale) evaluated at a time t.
//!
//! # References
//! - Khronos, *glTF 2.0 Specification* (2021): §3.11 "Animations" (channels,
//!   samplers, key times strictly increasing, output counts, clamping outside
//!   the key range, nodes with a `matrix` cannot be animated) and Appendix C
//!   "Interpolation" (STEP, LINEAR with spherical linear interpolation for
//!   rotations, CUBICSPLINE Hermite splines with tangents scaled by the key
//!   interval).
//!
//! # Conventions
//! - [`AnimationSelection::All`] applies every animation at once; a later
//!   channel on the same node and path overrides an earlier one (file order).
//! - Channels targeting `weights` (morph targets) are skipped and counted.
//! - Rotations are normalised after interpolation; a rotation that cannot be
//!   normalised is left to the loader's check of the node transform.

use std::collections::HashMap;
use std::path::Path;

use glam::{Quat, Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::animation::util::ReadOutputs;
use gltf::animation::{Interpolation, Property};

use super::error::SceneError;
use super::gltf::{check_accessor, label};

/// Which of a file's animations to apply.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum AnimationSelection {
    /// Every animation at once (later channels override earlier ones).
    #[default]
    All,
    /// The animation with this index.
    Index(usize),
    /// The first animation with this name.
    Name(String),
}

/// Animated property of a node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Target {
    Translation,
    Rotation,
    Scale,
}

/// One sampler's keys: `values` holds xyz (w = 0) or quaternions xyzw; for
/// CUBICSPLINE three per key (in-tangent, value, out-tangent).
#[derive(Clone, Debug)]
struct Track {
    interpolation: Interpolation,
    times: Vec<f32>,
    values: Vec<Vec4>,
}

/// The node animations of one glTF file, ready to evaluate.
#[derive(Clone, Debug, Default)]
pub struct Animations {
    tracks: HashMap<(usize, Target), Track>,
    names: Vec<String>,
    duration: f32,
    skipped_morph_channels: usize,
}

impl Animations {
    /// Read and check the animations of `document` and keep those `selection`
    /// names. Errors name the file, the animation and the sampler.
    pub fn read(
        path: &Path,
        document: &gltf::Document,
        buffers: &[gltf::buffer::Data],
        selection: &AnimationSelection,
    ) -> Result<Animations, SceneError> {
        let invalid = |message: String| SceneError::Invalid {
            path: path.to_path_buf(),
            message,
        };
        let names: Vec<String> = document
            .animations()
            .map(|a| a.name().unwrap_or("").to_string())
            .collect();
        let chosen = match selection {
            AnimationSelection::All => None,
            AnimationSelection::Index(i) if *i < names.len() => Some(*i),
            AnimationSelection::Index(i) => {
                return Err(invalid(format!(
                    "animation {i} does not exist (the file has {})",
                    names.len()
                )))
            }
            AnimationSelection::Name(name) => match names.iter().position(|n| n == name) {
                Some(i) => Some(i),
                None => {
                    return Err(invalid(format!(
                        "no animation named {name:?} (the file has {}: {:?})",
                        names.len(),
                        names
                    )))
                }
            },
        };
        let mut animations = Animations {
            names,
            ..Animations::default()
        };
        for animation in document.animations() {
            if chosen.is_some_and(|i| i != animation.index()) {
                continue;
            }
            let what = label("animation", animation.index(), animation.name());
            for channel in animation.channels() {
                let target = match channel.target().property() {
                    Property::Translation => Target::Translation,
                    Property::Rotation => Target::Rotation,
                    Property::Scale => Target::Scale,
                    Property::MorphTargetWeights => {
                        animations.skipped_morph_channels += 1;
                        continue;
                    }
                };
                let sampler = channel.sampler();
                let at = format!("{what} sampler {}", sampler.index());
                let node = channel.target().node();
                if matches!(node.transform(), gltf::scene::Transform::Matrix { .. }) {
                    return Err(invalid(format!(
                        "{at}: targets node {} which has a matrix (glTF §3.11: such nodes cannot be animated)",
                        node.index()
                    )));
                }
                let track = read_track(&channel, target, buffers)
                    .map_err(|message| invalid(format!("{at}: {message}")))?;
                let last = track.times.last().copied().unwrap_or(0.0);
                animations.duration = animations.duration.max(last);
                animations.tracks.insert((node.index(), target), track);
            }
        }
        Ok(animations)
    }

    /// No animated node (none in the file, or only morph-target channels).
    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }

    /// Largest key time of the selected animations (0 when none).
    pub fn duration(&self) -> f32 {
        self.duration
    }

    /// Animations in the file (selected or not).
    pub fn count(&self) -> usize {
        self.names.len()
    }

    /// Names of the file's animations in index order (`""` when unnamed).
    pub fn names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// `weights` channels skipped (morph targets are not supported).
    pub fn skipped_morph_channels(&self) -> usize {
        self.skipped_morph_channels
    }

    /// Whether any selected channel targets `node`.
    pub fn is_animated(&self, node: usize) -> bool {
        [Target::Translation, Target::Rotation, Target::Scale]
            .iter()
            .any(|&target| self.tracks.contains_key(&(node, target)))
    }

    /// The node's translation, rotation and scale at time `t`: `rest` (the
    /// node's own T, R, S) with its animated paths replaced.
    pub fn node_trs(&self, node: usize, rest: (Vec3, Quat, Vec3), t: f32) -> (Vec3, Quat, Vec3) {
        let (mut translation, mut rotation, mut scale) = rest;
        if let Some(track) = self.tracks.get(&(node, Target::Translation)) {
            translation = track.sample(t, false).truncate();
        }
        if let Some(track) = self.tracks.get(&(node, Target::Rotation)) {
            rotation = Quat::from_vec4(track.sample(t, true));
        }
        if let Some(track) = self.tracks.get(&(node, Target::Scale)) {
            scale = track.sample(t, false).truncate();
        }
        (translation, rotation, scale)
    }
}

/// Read one channel's sampler through [`check_accessor`] and check it (§3.11).
fn read_track(
    channel: &gltf::animation::Channel,
    target: Target,
    buffers: &[gltf::buffer::Data],
) -> Result<Track, String> {
    let sampler = channel.sampler();
    check_accessor(
        &sampler.input(),
        "input",
        &[DataType::F32],
        Dimensions::Scalar,
    )?;
    let output = sampler.output();
    match target {
        Target::Rotation => {
            check_accessor(
                &output,
                "output",
                &[
                    DataType::F32,
                    DataType::I8,
                    DataType::U8,
                    DataType::I16,
                    DataType::U16,
                ],
                Dimensions::Vec4,
            )?;
            if output.data_type() != DataType::F32 && !output.normalized() {
                return Err(format!(
                    "output accessor {}: integer rotations must be normalized",
                    output.index()
                ));
            }
        }
        _ => check_accessor(&output, "output", &[DataType::F32], Dimensions::Vec3)?,
    }
    let reader = channel.reader(|buffer| buffers.get(buffer.index()).map(|data| &data.0[..]));
    let times: Vec<f32> = reader.read_inputs().into_iter().flatten().collect();
    let values: Vec<Vec4> = match reader.read_outputs() {
        Some(ReadOutputs::Translations(v)) | Some(ReadOutputs::Scales(v)) => {
            v.map(|v| Vec3::from(v).extend(0.0)).collect()
        }
        Some(ReadOutputs::Rotations(r)) => r.into_f32().map(Vec4::from).collect(),
        _ => Vec::new(),
    };
    let input_count = sampler.input().count();
    if times.len() != input_count {
        return Err(format!("read {} of {input_count} key times", times.len()));
    }
    if times.is_empty() {
        return Err("no keys".into());
    }
    if let Some(k) = times.iter().position(|t| !t.is_finite()) {
        return Err(format!("key time {k} is not finite"));
    }
    if let Some(k) = times.windows(2).position(|w| w[1] <= w[0]) {
        return Err(format!("non-increasing key times at key {}", k + 1));
    }
    let per_key = match sampler.interpolation() {
        Interpolation::CubicSpline => 3,
        _ => 1,
    };
    let expected = per_key * times.len();
    if output.count() != expected || values.len() != expected {
        return Err(format!(
            "{} outputs for {} keys ({:?} needs {expected})",
            output.count(),
            times.len(),
            sampler.interpolation()
        ));
    }
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(format!("output {k} is not finite"));
    }
    Ok(Track {
        interpolation: sampler.interpolation(),
        times,
        values,
    })
}

impl Track {
    /// Key `k`'s value (for CUBICSPLINE the middle of its three outputs).
    fn value(&self, k: usize) -> Vec4 {
        let index = match self.interpolation {
            Interpolation::CubicSpline => 3 * k + 1,
            _ => k,
        };
        self.values.get(index).copied().unwrap_or(Vec4::ZERO)
    }

    /// The value at time `t` (§3.11, Appendix C); rotations are normalised.
    fn sample(&self, t: f32, rotation: bool) -> Vec4 {
        let n = self.times.len();
        let (first, last) = match (self.times.first(), self.times.last()) {
            (Some(&first), Some(&last)) => (first, last),
            _ => return Vec4::ZERO,
        };
        // Clamped outside the key range; NaN takes the first key.
        let value = if t.is_nan() || t <= first {
            self.value(0)
        } else if t >= last {
            self.value(n - 1)
        } else {
            // t_k ≤ t < t_{k+1}, 0 ≤ k < n − 1.
            let k = self.times.partition_point(|&time| time <= t) - 1;
            let (t0, t1) = (self.times[k], self.times[k + 1]);
            let delta = t1 - t0;
            let s = (t - t0) / delta;
            match self.interpolation {
                Interpolation::Step => self.value(k),
                Interpolation::Linear if rotation => slerp(self.value(k), self.value(k + 1), s),
                Interpolation::Linear => self.value(k).lerp(self.value(k + 1), s),
                Interpolation::CubicSpline => {
                    // Appendix C: in-tangent a, value v, out-tangent b per key.
                    let v0 = self.value(k);
                    let b0 = self.values.get(3 * k + 2).copied().unwrap_or(Vec4::ZERO);
                    let a1 = self.values.get(3 * k + 3).copied().unwrap_or(Vec4::ZERO);
                    let v1 = self.value(k + 1);
                    let (s2, s3) = (s * s, s * s * s);
                    (2.0 * s3 - 3.0 * s2 + 1.0) * v0
                        + (s3 - 2.0 * s2 + s) * delta * b0
                        + (-2.0 * s3 + 3.0 * s2) * v1
                        + (s3 - s2) * delta * a1
                }
            }
        };
        if rotation {
            value.normalize_or_zero()
        } else {
            value
        }
    }
}

/// Spherical linear interpolation of unit quaternions along the shorter arc
/// (Appendix C: the sign of `b` flips when the dot product is negative).
fn slerp(a: Vec4, b: Vec4, s: f32) -> Vec4 {
    let mut dot = a.dot(b);
    let b = if dot < 0.0 {
        dot = -dot;
        -b
    } else {
        b
    };
    // Nearly parallel: the linear blend is exact to f32 precision.
    if dot > 0.9995 {
        return a.lerp(b, s).normalize_or_zero();
    }
    let theta = dot.min(1.0).acos();
    let sin_theta = theta.sin();
    let result = (((1.0 - s) * theta).sin() * a + (s * theta).sin() * b) / sin_theta;
    result.normalize_or_zero()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(interpolation: Interpolation, times: &[f32], values: &[Vec4]) -> Track {
        Track {
            interpolation,
            times: times.to_vec(),
            values: values.to_vec(),
        }
    }

    fn close(a: Vec4, b: Vec4) -> bool {
        (a - b).abs().max_element() < 1e-6
    }

    #[test]
    fn step_takes_the_key_at_or_before_t() {
        let x = |v: f32| Vec4::new(v, 0.0, 0.0, 0.0);
        let step = track(
            Interpolation::Step,
            &[1.0, 2.0, 4.0],
            &[x(1.0), x(2.0), x(3.0)],
        );
        assert_eq!(step.sample(1.5, false), x(1.0));
        assert_eq!(step.sample(2.0, false), x(2.0));
        assert_eq!(step.sample(3.999, false), x(2.0));
    }

    #[test]
    fn linear_vec3_and_clamping() {
        let a = Vec4::new(1.0, 2.0, 3.0, 0.0);
        let b = Vec4::new(3.0, 6.0, -1.0, 0.0);
        let linear = track(Interpolation::Linear, &[1.0, 3.0], &[a, b]);
        // s = (1.5 − 1)/2 = 0.25: a + 0.25(b − a) = (1.5, 3, 2).
        assert!(close(
            linear.sample(1.5, false),
            Vec4::new(1.5, 3.0, 2.0, 0.0)
        ));
        // Before the first key, after the last: clamped.
        assert_eq!(linear.sample(-5.0, false), a);
        assert_eq!(linear.sample(f32::NAN, false), a);
        assert_eq!(linear.sample(10.0, false), b);
    }

    #[test]
    fn slerp_of_quaternions_90_degrees_apart() {
        // Identity to 90° about z; at s = 0.25 the rotation is by 22.5° about z.
        let q0 = Vec4::from(Quat::IDENTITY);
        let q1 = Vec4::from(Quat::from_rotation_z(90f32.to_radians()));
        let rotation = track(Interpolation::Linear, &[0.0, 1.0], &[q0, q1]);
        let expected = Vec4::from(Quat::from_rotation_z(22.5f32.to_radians()));
        assert!(close(rotation.sample(0.25, true), expected));
    }

    #[test]
    fn slerp_takes_the_shorter_arc() {
        // q and −q are the same rotation: the result stays that rotation.
        let q = Vec4::from(Quat::from_rotation_x(0.7));
        let rotation = track(Interpolation::Linear, &[0.0, 1.0], &[q, -q]);
        for s in [0.1, 0.5, 0.9] {
            let r = rotation.sample(s, true);
            assert!(close(r, q) || close(r, -q), "{r}");
        }
    }

    #[test]
    fn cubic_spline_scales_tangents_by_the_key_interval() {
        // Keys t = 0 and t = 2 (Δ = 2): v0 = 0, b0 = 1, a1 = 0, v1 = 1. At t = 1,
        // s = 0.5: (2s³−3s²+1)·0 + (s³−2s²+s)·Δ·b0 + (−2s³+3s²)·1 + (s³−s²)·Δ·a1
        // = 0.5·0 + 0.125·2·1 + 0.5·1 + (−0.125)·2·0 = 0.75.
        let x = |v: f32| Vec4::new(v, 0.0, 0.0, 0.0);
        let values = [x(9.0), x(0.0), x(1.0), x(0.0), x(1.0), x(9.0)];
        let cubic = track(Interpolation::CubicSpline, &[0.0, 2.0], &values);
        assert!(close(cubic.sample(1.0, false), x(0.75)));
        // Clamped to the key values (not the tangents) outside the range.
        assert_eq!(cubic.sample(-1.0, false), x(0.0));
        assert_eq!(cubic.sample(3.0, false), x(1.0));
    }
}
