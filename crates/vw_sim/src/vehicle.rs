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

impl Vehicle {
    /// Inserts the vehicle with its chassis frame at `pose`, springs at rest.
    pub fn insert(world: &mut PhysicsWorld, model: &VehicleModel, pose: Pose) -> Self {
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

        let w = &model.wheel;
        let sag = model.static_sag();
        // Small-body inertia about x and z (a compact hub); about the axle (y) the
        // model's conditioning value (that rotation is locked to the chassis anyway).
        let hub_inertia = 0.4 * model.axle.mass * (0.5 * w.radius).powi(2);
        let axle_inertia = Vector::new(hub_inertia, model.axle.spin_inertia, hub_inertia);
        let mut axles = Vec::with_capacity(4);
        let mut wheels = Vec::with_capacity(4);
        let mut wheel_colliders = Vec::with_capacity(4);
        let mut struts = Vec::with_capacity(4);
        let mut hubs = Vec::with_capacity(4);
        for corner in Corner::ALL {
            let rest = v3(model.wheel_rest_position(corner));
            let at = Pose::from_parts(pose.transform_point(rest), pose.rotation);
            let axle = world.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .pose(at)
                    .additional_mass_properties(MassProperties::new(
                        Vector::ZERO,
                        model.axle.mass,
                        axle_inertia,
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
            let shape = match w.shape {
                WheelShape::Ball => ColliderBuilder::ball(w.radius),
                WheelShape::Cylinder => ColliderBuilder::round_cylinder(
                    0.5 * w.width - w.border_radius,
                    w.radius - w.border_radius,
                    w.border_radius,
                ),
            };
            let collider = shape
                .mass(w.mass)
                .friction(w.friction)
                .collision_groups(WHEEL_GROUPS)
                .build();
            let wheel_collider =
                world
                    .colliders
                    .insert_with_parent(collider, wheel, &mut world.bodies);

            // Strut: position 0 = spring unloaded; at rest it is compressed by the sag.
            let s = &model.suspension;
            let sag = if corner.is_front() { sag[0] } else { sag[1] };
            let anchor = rest - Vector::Z * sag;
            let mut locked = JointAxesMask::LIN_Y
                | JointAxesMask::LIN_Z
                | JointAxesMask::ANG_Y
                | JointAxesMask::ANG_Z;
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
            let strut_data = strut.build();

            let d = &model.drive;
            let hub = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(Pose::from_rotation(axle_frame()))
                .local_frame2(Pose::from_rotation(axle_frame()))
                .motor_model(JointAxis::AngX, MotorModel::ForceBased)
                .motor_velocity(JointAxis::AngX, 0.0, d.motor_gain)
                .motor_max_force(JointAxis::AngX, d.max_wheel_torque)
                .contacts_enabled(false)
                .build();
            let hub = world.impulse_joints.insert(axle, wheel, hub, true);

            let strut = world.impulse_joints.insert(chassis, axle, strut_data, true);
            axles.push(axle);
            wheels.push(wheel);
            wheel_colliders.push(wheel_collider);
            struts.push(strut);
            hubs.push(hub);
        }
        let arr = |v: Vec<RigidBodyHandle>| [v[0], v[1], v[2], v[3]];
        Self {
            chassis,
            axles: arr(axles),
            wheels: arr(wheels),
            wheel_colliders: [
                wheel_colliders[0],
                wheel_colliders[1],
                wheel_colliders[2],
                wheel_colliders[3],
            ],
            struts: [struts[0], struts[1], struts[2], struts[3]],
            hubs: [hubs[0], hubs[1], hubs[2], hubs[3]],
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
