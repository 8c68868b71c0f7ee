//! Scene files: any bytes must give a scene or an error, never a panic, hang or huge
//! allocation. A scene that loads is also animated and one small frame rendered, so
//! extreme (but accepted) values reach the gait, IK, camera and rasteriser.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use strider::pipeline::FrameSource;

fuzz_target!(|data: &[u8]| {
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
});
