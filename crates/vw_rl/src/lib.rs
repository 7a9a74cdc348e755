//! Vertiwheel's reinforcement learning: PPO (clipped surrogate, GAE, observation
//! normalisation) over `[frozen SWAE latent, heading error, speed]`, trained through the
//! paper's four-stage difficulty curriculum.
