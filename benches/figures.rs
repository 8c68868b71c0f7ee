//! Raster cost over figure complexity and image size: the capsule look against the mesh
//! look of figures of about 1k, 5k and 20k triangles, at 320×240 to 1920×1080 — one
//! thread, pose + record + raster of a frame (no encoding), default full look, side view.
//! `cargo bench --bench figures`; the table is in `benches/README.md`.
//!
//! The meshes are made here: the shipped BoxMan figure with, in each of its segments, a
//! box around the segment's joint whose faces are split into k × m rectangles (two
//! triangles each), k and m chosen for the total with BoxMan's own 888 skin triangles,
//! which the mesh look draws with them.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use strider::pipeline::FrameSource;

/// A box of half-size `s` (m) centred at `c`, each face split into `k` × `m` rectangles:
/// `Shape` X3D text, 12 k m triangles.
fn subdivided_box(c: [f64; 3], s: f64, (k, m): (usize, usize)) -> String {
    let mut points = String::new();
    let mut index = String::new();
    let mut n = 0;
    // Each face: an axis `a` held at ±s, the grid over the other two axes.
    for a in 0..3 {
        for sign in [-1.0, 1.0] {
            let (u, v) = ((a + 1) % 3, (a + 2) % 3);
            for i in 0..=k {
                for j in 0..=m {
                    let mut p = c;
                    p[a] += sign * s;
                    p[u] += s * (2.0 * i as f64 / k as f64 - 1.0);
                    p[v] += s * (2.0 * j as f64 / m as f64 - 1.0);
                    let _ = write!(points, "{:.5} {:.5} {:.5} ", p[0], p[1], p[2]);
                }
            }
            let at = |i: usize, j: usize| n + i * (m + 1) + j;
            for i in 0..k {
                for j in 0..m {
                    let (p, q, r, t) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                    let _ = write!(index, "{p} {q} {r} -1 {p} {r} {t} -1 ");
                }
            }
            n += (k + 1) * (m + 1);
        }
    }
    format!(
        "<Shape><IndexedFaceSet coordIndex='{index}'><Coordinate point='{points}'/></IndexedFaceSet></Shape>"
    )
}

/// BoxMan's own skin triangles.
const SKIN: usize = 888;

/// BoxMan with a subdivided box in every segment, as near `triangles` in all (its skin
/// and the boxes; 0: BoxMan as shipped) as k × m splits with m ∈ {k, k + 1} come; the
/// triangles added.
fn figure(triangles: usize) -> (String, usize) {
    let src = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/figures/BoxMan.x3d"),
    )
    .expect("BoxMan.x3d");
    // Segments with geometry of their own (not the `USE` references, which close at once).
    let segments = src
        .match_indices("<HAnimSegment")
        .filter(|&(at, _)| {
            let tag = &src[at..];
            let end = tag.find('>').map_or(tag.len(), |e| e + 1);
            !tag[..end].ends_with("/>")
        })
        .count();
    if triangles == 0 || segments == 0 {
        return (src, 0);
    }
    let per_box = |(k, m): (usize, usize)| 12 * k * m;
    let want = triangles.saturating_sub(SKIN);
    let split = (1..=64)
        .flat_map(|k| [(k, k), (k, k + 1)])
        .min_by_key(|&km| (segments * per_box(km)).abs_diff(want))
        .unwrap_or((1, 1));
    let mut out = String::new();
    let mut centre = [0.0; 3];
    let mut added = 0;
    let mut rest = src.as_str();
    while let Some(at) = rest.find('<') {
        out.push_str(&rest[..at]);
        rest = &rest[at..];
        let end = rest.find('>').map_or(rest.len(), |e| e + 1);
        let tag = &rest[..end];
        out.push_str(tag);
        if tag.starts_with("<HAnimJoint") {
            if let Some(c) = tag
                .split("center='")
                .nth(1)
                .and_then(|t| t.split('\'').next())
            {
                let v: Vec<f64> = c
                    .split_whitespace()
                    .filter_map(|x| x.parse().ok())
                    .collect();
                if v.len() == 3 {
                    centre = [v[0], v[1], v[2]];
                }
            }
        } else if tag.starts_with("<HAnimSegment") && !tag.ends_with("/>") {
            out.push_str(&subdivided_box(centre, 0.04, split));
            added += per_box(split);
        }
        rest = &rest[end..];
    }
    (out, added)
}

fn bench(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("strider-bench-figures-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut g = c.benchmark_group("figure");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .throughput(Throughput::Elements(1));
    let looks: [(&str, usize); 4] = [
        ("capsules", 0),
        ("mesh_1k", 1000),
        ("mesh_5k", 5000),
        ("mesh_20k", 20000),
    ];
    for (name, triangles) in looks {
        let (x3d, added) = figure(triangles);
        let file = dir.join(format!("{name}.x3d"));
        std::fs::write(&file, x3d).expect("figure");
        let geometry = if name == "capsules" {
            ""
        } else {
            " geometry=\"mesh\""
        };
        let xml = format!(
            "<scene fps=\"30\" duration=\"10\"><figure src=\"{name}.x3d\"/><walk velocity=\"1.3\"/>\
             <camera view=\"side\" follow=\"true\"/><image width=\"640\" height=\"480\"/>\
             <look shading=\"gradient\" ground=\"grid\" shadow=\"true\" footprints=\"true\"{geometry}/>\
             <overlay trail=\"1.5\" label=\"true\" phase-strip=\"true\"/></scene>"
        );
        let mut scene =
            strider::scene::parse(xml.as_bytes(), &dir.join("s.xml"), &dir).expect("bench scene");
        eprintln!(
            "{name}: {added} triangles added to BoxMan's {SKIN}: {} in all",
            added + SKIN
        );
        for (w, h) in [(320u32, 240u32), (640, 480), (1280, 720), (1920, 1080)] {
            scene.image.width = w;
            scene.image.height = h;
            let src = FrameSource::new(&scene).expect("scene");
            let mut scratch = src.scratch().expect("scratch");
            let mut i = 0usize;
            g.bench_function(BenchmarkId::new(name, format!("{w}x{h}")), |b| {
                b.iter(|| {
                    i = (i + 1) % scene.frame_count;
                    black_box(src.render(i, &mut scratch).expect("frame").data()[0])
                })
            });
        }
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
