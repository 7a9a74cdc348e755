//! Physical properties of the simulated V4W (not implementation details), for each
//! simulator profile: the default (converged), the old reference model and the fast one.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vw_sim::scenario::Scenario;
use vw_sim::{DriveCommand, SimConfig, Simulator, VehicleModel};
use vw_terrain::{Heightmap, Pose2};

/// The whole suite, once per profile.
macro_rules! physics_suite {
    ($profile:ident, $config:expr) => {
        mod $profile {
            use super::*;

            fn config() -> SimConfig {
                $config
            }

            fn model() -> VehicleModel {
                VehicleModel::v4w().unwrap()
            }

            #[test]
            fn drives_straight_on_flat_ground_at_the_commanded_speed() {
                let out = Scenario::straight()
                    .unwrap()
                    .run(&model(), &config())
                    .unwrap();
                let travelled = out.end().position[0] - out.start.position[0];
                assert!(travelled > 3.0, "only travelled {travelled} m");
                let drift = out.lateral_drift_over(3.0);
                eprintln!(
                    "straight: lateral drift {drift:.4} m over 3 m, end speed {:.3} m/s",
                    out.end().speed
                );
                assert!(drift < 0.02, "lateral drift {drift} m over 3 m");
                // Speed over the last second (after the 1 m/s command has been held for 3 s).
                let tail = &out.trajectory[out.trajectory.len() - 10..];
                for s in tail {
                    assert!(
                        (s.speed - 1.0).abs() < 0.1,
                        "speed {} vs 1.0 commanded",
                        s.speed
                    );
                }
                assert!(out.end().wheel_contacts.iter().all(|&c| c));
            }

            #[test]
            fn climbs_a_rounded_rock_of_0_8_wheel_radii() {
                let m = model();
                let out = Scenario::rounded_rock(0.8 * m.wheel.radius)
                    .unwrap()
                    .run(&m, &config())
                    .unwrap();
                let rear_axle_x = out.end().position[0] - 0.5 * m.geometry.wheelbase;
                assert!(
                    rear_axle_x > 0.3,
                    "rear axle at x = {rear_axle_x}, rock at 0"
                );
                assert!(!out.end().flipped);
            }

            #[test]
            fn cannot_climb_a_vertical_step_of_2_5_wheel_radii() {
                let m = model();
                let out = Scenario::step(2.5 * m.wheel.radius)
                    .unwrap()
                    .run(&m, &config())
                    .unwrap();
                // Getting over means the rear axle reaching the top (x >= 0).
                let max_rear = out
                    .trajectory
                    .iter()
                    .map(|s| s.position[0] - 0.5 * m.geometry.wheelbase * s.pitch.cos())
                    .fold(f32::MIN, f32::max);
                assert!(
                    max_rear < 0.0,
                    "rear axle reached x = {max_rear} past the step"
                );
            }

            /// Ramps gravity's component along `dir` (a tilt table rotating about the axis normal to
            /// `dir`) by `rate` rad per control step from `from`, until `done(state)`; returns the
            /// table angle then.
            fn ramp_until(
                sim: &mut Simulator,
                dir: [f32; 2],
                from: f32,
                to: f32,
                rate: f32,
                done: impl Fn(&vw_sim::VehicleState) -> bool,
            ) -> Option<f32> {
                let g = 9.81f32;
                let mut theta = from;
                while theta <= to {
                    sim.set_gravity([
                        dir[0] * g * theta.sin(),
                        dir[1] * g * theta.sin(),
                        -g * theta.cos(),
                    ]);
                    let s = sim.step(DriveCommand::stop()).unwrap();
                    if done(&s) {
                        return Some(theta);
                    }
                    theta += rate;
                }
                None
            }

            #[test]
            fn tilt_table_side_tip_over_angle_matches_the_static_formula() {
                let m = model();
                let expected = m.static_side_tip_angle();
                let map = Heightmap::with_cell_size([2.0, 2.0], 0.05, 0.0).unwrap();
                let mut cfg = config();
                // A grippy table so the vehicle tips before it slides (as on a real tilt table).
                cfg.terrain.friction = 3.0;
                let mut sim = Simulator::new(&map, m.clone(), cfg).unwrap();
                sim.spawn(Pose2::new(0.0, 0.0, 0.0)).unwrap();
                // Table tilts with the vehicle's right side down (gravity towards -y).
                let start = expected - 6f32.to_radians();
                let tip = ramp_until(
                    &mut sim,
                    [0.0, -1.0],
                    start,
                    expected + 8f32.to_radians(),
                    0.1f32.to_radians(),
                    |s| s.roll.abs() > 10f32.to_radians(),
                )
                .expect("never tipped");
                let err = (tip - expected).abs().to_degrees();
                eprintln!(
                    "tilt table: tipped at {:.2} deg, atan((track/2)/cg) = {:.2} deg",
                    tip.to_degrees(),
                    expected.to_degrees()
                );
                assert!(
                    err < 3.0,
                    "tipped at {:.2} deg, formula atan((track/2)/cg) = {:.2} deg",
                    tip.to_degrees(),
                    expected.to_degrees()
                );
            }

            /// Tilts the ground under the braked vehicle nose-up to `theta_deg` over 1 s, then
            /// returns how far it moves in the following 2 s.
            fn slide_after_tilt(mu: f32, theta_deg: f32) -> f32 {
                let mut m = model();
                m.wheel.friction = mu;
                let map = Heightmap::with_cell_size([3.0, 1.0], 0.05, 0.0).unwrap();
                let mut cfg = config();
                cfg.terrain.friction = mu;
                let mut sim = Simulator::new(&map, m, cfg).unwrap();
                sim.spawn(Pose2::new(0.0, 0.0, 0.0)).unwrap();
                let theta = theta_deg.to_radians();
                let g = 9.81f32;
                let mut held_from = None;
                for k in 1..=30 {
                    let t = theta * (k as f32 / 10.0).min(1.0);
                    sim.set_gravity([-g * t.sin(), 0.0, -g * t.cos()]);
                    let s = sim.step(DriveCommand::stop()).unwrap();
                    if k == 10 {
                        held_from = Some(s.position);
                    }
                }
                let s = sim.state().unwrap();
                let p0 = held_from.unwrap();
                ((s.position[0] - p0[0]).powi(2) + (s.position[1] - p0[1]).powi(2)).sqrt()
            }

            #[test]
            fn braked_vehicle_holds_below_the_friction_angle_and_slides_above() {
                let mu = 0.5f32;
                let limit = mu.atan().to_degrees(); // 26.6 deg
                let held = slide_after_tilt(mu, limit - 4.0);
                let slid = slide_after_tilt(mu, limit + 4.0);
                eprintln!(
                    "friction mu = {mu}: moved {held:.4} m at {:.1} deg, {slid:.3} m at {:.1} deg",
                    limit - 4.0,
                    limit + 4.0
                );
                assert!(held < 0.01, "moved {held} m at {} deg", limit - 4.0);
                assert!(slid > 0.2, "moved only {slid} m at {} deg", limit + 4.0);
            }

            #[test]
            fn spawns_settled_on_a_slope_and_holds() {
                let theta = 20f32.to_radians();
                let map = Heightmap::from_fn(101, 61, [2.0, 1.2], |x, _| x * theta.tan()).unwrap();
                let mut sim = Simulator::new(&map, model(), config()).unwrap();
                let s0 = sim.spawn(Pose2::new(0.0, 0.0, 0.0)).unwrap();
                assert_eq!(s0.wheels_in_contact(), 4, "{:?}", s0.wheel_contacts);
                assert!(
                    (s0.pitch + theta).abs() < 2f32.to_radians(),
                    "pitch {}",
                    s0.pitch
                );
                for _ in 0..20 {
                    sim.step(DriveCommand::stop()).unwrap();
                }
                let s = sim.state().unwrap();
                let moved = (s.position[0] - s0.position[0]).abs();
                assert!(moved < 0.01, "slid {moved} m on a 20 deg slope");
            }

            #[test]
            fn same_scenario_twice_is_bit_identical() {
                let sc = Scenario::rounded_rock(0.05).unwrap();
                let a = sc.run(&model(), &config()).unwrap();
                let b = sc.run(&model(), &config()).unwrap();
                assert_eq!(a.trajectory.len(), b.trajectory.len());
                for (x, y) in a.trajectory.iter().zip(&b.trajectory) {
                    assert_eq!(
                        x.bit_pattern(),
                        y.bit_pattern(),
                        "diverged at t = {}",
                        x.time
                    );
                }
                // Re-spawning in the same simulator replays the episode exactly too.
                let mut sim = Simulator::new(&sc.terrain, model(), config()).unwrap();
                let c = sc.run_in(&mut sim).unwrap();
                let d = sc.run_in(&mut sim).unwrap();
                assert_eq!(c.end().bit_pattern(), a.end().bit_pattern());
                assert_eq!(d.end().bit_pattern(), a.end().bit_pattern());
            }

            #[test]
            fn steering_left_turns_left() {
                let map = Heightmap::with_cell_size([4.0, 4.0], 0.05, 0.0).unwrap();
                let mut sim = Simulator::new(&map, model(), config()).unwrap();
                sim.spawn(Pose2::new(-1.0, -1.0, 0.0)).unwrap();
                let mut s = sim.state().unwrap();
                for _ in 0..15 {
                    s = sim.step(DriveCommand::new(0.8, 0.4)).unwrap();
                }
                assert!(s.yaw > 0.3, "yaw {}", s.yaw);
                assert!(s.position[1] > -1.0);
                assert!((s.steering - 0.4).abs() < 1e-4);
            }

            #[test]
            fn heightfield_collider_drives_like_the_trimesh() {
                let sc = Scenario::straight().unwrap();
                let mut cfg = config();
                cfg.terrain.shape = vw_sim::TerrainShape::HeightField;
                let a = sc.run(&model(), &cfg).unwrap();
                let b = sc.run(&model(), &config()).unwrap();
                let d = vw_sim::scenario::StateDifference::between(a.end(), b.end());
                assert!(d.position < 0.01 && d.angle < 0.01, "{d:?}");
            }

            #[test]
            fn random_driving_on_the_stage4_course_never_panics() {
                let map = vw_terrain::TerrainPreset::stage(4)
                    .unwrap()
                    .build(&vw_terrain::asset_dir())
                    .unwrap();
                let mut sim = Simulator::new(&map, model(), config()).unwrap();
                let mut seed = 7u64;
                let mut uniform = move || {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    (seed % 10_000) as f32 / 10_000.0
                };
                for _ in 0..4 {
                    let start = Pose2::new(
                        -1.0 + 2.0 * uniform(),
                        -0.3 + 0.6 * uniform(),
                        6.0 * uniform(),
                    );
                    let s0 = sim.spawn(start).unwrap();
                    assert!(s0.on_map && !s0.flipped, "{s0:?}");
                    for _ in 0..30 {
                        let cmd = DriveCommand::from_normalized(
                            2.0 * uniform() - 1.0,
                            2.0 * uniform() - 1.0,
                            sim.model(),
                        )
                        .unwrap();
                        match sim.step(cmd) {
                            Ok(s) if s.on_map => {}
                            Ok(_) => break,
                            // A fault is a value the caller handles, never a panic.
                            Err(vw_sim::SimError::Fault(_)) => break,
                            Err(e) => panic!("{e}"),
                        }
                    }
                }
            }

            #[test]
            fn simulators_on_other_threads_give_the_same_bits() {
                let sc = Scenario::rounded_rock(0.05).unwrap();
                let serial = sc.run(&model(), &config()).unwrap();
                let ends: Vec<_> = std::thread::scope(|s| {
                    let handles: Vec<_> = (0..2)
                        .map(|_| s.spawn(|| *sc.run(&model(), &config()).unwrap().end()))
                        .collect();
                    handles.into_iter().map(|h| h.join().unwrap()).collect()
                });
                for e in ends {
                    assert_eq!(e.bit_pattern(), serial.end().bit_pattern());
                }
            }
        }
    };
}

physics_suite!(converged, SimConfig::converged());
physics_suite!(reference, SimConfig::reference());
physics_suite!(fast, SimConfig::fast());
