//! `<ground>`: the terrain the walk goes over (see [`crate::terrain`]).
//!
//! ```xml
//! <ground>
//!   <ramp angle="6" start="2" length="4"/>
//!   <stairs riser="0.17" tread="0.28" count="6" start="8" direction="up" landing="1"/>
//! </ground>
//! ```
//!
//! No `<ground>`, an empty one or `<ground><flat/></ground>` is the plane y = 0.

use crate::terrain::{self, Feature, Terrain};
use crate::xml::{Element, Loc, XmlError};

/// The ground, resolved at load.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GroundSpec {
    /// The height profile along the path.
    pub terrain: Terrain,
    /// Where each feature is, by its index in [`Terrain::features`], for errors found when
    /// the walk is planned on it.
    pub locs: Vec<Loc>,
}

impl GroundSpec {
    /// The location of feature `index`, as `file:line:col: <element>`, for messages.
    pub fn describe(&self, index: usize) -> String {
        let name = match self.terrain.features().get(index) {
            Some(Feature::Ramp { .. }) => "<ramp>",
            Some(Feature::Stairs { .. }) => "<stairs>",
            None => "<ground>",
        };
        match self.locs.get(index) {
            Some(l) => format!("{l}: {name}"),
            None => name.to_string(),
        }
    }
}

/// Parses `<ground>` (absent: flat).
pub(crate) fn parse_ground(el: Option<&Element>) -> Result<GroundSpec, XmlError> {
    let Some(el) = el else {
        return Ok(GroundSpec::default());
    };
    el.check_attrs(&[])?;
    el.check_children(&["flat", "ramp", "stairs"])?;
    let mut features = Vec::new();
    let mut locs = Vec::new();
    let mut elements = Vec::new();
    for c in &el.children {
        let f = match c.name.as_str() {
            "flat" => {
                c.check_attrs(&[])?;
                c.check_children(&[])?;
                if el.children.len() > 1 {
                    return Err(c.error(
                        "<flat> is the whole ground; it cannot be combined with <ramp> or <stairs>",
                    ));
                }
                continue;
            }
            "ramp" => parse_ramp(c)?,
            _ => parse_stairs(c)?,
        };
        features.push(f);
        locs.push(c.loc.clone());
        elements.push(c);
    }
    let terrain = Terrain::new(features).map_err(|e| match elements.get(e.index) {
        Some(c) => c.error(format!("<{}>: {}", c.name, e.message)),
        None => el.error(e.message),
    })?;
    Ok(GroundSpec { terrain, locs })
}

fn required_f64(el: &Element, name: &str, min: f64, max: f64, unit: &str) -> Result<f64, XmlError> {
    el.required(name)?;
    el.f64_in(name, min, max, unit)?
        .ok_or_else(|| el.error(format!("<{}> needs the attribute `{name}`", el.name)))
}

fn parse_ramp(el: &Element) -> Result<Feature, XmlError> {
    el.check_attrs(&["angle", "start", "length"])?;
    el.check_children(&[])?;
    let m = terrain::MAX_RAMP_DEG;
    let angle = required_f64(el, "angle", -m, m, "degrees (positive climbs)")?;
    if angle == 0.0 {
        return Err(
            el.error("`angle` = 0 is flat ground, not a ramp; valid: −15 to 15 degrees, not 0")
        );
    }
    let l = terrain::MAX_LENGTH;
    Ok(Feature::Ramp {
        start: required_f64(el, "start", -l, l, "m along the path")?,
        length: match el.positive("length", l, "m")? {
            Some(v) => v,
            None => return Err(el.error("<ramp> needs the attribute `length`")),
        },
        angle: angle.to_radians(),
    })
}

fn parse_stairs(el: &Element) -> Result<Feature, XmlError> {
    el.check_attrs(&["riser", "tread", "count", "start", "direction", "landing"])?;
    el.check_children(&[])?;
    let riser = match el.positive("riser", terrain::MAX_RISER, "m")? {
        Some(v) => v,
        None => return Err(el.error("<stairs> needs the attribute `riser`")),
    };
    let (t0, t1) = terrain::TREAD_RANGE;
    let tread = required_f64(el, "tread", t0, t1, "m")?;
    let count = required_f64(el, "count", 1.0, f64::from(terrain::MAX_STEP_COUNT), "")?;
    if count.fract() != 0.0 {
        return Err(el.error(format!(
            "`count` = {count} is not a whole number of steps; valid: 1 to {}",
            terrain::MAX_STEP_COUNT
        )));
    }
    let l = terrain::MAX_LENGTH;
    let start = required_f64(el, "start", -l, l, "m along the path")?;
    let up = el.choice("direction", &["up", "down"])? != Some("down");
    let landing = el.f64_in("landing", tread, l, "m (at least the tread)")?;
    Ok(Feature::Stairs {
        start,
        riser,
        tread,
        count: count as u32,
        up,
        landing: landing.unwrap_or(tread),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn ground(xml: &str) -> Result<GroundSpec, XmlError> {
        let root = crate::xml::parse_document(
            xml.as_bytes(),
            Path::new("g.xml"),
            crate::xml::XmlLimits::SCENE,
        )?;
        parse_ground(Some(&root))
    }

    #[test]
    fn ramps_and_stairs_parse_in_path_order() {
        let g = ground(
            "<ground>\n<ramp angle=\"6\" start=\"2\" length=\"4\"/>\n\
             <stairs riser=\"0.17\" tread=\"0.28\" count=\"6\" start=\"7\" direction=\"down\"/>\n</ground>",
        )
        .expect("ground");
        assert_eq!(g.terrain.features().len(), 2);
        assert_eq!(g.locs[1].line, 3);
        assert_eq!(g.terrain.edges().len(), 6);
        assert!(
            g.describe(1).starts_with("g.xml:3:1: <stairs>"),
            "{}",
            g.describe(1)
        );
        let flat = ground("<ground><flat/></ground>").expect("flat");
        assert!(flat.terrain.is_flat());
    }

    #[test]
    fn bad_ground_names_the_line_column_and_bound() {
        let e = ground("<ground>\n  <ramp angle=\"30\" start=\"0\" length=\"1\"/></ground>")
            .expect_err("steep");
        assert_eq!((e.loc.line, e.loc.col), (2, 9), "{e}");
        assert!(e.message.contains("-15 to 15"), "{e}");
        let e = ground(
            "<ground><stairs riser=\"0.4\" tread=\"0.3\" count=\"2\" start=\"0\"/></ground>",
        )
        .expect_err("riser");
        assert!(e.message.contains("at most 0.25"), "{e}");
        let e = ground(
            "<ground><stairs riser=\"0.17\" tread=\"0.3\" count=\"2.5\" start=\"0\"/></ground>",
        )
        .expect_err("count");
        assert!(e.message.contains("whole number"), "{e}");
        let e = ground("<ground><stairs riser=\"0.17\" tread=\"0.3\" count=\"2\"/></ground>")
            .expect_err("start");
        assert!(e.message.contains("`start`"), "{e}");
        let e = ground(
            "<ground><ramp angle=\"5\" start=\"0\" length=\"3\"/>\n<ramp angle=\"-5\" start=\"2\" length=\"3\"/></ground>",
        )
        .expect_err("overlap");
        assert_eq!(e.loc.line, 2, "{e}");
        assert!(
            e.message.contains("before the previous feature ends"),
            "{e}"
        );
        let e = ground("<ground><hill/></ground>").expect_err("unknown");
        assert!(e.message.contains("<ramp>"), "{e}");
    }
}
