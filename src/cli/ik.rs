//! `strider ik`: solve one S–R–S limb from the command line.
//!
//! Rest configuration: root joint at the origin, limb hanging straight down −Y
//! (mid at `(0, −L1, 0)`, end at `(0, −L1−L2, 0)`), bending so the mid joint goes toward +Z
//! (revolute axis +X). All positions are in that frame (the limb frame), metres.

use anyhow::Context;
use clap::Args;
use glam::DVec3;
use strider::ik::{EndOrientation, LimbGoal, LimbRig, LimbSolution, Swivel, Target};

fn parse_numbers(s: &str, count: usize, form: &str) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != count {
        return Err(format!(
            "expected {count} comma-separated numbers ({form}), got {}",
            parts.len()
        ));
    }
    parts
        .iter()
        .map(|p| match p.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(format!("'{p}' is not a finite number; expected {form}")),
            Err(_) => Err(format!("'{p}' is not a number; expected {form}")),
        })
        .collect()
}

/// Parses `x,y,z` (three finite numbers).
pub fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let v = parse_numbers(s, 3, "x,y,z")?;
    Ok([v[0], v[1], v[2]])
}

/// Parses `L1,L2` (two finite positive numbers, metres).
pub fn parse_lengths(s: &str) -> Result<[f64; 2], String> {
    let v = parse_numbers(s, 2, "L1,L2 in metres, both > 0")?;
    if v.iter().any(|&x| x <= 0.0) {
        return Err("lengths must be > 0; expected L1,L2 in metres, both > 0".into());
    }
    Ok([v[0], v[1]])
}

/// Parses one finite number (radians).
pub fn parse_angle(s: &str) -> Result<f64, String> {
    Ok(parse_numbers(s, 1, "an angle in radians")?[0])
}

/// Arguments of `strider ik`. Space: root at the origin, rest limb straight down −Y, bending
/// toward +Z (revolute axis +X); metres and radians.
#[derive(Debug, Clone, Args)]
pub struct IkArgs {
    /// Segment lengths L1,L2 (upper, lower) in metres, both > 0.
    #[arg(long, value_name = "L1,L2", value_parser = parse_lengths, allow_hyphen_values = true)]
    pub lengths: [f64; 2],
    /// Goal for the end joint, x,y,z in metres (root at the origin).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub goal: [f64; 3],
    /// Swivel reference axis x,y,z: swivel 0 puts the mid joint nearest this direction.
    #[arg(long, value_name = "X,Y,Z", default_value = "0,0,1", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub axis: [f64; 3],
    /// Swivel angle in radians about the root→goal axis (right-handed), 0 = mid joint toward
    /// --axis. Default 0 when neither --swivel nor --pole is given.
    #[arg(long, value_name = "RAD", value_parser = parse_angle, allow_hyphen_values = true, conflicts_with = "pole")]
    pub swivel: Option<f64>,
    /// Pole point x,y,z (metres): the mid joint bends toward it (instead of --swivel).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub pole: Option<[f64; 3]>,
    /// Print one JSON object {reached, flexion, swivel, mid, end} instead of text.
    #[arg(long)]
    pub json: bool,
}

fn json_num(x: f64) -> String {
    if x.is_finite() {
        // `{:?}` is the shortest round-trip form and always valid JSON for finite values.
        format!("{x:?}")
    } else {
        "null".into()
    }
}

fn json_vec(v: DVec3) -> String {
    format!("[{},{},{}]", json_num(v.x), json_num(v.y), json_num(v.z))
}

/// Runs `strider ik`, printing to `out`.
pub fn run(args: &IkArgs, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
    let [l1, l2] = args.lengths;
    let rig = LimbRig::new(
        DVec3::ZERO,
        DVec3::new(0.0, -l1, 0.0),
        DVec3::new(0.0, -l1 - l2, 0.0),
        DVec3::Z,
    )
    .context("--lengths: invalid limb")?
    .with_reference(DVec3::from_array(args.axis), None)
    .context("--axis must be a non-zero vector x,y,z")?;
    let swivel = match (args.swivel, args.pole) {
        (Some(_), Some(_)) => anyhow::bail!("--swivel and --pole are mutually exclusive"),
        (_, Some(p)) => Swivel::Pole(DVec3::from_array(p)),
        (Some(a), None) => Swivel::Angle(a),
        (None, None) => Swivel::Angle(0.0),
    };
    let goal = LimbGoal {
        target: Target::End(DVec3::from_array(args.goal)),
        orientation: EndOrientation::Rigid,
        swivel,
        apply_limits: false,
        transport_frame: false,
    };
    let mut sol = LimbSolution::default();
    rig.solve(&goal, &mut sol).context("ik solve")?;
    if args.json {
        writeln!(
            out,
            "{{\"reached\":{},\"flexion\":{},\"swivel\":{},\"mid\":{},\"end\":{}}}",
            sol.reached,
            json_num(sol.flexion),
            json_num(sol.swivel),
            json_vec(sol.mid),
            json_vec(sol.end)
        )?;
    } else {
        writeln!(out, "reached: {}", if sol.reached { "yes" } else { "no" })?;
        if !sol.reached {
            writeln!(out, "miss: {:.9} m", sol.miss)?;
        }
        writeln!(out, "flexion: {:.9} rad", sol.flexion)?;
        writeln!(out, "swivel: {:.9} rad", sol.swivel)?;
        writeln!(
            out,
            "mid: {:.9} {:.9} {:.9}",
            sol.mid.x, sol.mid.y, sol.mid.z
        )?;
        writeln!(
            out,
            "end: {:.9} {:.9} {:.9}",
            sol.end.x, sol.end.y, sol.end.z
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct W {
        #[command(flatten)]
        a: IkArgs,
    }

    fn run_args(args: &[&str]) -> Result<String, String> {
        let w = W::try_parse_from(std::iter::once("ik").chain(args.iter().copied()))
            .map_err(|e| e.to_string())?;
        let mut buf = Vec::new();
        run(&w.a, &mut buf).map_err(|e| format!("{e:#}"))?;
        Ok(String::from_utf8(buf).unwrap())
    }

    #[test]
    fn json_output() {
        let s = run_args(&["--lengths", "0.45,0.40", "--goal", "0.3,0.4,0.2", "--json"]).unwrap();
        assert!(s.starts_with("{\"reached\":true,\"flexion\":"), "{s}");
        for k in ["\"swivel\":", "\"mid\":[", "\"end\":["] {
            assert!(s.contains(k), "{s}");
        }
    }

    #[test]
    fn negative_numbers() {
        assert!(run_args(&["--lengths", "0.45,0.40", "--goal=-0.1,0,0"]).is_ok());
        let s = run_args(&[
            "--lengths",
            "0.45,0.40",
            "--goal",
            "-0.1,0,-0.5",
            "--swivel",
            "-0.5",
        ])
        .unwrap();
        assert!(s.contains("swivel: -0.500000000"), "{s}");
    }

    #[test]
    fn bad_arguments_name_the_argument() {
        for (args, needle) in [
            (vec!["--lengths", "0.45", "--goal", "0,0,0.5"], "--lengths"),
            (
                vec!["--lengths", "0.45,0", "--goal", "0,0,0.5"],
                "--lengths",
            ),
            (
                vec!["--lengths", "0.45,-1", "--goal", "0,0,0.5"],
                "--lengths",
            ),
            (vec!["--lengths", "0.45,0.4", "--goal", "0,0"], "--goal"),
            (vec!["--lengths", "0.45,0.4", "--goal", "0,a,0"], "--goal"),
            (vec!["--lengths", "0.45,0.4", "--goal", "0,NaN,0"], "--goal"),
            (vec!["--lengths", "0.45,0.4", "--goal", "0,inf,0"], "--goal"),
            (
                vec![
                    "--lengths",
                    "0.45,0.4",
                    "--goal",
                    "0,0,1",
                    "--axis",
                    "0,0,0",
                ],
                "--axis",
            ),
            (
                vec!["--lengths", "0.45,0.4", "--goal", "0,0,1", "--swivel", "x"],
                "--swivel",
            ),
            (
                vec![
                    "--lengths",
                    "0.45,0.4",
                    "--goal",
                    "0,0,1",
                    "--swivel",
                    "1",
                    "--pole",
                    "1,0,0",
                ],
                "--pole",
            ),
        ] {
            let e = run_args(&args).unwrap_err();
            assert!(e.contains(needle), "{args:?}: {e}");
        }
    }

    #[test]
    fn text_output_out_of_reach() {
        let s = run_args(&["--lengths", "0.45,0.40", "--goal", "0.6,0.6,0.6"]).unwrap();
        assert!(s.contains("reached: no"), "{s}");
        assert!(
            s.contains("end: 0.490747729 0.490747729 0.490747729"),
            "{s}"
        );
    }
}
