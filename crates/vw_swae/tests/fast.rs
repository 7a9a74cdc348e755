//! The fast CPU kernel of `FrozenEncoder` against burn's forward pass on the same weights.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "test helpers: a failure is a test failure"
)]

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vw_swae::{Device, FrozenEncoder, LatentNorm, ModelConfig, Swae, SwaeError};
use vw_terrain::{CropConfig, CropSampler, Heightmap, Pose2, TerrainPreset};

/// Largest absolute difference the standardised latents may show.
const TOLERANCE: f32 = 1e-4;

fn bundled() -> FrozenEncoder {
    FrozenEncoder::load_bundled(&vw_terrain::asset_dir()).unwrap()
}

/// Both paths on `crops`; returns the largest absolute difference.
fn max_diff(enc: &FrozenEncoder, crops: &[f32], batch: usize) -> f32 {
    let fast = enc.encode_batch(crops, batch).unwrap();
    let reference = enc.encode_batch_reference(crops, batch).unwrap();
    assert_eq!(fast.len(), reference.len());
    assert!(fast.iter().all(|v| v.is_finite()));
    fast.iter()
        .zip(&reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max)
}

/// `n` crops of the stage presets, the vehicle anywhere up to 0.3 m past the map edge, so
/// some crops hold off-map cells (the -0.5 m drop).
fn stage_crops(n: usize, seed: u64) -> Vec<f32> {
    let assets = vw_terrain::asset_dir();
    let maps: Vec<Heightmap> = (1..=4)
        .map(|s| TerrainPreset::stage(s).unwrap().build(&assets).unwrap())
        .collect();
    let sampler = CropSampler::new(CropConfig::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut crops = Vec::with_capacity(n * sampler.len());
    for i in 0..n {
        let map = &maps[i % maps.len()];
        let [ex, ey] = map.extent();
        let x = (rng.random::<f32>() - 0.5) * (ex + 0.6);
        let y = (rng.random::<f32>() - 0.5) * (ey + 0.6);
        let yaw = rng.random::<f32>() * std::f32::consts::TAU;
        let reference = map.height_at_clamped(x, y);
        crops.extend(
            sampler
                .sample(map, Pose2::new(x, y, yaw), reference)
                .unwrap(),
        );
    }
    crops
}

#[test]
fn the_fast_kernel_matches_burn_on_stage_crops_at_batches_1_3_16() {
    let enc = bundled();
    let crops = stage_crops(16, 11);
    let drops = crops.iter().filter(|&&h| h < -0.4).count();
    assert!(drops > 0, "no crop reaches past the map edge");
    let len = enc.crop_len();
    let mut worst = 0.0f32;
    for batch in [1, 3, 16] {
        let d = max_diff(&enc, &crops[..batch * len], batch);
        assert!(d <= TOLERANCE, "batch {batch}: max difference {d}");
        worst = worst.max(d);
    }
    eprintln!("bundled encoder, stage crops: max |fast - burn| = {worst:e}");
}

#[test]
fn the_fast_kernel_matches_burn_at_batch_64_and_on_extreme_crops() {
    let enc = bundled();
    let len = enc.crop_len();
    let mut crops = stage_crops(64, 12);
    // A crop wholly off the map, one half off, a flat one and a spiky one.
    crops[..len].fill(-0.5);
    for (i, h) in crops[len..2 * len].iter_mut().enumerate() {
        if i % 64 < 32 {
            *h = -0.55;
        }
    }
    crops[2 * len..3 * len].fill(0.0);
    for (i, h) in crops[3 * len..4 * len].iter_mut().enumerate() {
        *h = if i % 7 == 0 { 0.4 } else { -0.3 };
    }
    let d = max_diff(&enc, &crops, 64);
    assert!(d <= TOLERANCE, "max difference {d}");
    // A crop's latent does not depend on its neighbours in the batch.
    let all = enc.encode_batch(&crops, 64).unwrap();
    let one = enc.encode_batch(&crops[5 * len..6 * len], 1).unwrap();
    assert_eq!(&all[5 * enc.latent()..6 * enc.latent()], &one[..]);
}

/// A randomly initialised encoder (random biases too) of `channels` on `size` crops.
fn random_encoder(channels: Vec<usize>, size: usize, latent: usize, seed: u64) -> FrozenEncoder {
    use burn::module::{Module, ModuleMapper, Param};
    use burn::tensor::Tensor;

    /// Replaces every parameter (biases included, which start at zero) with uniform noise
    /// of variance 1 / fan-in (weights) or of +-0.1 (biases).
    struct Noise(ChaCha8Rng);
    impl ModuleMapper for Noise {
        fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let t = param.val();
            let dims = t.dims();
            let n = dims.iter().product();
            let fan_in: usize = match D {
                4 => dims[1..].iter().product(),
                2 => dims[0],
                _ => 300,
            };
            let b = (3.0 / fan_in as f32).sqrt();
            let v: Vec<f32> = (0..n)
                .map(|_| (self.0.random::<f32>() * 2.0 - 1.0) * b)
                .collect();
            let data = burn::tensor::TensorData::new(v, dims);
            Param::from_tensor(Tensor::from_data(data, &t.device()))
        }
    }

    let model = ModelConfig {
        latent,
        channels,
        height_scale: 0.05,
        leaky_slope: 0.1,
    };
    let device = Device::default();
    let swae = Swae::new(&model, size, seed, &device).unwrap();
    let encoder = swae
        .encoder
        .map(&mut Noise(ChaCha8Rng::seed_from_u64(seed)));
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 1);
    let norm = LatentNorm {
        mean: (0..latent).map(|_| rng.random::<f32>() - 0.5).collect(),
        std: (0..latent).map(|_| 0.5 + rng.random::<f32>()).collect(),
    };
    FrozenEncoder::from_parts(&encoder, model, size, norm, &device).unwrap()
}

fn random_crops(n: usize, size: usize, seed: u64) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n * size * size)
        .map(|_| (rng.random::<f32>() - 0.5) * 0.4)
        .collect()
}

#[test]
fn the_fast_kernel_matches_burn_on_other_shapes() {
    // Channels that are not multiples of the 8-lane panels, odd latents, 1 x 1 outputs.
    let shapes: [(Vec<usize>, usize, usize); 5] = [
        (vec![2, 4], 16, 8),
        (vec![3], 8, 5),
        (vec![5, 9, 17], 32, 13),
        (vec![1, 1, 1, 1], 16, 1),
        (vec![4, 8, 16, 32], 64, 64),
    ];
    let mut worst = 0.0f32;
    for (i, (channels, size, latent)) in shapes.into_iter().enumerate() {
        let enc = random_encoder(channels.clone(), size, latent, 40 + i as u64);
        for batch in [1, 3, 16] {
            let crops = random_crops(batch, size, i as u64);
            let d = max_diff(&enc, &crops, batch);
            assert!(d <= TOLERANCE, "{channels:?} on {size}: batch {batch}, {d}");
            worst = worst.max(d);
        }
    }
    eprintln!("random encoders: max |fast - burn| = {worst:e}");
}

#[test]
fn bad_input_gives_the_same_errors_on_both_paths() {
    let enc = random_encoder(vec![2, 4], 16, 8, 1);
    let len = enc.crop_len();
    let good = random_crops(2, 16, 3);
    let mut nan = good.clone();
    nan[7] = f32::NAN;
    let mut inf = good.clone();
    inf[len + 3] = f32::INFINITY;
    let cases: [(&[f32], usize, &str); 5] = [
        (&good, 0, "0 crops"),
        (&good, 3, "for 3 crops"),
        (&good[1..], 2, "for 2 crops"),
        (&nan, 2, "non-finite"),
        (&inf, 2, "non-finite"),
    ];
    for (crops, batch, needle) in cases {
        for result in [
            enc.encode_batch(crops, batch),
            enc.encode_batch_reference(crops, batch),
        ] {
            match result {
                Err(SwaeError::InvalidInput(m)) => assert!(m.contains(needle), "{m}"),
                other => panic!("batch {batch}: expected an error with {needle:?}, got {other:?}"),
            }
        }
    }
    let mut short = vec![0.0; 2 * enc.latent() - 1];
    for result in [
        enc.encode_batch_into(&good, 2, &mut short),
        enc.encode_batch_reference_into(&good, 2, &mut short),
        enc.encode_batch_profiled(&good, 2, &mut short).map(|_| ()),
    ] {
        assert!(matches!(result, Err(SwaeError::InvalidInput(m)) if m.contains("output holds")));
    }
}

#[test]
fn the_profile_has_one_time_per_stage_and_the_same_output() {
    let enc = bundled();
    let crops = stage_crops(3, 5);
    let mut out = vec![0.0; 3 * enc.latent()];
    let times = enc.encode_batch_profiled(&crops, 3, &mut out).unwrap();
    assert_eq!(out, enc.encode_batch(&crops, 3).unwrap());
    let names: Vec<String> = times.stages().into_iter().map(|(n, _)| n).collect();
    assert_eq!(
        names,
        ["input", "conv1", "conv2", "conv3", "conv4", "head", "norm"]
    );
    assert!(times.total() > std::time::Duration::ZERO);
}
