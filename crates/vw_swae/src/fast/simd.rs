//! Eight-lane `f32` arithmetic, written once for the kernels and implemented twice: with
//! AVX2 + FMA (pulp's `V3`, chosen at run time when the CPU has it) and portably.

/// Values in one vector.
pub(crate) const LANES: usize = 8;

/// The vector operations the kernels use. Every method is `#[inline(always)]`, so a
/// kernel generic over `Lanes` compiles to straight vector code once it is inlined into
/// [`Isa::run`]'s target-feature context. Kernels therefore call them only from
/// `#[inline(always)]` functions and plain loops, never from closures handed to library
/// functions (`array::map`, `from_fn`), which are compiled without the target features
/// and would turn every vector operation into a call.
pub(crate) trait Lanes: Copy {
    /// An eight-lane vector.
    type V: Copy;
    /// Every lane `x`.
    fn splat(self, x: f32) -> Self::V;
    /// Loads eight values.
    fn load(self, a: &[f32; LANES]) -> Self::V;
    /// The eight values of `v`.
    fn store(self, v: Self::V) -> [f32; LANES];
    /// `a * b + c` (fused where the hardware has it).
    fn mul_add(self, a: Self::V, b: Self::V, c: Self::V) -> Self::V;
    /// Leaky ReLU with a slope in `[0, 1)`: `max(v, slope * v)`, exact for either sign.
    fn leaky(self, v: Self::V, slope: Self::V) -> Self::V;
}

/// Plain Rust arrays: correct everywhere, as fast as the autovectoriser makes it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Portable;

impl Lanes for Portable {
    type V = [f32; LANES];

    #[inline(always)]
    fn splat(self, x: f32) -> Self::V {
        [x; LANES]
    }

    #[inline(always)]
    fn load(self, a: &[f32; LANES]) -> Self::V {
        *a
    }

    #[inline(always)]
    fn store(self, v: Self::V) -> [f32; LANES] {
        v
    }

    #[inline(always)]
    fn mul_add(self, a: Self::V, b: Self::V, c: Self::V) -> Self::V {
        let mut r = c;
        for ((r, a), b) in r.iter_mut().zip(a).zip(b) {
            *r += a * b;
        }
        r
    }

    #[inline(always)]
    fn leaky(self, v: Self::V, slope: Self::V) -> Self::V {
        let mut r = v;
        for (r, s) in r.iter_mut().zip(slope) {
            *r = r.max(*r * s);
        }
        r
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use pulp::Simd;
    use pulp::x86::V3;

    use super::{Kernel, LANES, Lanes};

    /// Runs a kernel inside pulp's AVX2 + FMA function, everything inlined into it.
    pub(super) struct InV3<K>(pub K, pub V3);

    impl<K: Kernel> pulp::WithSimd for InV3<K> {
        type Output = K::Output;

        #[inline(always)]
        fn with_simd<S: Simd>(self, _: S) -> K::Output {
            self.0.run(self.1)
        }
    }

    impl Lanes for V3 {
        type V = pulp::f32x8;

        #[inline(always)]
        fn splat(self, x: f32) -> Self::V {
            self.splat_f32s(x)
        }

        #[inline(always)]
        fn load(self, a: &[f32; LANES]) -> Self::V {
            pulp::cast(*a)
        }

        #[inline(always)]
        fn store(self, v: Self::V) -> [f32; LANES] {
            pulp::cast(v)
        }

        #[inline(always)]
        fn mul_add(self, a: Self::V, b: Self::V, c: Self::V) -> Self::V {
            self.mul_add_f32s(a, b, c)
        }

        #[inline(always)]
        fn leaky(self, v: Self::V, slope: Self::V) -> Self::V {
            self.max_f32s(v, self.mul_f32s(v, slope))
        }
    }
}

/// The instruction set a kernel runs with, detected once.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Isa {
    /// AVX2 + FMA.
    #[cfg(target_arch = "x86_64")]
    Avx2(pulp::x86::V3),
    /// No target features beyond the build's.
    Portable,
}

/// A computation generic over [`Lanes`] (a closure cannot be generic).
pub(crate) trait Kernel {
    /// What it returns.
    type Output;
    /// Runs with `s`'s instructions.
    fn run<L: Lanes>(self, s: L) -> Self::Output;
}

impl Isa {
    /// The best instruction set this CPU has.
    pub(crate) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = pulp::x86::V3::try_new() {
            return Self::Avx2(v3);
        }
        Self::Portable
    }

    /// What the kernels run on, for reports.
    pub(crate) fn name(self) -> &'static str {
        match self {
            #[cfg(target_arch = "x86_64")]
            Self::Avx2(_) => "AVX2 + FMA",
            Self::Portable => "portable",
        }
    }

    /// Runs `k` with this instruction set (inside a function compiled for it).
    #[inline(always)]
    pub(crate) fn run<K: Kernel>(self, k: K) -> K::Output {
        match self {
            #[cfg(target_arch = "x86_64")]
            Self::Avx2(v3) => pulp::Simd::vectorize(v3, avx2::InV3(k, v3)),
            Self::Portable => k.run(Portable),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Ops([f32; LANES], [f32; LANES]);

    impl Kernel for Ops {
        type Output = ([f32; LANES], [f32; LANES]);
        fn run<L: Lanes>(self, s: L) -> Self::Output {
            let (a, b) = (s.load(&self.0), s.load(&self.1));
            let fma = s.mul_add(a, b, s.splat(1.0));
            (s.store(fma), s.store(s.leaky(a, s.splat(0.25))))
        }
    }

    #[test]
    fn every_instruction_set_gives_the_same_lanes() {
        let a = [-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 4.0];
        let b = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        let want = (
            [-1.0, -1.0, -0.5, 1.0, 3.5, 7.0, 15.0, 33.0],
            [-0.5, -0.25, -0.125, 0.0, 0.5, 1.0, 2.0, 4.0],
        );
        assert_eq!(Isa::Portable.run(Ops(a, b)), want);
        assert_eq!(Isa::detect().run(Ops(a, b)), want);
    }
}
