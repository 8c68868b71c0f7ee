//! `strider info [SCENE] [--json]`: what a scene is, without rendering it.

use std::fmt::Write as _;
use std::path::PathBuf;
use strider::json;

use super::common::load_scene;

/// `strider info`.
#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// Scene file (XML). Without it, the built-in default scene.
    pub scene: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// A JSON number, or `null` for a non-finite one.
fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{}", (x * 1e6).round() / 1e6)
    } else {
        "null".into()
    }
}

/// Runs `strider info`.
pub fn run(args: &InfoArgs, figure_dirs: &[std::path::PathBuf]) -> anyhow::Result<()> {
    let scene = load_scene(args.scene.as_deref(), figure_dirs)?;
    let figure_file = match &args.scene {
        Some(p) => strider::scene::input_files(p)?.get(1).cloned(),
        None => None,
    };
    let figure_source = figure_file
        .as_ref()
        .map_or_else(|| "built-in".to_string(), |p| p.display().to_string());
    let animator = strider::motion::Animator::build(&scene, super::cancel())?;
    let sk = &scene.skeleton;
    let img = &scene.image;
    let plan = animator.plan();
    // The steady stretch, clipped to the clip: (start, end) s.
    let steady = plan.map(|p| {
        let (a, b) = p.steady_span();
        (a.max(0.0), b.min(scene.duration))
    });
    if args.json {
        let mut o = String::new();
        let _ = write!(
            o,
            "{{\"scene\":{},\"frames\":{},\"fps\":{},\"duration_s\":{},\"width\":{},\"height\":{},\
             \"figure\":{{\"source\":{},\"joints\":{},\"height_m\":{}}}",
            json::string(&scene.source),
            scene.frame_count,
            num(scene.fps),
            num(scene.duration),
            img.width,
            img.height,
            json::string(&figure_source),
            sk.len(),
            num(sk.height()),
        );
        match (plan, steady) {
            (Some(p), Some((a, b))) => {
                let g = p.params();
                let _ = write!(
                    o,
                    ",\"walk\":{{\"velocity_m_s\":{},\"step_length_m\":{},\
                     \"step_frequency_per_min\":{},\"cycle_s\":{},\"step_s\":{},\
                     \"double_support_s\":{},\"stance_s\":{},\"swing_s\":{},\
                     \"start_at_s\":{},\"stop_at_s\":{}}},\"steady\":{{\"from_s\":{},\"to_s\":{},\
                     \"cycles\":{}}}",
                    num(g.velocity),
                    num(g.step_length),
                    num(g.step_frequency),
                    num(g.t_cycle),
                    num(g.t_step),
                    num(g.t_ds),
                    num(g.t_stance),
                    num(g.t_swing),
                    g.start_at.map_or("null".into(), num),
                    g.stop_at.map_or("null".into(), num),
                    num(a),
                    num(b),
                    if b > a {
                        ((b - a) / g.t_cycle).floor() as u64
                    } else {
                        0
                    },
                );
            }
            _ => o.push_str(",\"walk\":null,\"steady\":null"),
        }
        o.push('}');
        println!("{o}");
        return Ok(());
    }
    let mut o = String::new();
    let _ = writeln!(o, "scene      {}", scene.source);
    let _ = writeln!(
        o,
        "frames     {} at {} fps ({} s), frames 0..{}",
        scene.frame_count, scene.fps, scene.duration, scene.frame_count
    );
    let _ = writeln!(o, "image      {}×{} px", img.width, img.height);
    let _ = writeln!(
        o,
        "figure     {figure_source}: {} joints, {:.3} m tall",
        sk.len(),
        sk.height()
    );
    match (plan, steady) {
        (Some(p), Some((a, b))) => {
            let g = p.params();
            let _ = writeln!(
                o,
                "walk       {:.3} m/s, step length {:.3} m, {:.1} steps/min",
                g.velocity, g.step_length, g.step_frequency
            );
            let _ = writeln!(
                o,
                "gait cycle {:.4} s (step {:.4} s), double support {:.4} s, stance {:.4} s, swing {:.4} s",
                g.t_cycle, g.t_step, g.t_ds, g.t_stance, g.t_swing
            );
            if let Some(t) = g.start_at {
                let _ = writeln!(o, "start      from standing at {t} s");
            }
            if let Some(t) = g.stop_at {
                let _ = writeln!(o, "stop       from {t} s");
            }
            if b > a {
                let _ = writeln!(
                    o,
                    "steady     {a:.3}..{b:.3} s ({} whole cycles: `render --cycles N` up to that)",
                    ((b - a) / g.t_cycle).floor() as u64
                );
            } else {
                let _ = writeln!(o, "steady     none (the start runs into the stop)");
            }
        }
        _ => {
            let _ = writeln!(o, "walk       none");
        }
    }
    print!("{o}");
    Ok(())
}
