//! Working memory of the fast encoder, kept between calls.

use std::sync::Mutex;

/// Floats per 64-byte cache line.
const LINE: usize = 16;

/// A zero-initialised `f32` buffer whose used part starts on a cache line, so vector
/// loads split across lines only where the data layout makes them (not by where the
/// allocator happened to put the buffer).
pub(crate) struct Aligned {
    buf: Vec<f32>,
    start: usize,
    len: usize,
}

impl Aligned {
    /// `len` zeros.
    pub(crate) fn zeroed(len: usize) -> Self {
        let buf = vec![0.0f32; len + LINE];
        let misalign = (buf.as_ptr() as usize / std::mem::size_of::<f32>()) % LINE;
        let start = (LINE - misalign) % LINE;
        Self { buf, start, len }
    }

    pub(crate) fn len(&self) -> usize {
        self.len
    }

    pub(crate) fn as_slice(&self) -> &[f32] {
        &self.buf[self.start..self.start + self.len]
    }

    pub(crate) fn as_mut_slice(&mut self) -> &mut [f32] {
        &mut self.buf[self.start..self.start + self.len]
    }
}

/// The buffers of one call: the first layer's phase-split crop, every later
/// convolution's zero-bordered input (borders stay zero: only interiors are written), and
/// the last convolution's output for every crop of the batch.
pub(crate) struct Scratch {
    pub(crate) phases: Aligned,
    pub(crate) inputs: Vec<Aligned>,
    pub(crate) feats: Aligned,
}

/// One `Scratch` kept for the next call; concurrent callers allocate their own.
#[derive(Default)]
pub(crate) struct ScratchCache(Mutex<Option<Scratch>>);

impl std::fmt::Debug for ScratchCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ScratchCache")
    }
}

impl ScratchCache {
    /// The kept buffers if they fit (`phases`, `inputs` lengths and at least `feats`
    /// values), otherwise fresh ones.
    pub(crate) fn take(&self, phases: usize, inputs: &[usize], feats: usize) -> Scratch {
        let kept = self.0.try_lock().ok().and_then(|mut g| g.take());
        match kept {
            Some(s)
                if s.phases.len() == phases
                    && s.inputs.iter().map(Aligned::len).eq(inputs.iter().copied())
                    && s.feats.len() >= feats =>
            {
                s
            }
            _ => Scratch {
                phases: Aligned::zeroed(phases),
                inputs: inputs.iter().map(|&n| Aligned::zeroed(n)).collect(),
                feats: Aligned::zeroed(feats),
            },
        }
    }

    /// Keeps `s` for the next call (drops it if another call holds the lock).
    pub(crate) fn put(&self, s: Scratch) {
        if let Ok(mut g) = self.0.try_lock() {
            *g = Some(s);
        }
    }
}
