//! The lighting policy: what lights a scene, and when radcache adds its
//! default environment (uniform radiance [`DEFAULT_ENVIRONMENT_RADIANCE`]).
//!
//! A glTF file's emission is often decorative: an emissive texture's indicator
//! lamps (`DamagedHelmet`) radiate a thousandth of what lights a room, and a
//! render lit by them alone is black. The rule, in order:
//! 1. An environment the user chose (any `--env`, `none` included, or a scene
//!    `.toml`'s `environment`/`sunsky` light) is exactly what lights the scene.
//! 2. Otherwise the file's own lights suffice when it has a punctual light
//!    (`KHR_lights_punctual`), or an emitter brighter than radiance 1 in some
//!    channel (an area light: glTF's emissiveFactor stops at 1, so brighter
//!    emission was authored with `KHR_materials_emissive_strength`), or
//!    emitters that would give the scene's surfaces on average at least
//!    [`EMISSION_IRRADIANCE_FRACTION`] of the irradiance the default
//!    environment gives an unoccluded surface.
//! 3. Otherwise the default environment is added; the emitters keep emitting.
//!
//! The mean irradiance emitters give, by energy balance: their power
//! Φ = Σ π A L (per emitting side; the light selector's, pbrt-v4
//! `Light::Phi`) spread over the scene's surface area A_s, Φ / A_s, against
//! π · 1 from the default environment: the ratio Σ A L / A_s. It ignores
//! occlusion and interreflection, which is all a yes/no rule needs.

use std::fmt;

use crate::scene::lights::{Environment, LightPower, LightSet};

/// Emitters of radiance ≤ 1 light the scene by themselves when the mean
/// irradiance they give its surfaces is at least this share of the default
/// environment's: a tenth, where the emission-lit image is about ten times
/// darker than the environment-lit one (mean luminance ≈ 0.05 for albedo
/// 0.5), still a picture; indicator lamps, screens and glowing trims give
/// a hundredth or less.
pub const EMISSION_IRRADIANCE_FRACTION: f32 = 0.1;

/// Where the environment of a scene came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvironmentSource {
    /// None: the user asked for none, or the file's lights suffice.
    None,
    /// radcache's default (rule 3).
    Default,
    /// The user's (`--env`, a `.toml` light).
    Given,
}

/// What lights a scene, for the one line a render prints.
#[derive(Clone, Debug, PartialEq)]
pub struct Lighting {
    pub emissive_materials: usize,
    pub emissive_triangles: usize,
    pub punctual_lights: usize,
    /// Some emitter is brighter than radiance 1 (rule 2).
    pub bright_emitter: bool,
    pub power: LightPower,
    pub environment: EnvironmentSource,
    /// The environment's description (`Environment::describe`), if any.
    pub environment_kind: Option<String>,
}

/// Rule 2: whether the file's own lights light the scene, given the
/// emitters' power and the scene's surface area (one side of every triangle;
/// computed only when the first two tests leave the question open).
pub fn lights_suffice(
    punctual_lights: usize,
    bright_emitter: bool,
    emitter_power: f32,
    surface_area: impl FnOnce() -> f32,
) -> bool {
    punctual_lights > 0
        || bright_emitter
        || emitter_power >= EMISSION_IRRADIANCE_FRACTION * std::f32::consts::PI * surface_area()
}

impl Lighting {
    /// Summarise a built light set.
    pub fn new(
        lights: &LightSet,
        emissive_materials: usize,
        bright_emitter: bool,
        environment: EnvironmentSource,
    ) -> Lighting {
        let power = lights.power();
        let (emissive_triangles, punctual_lights) = lights.counts();
        Lighting {
            emissive_materials,
            emissive_triangles,
            punctual_lights,
            bright_emitter,
            power,
            environment: if lights.environment.is_none() {
                EnvironmentSource::None
            } else {
                environment
            },
            environment_kind: lights.environment.as_ref().map(Environment::describe),
        }
    }
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

impl fmt::Display for Lighting {
    /// For example: `lighting: 2 emissive materials (1204 triangles, 3 % of
    /// the power) + default environment, uniform radiance 1 (the emission
    /// alone is too weak to light the scene; --env none to disable)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let total = self.power.total();
        let share = |p: f32| {
            if total > 0.0 {
                format!("{:.0} % of the power", 100.0 * p / total)
            } else {
                "no power".into()
            }
        };
        let mut parts = Vec::new();
        if self.emissive_triangles > 0 {
            parts.push(format!(
                "{} ({}, {})",
                plural(
                    self.emissive_materials,
                    "emissive material",
                    "emissive materials"
                ),
                plural(self.emissive_triangles, "triangle", "triangles"),
                share(self.power.triangles)
            ));
        }
        if self.punctual_lights > 0 {
            parts.push(format!(
                "{} ({})",
                plural(self.punctual_lights, "punctual light", "punctual lights"),
                share(self.power.punctual)
            ));
        }
        let kind = self.environment_kind.as_deref().unwrap_or("");
        match self.environment {
            EnvironmentSource::Given => {
                parts.push(format!("{kind} ({})", share(self.power.environment)))
            }
            EnvironmentSource::Default => parts.push(format!("default environment, {kind}")),
            EnvironmentSource::None => {}
        }
        write!(f, "lighting: ")?;
        if parts.is_empty() {
            write!(f, "nothing (the image is black)")?;
        } else {
            write!(f, "{}", parts.join(" + "))?;
        }
        match self.environment {
            EnvironmentSource::Default if self.emissive_triangles > 0 => write!(
                f,
                " (the emission alone is too weak to light the scene; `--env none` to disable)"
            ),
            EnvironmentSource::Default => {
                write!(f, " (the file has no lights; `--env none` to disable)")
            }
            EnvironmentSource::None if self.emissive_triangles + self.punctual_lights > 0 => {
                write!(f, "; no environment")
            }
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The threshold: radiance-1 emission over a tenth of the surface area
    /// (power π · 0.1 A_s) lights the scene; over a hundredth it does not.
    #[test]
    fn decorative_threshold_is_a_tenth_of_the_irradiance() {
        let area = 37.0f32;
        let power = |emitting: f32| std::f32::consts::PI * emitting; // π A L, L = 1
        assert!(lights_suffice(0, false, power(0.1 * area) * 1.0001, || {
            area
        }));
        assert!(!lights_suffice(0, false, power(0.01 * area), || area));
        assert!(
            lights_suffice(1, false, 0.0, || area),
            "a punctual light suffices"
        );
        assert!(
            lights_suffice(0, true, 0.0, || area),
            "an area light suffices"
        );
    }
}
