//! Figure files (strider figure XML, or X3D recognised by content): any bytes must give
//! a figure or an error. A figure that parses is also built into a skeleton and posed.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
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
});
