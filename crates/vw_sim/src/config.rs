//! The simulator's settings, with the named profiles they can start from.

use serde::{Deserialize, Serialize};

use crate::controller::ControllerConfig;
use crate::error::{Result, SimError};
use crate::fault::FaultConfig;
use crate::terrain_collider::{TerrainColliderConfig, TerrainShape};

/// Which set of defaults a config starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SimProfile {
    /// [`SimConfig::converged`], the default: the cheapest measured profile whose task outcomes
    /// (the planners' expected successes under start jitter, every stage) lie inside
    /// [`SimProfile::Gold`]'s 95 % intervals (docs/BENCHMARKS.md, "Convergence").
    #[default]
    Converged,
    /// [`SimConfig::reference`]: 5 ms steps of 4 solver iterations, wheels and chassis
    /// against triangle meshes; the default until the convergence study, kept by name so
    /// that results measured on it can be reproduced. Its 4 iterations climb rocks more
    /// easily than any refined setting.
    Reference,
    /// [`SimConfig::fast`]: 10 ms steps of 8 solver substeps, the wheels' contacts
    /// computed on the grid ([`TerrainShape::Surface`]), the chassis on an 8 cm copy.
    Fast,
    /// [`SimConfig::gold`]: the reference colliders at 1 ms steps of 16 iterations, the
    /// converged model every other profile is judged against (about 7x the reference's
    /// cost); checked against 0.5 ms and 32 iterations (docs/BENCHMARKS.md).
    Gold,
}

impl SimProfile {
    /// Every profile, default first.
    pub const ALL: [SimProfile; 4] = [Self::Converged, Self::Reference, Self::Fast, Self::Gold];

    /// The profile's name in TOML and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::Reference => "reference",
            Self::Fast => "fast",
            Self::Gold => "gold",
        }
    }
}

impl std::str::FromStr for SimProfile {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Self::ALL.iter().map(|p| p.name()).collect();
                format!("unknown simulator profile {s:?} ({})", names.join(", "))
            })
    }
}

/// Simulator settings. Every field has a documented default (see [`SimConfig::default`]).
///
/// In TOML, `profile` picks the defaults the other keys override (`profile =
/// "reference"` alone is the reference model); tables merge key by key.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(remote = "Self", default, deny_unknown_fields)]
pub struct SimConfig {
    /// The defaults this config started from; default [`SimProfile::Converged`].
    pub profile: SimProfile,
    /// Physics step (s); default 0.01 (100 Hz; the reference profile: 0.005, gold: 0.001).
    pub physics_dt: f32,
    /// Control step (s), a whole multiple of `physics_dt`; default 0.1 (10 Hz).
    pub control_dt: f32,
    /// Solver iterations (rapier substeps) per physics step; default 20 (the reference
    /// profile: 4, rapier's default; fast: 8; gold: 16).
    pub solver_iterations: usize,
    /// Projected Gauss-Seidel sweeps inside each solver iteration; default 1.
    pub pgs_iterations: usize,
    /// rapier's `normalized_prediction_distance` (m); default 0.002. rapier's own
    /// default (0.02) makes a ball wheel touch ~25 heightfield triangles at once and
    /// halves the speed for no change in behaviour.
    pub prediction_distance: f32,
    /// rapier's contact recycling (reuse contacts of pairs that barely moved); default true.
    pub contact_recycling: bool,
    /// rapier's joint warm-starting (better convergence of the joint chain); default true.
    pub warmstart_joints: bool,
    /// Gravity (m/s^2, along -z); default 9.81.
    pub gravity: f32,
    /// Terrain collider; default the wheels on [`TerrainShape::Surface`], the chassis on the
    /// 4 cm mesh (the reference and gold: [`TerrainColliderConfig::default`], meshes; fast:
    /// the chassis on an 8 cm mesh).
    pub terrain: TerrainColliderConfig,
    /// Low-level controller gains.
    pub controller: ControllerConfig,
    /// Fault thresholds.
    pub fault: FaultConfig,
    /// Time the vehicle settles, braked, after a spawn (s); not counted in `time`;
    /// default 0.5.
    pub settle_time: f32,
    /// Gap left under the wheels and chassis when spawning (m); default 0.005.
    pub spawn_clearance: f32,
    /// Tilt (deg) beyond which the vehicle counts as flipped; default 90.
    pub flip_tilt_deg: f32,
}

impl Default for SimConfig {
    /// [`SimConfig::converged`].
    fn default() -> Self {
        Self::converged()
    }
}

impl Serialize for SimConfig {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        SimConfig::serialize(self, s)
    }
}

impl<'de> Deserialize<'de> for SimConfig {
    /// The profile's defaults, overridden key by key (nested tables merged) by the given
    /// ones; unknown keys are errors.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::Error;
        let mut given = toml::Table::deserialize(d)?;
        let profile = match given.remove("profile") {
            Some(v) => SimProfile::deserialize(v).map_err(D::Error::custom)?,
            None => SimProfile::default(),
        };
        let base = Self::profile(profile);
        let mut merged = toml::Table::try_from(base).map_err(D::Error::custom)?;
        vw_files::toml_table::merge(&mut merged, given);
        SimConfig::deserialize(toml::Value::Table(merged)).map_err(D::Error::custom)
    }
}

impl SimConfig {
    /// The defaults of `profile`.
    pub fn profile(profile: SimProfile) -> Self {
        match profile {
            SimProfile::Converged => Self::converged(),
            SimProfile::Reference => Self::reference(),
            SimProfile::Fast => Self::fast(),
            SimProfile::Gold => Self::gold(),
        }
    }

    /// The default (`profile = "converged"`): the fast profile's wheel contacts on the grid
    /// at 10 ms steps of 20 solver iterations, the chassis on the reference's 4 cm mesh.
    /// The cheapest measured profile whose planners' expected successes under start jitter
    /// lie inside gold's 95 % intervals on every stage, at 1.1-1.3x the old reference's env
    /// steps/s (docs/BENCHMARKS.md, "Convergence"). With the fast profile's 8 cm chassis
    /// copy stage 4 is climbed more easily than on gold.
    pub fn converged() -> Self {
        Self {
            profile: SimProfile::Converged,
            solver_iterations: 20,
            terrain: TerrainColliderConfig {
                chassis_cell_size: Some(0.04),
                ..Self::fast().terrain
            },
            ..Self::fast()
        }
    }

    /// The converged model (`profile = "gold"`): the reference's meshes at 1 ms steps of
    /// 16 solver iterations; every cheaper profile is judged against it. On stages 3-4 its
    /// task outcomes agree with 0.5 ms / 32 iterations within their intervals (the other
    /// stages: docs/BENCHMARKS.md, "Convergence").
    pub fn gold() -> Self {
        Self {
            profile: SimProfile::Gold,
            physics_dt: 0.001,
            solver_iterations: 16,
            ..Self::reference()
        }
    }

    /// The fast profile (`profile = "fast"`): the reference with 10 ms physics steps of
    /// 8 solver iterations (the reference's 1.25 ms substep: with 4, the 2.5 ms substeps
    /// climb rocks more easily and the baselines' stage-4 successes rise by 5-10 of 100),
    /// the wheels' contacts on the grid ([`TerrainShape::Surface`]) and the chassis box on
    /// an 8 cm mesh copy (the 4 cm copy is most of what is left of the contact cost).
    pub fn fast() -> Self {
        Self {
            profile: SimProfile::Fast,
            physics_dt: 0.01,
            solver_iterations: 8,
            terrain: TerrainColliderConfig {
                shape: TerrainShape::Surface,
                chassis_cell_size: Some(0.08),
                ..TerrainColliderConfig::default()
            },
            ..Self::reference()
        }
    }

    /// The old default (`profile = "reference"`): 5 ms step, 4 solver iterations, wheels
    /// and chassis against triangle meshes of 2 cm and 4 cm. Kept so that results measured
    /// on it can be reproduced; [`SimConfig::gold`] is the same colliders refined.
    pub fn reference() -> Self {
        Self {
            profile: SimProfile::Reference,
            physics_dt: 0.005,
            control_dt: 0.1,
            solver_iterations: 4,
            pgs_iterations: 1,
            prediction_distance: 0.002,
            contact_recycling: true,
            warmstart_joints: true,
            gravity: 9.81,
            terrain: TerrainColliderConfig::default(),
            controller: ControllerConfig::default(),
            fault: FaultConfig::default(),
            settle_time: 0.5,
            spawn_clearance: 0.005,
            flip_tilt_deg: 90.0,
        }
    }
}

fn bad_config(field: &str, value: impl std::fmt::Display, reason: &str) -> SimError {
    SimError::InvalidConfig {
        field: field.to_string(),
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

impl SimConfig {
    /// Sets the physics step (s).
    #[must_use]
    pub fn with_physics_dt(mut self, dt: f32) -> Self {
        self.physics_dt = dt;
        self
    }

    /// Sets the solver iterations.
    #[must_use]
    pub fn with_solver_iterations(mut self, n: usize) -> Self {
        self.solver_iterations = n;
        self
    }

    /// Sets the prediction distance (m).
    #[must_use]
    pub fn with_prediction_distance(mut self, d: f32) -> Self {
        self.prediction_distance = d;
        self
    }

    /// Sets the terrain collider settings.
    #[must_use]
    pub fn with_terrain(mut self, terrain: TerrainColliderConfig) -> Self {
        self.terrain = terrain;
        self
    }

    /// Physics steps per control step.
    pub fn substeps(&self) -> usize {
        (f64::from(self.control_dt) / f64::from(self.physics_dt)).round() as usize
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        let dt = self.physics_dt;
        if !(dt.is_finite() && dt > 0.0 && dt <= 0.05) {
            return Err(bad_config(
                "physics_dt",
                f64::from(dt),
                "must be in (0, 0.05] s",
            ));
        }
        let c = self.control_dt;
        if !(c.is_finite() && c >= dt) {
            return Err(bad_config(
                "control_dt",
                f64::from(c),
                "must be finite and >= physics_dt",
            ));
        }
        let ratio = f64::from(c) / f64::from(dt);
        if (ratio - ratio.round()).abs() > 1e-3 {
            return Err(bad_config(
                "control_dt",
                f64::from(c),
                "must be a whole multiple of physics_dt",
            ));
        }
        if !(1..=200).contains(&self.solver_iterations) {
            return Err(bad_config(
                "solver_iterations",
                self.solver_iterations as f64,
                "must be in 1..=200",
            ));
        }
        if !(1..=50).contains(&self.pgs_iterations) {
            return Err(bad_config(
                "pgs_iterations",
                self.pgs_iterations as f64,
                "must be in 1..=50",
            ));
        }
        let p = self.prediction_distance;
        if !(p.is_finite() && p > 0.0 && p <= 0.1) {
            return Err(bad_config(
                "prediction_distance",
                f64::from(p),
                "must be in (0, 0.1] m",
            ));
        }
        vw_range::non_negative("gravity", self.gravity)?;
        vw_range::non_negative("settle_time", self.settle_time)?;
        vw_range::non_negative("spawn_clearance", self.spawn_clearance)?;
        vw_range::positive("flip_tilt_deg", self.flip_tilt_deg)?;
        let f = &self.fault;
        vw_range::positive("fault.max_linear_speed", f.max_linear_speed)?;
        vw_range::positive("fault.max_angular_speed", f.max_angular_speed)?;
        vw_range::positive("fault.max_position", f.max_position)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> std::result::Result<SimConfig, toml::de::Error> {
        toml::from_str(text)
    }

    #[test]
    fn a_profile_sets_the_defaults_that_keys_then_override() {
        assert_eq!(parse("").unwrap(), SimConfig::default());
        assert_eq!(SimConfig::default(), SimConfig::converged());
        assert_eq!(
            parse("profile = \"reference\"").unwrap(),
            SimConfig::reference()
        );
        assert_eq!(parse("profile = \"gold\"").unwrap(), SimConfig::gold());
        assert_eq!(parse("profile = \"fast\"").unwrap(), SimConfig::fast());
        let text = "profile = \"fast\"\nsolver_iterations = 6\n[terrain]\nfriction = 0.8";
        let c = parse(text).unwrap();
        assert_eq!(c.solver_iterations, 6);
        assert_eq!(
            c.terrain.chassis_cell_size,
            Some(0.08),
            "the profile's, merged"
        );
        assert_eq!(c.physics_dt, 0.01, "the profile's step");
        let r = parse("profile = \"reference\"\nsolver_iterations = 6").unwrap();
        assert_eq!(r.physics_dt, 0.005, "the profile's step, not the default's");
        assert_eq!(
            c.terrain.shape,
            TerrainShape::Surface,
            "nested tables merge"
        );
        assert_eq!(c.terrain.friction, 0.8);
        let d = parse("profile = \"reference\"\n[terrain]\nfriction = 0.8").unwrap();
        assert_eq!(d.terrain.shape, TerrainShape::TriMesh);
        let d = parse("[terrain]\nfriction = 0.8").unwrap();
        assert_eq!(
            d.terrain.shape,
            TerrainShape::Surface,
            "the default's collider"
        );
        for c in SimProfile::ALL
            .map(SimConfig::profile)
            .into_iter()
            .chain([c])
        {
            let text = toml::to_string(&c).unwrap();
            assert_eq!(parse(&text).unwrap(), c, "{text}");
        }
    }

    /// The profiles are the settings the convergence study measured
    /// (docs/results/convergence/, docs/BENCHMARKS.md "Convergence").
    #[test]
    fn the_profiles_are_the_measured_settings() {
        let measured = |text: &str| {
            let mut t: toml::Table = toml::from_str(text).unwrap();
            let sim = t.remove("sim").unwrap();
            <SimConfig as Deserialize>::deserialize(sim).unwrap()
        };
        let dir = "/../../docs/results/convergence/";
        let read = |name: &str| {
            let path = format!("{}{dir}{name}/env.toml", env!("CARGO_MANIFEST_DIR"));
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
        };
        for (name, profile) in [
            ("fast_i20_c4", SimConfig::converged()),
            ("gold", SimConfig::gold()),
            ("reference_old", SimConfig::reference()),
        ] {
            let m = measured(&read(name));
            assert_eq!(
                SimConfig {
                    profile: profile.profile,
                    ..m
                },
                profile,
                "{name}"
            );
        }
    }

    #[test]
    fn unknown_keys_and_profiles_are_errors() {
        let e = parse("physics_td = 0.01").unwrap_err().to_string();
        assert!(e.contains("physics_td"), "{e}");
        let e = parse("profile = \"fastest\"").unwrap_err().to_string();
        assert!(e.contains("fastest"), "{e}");
        let e = "fastest".parse::<SimProfile>().unwrap_err();
        assert!(
            e.contains("fastest") && e.contains("converged, reference"),
            "{e}"
        );
        let e = parse("[terrain]\nfrict = 1.0").unwrap_err().to_string();
        assert!(e.contains("frict"), "{e}");
    }
}
