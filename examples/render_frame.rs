//! Renders one frame of a scene through the library API and writes it as a PNG.
//!
//! Usage: `cargo run --example render_frame [SCENE.xml] [FRAME] [OUT.png]` — defaults: the
//! built-in scene, frame 100, `target/frame.png`. Uses only the crate-root API, which needs
//! none of the command line's dependencies (`default-features = false` builds it).

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let scene = match args.next() {
        Some(path) if path != "-" => strider::load_scene(path.as_ref())?,
        _ => strider::builtin_scene(),
    };
    let index: usize = match args.next() {
        Some(s) => s.parse()?,
        None => 100.min(scene.frame_count - 1),
    };
    let out = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/frame.png"));
    if index >= scene.frame_count {
        return Err(format!(
            "frame {index}: the scene has frames 0..{}",
            scene.frame_count
        )
        .into());
    }

    // The motion is built once per scene; each frame is then a pure function of its index.
    let source = strider::FrameSource::new(&scene)?;
    let mut state = strider::FrameState::new(&scene.skeleton);
    source.sample(index, &mut state);
    println!(
        "frame {index} (t = {:.3} s): pelvis at {:.3?} m",
        state.t,
        state.world.pos[0].to_array()
    );

    let mut scratch = source.scratch()?;
    let pixmap = source.render(index, &mut scratch)?;
    let mut png = Vec::new();
    strider::encode_png(&strider::encode::Frame::from_pixmap(pixmap), &mut png)?;
    std::fs::write(&out, &png)?;
    println!("wrote {} ({} bytes)", out.display(), png.len());
    Ok(())
}
