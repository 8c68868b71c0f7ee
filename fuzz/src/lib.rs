//! The fuzz targets' bodies, in one place: `fuzz_targets/<target>.rs` call them, and
//! `tests/hostile.rs` includes this file (`#[path]`, so the main crate's `cargo test` needs
//! neither cargo-fuzz nor libfuzzer) to replay `tests/data/fuzz-regressions/<target>/`
//! through exactly the same code.
//!
//! Only `std` and `strider` are used here, so the file compiles in both crates.

use std::path::Path;

use strider::pipeline::FrameSource;

/// Scene files: any bytes must give a scene or an error, never a panic, hang or huge
/// allocation. A scene that loads is also animated and three small frames rendered (first,
/// middle, last), so extreme (but accepted) values reach the gait, IK, camera and rasteriser.
pub fn scene(data: &[u8]) {
    // A base directory that does not exist: relative figure paths fail to resolve
    // instead of reading the fuzzer's working directory.
    let base = Path::new("/nonexistent-strider-fuzz");
    let Ok(mut scene) = strider::scene::parse(data, Path::new("fuzz.xml"), base) else {
        return;
    };
    scene.image.width = scene.image.width.min(64);
    scene.image.height = scene.image.height.min(48);
    let Ok(source) = FrameSource::new(&scene) else {
        return;
    };
    let Ok(mut scratch) = source.scratch() else {
        return;
    };
    let last = scene.frame_count - 1;
    for index in [0, last / 2, last] {
        let _ = source.render(index, &mut scratch);
    }
}

/// Figure files (strider figure XML, or X3D recognised by content): any bytes must give a
/// figure or an error. A figure that parses is also built into a skeleton (at its own
/// height and at 1.75 m) and posed at rest.
pub fn figure(data: &[u8]) {
    let Ok(raw) = strider::figure::parse_bytes(data, Path::new("fuzz-figure.xml")) else {
        return;
    };
    let _ = raw.natural_height();
    for height in [None, Some(1.75)] {
        if let Ok(sk) = raw.build(height, "fuzz-figure.xml") {
            let _ = sk.missing_for_walk();
            let pose = sk.rest_pose();
            let mut world = strider::skeleton::WorldPose::default();
            sk.forward(&pose, &mut world);
        }
    }
}

/// X3D H-Anim humanoids: the same entry point as figure files, for the input as it is and
/// wrapped so it starts as an X3D document, which steers the fuzzer into the X3D importer
/// (and the X3D parser limits) rather than the strider figure format.
pub fn x3d(data: &[u8]) {
    let mut doc = b"<X3D profile=\"Immersive\" version=\"3.3\"><Scene>".to_vec();
    doc.extend_from_slice(data);
    doc.extend_from_slice(b"</Scene></X3D>");
    for bytes in [data, &doc[..]] {
        let Ok(raw) = strider::figure::parse_bytes(bytes, Path::new("fuzz.x3d")) else {
            continue;
        };
        if let Ok(sk) = raw.build(None, "fuzz.x3d") {
            let _ = sk.missing_for_walk();
        }
    }
}

/// `--shard` values and the environment `--shard auto` reads: any text must give a shard
/// or an error. The input's first line is the `--shard` value; the next lines are the
/// variables `auto` reads (`STRIDER_SHARD_COUNT`, `STRIDER_SHARD_INDEX`, then Slurm's
/// task id, min, step and count, then Kubernetes' completion index). A shard
/// that resolves is cut from a frame range taken from the input's bytes: the shards of a
/// range cover it exactly once, in order.
pub fn shard(data: &[u8]) {
    use strider::pipeline::shard::{
        ENV_COUNT, ENV_INDEX, ENV_K8S_INDEX, ENV_SLURM_COUNT, ENV_SLURM_ID, ENV_SLURM_MIN,
        ENV_SLURM_STEP,
    };
    use strider::pipeline::{shard_range, shard_ranges, ShardSpec};
    let text = String::from_utf8_lossy(data);
    let mut lines = text.split('\n');
    let Ok(spec) = lines.next().unwrap_or("").parse::<ShardSpec>() else {
        return;
    };
    let values: Vec<&str> = lines.collect();
    let names = [
        ENV_COUNT,
        ENV_INDEX,
        ENV_SLURM_ID,
        ENV_SLURM_MIN,
        ENV_SLURM_STEP,
        ENV_SLURM_COUNT,
        ENV_K8S_INDEX,
    ];
    let env = |k: &str| {
        let at = names.iter().position(|n| *n == k)?;
        values.get(at).map(|v| v.to_string())
    };
    let Ok((index, count)) = spec.resolve(env) else {
        return;
    };
    assert!(index < count, "{index}/{count}");
    let word = |at: usize| {
        data.get(at..at + 4)
            .map_or(0, |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    let (start, len) = (word(0) % 2_000_000, word(4) % 2_000_000);
    let frames = start..start + len;
    if let Ok(r) = shard_range(frames.clone(), index, count) {
        assert!(r.start >= frames.start && r.end <= frames.end && r.start < r.end);
    }
    // Every shard of a small count, when the count is small enough to list.
    if count <= 4096 {
        if let Ok(all) = shard_ranges(frames.clone(), count) {
            assert_eq!(all.len(), count);
            let mut at = frames.start;
            for r in &all {
                assert_eq!(r.start, at, "shards in order, without gaps");
                assert!(r.end > r.start, "no empty shard");
                at = r.end;
            }
            assert_eq!(at, frames.end, "the shards cover the range");
        }
    }
}

/// Reference images of `strider check`: any bytes must decode to an image or an error
/// (never a panic or a huge allocation). An image that decodes is encoded again (RGBA8, the
/// encoder strider's frames use) and decodes to the same pixels; `png_size` of its header
/// agrees.
pub fn png(data: &[u8]) {
    let _ = strider::check::png_size(data);
    let Ok(image) = strider::check::decode_png(data) else {
        return;
    };
    let mut bytes = Vec::new();
    if image.encode_png(&mut bytes).is_err() {
        return;
    }
    let again = strider::check::decode_png(&bytes).expect("strider's own PNG decodes");
    assert!(again == image, "an RGBA8 round trip changes nothing");
    assert_eq!(
        strider::check::png_size(&bytes),
        Some((image.width, image.height))
    );
}
