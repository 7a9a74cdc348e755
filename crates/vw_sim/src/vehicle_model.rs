//! The vehicle as data: a TOML model of a two-axle, four-wheel-drive crawler.
//!
//! The default, [`VehicleModel::v4w`], is `assets/vehicles/v4w.toml` (compiled in); see
//! `assets/vehicles/README.md` for where each number comes from.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};

/// The bundled V4W model file.
pub const V4W_TOML: &str = include_str!("../../../assets/vehicles/v4w.toml");

/// Standard gravity (m/s^2), used for the model's static (sag, CG) quantities.
pub const STANDARD_GRAVITY: f32 = 9.81;

/// A complete vehicle model. Frame: x forward, y left, z up; chassis origin = centre of
/// the chassis box. All fields are validated by [`VehicleModel::validate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleModel {
    /// Display name.
    pub name: String,
    /// Chassis body.
    pub chassis: ChassisModel,
    /// Axle layout.
    pub geometry: GeometryModel,
    /// Wheels (all four identical).
    pub wheel: WheelModel,
    /// The body between strut and wheel.
    pub axle: AxleModel,
    /// Spring-damper struts (one per corner).
    pub suspension: SuspensionModel,
    /// Front steering.
    pub steering: SteeringModel,
    /// Drive train (locked differentials: all four wheels at one speed).
    pub drive: DriveModel,
}

/// The chassis collision box and its mass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChassisModel {
    /// Half sizes of the box (m), `[x, y, z]`.
    pub half_extents: [f32; 3],
    /// Mass (kg).
    pub mass: f32,
    /// Centre of mass relative to the box centre (m).
    pub com_offset: [f32; 3],
    /// Box centre height above the wheel centres at rest (m).
    pub height_above_wheels: f32,
}

/// Axle layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometryModel {
    /// Distance between front and rear axles (m).
    pub wheelbase: f32,
    /// Distance between left and right wheel centres (m).
    pub track: f32,
}

/// Wheel collider shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum WheelShape {
    /// A sphere of the wheel radius: cheapest, contact always under the hub.
    #[default]
    Ball,
    /// A rounded cylinder of the wheel radius and width.
    Cylinder,
}

/// A wheel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelModel {
    /// Radius (m).
    pub radius: f32,
    /// Tyre width (m), for [`WheelShape::Cylinder`].
    pub width: f32,
    /// Mass (kg).
    pub mass: f32,
    /// Collider shape.
    pub shape: WheelShape,
    /// Edge rounding of the cylinder shape (m).
    pub border_radius: f32,
    /// Coulomb friction coefficient of the tyre (combined with the terrain's by averaging).
    pub friction: f32,
}

/// The hub/knuckle/axle share carried by each strut.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxleModel {
    /// Mass (kg) per corner. Must not be tiny: nearly massless bodies between stiff
    /// joints make the suspension collapse.
    pub mass: f32,
    /// Moment of inertia about the axle (kg m^2). That rotation is locked to the chassis
    /// by the strut, so this is a solver-conditioning value: it must be several times the
    /// wheel's own spin inertia, or the chain wheel-axle-chassis converges so slowly that
    /// braked wheels creep (see the README).
    pub spin_inertia: f32,
}

/// One spring-damper strut along the chassis z axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuspensionModel {
    /// Spring rate (N/m).
    pub stiffness: f32,
    /// Damping (N s/m).
    pub damping: f32,
    /// Travel below the rest position (m).
    pub droop: f32,
    /// Travel above the rest position (m).
    pub bump: f32,
}

/// Front-axle steering servo.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteeringModel {
    /// Steering lock (deg).
    pub max_angle_deg: f32,
    /// Servo slew rate (deg/s).
    pub rate_deg_per_s: f32,
    /// Servo torque limit about the kingpin (N m).
    pub max_torque: f32,
    /// Kingpin position-motor stiffness (acceleration-based, 1/s^2).
    pub stiffness: f32,
    /// Kingpin position-motor damping (acceleration-based, 1/s).
    pub damping: f32,
}

/// Drive train.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveModel {
    /// Top forward speed (m/s).
    pub max_speed_forward: f32,
    /// Top reverse speed (m/s, positive).
    pub max_speed_reverse: f32,
    /// Drive torque limit per wheel (N m).
    pub max_wheel_torque: f32,
    /// Velocity-motor gain (force-based: drive torque per unit of wheel-speed error,
    /// N m s/rad), before the torque limit. High = locked wheels when braking.
    pub motor_gain: f32,
}

/// The four wheels, in the order used everywhere (state arrays, CSV columns).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corner {
    /// Front left.
    FrontLeft = 0,
    /// Front right.
    FrontRight = 1,
    /// Rear left.
    RearLeft = 2,
    /// Rear right.
    RearRight = 3,
}

impl Corner {
    /// All corners in index order.
    pub const ALL: [Corner; 4] = [
        Corner::FrontLeft,
        Corner::FrontRight,
        Corner::RearLeft,
        Corner::RearRight,
    ];

    /// Whether the wheel steers.
    pub fn is_front(self) -> bool {
        matches!(self, Corner::FrontLeft | Corner::FrontRight)
    }

    /// +1 for left wheels, -1 for right.
    pub fn side(self) -> f32 {
        match self {
            Corner::FrontLeft | Corner::RearLeft => 1.0,
            Corner::FrontRight | Corner::RearRight => -1.0,
        }
    }

    /// Short name (`fl`, `fr`, `rl`, `rr`).
    pub fn short_name(self) -> &'static str {
        match self {
            Corner::FrontLeft => "fl",
            Corner::FrontRight => "fr",
            Corner::RearLeft => "rl",
            Corner::RearRight => "rr",
        }
    }
}

impl VehicleModel {
    /// The bundled V4W model.
    pub fn v4w() -> Result<Self> {
        Self::from_toml(V4W_TOML, "assets/vehicles/v4w.toml (built in)")
    }

    /// Parses and validates a model; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self> {
        let model: Self = toml::from_str(text).map_err(|e| SimError::ModelParse {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        model.validate().map_err(|e| match e {
            SimError::InvalidModel {
                field,
                value,
                reason,
                ..
            } => SimError::InvalidModel {
                origin: origin.to_string(),
                field,
                value,
                reason,
            },
            other => other,
        })?;
        Ok(model)
    }

    /// Loads and validates a model file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Serialises the model back to TOML.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string_pretty(self).map_err(|e| SimError::ModelParse {
            origin: self.name.clone(),
            message: e.to_string(),
        })
    }

    /// Checks every number: finite, in its physical range, and consistent.
    pub fn validate(&self) -> Result<()> {
        let c = &self.chassis;
        for (i, v) in c.half_extents.iter().enumerate() {
            positive(&format!("chassis.half_extents[{i}]"), *v)?;
        }
        positive("chassis.mass", c.mass)?;
        for (i, v) in c.com_offset.iter().enumerate() {
            finite(&format!("chassis.com_offset[{i}]"), *v)?;
            if v.abs() > c.half_extents[i] {
                return Err(invalid(
                    &format!("chassis.com_offset[{i}]"),
                    *v,
                    "must lie inside the chassis box",
                ));
            }
        }
        finite("chassis.height_above_wheels", c.height_above_wheels)?;
        positive("geometry.wheelbase", self.geometry.wheelbase)?;
        positive("geometry.track", self.geometry.track)?;
        let w = &self.wheel;
        positive("wheel.radius", w.radius)?;
        positive("wheel.width", w.width)?;
        positive("wheel.mass", w.mass)?;
        non_negative("wheel.border_radius", w.border_radius)?;
        if w.border_radius >= w.radius.min(0.5 * w.width) {
            return Err(invalid(
                "wheel.border_radius",
                w.border_radius,
                "must be smaller than the radius and half the width",
            ));
        }
        non_negative("wheel.friction", w.friction)?;
        positive("axle.mass", self.axle.mass)?;
        positive("axle.spin_inertia", self.axle.spin_inertia)?;
        if self.axle.mass < 0.01 * c.mass {
            return Err(invalid(
                "axle.mass",
                self.axle.mass,
                "must be at least 1% of the chassis mass (tiny bodies collapse the suspension)",
            ));
        }
        let s = &self.suspension;
        positive("suspension.stiffness", s.stiffness)?;
        non_negative("suspension.damping", s.damping)?;
        non_negative("suspension.droop", s.droop)?;
        non_negative("suspension.bump", s.bump)?;
        let st = &self.steering;
        non_negative("steering.max_angle_deg", st.max_angle_deg)?;
        if st.max_angle_deg >= 80.0 {
            return Err(invalid(
                "steering.max_angle_deg",
                st.max_angle_deg,
                "must be < 80",
            ));
        }
        positive("steering.rate_deg_per_s", st.rate_deg_per_s)?;
        positive("steering.max_torque", st.max_torque)?;
        positive("steering.stiffness", st.stiffness)?;
        non_negative("steering.damping", st.damping)?;
        let d = &self.drive;
        positive("drive.max_speed_forward", d.max_speed_forward)?;
        non_negative("drive.max_speed_reverse", d.max_speed_reverse)?;
        positive("drive.max_wheel_torque", d.max_wheel_torque)?;
        positive("drive.motor_gain", d.motor_gain)?;
        Ok(())
    }

    /// Total mass (kg): chassis, four axles, four wheels.
    pub fn total_mass(&self) -> f32 {
        self.chassis.mass + 4.0 * (self.axle.mass + self.wheel.mass)
    }

    /// Wheel centre in the chassis frame at rest (m).
    pub fn wheel_rest_position(&self, corner: Corner) -> [f32; 3] {
        let x = if corner.is_front() { 0.5 } else { -0.5 } * self.geometry.wheelbase;
        [
            x,
            corner.side() * 0.5 * self.geometry.track,
            -self.chassis.height_above_wheels,
        ]
    }

    /// Static spring compression at rest (m) of the front and rear struts, from the
    /// chassis weight split by the centre of mass position.
    pub fn static_sag(&self) -> [f32; 2] {
        let front_share = 0.5 + self.chassis.com_offset[0] / self.geometry.wheelbase;
        let weight = self.chassis.mass * STANDARD_GRAVITY;
        let k = self.suspension.stiffness;
        [
            0.5 * front_share * weight / k,
            0.5 * (1.0 - front_share) * weight / k,
        ]
    }

    /// Height of the whole vehicle's centre of mass above flat ground at rest (m).
    pub fn cg_height(&self) -> f32 {
        let r = self.wheel.radius;
        let chassis_cg = r + self.chassis.height_above_wheels + self.chassis.com_offset[2];
        let unsprung = 4.0 * (self.axle.mass + self.wheel.mass);
        (self.chassis.mass * chassis_cg + unsprung * r) / self.total_mass()
    }

    /// Rigid-body static tip-over angle on a side slope (rad): `atan((track/2) / cg)`.
    pub fn static_side_tip_angle(&self) -> f32 {
        (0.5 * self.geometry.track / self.cg_height()).atan()
    }

    /// Steering lock (rad).
    pub fn max_steering(&self) -> f32 {
        self.steering.max_angle_deg.to_radians()
    }
}

fn invalid(field: &str, value: f32, reason: &str) -> SimError {
    SimError::InvalidModel {
        origin: String::new(),
        field: field.to_string(),
        value,
        reason: reason.to_string(),
    }
}

fn finite(field: &str, v: f32) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, v, "must be finite"))
    }
}

fn positive(field: &str, v: f32) -> Result<()> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, v, "must be > 0"))
    }
}

fn non_negative(field: &str, v: f32) -> Result<()> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, v, "must be >= 0"))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn bundled_model_is_valid_and_round_trips() {
        let m = VehicleModel::v4w().unwrap();
        assert!((m.total_mass() - 3.0).abs() < 0.5);
        let again = VehicleModel::from_toml(&m.to_toml().unwrap(), "rt").unwrap();
        assert_eq!(m, again);
    }

    #[test]
    fn nan_is_rejected_with_field_name() {
        let text = V4W_TOML.replace("stiffness = 800.0", "stiffness = nan");
        let err = VehicleModel::from_toml(&text, "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("suspension.stiffness") && err.contains("bad.toml"),
            "{err}"
        );
    }
}
