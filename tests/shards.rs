//! Shards of a render are the frames of one render: every shipped scene rendered whole
//! and as N contiguous `--frames` ranges (N = 1, 2, 3, 7, over a frame count none of them
//! divides) gives the same bytes for every frame. Overlays (trails, the phase strip, the
//! HUD, footprints) sample the walk on the absolute time grid, never from the first frame
//! asked for.

use std::ops::Range;
use std::path::PathBuf;

use strider::FrameSource;

fn scenes() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("scenes/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no scenes in {}", dir.display());
    v
}

/// `n` contiguous ranges covering `0..count` with sizes as unequal as the split allows.
fn shards(count: usize, n: usize) -> Vec<Range<usize>> {
    if n == 1 {
        return std::iter::once(0..count).collect();
    }
    // Uneven on purpose: the first shard is short, the others share the rest.
    let first = (count / (2 * n)).max(1);
    let mut v: Vec<Range<usize>> = std::iter::once(0..first).collect();
    let rest = count - first;
    for i in 0..n - 1 {
        let a = first + rest * i / (n - 1);
        let b = first + rest * (i + 1) / (n - 1);
        v.push(a..b);
    }
    v.retain(|r| !r.is_empty());
    v
}

/// The largest clip length ≤ `count` that 2, 3 and 7 do not divide.
fn awkward(count: usize) -> usize {
    (1..=count)
        .rev()
        .find(|m| m % 2 != 0 && m % 3 != 0 && m % 7 != 0)
        .unwrap_or(1)
}

#[test]
fn every_scene_renders_the_same_frames_whole_and_in_shards() {
    for path in scenes() {
        let mut scene = strider::load_scene(&path).expect("scene loads");
        scene.image.width = 96;
        scene.image.height = 72;
        let count = awkward(scene.frame_count);
        let whole = FrameSource::for_range(&scene, 0..count).expect("source");
        let mut scratch = whole.scratch().expect("scratch");
        let reference: Vec<Vec<u8>> = (0..count)
            .map(|i| {
                whole
                    .render(i, &mut scratch)
                    .expect("frame")
                    .data()
                    .to_vec()
            })
            .collect();
        for n in [1, 2, 3, 7] {
            for range in shards(count, n) {
                let part = FrameSource::for_range(&scene, range.clone()).expect("source");
                let mut scratch = part.scratch().expect("scratch");
                for i in range.clone() {
                    let px = part.render(i, &mut scratch).expect("frame");
                    assert!(
                        px.data() == reference[i].as_slice(),
                        "{}: frame {i} rendered in shard {range:?} of {n} differs from the whole render",
                        path.display()
                    );
                }
            }
        }
    }
}

#[test]
fn shard_ranges_cover_the_clip_once() {
    for count in [1, 5, 11, 299, 301] {
        for n in [1, 2, 3, 7] {
            let v = shards(count, n);
            assert_eq!(v.first().map(|r| r.start), Some(0));
            assert_eq!(v.last().map(|r| r.end), Some(count));
            assert!(v.windows(2).all(|w| w[0].end == w[1].start));
        }
    }
}
