//! `strider plot`: the figures it writes and the data it plots.

use std::path::{Path, PathBuf};
use std::process::Command;

use strider::gait::Contact;
use strider::plot::{self, AnkleCurves, AnkleSeries};

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("strider-plot-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn strider(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_strider"))
        .args(args)
        .output()
        .expect("run strider")
}

fn series() -> AnkleSeries {
    plot::ankle_series(&strider::scene::builtin()).expect("the default scene walks")
}

/// Samples whose neighbours share their phase (central differences stay inside it).
fn inside(f: &AnkleCurves, i: usize, c: Contact) -> bool {
    i > 0 && i + 1 < f.contact.len() && (i - 1..=i + 1).all(|j| f.contact[j] == c)
}

#[test]
fn the_command_writes_every_png_of_the_documented_size_and_no_temp_files() {
    let dir = temp_dir("cli").join("nested");
    let out = strider(&[
        "plot".as_ref(),
        scene("default.xml").as_os_str(),
        "-o".as_ref(),
        dir.as_os_str(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .expect("dir created")
        .map(|e| e.expect("entry").file_name().to_string_lossy().to_string())
        .collect();
    names.sort();
    let mut want: Vec<String> = plot::FILES.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(names, want, "exactly the figures, no temporary files");
    for name in plot::FILES {
        let img = image::open(dir.join(name)).expect("decodes as PNG");
        assert_eq!(
            (img.width(), img.height()),
            (plot::WIDTH, plot::HEIGHT),
            "{name}"
        );
        // Not blank: a white background with ink on it.
        let rgb = img.to_rgb8();
        let white = rgb.pixels().filter(|p| p.0 == [255, 255, 255]).count();
        let total = (plot::WIDTH * plot::HEIGHT) as usize;
        assert!(
            white > total / 3 && white < total,
            "{name}: {white} white pixels"
        );
    }
    let _ = std::fs::remove_dir_all(dir.parent().expect("parent"));
}

#[test]
fn a_scene_without_walk_and_a_file_in_the_way_are_clear_errors() {
    let dir = temp_dir("errors");
    let out = strider(&[
        "plot".as_ref(),
        scene("standing.xml").as_os_str(),
        "-o".as_ref(),
        dir.as_os_str(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no <walk>"), "{err}");
    assert!(!dir.exists(), "nothing is written for a scene without walk");
    let standing = strider::scene::load(&scene("standing.xml")).expect("scene");
    assert!(matches!(
        plot::ankle_series(&standing),
        Err(plot::PlotError::NoWalk)
    ));

    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("a-file");
    std::fs::write(&file, b"x").expect("file");
    let out = strider(&["plot".as_ref(), "-o".as_ref(), file.as_os_str()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not a directory"), "{err}");
    assert_eq!(std::fs::read(&file).expect("file"), b"x");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_series_covers_two_cycles_at_240_hz() {
    let s = series();
    let n = s.time.len();
    assert!((s.time[n - 1] - 2.0 * s.t_cycle).abs() <= 0.5 / plot::SAMPLE_RATE);
    assert!((s.time[1] - s.time[0] - 1.0 / plot::SAMPLE_RATE).abs() < 1e-12);
    for f in &s.feet {
        assert_eq!(f.velocity.len(), n);
        assert_eq!(f.distance.len(), n);
        assert_eq!(f.contact.len(), n);
        assert_eq!(f.distance[0], 0.0);
    }
}

#[test]
fn the_ankle_is_still_while_its_foot_is_flat_and_moves_forward_in_swing() {
    let s = series();
    let t_swing = s.t_cycle - s.t_stance;
    for (k, f) in s.feet.iter().enumerate() {
        let flat: Vec<usize> = (0..s.time.len())
            .filter(|&i| inside(f, i, Contact::Flat))
            .collect();
        assert!(flat.len() > 50, "foot {k}: a flat-foot period is sampled");
        for &i in &flat {
            assert!(
                f.velocity[i].abs() < 1e-6,
                "foot {k} flat at {:.3} s: v = {}",
                s.time[i],
                f.velocity[i]
            );
        }
        let mut swing = 0;
        let mut since_toe_off = f64::NEG_INFINITY;
        for i in 1..s.time.len() {
            if f.contact[i] == Contact::Swing && f.contact[i - 1] != Contact::Swing {
                since_toe_off = s.time[i];
            }
            // The first 5 % of the swing is left out, see the ignored test below.
            if inside(f, i, Contact::Swing) && s.time[i] - since_toe_off > 0.05 * t_swing {
                swing += 1;
                assert!(
                    f.velocity[i] > 0.0,
                    "foot {k} swing at {:.3} s: v = {}",
                    s.time[i],
                    f.velocity[i]
                );
            }
        }
        assert!(swing > 100, "foot {k}: swing is sampled");
        // Mean swing speed: a cycle's travel (two steps) within the swing.
        let peak = f.velocity.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(peak > 2.0 * s.velocity, "foot {k}: swing peak {peak} m/s");
    }
}

#[test]
fn the_distance_grows_by_two_steps_a_cycle_and_only_forward_outside_toe_off() {
    let s = series();
    let t_swing = s.t_cycle - s.t_stance;
    let per_cycle = (s.t_cycle * plot::SAMPLE_RATE).round() as usize;
    for (k, f) in s.feet.iter().enumerate() {
        // Flat a cycle later, the foot is planted two steps (velocity × cycle) ahead.
        let mut checked = 0;
        for i in 0..s.time.len() - per_cycle {
            if inside(f, i, Contact::Flat) && inside(f, i + per_cycle, Contact::Flat) {
                let d = f.distance[i + per_cycle] - f.distance[i];
                let want = s.velocity * s.t_cycle;
                assert!(
                    (d - want).abs() < 1e-6,
                    "foot {k} at {:.3} s: {d} vs {want}",
                    s.time[i]
                );
                checked += 1;
            }
        }
        assert!(checked > 0, "foot {k}: two flat periods are sampled");
        let mut since_toe_off = f64::NEG_INFINITY;
        for i in 1..s.time.len() {
            if f.contact[i] == Contact::Swing && f.contact[i - 1] != Contact::Swing {
                since_toe_off = s.time[i];
            }
            if s.time[i] - since_toe_off > 0.05 * t_swing {
                assert!(
                    f.distance[i] >= f.distance[i - 1] - 1e-9,
                    "foot {k} moves back at {:.3} s",
                    s.time[i]
                );
            }
        }
    }
}

/// The strict form of the two tests above: the ankle never moves backwards, not even in
/// the instant after toe off (the swing leaves along the ankle's own velocity).
#[test]
fn the_ankle_never_moves_backwards() {
    let s = series();
    for (k, f) in s.feet.iter().enumerate() {
        for i in 1..s.time.len() {
            assert!(
                f.distance[i] >= f.distance[i - 1] - 1e-9,
                "foot {k} moves back {:.4} m at {:.4} s ({:?})",
                f.distance[i - 1] - f.distance[i],
                s.time[i],
                f.contact[i]
            );
        }
    }
}

/// The figures go through the atomic-write routine of every output: a link planted at a
/// figure's old fixed temporary name is never followed, and two runs writing one directory
/// at once each leave complete figures.
#[cfg(unix)]
#[test]
fn plots_never_follow_planted_links_and_parallel_runs_leave_complete_figures() {
    let dir = temp_dir("atomic");
    std::fs::create_dir_all(&dir).expect("dir");
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, b"precious").expect("victim");
    let out = dir.join("figures");
    std::fs::create_dir_all(&out).expect("out");
    for name in plot::FILES {
        std::os::unix::fs::symlink(&victim, out.join(format!(".{name}.tmp"))).expect("link");
    }
    let run = || {
        strider(&[
            "plot".as_ref(),
            scene("default.xml").as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ])
    };
    let first = run();
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let want: Vec<Vec<u8>> = plot::FILES
        .iter()
        .map(|n| std::fs::read(out.join(n)).expect("figure"))
        .collect();
    let runs: Vec<std::process::Output> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..2).map(|_| s.spawn(run)).collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("run"))
            .collect()
    });
    for o in &runs {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for (name, want) in plot::FILES.iter().zip(&want) {
        assert!(
            &std::fs::read(out.join(name)).expect("figure") == want,
            "{name}: not one run's figure"
        );
        let link = std::fs::symlink_metadata(out.join(format!(".{name}.tmp"))).expect("link");
        assert!(
            link.file_type().is_symlink(),
            "{name}: the planted link is left alone"
        );
    }
    assert_eq!(std::fs::read(&victim).expect("victim"), b"precious");
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .expect("out")
        .map(|e| e.expect("entry").file_name().to_string_lossy().to_string())
        .filter(|n| !n.starts_with('.'))
        .collect();
    names.sort();
    let mut files: Vec<String> = plot::FILES.iter().map(|s| s.to_string()).collect();
    files.sort();
    assert_eq!(names, files);
    assert_eq!(
        std::fs::read_dir(&out).expect("out").count(),
        2 * plot::FILES.len(),
        "only the figures and the planted links"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_upper_body_figures_plot_the_walk_against_the_normative_curves() {
    for name in ["trunk.png", "shoulder.png", "elbow.png"] {
        assert!(plot::FILES.contains(&name), "{name}");
    }
    let figures = plot::render_plots(&strider::scene::builtin()).expect("plots");
    assert_eq!(figures.len(), plot::FILES.len());
    let by_name = |n: &str| {
        figures
            .iter()
            .find(|(f, _)| *f == n)
            .map(|(_, p)| p.data().to_vec())
            .expect("figure")
    };
    let [trunk, shoulder, elbow] = ["trunk.png", "shoulder.png", "elbow.png"].map(by_name);
    assert!(trunk != shoulder && shoulder != elbow && trunk != elbow);
    // The curves behind them: whole cycles of the walk's upper body.
    let r = strider::analyze::analyze(&strider::scene::builtin(), 4).expect("analysis");
    for (what, c) in [
        ("trunk lean", &r.upper.trunk_lean_curve),
        ("arm", &r.upper.arm_curve),
        ("elbow", &r.upper.elbow_curve),
    ] {
        assert_eq!(c.len(), 51, "{what}");
        assert!((c[0] - c[50]).abs() < 1.0, "{what}: the cycle closes");
    }
    // The arm swings forward mid-cycle (its own heel strike finds it back).
    assert!(r.upper.arm_curve[0] < -10.0 && r.upper.arm_curve[23] > 10.0);
}

#[test]
fn the_ankle_foot_and_pelvis_figures_plot_the_walk_against_the_normative_curves() {
    let names = [
        "ankle.png",
        "foot_pitch.png",
        "pelvis_obliquity.png",
        "pelvis_rotation.png",
    ];
    for name in names {
        assert!(plot::FILES.contains(&name), "{name}");
    }
    let figures = plot::render_plots(&strider::scene::builtin()).expect("plots");
    let images: Vec<Vec<u8>> = names
        .iter()
        .map(|n| {
            figures
                .iter()
                .find(|(f, _)| f == n)
                .map(|(_, p)| p.data().to_vec())
                .expect("figure")
        })
        .collect();
    for i in 0..images.len() {
        for j in i + 1..images.len() {
            assert!(images[i] != images[j], "{} = {}", names[i], names[j]);
        }
    }
    // The curves behind them close over the cycle, and the pelvis's follow the norms'
    // phases: left side forward at its heel strike, left side up in its loading response.
    let r = strider::analyze::analyze(&strider::scene::builtin(), 4).expect("analysis");
    let c = &r.legs.curves;
    for (k, what) in [
        (2, "ankle"),
        (3, "foot pitch"),
        (4, "obliquity"),
        (5, "rotation"),
    ] {
        let n = c[k].len();
        assert_eq!(n, 201, "{what}");
        assert!(
            (c[k][0] - c[k][n - 1]).abs() < 1.5,
            "{what}: the cycle closes"
        );
    }
    assert!(
        c[5][0] > 4.0 && c[5][100] < -4.0,
        "rotation {} / {}",
        c[5][0],
        c[5][100]
    );
    assert!(
        c[4][30] > 3.0 && c[4][130] < -3.0,
        "obliquity {} / {}",
        c[4][30],
        c[4][130]
    );
}
