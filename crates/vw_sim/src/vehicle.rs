//! The vehicle's rigid bodies and joints in a rapier world.
//!
//! Nine bodies: the chassis, four axle bodies (hub/knuckle) and four wheels. Each axle
//! hangs from the chassis on a strut joint: free along the chassis z axis (a force-based
//! spring-damper position motor with travel limits) and, at the front, about that axis
//! too (the steering kingpin, an acceleration-based position motor with a torque limit
//! driven by the servo). Each wheel turns on its axle body about the axle (y) through a
//! revolute joint whose velocity motor, torque-limited, is the drive; all four get the
//! same speed target (locked differentials). Wheels are real colliders (ball or rounded
//! cylinder), so they can touch rock faces.

use std::f32::consts::FRAC_PI_2;

use rapier3d::prelude::*;

use crate::fault::BodyKinematics;
use crate::terrain_collider::{CHASSIS_GROUPS, WHEEL_GROUPS};
use crate::vehicle_model::{Corner, VehicleModel, WheelShape};

/// Handles of one vehicle's parts.
#[derive(Debug, Clone)]
pub(crate) struct Vehicle {
    pub chassis: RigidBodyHandle,
    pub axles: [RigidBodyHandle; 4],
    pub wheels: [RigidBodyHandle; 4],
    pub wheel_colliders: [ColliderHandle; 4],
    pub struts: [ImpulseJointHandle; 4],
    pub hubs: [ImpulseJointHandle; 4],
    /// Last motor targets written, to avoid touching joints that did not change.
    last_wheel_speed: f32,
    last_steer: f32,
    model: VehicleModel,
}

/// Joint frame whose x axis is the chassis z axis (strut / kingpin).
fn strut_frame() -> Rotation {
    Rotation::from_rotation_y(-FRAC_PI_2)
}

/// Joint frame whose x axis is the chassis y axis (wheel axle).
fn axle_frame() -> Rotation {
    Rotation::from_rotation_z(FRAC_PI_2)
}

fn v3(a: [f32; 3]) -> Vector {
    Vector::new(a[0], a[1], a[2])
}

/// Handles of one corner's parts: its axle body and wheel, the wheel's collider, and the
/// strut and hub joints.
struct CornerParts {
    axle: RigidBodyHandle,
    wheel: RigidBodyHandle,
    wheel_collider: ColliderHandle,
    strut: ImpulseJointHandle,
    hub: ImpulseJointHandle,
}

impl Vehicle {
    /// Inserts the vehicle with its chassis frame at `pose`, springs at rest: the chassis,
    /// then each corner in [`Corner::ALL`] order.
    pub fn insert(world: &mut PhysicsWorld, model: &VehicleModel, pose: Pose) -> Self {
        let chassis = insert_chassis(world, model, pose);
        let corners = Corner::ALL.map(|corner| insert_corner(world, model, pose, chassis, corner));
        Self {
            chassis,
            axles: corners.each_ref().map(|c| c.axle),
            wheels: corners.each_ref().map(|c| c.wheel),
            wheel_colliders: corners.each_ref().map(|c| c.wheel_collider),
            struts: corners.each_ref().map(|c| c.strut),
            hubs: corners.each_ref().map(|c| c.hub),
            last_wheel_speed: 0.0,
            last_steer: 0.0,
            model: model.clone(),
        }
    }

    /// Sets the drive: rim speed `speed` (m/s) on all four wheels (locked differentials).
    pub fn set_wheel_speed(&mut self, world: &mut PhysicsWorld, speed: f32) {
        if speed.to_bits() == self.last_wheel_speed.to_bits() {
            return;
        }
        self.last_wheel_speed = speed;
        let omega = speed / self.model.wheel.radius;
        let gain = self.model.drive.motor_gain;
        for hub in self.hubs {
            if let Some(j) = world.impulse_joints.get_mut(hub, false) {
                j.data.set_motor_velocity(JointAxis::AngX, omega, gain);
            }
        }
    }

    /// Sets the kingpin target angle (rad, positive = left) of both front wheels.
    pub fn set_steering(&mut self, world: &mut PhysicsWorld, angle: f32) {
        if angle.to_bits() == self.last_steer.to_bits() {
            return;
        }
        self.last_steer = angle;
        let st = &self.model.steering;
        for strut in &self.struts[..2] {
            if let Some(j) = world.impulse_joints.get_mut(*strut, false) {
                j.data
                    .set_motor_position(JointAxis::AngX, angle, st.stiffness, st.damping);
            }
        }
    }

    /// All nine bodies with their names, for fault checks.
    pub fn bodies(&self) -> impl Iterator<Item = (&'static str, RigidBodyHandle)> + '_ {
        const AXLES: [&str; 4] = ["axle fl", "axle fr", "axle rl", "axle rr"];
        const WHEELS: [&str; 4] = ["wheel fl", "wheel fr", "wheel rl", "wheel rr"];
        std::iter::once(("chassis", self.chassis))
            .chain(AXLES.into_iter().zip(self.axles))
            .chain(WHEELS.into_iter().zip(self.wheels))
    }
}

/// Kinematics of one body.
pub(crate) fn kinematics(body: &RigidBody) -> BodyKinematics {
    let p = body.translation();
    let q = body.rotation();
    let v = body.linvel();
    let w = body.angvel();
    BodyKinematics {
        position: p.to_array(),
        rotation: [q.x, q.y, q.z, q.w],
        linvel: v.to_array(),
        angvel: w.to_array(),
    }
}

/// The chassis: a box of the model's half extents whose mass sits at the centre-of-mass
/// offset, with the inertia of a uniform box of that mass.
fn insert_chassis(world: &mut PhysicsWorld, model: &VehicleModel, pose: Pose) -> RigidBodyHandle {
    let c = &model.chassis;
    let [hx, hy, hz] = c.half_extents;
    let m = c.mass;
    let inertia = Vector::new(
        m / 3.0 * (hy * hy + hz * hz),
        m / 3.0 * (hx * hx + hz * hz),
        m / 3.0 * (hx * hx + hy * hy),
    );
    let chassis_body = RigidBodyBuilder::dynamic()
        .pose(pose)
        .can_sleep(false)
        .build();
    let chassis = world.bodies.insert(chassis_body);
    let chassis_collider = ColliderBuilder::cuboid(hx, hy, hz)
        .mass_properties(MassProperties::new(v3(c.com_offset), m, inertia))
        .friction(0.5)
        .collision_groups(CHASSIS_GROUPS)
        .build();
    world
        .colliders
        .insert_with_parent(chassis_collider, chassis, &mut world.bodies);
    chassis
}

/// One corner at its rest position: the axle body and the wheel with its collider, the
/// hub joint that drives the wheel on the axle, then the strut joint that hangs the axle
/// from the chassis.
fn insert_corner(
    world: &mut PhysicsWorld,
    model: &VehicleModel,
    pose: Pose,
    chassis: RigidBodyHandle,
    corner: Corner,
) -> CornerParts {
    let rest = v3(model.wheel_rest_position(corner));
    let at = Pose::from_parts(pose.transform_point(rest), pose.rotation);
    let axle = world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .pose(at)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                model.axle.mass,
                axle_inertia(model),
            ))
            .can_sleep(false)
            .build(),
    );
    let wheel = world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .pose(at)
            .can_sleep(false)
            .build(),
    );
    let wheel_collider =
        world
            .colliders
            .insert_with_parent(wheel_collider(model), wheel, &mut world.bodies);
    let strut_data = strut_joint(model, corner, rest);
    let hub = world
        .impulse_joints
        .insert(axle, wheel, hub_joint(model), true);
    let strut = world.impulse_joints.insert(chassis, axle, strut_data, true);
    CornerParts {
        axle,
        wheel,
        wheel_collider,
        strut,
        hub,
    }
}

/// The axle body's inertia: a compact hub's about x and z; about the axle (y) the
/// model's conditioning value (that rotation is locked to the chassis anyway).
fn axle_inertia(model: &VehicleModel) -> Vector {
    let hub_inertia = 0.4 * model.axle.mass * (0.5 * model.wheel.radius).powi(2);
    Vector::new(hub_inertia, model.axle.spin_inertia, hub_inertia)
}

/// The wheel's collider: a ball or a rounded cylinder of the wheel's radius, with its
/// mass and friction.
fn wheel_collider(model: &VehicleModel) -> Collider {
    let w = &model.wheel;
    let shape = match w.shape {
        WheelShape::Ball => ColliderBuilder::ball(w.radius),
        WheelShape::Cylinder => ColliderBuilder::round_cylinder(
            0.5 * w.width - w.border_radius,
            w.radius - w.border_radius,
            w.border_radius,
        ),
    };
    shape
        .mass(w.mass)
        .friction(w.friction)
        .collision_groups(WHEEL_GROUPS)
        .build()
}

/// The strut from the chassis to the axle at `rest`: free along the chassis z axis, a
/// spring-damper position motor with travel limits (position 0 = spring unloaded; at
/// rest it is compressed by the static sag), and at the front also free about that axis,
/// the steering kingpin with its torque-limited servo.
fn strut_joint(model: &VehicleModel, corner: Corner, rest: Vector) -> GenericJoint {
    let s = &model.suspension;
    let sag = model.static_sag();
    let sag = if corner.is_front() { sag[0] } else { sag[1] };
    let anchor = rest - Vector::Z * sag;
    let mut locked =
        JointAxesMask::LIN_Y | JointAxesMask::LIN_Z | JointAxesMask::ANG_Y | JointAxesMask::ANG_Z;
    if !corner.is_front() {
        locked |= JointAxesMask::ANG_X;
    }
    let mut strut = GenericJointBuilder::new(locked)
        .local_frame1(Pose::from_parts(anchor, strut_frame()))
        .local_frame2(Pose::from_parts(Vector::ZERO, strut_frame()))
        .limits(JointAxis::LinX, [sag - s.droop, sag + s.bump])
        .motor_model(JointAxis::LinX, MotorModel::ForceBased)
        .motor_position(JointAxis::LinX, 0.0, s.stiffness, s.damping)
        .contacts_enabled(false);
    if corner.is_front() {
        let st = &model.steering;
        strut = strut
            .motor_position(JointAxis::AngX, 0.0, st.stiffness, st.damping)
            .motor_max_force(JointAxis::AngX, st.max_torque);
    }
    strut.build()
}

/// The hub from the axle body to the wheel: a revolute joint about the axle whose
/// torque-limited velocity motor is the drive (target 0 until the first command).
fn hub_joint(model: &VehicleModel) -> GenericJoint {
    let d = &model.drive;
    GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
        .local_frame1(Pose::from_rotation(axle_frame()))
        .local_frame2(Pose::from_rotation(axle_frame()))
        .motor_model(JointAxis::AngX, MotorModel::ForceBased)
        .motor_velocity(JointAxis::AngX, 0.0, d.motor_gain)
        .motor_max_force(JointAxis::AngX, d.max_wheel_torque)
        .contacts_enabled(false)
        .build()
}
