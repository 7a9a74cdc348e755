//! Where the fast encoder's time goes: one duration per stage, summed over a call.

use std::time::{Duration, Instant};

/// Time spent in each stage of
/// [`FrozenEncoder::encode_batch_profiled`](crate::FrozenEncoder::encode_batch_profiled),
/// summed over the crops of the call.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LayerTimes {
    /// Scaling the heights into the first layer's bordered input.
    pub input: Duration,
    /// Each convolution with its leaky ReLU, first to last.
    pub convs: Vec<Duration>,
    /// The linear head.
    pub head: Duration,
    /// Standardising the latents.
    pub norm: Duration,
}

impl LayerTimes {
    /// `(stage name, duration)` in pipeline order: `input`, `conv1`.., `head`, `norm`.
    pub fn stages(&self) -> Vec<(String, Duration)> {
        let mut v = vec![("input".to_string(), self.input)];
        v.extend(
            self.convs
                .iter()
                .enumerate()
                .map(|(i, d)| (format!("conv{}", i + 1), *d)),
        );
        v.push(("head".into(), self.head));
        v.push(("norm".into(), self.norm));
        v
    }

    /// Sum of every stage.
    pub fn total(&self) -> Duration {
        self.stages().iter().map(|(_, d)| *d).sum()
    }

    /// Adds `other` stage by stage.
    pub fn add(&mut self, other: &Self) {
        self.input += other.input;
        if self.convs.len() < other.convs.len() {
            self.convs.resize(other.convs.len(), Duration::ZERO);
        }
        for (a, b) in self.convs.iter_mut().zip(&other.convs) {
            *a += *b;
        }
        self.head += other.head;
        self.norm += other.norm;
    }
}

/// A stage of the pipeline.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Stage {
    Input,
    Conv(usize),
    Head,
}

/// Charges the time since the previous lap to a stage; does nothing when not profiling.
#[derive(Debug)]
pub(crate) struct Clock<'a> {
    run: Option<(&'a mut LayerTimes, Instant)>,
}

impl<'a> Clock<'a> {
    /// Starts timing into `times`, or a no-op clock for `None`.
    pub(crate) fn start(times: Option<&'a mut LayerTimes>) -> Self {
        Self {
            run: times.map(|t| (t, Instant::now())),
        }
    }

    /// Charges the time since the last lap to `stage`.
    pub(crate) fn lap(&mut self, stage: Stage) {
        if let Some((times, last)) = &mut self.run {
            let now = Instant::now();
            let d = now - *last;
            *last = now;
            match stage {
                Stage::Input => times.input += d,
                Stage::Conv(i) => {
                    if times.convs.len() <= i {
                        times.convs.resize(i + 1, Duration::ZERO);
                    }
                    times.convs[i] += d;
                }
                Stage::Head => times.head += d,
            }
        }
    }
}
