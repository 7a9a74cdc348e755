//! Low-level control (paper 3.B.2): a PID speed controller that turns the desired linear
//! speed into a wheel-speed drive command, and a steering servo with a slew-rate limit.
//!
//! Both run at the physics rate (as an ESC and a servo do), tracking the command that the
//! control step (10 Hz by default) holds.

use serde::{Deserialize, Serialize};

/// Speed PID gains. The output is a wheel rim speed (m/s): feed-forward of the desired
/// speed plus the PID correction on the measured speed along the heading, saturated at the
/// vehicle's top speed; the wheel velocity motors (torque-limited) then track it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(default, deny_unknown_fields)]
pub struct SpeedPidConfig {
    /// Proportional gain (m/s per m/s of error); default 1.0.
    pub kp: f32,
    /// Integral gain (m/s per m of accumulated error); default 2.0.
    pub ki: f32,
    /// Derivative gain (m/s per m/s^2); default 0.0.
    pub kd: f32,
    /// Limit of the integral term's contribution (m/s); default 0.5.
    pub integral_limit: f32,
}

impl Default for SpeedPidConfig {
    fn default() -> Self {
        Self {
            kp: 1.0,
            ki: 2.0,
            kd: 0.0,
            integral_limit: 0.5,
        }
    }
}

/// Low-level controller settings.
#[derive(
    Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default, documented::DocumentedFields,
)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// Speed PID gains.
    pub speed: SpeedPidConfig,
}

/// The PID speed controller state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpeedController {
    cfg: SpeedPidConfig,
    integral: f32,
    prev_error: Option<f32>,
}

impl SpeedController {
    /// A controller at rest.
    #[must_use]
    pub fn new(cfg: SpeedPidConfig) -> Self {
        Self {
            cfg,
            integral: 0.0,
            prev_error: None,
        }
    }

    /// Clears the integral and derivative memory.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.prev_error = None;
    }

    /// One update: the rim-speed command (m/s) in `[-max_reverse, max_forward]`.
    pub fn update(
        &mut self,
        desired: f32,
        measured: f32,
        dt: f32,
        max_forward: f32,
        max_reverse: f32,
    ) -> f32 {
        if desired == 0.0 {
            // Stop means brake: hold the wheels, forget the integral.
            self.reset();
            return 0.0;
        }
        let error = desired - measured;
        let derivative = match self.prev_error {
            Some(prev) if dt > 0.0 => (error - prev) / dt,
            _ => 0.0,
        };
        self.prev_error = Some(error);
        let unsaturated = |integral: f32| {
            desired + self.cfg.kp * error + self.cfg.ki * integral + self.cfg.kd * derivative
        };
        // Conditional integration (anti-windup): only integrate while the output is not
        // saturated, and keep the integral's contribution within its limit.
        if self.cfg.ki > 0.0 {
            let lim = self.cfg.integral_limit / self.cfg.ki;
            let candidate = (self.integral + error * dt).clamp(-lim, lim);
            let out = unsaturated(candidate);
            if out < max_forward && out > -max_reverse {
                self.integral = candidate;
            }
        }
        let out = unsaturated(self.integral);
        // Never drive against the commanded direction (no reverse while braking to a lower speed).
        let out = if desired > 0.0 {
            out.max(0.0)
        } else {
            out.min(0.0)
        };
        out.clamp(-max_reverse, max_forward)
    }
}

/// A steering servo: moves towards the target angle at most `rate` rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SteeringServo {
    angle: f32,
    rate: f32,
    max_angle: f32,
}

impl SteeringServo {
    /// A servo centred, with slew rate `rate` (rad/s) and lock `max_angle` (rad).
    #[must_use]
    pub fn new(rate: f32, max_angle: f32) -> Self {
        Self {
            angle: 0.0,
            rate,
            max_angle,
        }
    }

    /// Current servo angle (rad).
    pub fn angle(&self) -> f32 {
        self.angle
    }

    /// Re-centres the servo.
    pub fn reset(&mut self) {
        self.angle = 0.0;
    }

    /// Moves towards `target` (clamped to the lock) for `dt` seconds; returns the angle.
    pub fn update(&mut self, target: f32, dt: f32) -> f32 {
        let target = target.clamp(-self.max_angle, self.max_angle);
        let max_step = self.rate * dt;
        self.angle += (target - self.angle).clamp(-max_step, max_step);
        self.angle
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn servo_is_rate_limited_and_clamped() {
        let mut s = SteeringServo::new(1.0, 0.5);
        assert!((s.update(1.0, 0.1) - 0.1).abs() < 1e-6);
        for _ in 0..20 {
            s.update(1.0, 0.1);
        }
        assert!((s.angle() - 0.5).abs() < 1e-6);
    }

    #[test]
    fn pid_saturates_and_brakes() {
        let mut c = SpeedController::new(SpeedPidConfig::default());
        let out = c.update(2.0, 0.0, 0.005, 2.1, 0.8);
        assert!((out - 2.1).abs() < 1e-6);
        assert_eq!(c.update(0.0, 1.0, 0.005, 2.1, 0.8), 0.0);
        let out = c.update(-0.5, 0.0, 0.005, 2.1, 0.8);
        assert!((-0.8..0.0).contains(&out));
    }
}
