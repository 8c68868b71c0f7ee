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
