//! A `--cycles` loop under a following camera: frame `count` (one past the last, where the
//! clip wraps to frame 0) must look like frame 0, ground included. The figure has moved
//! `cycles` strides; the ground grid must not appear to jump at the loop point.

use strider::pipeline::{FrameSource, Timing};

fn scene(grid: &str) -> strider::scene::Scene {
    let xml = format!(
        r#"<scene fps="30" duration="10">
  <walk velocity="1.3"/>
  <camera view="side" follow="true"/>
  <look ground="grid" grid="{grid}"/>
  <image width="320" height="240"/>
</scene>"#
    );
    strider::scene::parse(
        xml.as_bytes(),
        std::path::Path::new("loop.xml"),
        std::path::Path::new("."),
    )
    .expect("scene")
}

/// Frames 0 and `count` (the wrap) of a loop of `cycles` cycles, as RGBA bytes.
fn first_and_wrap(scene: &strider::scene::Scene, cycles: u32) -> (Vec<u8>, Vec<u8>, usize) {
    let animator =
        strider::motion::Animator::build(scene, &strider::Cancel::new()).expect("motion");
    let Timing::Cycles {
        t0,
        span,
        cycles,
        count,
    } = Timing::cycles(scene, &animator, cycles).expect("loop")
    else {
        panic!("a loop timing")
    };
    // One frame more over one frame's more time: frame `count` is at t0 + span.
    let timing = Timing::Cycles {
        t0,
        span: span * (count + 1) as f64 / count as f64,
        cycles,
        count: count + 1,
    };
    let source = FrameSource::from_parts(scene, animator, 0..count + 1, timing);
    let mut scratch = source.scratch().expect("scratch");
    let a = source
        .render(0, &mut scratch)
        .expect("frame 0")
        .data()
        .to_vec();
    let b = source
        .render(count, &mut scratch)
        .expect("wrap")
        .data()
        .to_vec();
    (a, b, count)
}

fn differing(a: &[u8], b: &[u8]) -> usize {
    a.chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > 2))
        .count()
}

/// Fails today (measured: grid 0.5 m, one cycle, 320×240 side view: frame 34 differs from
/// frame 0 in 175 pixels, all in the ground band, rows 191–201): the grid scrolls by the
/// distance walked over the loop, a whole number of cells only when the step divides it.
/// Not fixed yet (a fix: for a `--cycles` timing, draw the grid with the step the loop's
/// displacement divides, per axis); run with `--ignored`.
#[test]
#[ignore = "known: the ground grid jumps at the loop point of a --cycles clip (see the doc comment)"]
fn the_ground_does_not_jump_at_the_loop_point() {
    for grid in ["0.5", "0.37", "1"] {
        for cycles in [1, 2] {
            let s = scene(grid);
            let (a, b, count) = first_and_wrap(&s, cycles);
            let n = differing(&a, &b);
            let rows: Vec<usize> = (0..240)
                .filter(|&y| {
                    differing(&a[y * 1280..(y + 1) * 1280], &b[y * 1280..(y + 1) * 1280]) > 0
                })
                .collect();

            assert!(
                n <= 2,
                "grid {grid}, {cycles} cycle(s): frame {count} (the wrap) differs from frame 0 in {n} pixels, rows {rows:?}"
            );
        }
    }
}
