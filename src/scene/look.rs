//! `<look>` (how the figure and ground are drawn) and `<overlay>` (trajectories, labels,
//! the gait-phase strip): parsed and resolved here so the renderer sees no optional values.

use super::colour::Rgba;
use crate::xml::{self, Element, XmlError};

/// How the ground is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GroundStyle {
    /// No ground at all.
    None,
    /// A plane with world-anchored grid lines every `grid` metres.
    Grid,
    /// A plane with a checkerboard of `grid`-metre squares.
    Checker,
}

/// The figure's and the ground's look, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct LookSpec {
    /// Body colour (near side), sRGB.
    pub body: Rgba,
    /// Brightness factor for far-side limbs, 0.2–1 (1 = same as near).
    pub far_shade: f64,
    /// Shade limbs with a gradient across each limb (light from the upper left);
    /// `false` paints flat colours.
    pub shading: bool,
    /// Draw the figure's segment meshes (X3D geometry), flat-shaded and depth-sorted,
    /// instead of capsules, where the figure has them.
    pub mesh: bool,
    /// Draw a marker at every joint.
    pub joints: bool,
    /// Joint marker colour.
    pub joint_color: Rgba,
    /// Ground style.
    pub ground: GroundStyle,
    /// Ground plane colour (the band or plane under the horizon).
    pub ground_color: Rgba,
    /// Grid / checker line colour.
    pub grid_color: Rgba,
    /// Grid spacing, metres (0.05–10).
    pub grid: f64,
    /// Soft contact shadows under the figure and its feet.
    pub shadow: bool,
    /// Shadow opacity at ground contact, 0–1.
    pub shadow_opacity: f64,
    /// Footprints where the feet were planted.
    pub footprints: bool,
    /// Footprint colour (its alpha is honoured).
    pub footprint_color: Rgba,
}

impl Default for LookSpec {
    fn default() -> Self {
        LookSpec {
            body: Rgba::rgb(0x3b, 0x6e, 0xa8),
            far_shade: 0.7,
            shading: true,
            mesh: false,
            joints: false,
            joint_color: Rgba::rgb(0xf4, 0xf1, 0xea),
            ground: GroundStyle::Grid,
            ground_color: Rgba::rgb(0xe6, 0xe1, 0xd6),
            grid_color: Rgba::rgb(0xb8, 0xb0, 0xa0),
            grid: 0.5,
            shadow: true,
            shadow_opacity: 0.55,
            footprints: false,
            footprint_color: Rgba {
                r: 0x8a,
                g: 0x80,
                b: 0x70,
                a: 0x70,
            },
        }
    }
}

/// How much of the path a trajectory shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Trail {
    /// No trajectories.
    None,
    /// The last this many seconds, fading out.
    Seconds(f64),
    /// The whole path from time 0 up to now.
    All,
}

/// What the curve HUD plots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hud {
    /// No HUD.
    None,
    /// The speed of both ankles, m/s: the paper's velocity curves (Fig. 1).
    AnkleSpeed,
    /// The flexion of both knees, degrees.
    Knee,
}

/// Overlays drawn over the figure, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct OverlaySpec {
    /// Ankle and pelvis trajectories.
    pub trail: Trail,
    /// Draw the ankle trajectories.
    pub ankles: bool,
    /// Draw the pelvis trajectory.
    pub pelvis: bool,
    /// Left ankle trajectory colour.
    pub left_color: Rgba,
    /// Right ankle trajectory colour.
    pub right_color: Rgba,
    /// Pelvis trajectory colour.
    pub pelvis_color: Rgba,
    /// Frame / time label in the top-left corner.
    pub label: bool,
    /// Gait-phase strip (stance and swing of both feet) along the bottom.
    pub phase_strip: bool,
    /// Time window the phase strip shows, seconds, centred on now (0.5–30).
    pub phase_window: f64,
    /// Text and strip colour.
    pub text_color: Rgba,
    /// The curve HUD in the top-right corner: a curve of both legs over the phase window,
    /// with now marked.
    pub hud: Hud,
}

impl OverlaySpec {
    /// No overlays: what a scene without `<overlay>` gets.
    pub fn none() -> OverlaySpec {
        OverlaySpec {
            trail: Trail::None,
            ankles: true,
            pelvis: true,
            left_color: Rgba::rgb(0xe0, 0x6c, 0x2b),
            right_color: Rgba::rgb(0x1f, 0x9e, 0x89),
            pelvis_color: Rgba::rgb(0x8e, 0x44, 0xad),
            label: false,
            phase_strip: false,
            phase_window: 3.0,
            text_color: Rgba::rgb(0x33, 0x30, 0x2c),
            hud: Hud::None,
        }
    }

    /// True if anything is drawn.
    pub fn any(&self) -> bool {
        self.trail != Trail::None || self.label || self.phase_strip || self.hud != Hud::None
    }
}

fn colour(el: &Element, name: &str, keep_alpha: bool) -> Result<Option<Rgba>, XmlError> {
    let Some(a) = el.attr(name) else {
        return Ok(None);
    };
    let c = Rgba::parse(&a.value).ok_or_else(|| XmlError {
        loc: a.loc.clone(),
        message: format!(
            "`{name}` = `{}` is not a colour; valid: #rrggbb{}",
            xml::truncate(&a.value, 40),
            if keep_alpha { " or #rrggbbaa" } else { "" }
        ),
    })?;
    Ok(Some(if keep_alpha { c } else { Rgba { a: 255, ..c } }))
}

/// Parses `<look>`; without the element, [`LookSpec::default`].
pub fn parse_look(el: Option<&Element>) -> Result<LookSpec, XmlError> {
    let mut l = LookSpec::default();
    let Some(el) = el else {
        return Ok(l);
    };
    el.check_attrs(&[
        "body",
        "far-shade",
        "shading",
        "geometry",
        "joints",
        "joint-color",
        "ground",
        "ground-color",
        "grid-color",
        "grid",
        "shadow",
        "shadow-opacity",
        "footprints",
        "footprint-color",
    ])?;
    el.check_children(&[])?;
    l.body = colour(el, "body", false)?.unwrap_or(l.body);
    l.far_shade = el.f64_in("far-shade", 0.2, 1.0, "")?.unwrap_or(l.far_shade);
    if let Some(s) = el.choice("shading", &["gradient", "flat"])? {
        l.shading = s == "gradient";
    }
    if let Some(g) = el.choice("geometry", &["capsules", "mesh"])? {
        l.mesh = g == "mesh";
    }
    l.joints = el.bool("joints")?.unwrap_or(l.joints);
    l.joint_color = colour(el, "joint-color", false)?.unwrap_or(l.joint_color);
    if let Some(g) = el.choice("ground", &["grid", "checker", "none"])? {
        l.ground = match g {
            "grid" => GroundStyle::Grid,
            "checker" => GroundStyle::Checker,
            _ => GroundStyle::None,
        };
    }
    l.ground_color = colour(el, "ground-color", false)?.unwrap_or(l.ground_color);
    l.grid_color = colour(el, "grid-color", false)?.unwrap_or(l.grid_color);
    l.grid = el.f64_in("grid", 0.05, 10.0, "m")?.unwrap_or(l.grid);
    l.shadow = el.bool("shadow")?.unwrap_or(l.shadow);
    l.shadow_opacity = el
        .f64_in("shadow-opacity", 0.0, 1.0, "")?
        .unwrap_or(l.shadow_opacity);
    l.footprints = el.bool("footprints")?.unwrap_or(l.footprints);
    l.footprint_color = colour(el, "footprint-color", true)?.unwrap_or(l.footprint_color);
    Ok(l)
}

/// Parses `<overlay>`; without the element, [`OverlaySpec::none`]. With it, trajectories
/// (1.5 s), the label and the phase strip are on unless turned off.
pub fn parse_overlay(el: Option<&Element>) -> Result<OverlaySpec, XmlError> {
    let mut o = OverlaySpec::none();
    let Some(el) = el else {
        return Ok(o);
    };
    el.check_attrs(&[
        "trail",
        "ankles",
        "pelvis",
        "left-color",
        "right-color",
        "pelvis-color",
        "label",
        "phase-strip",
        "phase-window",
        "text-color",
        "hud",
    ])?;
    el.check_children(&[])?;
    o.trail = match el.attr("trail") {
        None => Trail::Seconds(1.5),
        Some(a) => match a.value.trim() {
            "all" => Trail::All,
            "none" => Trail::None,
            _ => {
                let v = xml::parse_f64(a)?;
                if !(v > 0.0 && v <= 60.0) {
                    return Err(XmlError {
                        loc: a.loc.clone(),
                        message: format!(
                            "`trail` = {} is out of range; valid: seconds greater than 0 and \
                             at most 60, `all` or `none`",
                            a.value.trim()
                        ),
                    });
                }
                Trail::Seconds(v)
            }
        },
    };
    o.ankles = el.bool("ankles")?.unwrap_or(true);
    o.pelvis = el.bool("pelvis")?.unwrap_or(true);
    o.left_color = colour(el, "left-color", false)?.unwrap_or(o.left_color);
    o.right_color = colour(el, "right-color", false)?.unwrap_or(o.right_color);
    o.pelvis_color = colour(el, "pelvis-color", false)?.unwrap_or(o.pelvis_color);
    o.label = el.bool("label")?.unwrap_or(true);
    o.phase_strip = el.bool("phase-strip")?.unwrap_or(true);
    o.hud = match el.choice("hud", &["none", "ankle-speed", "knee"])? {
        Some("ankle-speed") => Hud::AnkleSpeed,
        Some("knee") => Hud::Knee,
        _ => Hud::None,
    };
    o.phase_window = el
        .f64_in("phase-window", 0.5, 30.0, "s")?
        .unwrap_or(o.phase_window);
    o.text_color = colour(el, "text-color", false)?.unwrap_or(o.text_color);
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn parse(s: &str) -> Result<crate::scene::Scene, crate::scene::SceneError> {
        crate::scene::parse(s.as_bytes(), Path::new("s.xml"), Path::new("."))
    }

    #[test]
    fn defaults_without_the_elements() {
        let s = parse("<scene/>").expect("valid");
        assert_eq!(s.look, LookSpec::default());
        assert_eq!(s.overlay, OverlaySpec::none());
        assert!(!s.overlay.any());
    }

    #[test]
    fn an_empty_overlay_turns_everything_on() {
        let s = parse("<scene><overlay/></scene>").expect("valid");
        assert_eq!(s.overlay.trail, Trail::Seconds(1.5));
        assert!(s.overlay.label && s.overlay.phase_strip && s.overlay.ankles);
    }

    #[test]
    fn every_attribute_is_read() {
        let s = parse(
            r##"<scene>
  <look body="#102030" far-shade="0.5" shading="flat" joints="true" joint-color="#ffffff"
        ground="checker" ground-color="#010203" grid-color="#040506" grid="0.25"
        shadow="false" shadow-opacity="0.2" footprints="true" footprint-color="#11223344"/>
  <overlay trail="all" ankles="false" pelvis="false" left-color="#aa0000"
           right-color="#00aa00" pelvis-color="#0000aa" label="false" phase-strip="false"
           phase-window="5" text-color="#222222"/>
</scene>"##,
        )
        .expect("valid");
        let l = &s.look;
        assert_eq!(l.body, Rgba::rgb(0x10, 0x20, 0x30));
        assert_eq!((l.far_shade, l.shading, l.joints), (0.5, false, true));
        assert_eq!(
            (l.ground, l.grid, l.shadow),
            (GroundStyle::Checker, 0.25, false)
        );
        assert_eq!(l.shadow_opacity, 0.2);
        assert_eq!(l.footprint_color.a, 0x44);
        let o = &s.overlay;
        assert_eq!(o.trail, Trail::All);
        assert!(!o.ankles && !o.pelvis && !o.label && !o.phase_strip);
        assert_eq!(o.phase_window, 5.0);
        let s = parse(r#"<scene><overlay trail="none"/></scene>"#).expect("valid");
        assert_eq!(s.overlay.trail, Trail::None);
    }

    #[test]
    fn bad_values_name_the_attribute_and_the_range() {
        for (xml, want) in [
            (
                r#"<scene><look grond="grid"/></scene>"#,
                "did you mean `ground`",
            ),
            (
                r#"<scene><look ground="dots"/></scene>"#,
                "grid, checker, none",
            ),
            (r#"<scene><look far-shade="2"/></scene>"#, "valid: 0.2 to 1"),
            (r#"<scene><look body="blue"/></scene>"#, "#rrggbb"),
            (r#"<scene><overlay trail="-1"/></scene>"#, "`all` or `none`"),
            (
                r#"<scene><overlay phase-window="100"/></scene>"#,
                "valid: 0.5 to 30",
            ),
        ] {
            let e = parse(xml).expect_err(xml).to_string();
            assert!(e.contains(want), "{xml}: {e}");
            assert!(e.starts_with("s.xml:1:"), "{e}");
        }
    }
}
