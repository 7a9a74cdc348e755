//! Generalised advantage estimation with explicit terminated / truncated flags.

/// One rollout's per-step data, `T x N` row-major (step `t`, environment `i` at
/// `t * N + i`).
#[derive(Debug, Clone, Copy)]
pub struct GaeInput<'a> {
    /// Environments `N`.
    pub num_envs: usize,
    /// Rewards `r_t` (already scaled).
    pub rewards: &'a [f32],
    /// Critic values `V(s_t)`.
    pub values: &'a [f32],
    /// The episode ended in a terminal state on step `t` (goal, roll-over): no bootstrap.
    pub terminated: &'a [bool],
    /// The episode hit the time limit on step `t`: bootstrap with `final_values`.
    pub truncated: &'a [bool],
    /// `V(final observation)` where `truncated`, ignored elsewhere.
    pub final_values: &'a [f32],
    /// `V(s_T)` of the observation after the rollout's last step, per environment.
    pub last_values: &'a [f32],
    /// Discount.
    pub gamma: f32,
    /// GAE lambda.
    pub lambda: f32,
}

/// Advantages and returns (`advantages + values`), `T x N` like the input.
///
/// `delta_t = r_t + gamma * V_next * (1 - terminated_t) - V(s_t)`, where `V_next` is
/// `V(final_obs_t)` after a truncation and `V(s_{t+1})` otherwise; the recursion
/// `A_t = delta_t + gamma * lambda * A_{t+1}` is cut wherever the episode ended. A time
/// limit is therefore not mistaken for a terminal state (Pardo et al., 2018).
pub fn compute_gae(input: &GaeInput<'_>) -> (Vec<f32>, Vec<f32>) {
    let n = input.num_envs;
    let len = input.rewards.len();
    let steps = len / n.max(1);
    let mut adv = vec![0.0f32; len];
    for i in 0..n {
        let mut carry = 0.0f32;
        for t in (0..steps).rev() {
            let k = t * n + i;
            let ended = input.terminated[k] || input.truncated[k];
            let next_value = if input.terminated[k] {
                0.0
            } else if input.truncated[k] {
                input.final_values[k]
            } else if t + 1 == steps {
                input.last_values[i]
            } else {
                input.values[k + n]
            };
            let delta = input.rewards[k] + input.gamma * next_value - input.values[k];
            if ended {
                carry = 0.0;
            }
            carry = delta + input.gamma * input.lambda * carry;
            adv[k] = carry;
        }
    }
    let returns = adv.iter().zip(input.values).map(|(a, v)| a + v).collect();
    (adv, returns)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One environment, 4 steps: a step, a truncation (bootstrapped with V = 5), a new
    /// episode's step, and a terminal step. Hand computation with gamma = 0.5,
    /// lambda = 0.5 (gamma * lambda = 0.25):
    /// - t=3 terminal:  delta = 4 - 1 = 3, A = 3
    /// - t=2: delta = 0 + 0.5 * 1 - 2 = -1.5, A = -1.5 + 0.25 * 3 = -0.75
    /// - t=1 truncated: delta = 2 + 0.5 * 5 - 3 = 1.5, A = 1.5 (cut: next step is a new episode)
    /// - t=0: delta = 1 + 0.5 * 3 - 1 = 1.5, A = 1.5 + 0.25 * 1.5 = 1.875
    #[test]
    fn hand_computed_example_with_a_truncated_episode() {
        let input = GaeInput {
            num_envs: 1,
            rewards: &[1.0, 2.0, 0.0, 4.0],
            values: &[1.0, 3.0, 2.0, 1.0],
            terminated: &[false, false, false, true],
            truncated: &[false, true, false, false],
            final_values: &[0.0, 5.0, 0.0, 0.0],
            last_values: &[100.0],
            gamma: 0.5,
            lambda: 0.5,
        };
        let (adv, ret) = compute_gae(&input);
        assert_eq!(adv, vec![1.875, 1.5, -0.75, 3.0]);
        assert_eq!(ret, vec![2.875, 4.5, 1.25, 4.0]);
    }

    /// Two environments interleaved; the last step bootstraps from `last_values`, and a
    /// truncation is not a terminal (treating it as one would give A = 2 - 3 = -1).
    #[test]
    fn bootstraps_the_rollout_end_and_interleaves_environments() {
        let input = GaeInput {
            num_envs: 2,
            rewards: &[1.0, 2.0, 1.0, 2.0],
            values: &[0.0, 3.0, 1.0, 3.0],
            terminated: &[false, false, false, false],
            truncated: &[false, false, false, true],
            final_values: &[0.0, 0.0, 0.0, 4.0],
            last_values: &[2.0, 9.0],
            gamma: 1.0,
            lambda: 1.0,
        };
        let (adv, _) = compute_gae(&input);
        // env 0: t=1: 1 + 2 - 1 = 2; t=0: 1 + 1 - 0 + 2 = 4.
        // env 1: t=1 truncated: 2 + 4 - 3 = 3; t=0: 2 + 3 - 3 + 3 = 5.
        assert_eq!(adv, vec![4.0, 5.0, 2.0, 3.0]);
    }
}
