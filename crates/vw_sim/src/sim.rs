//! The simulator: one vehicle on one terrain, stepped at a fixed physics rate under a
//! slower control rate.

use rapier3d::glamx::EulerRot;
use rapier3d::parry::query::QueryDispatcher;
use rapier3d::prelude::*;
use vw_terrain::{Heightmap, Pose2};

use crate::config::SimConfig;
use crate::controller::{SpeedController, SteeringServo};
use crate::error::{Result, SimError};
use crate::fault::SimFault;
use crate::state::{BodyPose, DriveCommand, VehicleState};
use crate::surface_dispatcher::SurfaceDispatcher;
use crate::terrain_collider::TerrainShape;
use crate::vehicle::{Vehicle, kinematics};
use crate::vehicle_model::{Corner, VehicleModel};

/// One vehicle on one terrain.
///
/// ```no_run
/// # use vw_sim::*;
/// # fn main() -> Result<(), SimError> {
/// let map = vw_terrain::Heightmap::flat(101, 101, [4.0, 4.0], 0.0).map_err(|e| SimError::Terrain(e.to_string()))?;
/// let mut sim = Simulator::new(&map, VehicleModel::v4w()?, SimConfig::default())?;
/// sim.spawn(vw_terrain::Pose2::new(0.0, 0.0, 0.0))?;
/// let state = sim.step(DriveCommand::new(1.0, 0.0))?;
/// println!("{:?}", state.position);
/// # Ok(()) }
/// ```
#[derive(Debug)]
pub struct Simulator {
    world: PhysicsWorldDebug,
    terrain: Heightmap,
    terrain_template: Collider,
    chassis_terrain_template: Option<Collider>,
    terrain_collider: Option<ColliderHandle>,
    model: VehicleModel,
    config: SimConfig,
    vehicle: Option<Vehicle>,
    speed_ctl: SpeedController,
    servo: SteeringServo,
    command: DriveCommand,
    physics_steps: u64,
    fault: Option<SimFault>,
    gravity: Vector,
}

/// `PhysicsWorld` is not `Debug`; this wrapper is.
struct PhysicsWorldDebug(PhysicsWorld);

impl std::fmt::Debug for PhysicsWorldDebug {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PhysicsWorld")
            .field("bodies", &self.0.bodies.len())
            .field("colliders", &self.0.colliders.len())
            .finish()
    }
}

impl Simulator {
    /// A simulator for `terrain`; call [`Simulator::spawn`] before stepping.
    pub fn new(terrain: &Heightmap, model: VehicleModel, config: SimConfig) -> Result<Self> {
        config.validate()?;
        model.validate()?;
        let terrain_template = config.terrain.build(terrain)?;
        let chassis_terrain_template = config.terrain.build_chassis(terrain)?;
        let gravity = Vector::new(0.0, 0.0, -config.gravity);
        Ok(Self {
            world: PhysicsWorldDebug(PhysicsWorld::new()),
            terrain: terrain.clone(),
            terrain_template,
            chassis_terrain_template,
            terrain_collider: None,
            speed_ctl: SpeedController::new(config.controller.speed),
            servo: SteeringServo::new(
                model.steering.rate_deg_per_s.to_radians(),
                model.max_steering(),
            ),
            model,
            config,
            vehicle: None,
            command: DriveCommand::stop(),
            physics_steps: 0,
            fault: None,
            gravity,
        })
    }

    /// The vehicle model.
    pub fn model(&self) -> &VehicleModel {
        &self.model
    }

    /// The settings.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The terrain.
    pub fn terrain(&self) -> &Heightmap {
        &self.terrain
    }

    /// Simulated time since the last spawn settled (s).
    pub fn time(&self) -> f64 {
        self.physics_steps as f64 * f64::from(self.config.physics_dt)
    }

    /// Physics steps since the last spawn settled.
    pub fn physics_steps(&self) -> u64 {
        self.physics_steps
    }

    /// The fault that ended this episode, if any.
    pub fn fault(&self) -> Option<&SimFault> {
        self.fault.as_ref()
    }

    /// Overrides the gravity vector (m/s^2, world frame). A tilt table is gravity
    /// rotated away from the table's normal; the next spawn resets it to `-z`.
    pub fn set_gravity(&mut self, gravity: [f32; 3]) {
        self.gravity = Vector::new(gravity[0], gravity[1], gravity[2]);
        self.world.0.gravity = self.gravity;
    }

    /// (Re)starts an episode: rebuilds the world, places the vehicle at `pose` tilted to
    /// the local slope just above the terrain, lets it settle (braked, wheels straight)
    /// for `settle_time`, and resets the clock and controllers.
    pub fn spawn(&mut self, pose: Pose2) -> Result<VehicleState> {
        if !(pose.x.is_finite() && pose.y.is_finite() && pose.yaw.is_finite()) {
            return Err(SimError::InvalidSpawn {
                x: pose.x,
                y: pose.y,
                yaw: pose.yaw,
                reason: "not finite".into(),
            });
        }
        if !self.terrain.contains(pose.x, pose.y) {
            return Err(SimError::InvalidSpawn {
                x: pose.x,
                y: pose.y,
                yaw: pose.yaw,
                reason: format!("off the terrain ({})", self.terrain.describe_grid()),
            });
        }
        let mut world = PhysicsWorld::new();
        self.gravity = Vector::new(0.0, 0.0, -self.config.gravity);
        world.gravity = self.gravity;
        let p = &mut world.integration_parameters;
        p.dt = self.config.physics_dt;
        p.num_solver_iterations = self.config.solver_iterations;
        p.num_internal_pgs_iterations = self.config.pgs_iterations;
        p.normalized_prediction_distance = self.config.prediction_distance;
        p.contact_recycling = self.config.contact_recycling;
        p.warmstart_joints = self.config.warmstart_joints;
        if self.config.terrain.shape == TerrainShape::Surface {
            world
                .narrow_phase
                .set_query_dispatcher(QueryDispatcher::chain(
                    SurfaceDispatcher,
                    rapier3d::parry::query::DefaultQueryDispatcher,
                ));
        }
        self.terrain_collider = Some(world.colliders.insert(self.terrain_template.clone()));
        if let Some(c) = &self.chassis_terrain_template {
            world.colliders.insert(c.clone());
        }
        let chassis_pose = self.spawn_pose(pose);
        self.vehicle = Some(Vehicle::insert(&mut world, &self.model, chassis_pose));
        self.world = PhysicsWorldDebug(world);
        self.fault = None;
        self.speed_ctl.reset();
        self.servo.reset();
        self.command = DriveCommand::stop();
        let settle_steps =
            (f64::from(self.config.settle_time) / f64::from(self.config.physics_dt)).round() as u64;
        for _ in 0..settle_steps {
            self.physics_step()?;
        }
        self.physics_steps = 0;
        self.speed_ctl.reset();
        self.state()
    }

    /// The chassis pose for a spawn at `pose`: tilted to the plane through the four
    /// wheels' resting heights, high enough that no wheel or chassis point is in the
    /// ground.
    fn spawn_pose(&self, pose: Pose2) -> Pose {
        let m = &self.model;
        let r = m.wheel.radius;
        let mut rot = Rotation::from_rotation_z(pose.yaw);
        let mut z_req = [0.0f32; 4];
        for _ in 0..3 {
            for (i, corner) in Corner::ALL.into_iter().enumerate() {
                let rest = Vector::from_array(m.wheel_rest_position(corner));
                let c = Vector::new(pose.x, pose.y, 0.0) + rot * rest;
                z_req[i] = self.wheel_rest_height(c.x, c.y, r);
            }
            let front = 0.5 * (z_req[0] + z_req[1]);
            let rear = 0.5 * (z_req[2] + z_req[3]);
            let left = 0.5 * (z_req[0] + z_req[2]);
            let right = 0.5 * (z_req[1] + z_req[3]);
            let pitch = -(front - rear).atan2(m.geometry.wheelbase);
            let roll = (left - right).atan2(m.geometry.track);
            rot = Rotation::from_euler(EulerRot::ZYX, pose.yaw, pitch, roll);
        }
        let clearance = self.config.spawn_clearance;
        let mut z = f32::NEG_INFINITY;
        for (i, corner) in Corner::ALL.into_iter().enumerate() {
            let rest = rot * Vector::from_array(m.wheel_rest_position(corner));
            z = z.max(z_req[i] - rest.z + clearance);
        }
        // Keep the chassis box's underside out of rocks between the wheels.
        let [hx, hy, hz] = m.chassis.half_extents;
        for ix in 0..=6 {
            for iy in 0..=4 {
                let local = Vector::new(
                    hx * (ix as f32 / 3.0 - 1.0),
                    hy * (iy as f32 / 2.0 - 1.0),
                    -hz,
                );
                let w = rot * local;
                let ground = self.terrain.height_at_clamped(pose.x + w.x, pose.y + w.y);
                z = z.max(ground - w.z + clearance);
            }
        }
        Pose::from_parts(Vector::new(pose.x, pose.y, z), rot)
    }

    /// Lowest height of a ball wheel's centre at `(x, y)` that keeps it out of the ground.
    fn wheel_rest_height(&self, x: f32, y: f32, r: f32) -> f32 {
        let [dx, dy] = self.terrain.cell_size();
        let step = dx.min(dy).min(0.25 * r).max(1e-3);
        let n = (r / step).ceil() as i32;
        let mut z = f32::NEG_INFINITY;
        for i in -n..=n {
            for j in -n..=n {
                let (ox, oy) = (i as f32 * step, j as f32 * step);
                let d2 = ox * ox + oy * oy;
                if d2 > r * r {
                    continue;
                }
                let h = self.terrain.height_at_clamped(x + ox, y + oy);
                z = z.max(h + (r * r - d2).sqrt());
            }
        }
        z
    }

    fn vehicle(&self) -> Result<&Vehicle> {
        self.vehicle.as_ref().ok_or(SimError::NotSpawned)
    }

    /// Sets the command held from now on (validated; clipped to the model's limits).
    pub fn set_command(&mut self, command: DriveCommand) -> Result<()> {
        command.validate()?;
        self.command = command.clipped(&self.model);
        Ok(())
    }

    /// The command being held.
    pub fn command(&self) -> DriveCommand {
        self.command
    }

    /// One control step: holds `command` for `control_dt` and returns the state after it.
    pub fn step(&mut self, command: DriveCommand) -> Result<VehicleState> {
        self.set_command(command)?;
        for _ in 0..self.config.substeps() {
            self.physics_step()?;
        }
        self.state()
    }

    /// One physics step under the held command (low-level controllers included).
    pub fn physics_step(&mut self) -> Result<()> {
        if let Some(f) = &self.fault {
            return Err(SimError::Fault(f.clone()));
        }
        let dt = self.config.physics_dt;
        let Self {
            world,
            vehicle,
            speed_ctl,
            servo,
            command,
            model,
            ..
        } = self;
        let Some(vehicle) = vehicle.as_mut() else {
            return Err(SimError::NotSpawned);
        };
        let world = &mut world.0;
        let measured = world.bodies.get(vehicle.chassis).map_or(0.0, |b| {
            let fwd = *b.rotation() * Vector::X;
            b.linvel().dot(fwd)
        });
        let rim = speed_ctl.update(
            command.speed,
            measured,
            dt,
            model.drive.max_speed_forward,
            model.drive.max_speed_reverse,
        );
        vehicle.set_wheel_speed(world, rim);
        let steer = servo.update(command.steering, dt);
        vehicle.set_steering(world, steer);
        world.step();
        self.physics_steps += 1;
        if let Some(f) = self.check_fault() {
            self.fault = Some(f.clone());
            return Err(SimError::Fault(f));
        }
        Ok(())
    }

    fn check_fault(&self) -> Option<SimFault> {
        let world = &self.world.0;
        let time = self.time();
        let quarantined = world.quarantine().bodies().len();
        if quarantined > 0 {
            return Some(SimFault::Quarantined {
                bodies: quarantined,
                time,
            });
        }
        let vehicle = self.vehicle.as_ref()?;
        for (name, h) in vehicle.bodies() {
            let Some(body) = world.bodies.get(h) else {
                return Some(SimFault::NonFinite {
                    body: name.to_string(),
                    time,
                });
            };
            if let Some(f) = self.config.fault.check(name, &kinematics(body), time) {
                return Some(f);
            }
        }
        None
    }

    /// The vehicle's current state.
    pub fn state(&self) -> Result<VehicleState> {
        let vehicle = self.vehicle()?;
        let world = &self.world.0;
        let missing = || {
            SimError::Fault(SimFault::NonFinite {
                body: "chassis".into(),
                time: self.time(),
            })
        };
        let chassis = world.bodies.get(vehicle.chassis).ok_or_else(missing)?;
        let rot = *chassis.rotation();
        let (yaw, pitch, roll) = rot.to_euler(EulerRot::ZYX);
        let pos = chassis.translation();
        let linvel = chassis.linvel();
        let fwd = rot * Vector::X;
        let up = rot * Vector::Z;
        let tilt = up.z.clamp(-1.0, 1.0).acos();
        let mut wheel_contacts = [false; 4];
        let mut wheel_speeds = [0.0; 4];
        for i in 0..4 {
            if let Some(t) = self.terrain_collider {
                wheel_contacts[i] = world
                    .narrow_phase
                    .contact_pair(vehicle.wheel_colliders[i], t)
                    .is_some_and(|p| p.has_any_active_contact());
            }
            if let (Some(w), Some(a)) = (
                world.bodies.get(vehicle.wheels[i]),
                world.bodies.get(vehicle.axles[i]),
            ) {
                let axis = *a.rotation() * Vector::Y;
                wheel_speeds[i] = (w.angvel() - a.angvel()).dot(axis);
            }
        }
        Ok(VehicleState {
            time: self.time(),
            position: pos.to_array(),
            orientation: [rot.x, rot.y, rot.z, rot.w],
            roll,
            pitch,
            yaw,
            linear_velocity: linvel.to_array(),
            angular_velocity: chassis.angvel().to_array(),
            speed: linvel.dot(fwd),
            wheel_contacts,
            wheel_speeds,
            steering: self.servo.angle(),
            tilt,
            flipped: tilt > self.config.flip_tilt_deg.to_radians(),
            on_map: self.terrain.contains(pos.x, pos.y),
        })
    }

    /// The poses of all nine bodies (chassis, axles, wheels), chassis first; for
    /// recordings. A body missing from the world is a fault, as in [`Self::state`].
    pub fn body_poses(&self) -> Result<Vec<BodyPose>> {
        let vehicle = self.vehicle()?;
        let world = &self.world.0;
        vehicle
            .bodies()
            .map(|(name, h)| {
                let body = world.bodies.get(h).ok_or_else(|| {
                    SimError::Fault(SimFault::NonFinite {
                        body: name.to_string(),
                        time: self.time(),
                    })
                })?;
                let k = kinematics(body);
                Ok(BodyPose {
                    name,
                    position: k.position,
                    rotation: k.rotation,
                })
            })
            .collect()
    }

    /// Runs `n` physics steps under the held command (benchmarks).
    pub fn run_physics_steps(&mut self, n: u64) -> Result<()> {
        for _ in 0..n {
            self.physics_step()?;
        }
        Ok(())
    }

    /// Corrupts the chassis velocity with NaN (fault-containment tests).
    #[doc(hidden)]
    pub fn inject_nan_for_tests(&mut self) {
        if let Some(v) = &self.vehicle
            && let Some(b) = self.world.0.bodies.get_mut(v.chassis)
        {
            b.set_linvel(Vector::new(f32::NAN, 0.0, 0.0), true);
        }
    }
}
