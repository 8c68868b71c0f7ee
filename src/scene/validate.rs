//! Checking a scene without rendering it (`strider validate`): as many of its errors as
//! can be found at once, and the warnings a render would print.
//!
//! The loader stops at a scene's first error. Here each part of the scene — the root
//! element, `<figure>`, `<walk>`, `<camera>`, `<image>`, the script (`<path>`,
//! `<keyframes>`, `<goal>`), `<look>` and `<overlay>` — is checked on its own, so a file
//! with a misspelled `<camera>` attribute and a bad `<image>` size reports both. Within
//! one part, the first error is reported. An XML syntax error ends the check of that file
//! (nothing after it can be read). A scene with no errors is then loaded as a render
//! loads it and its motion is planned: planning errors are errors, unreachable targets
//! and reduced grids are warnings.

use std::fmt;
use std::path::{Path, PathBuf};

use super::{
    look, parse_camera, parse_figure, parse_image, parse_root, parse_walk_spec, parse_within,
    script, SceneError,
};
use crate::figure;
use crate::xml::{self, Loc, XmlLimits};

/// One error in a scene.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// Where, if the error is about a place in the file (a file that cannot be read, or a
    /// motion that cannot be planned, has none).
    pub loc: Option<Loc>,
    /// What is wrong, and what would be valid (without the location).
    pub message: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.loc {
            Some(loc) => write!(f, "{loc}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl From<SceneError> for Problem {
    fn from(e: SceneError) -> Problem {
        match e {
            SceneError::Xml(e) => Problem {
                loc: Some(e.loc),
                message: e.message,
            },
            SceneError::Walk { loc, source } => Problem {
                loc: Some(loc),
                message: format!("<walk>: {source}"),
            },
            SceneError::Figure { loc, source } => Problem {
                loc: Some(loc),
                message: format!("figure: {source}"),
            },
            e @ SceneError::File(_) => Problem {
                loc: None,
                message: e.to_string(),
            },
        }
    }
}

/// What checking one scene file found.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// The file, as given.
    pub file: String,
    /// Its errors, in file order of the parts they are in (empty: the scene is valid).
    pub errors: Vec<Problem>,
    /// The warnings a render would print (`file:line:col: warning: …`).
    pub warnings: Vec<String>,
}

impl Report {
    /// Whether the scene has no errors (warnings allowed).
    pub fn is_valid(&self) -> bool {
        self.errors.is_empty()
    }
}

/// Checks the scene file `path` (with `figure_dirs` allowed to hold its figure, as
/// [`super::load_with`]); never fails: what is wrong is in the report.
pub fn validate_file(path: &Path, figure_dirs: &[PathBuf]) -> Report {
    let file = path.display().to_string();
    match xml::read_limited(path, XmlLimits::SCENE.max_bytes) {
        Ok(bytes) => {
            let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
            validate(&bytes, path, &base, figure_dirs)
        }
        Err(e) => Report {
            file,
            errors: vec![SceneError::from(e).into()],
            warnings: Vec::new(),
        },
    }
}

/// Checks scene XML `src` (`file` names it in messages, `base` resolves its figure path).
pub fn validate(src: &[u8], file: &Path, base: &Path, figure_dirs: &[PathBuf]) -> Report {
    let mut report = Report {
        file: file.display().to_string(),
        ..Report::default()
    };
    let root = match xml::parse_document(src, file, XmlLimits::SCENE) {
        Ok(root) => root,
        Err(e) => {
            report.errors.push(SceneError::from(e).into());
            return report;
        }
    };
    let errors = &mut report.errors;
    fn keep_in<T>(errors: &mut Vec<Problem>, r: Result<T, SceneError>) -> Option<T> {
        r.map_err(|e| errors.push(e.into())).ok()
    }
    if root.name != "scene" {
        // Nothing else of another kind of document is a scene's.
        keep_in(errors, parse_root(&root).map_err(SceneError::from));
        return report;
    }
    keep_in(
        errors,
        parse_root(&root).map(drop).map_err(SceneError::from),
    );
    let skeleton = keep_in(
        errors,
        root.single_child("figure")
            .map_err(SceneError::from)
            .and_then(|el| parse_figure(el, base, figure_dirs, &root))
            .map(|(sk, _)| sk),
    );
    // The parts that depend on the figure are checked against the default one when the
    // figure has an error of its own.
    let skeleton = skeleton.or_else(|| figure::builtin_skeleton(1.75).ok());
    if let Some(sk) = &skeleton {
        keep_in(
            errors,
            root.single_child("walk")
                .map_err(SceneError::from)
                .and_then(|el| parse_walk_spec(el, sk.height()))
                .map(drop),
        );
        keep_in(
            errors,
            root.single_child("camera")
                .and_then(|el| parse_camera(el, sk.height()))
                .map(drop)
                .map_err(SceneError::from),
        );
    }
    keep_in(
        errors,
        root.single_child("image")
            .and_then(parse_image)
            .map(drop)
            .map_err(SceneError::from),
    );
    if let Some(sk) = &skeleton {
        keep_in(
            errors,
            script::parse_script(&root, sk)
                .map(drop)
                .map_err(SceneError::from),
        );
    }
    keep_in(
        errors,
        root.single_child("look")
            .and_then(look::parse_look)
            .map(drop)
            .map_err(SceneError::from),
    );
    keep_in(
        errors,
        root.single_child("overlay")
            .and_then(look::parse_overlay)
            .map(drop)
            .map_err(SceneError::from),
    );
    keep_in(
        errors,
        root.single_child("ground")
            .and_then(super::ground::parse_ground)
            .map(drop)
            .map_err(SceneError::from),
    );
    if !report.errors.is_empty() {
        return report;
    }
    // Valid part by part: load it as a render does, and plan its motion.
    let scene = match parse_within(src, file, base, figure_dirs) {
        Ok(scene) => scene,
        Err(e) => {
            report.errors.push(e.into());
            return report;
        }
    };
    match crate::motion::Animator::new(&scene) {
        Ok(animator) => {
            report.warnings.extend(animator.warnings().iter().cloned());
            report
                .warnings
                .extend(crate::render::scene_warnings(&scene));
        }
        Err(e) => report.errors.push(Problem {
            loc: None,
            message: e.to_string(),
        }),
    }
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(s: &str) -> Report {
        validate(s.as_bytes(), Path::new("s.xml"), Path::new("."), &[])
    }

    #[test]
    fn independent_errors_are_all_reported() {
        let r = check(
            "<scene fps=\"0\">\n  <camera veiw=\"side\"/>\n  <image width=\"0\"/>\n  \
             <look shading=\"glossy\"/>\n</scene>",
        );
        let lines: Vec<u32> = r
            .errors
            .iter()
            .filter_map(|p| p.loc.as_ref())
            .map(|l| l.line)
            .collect();
        assert_eq!(lines, [1, 2, 3, 4], "{:?}", r.errors);
        assert!(
            r.errors[1].to_string().starts_with("s.xml:2:"),
            "{}",
            r.errors[1]
        );
        assert!(
            r.errors[1].message.contains("did you mean `view`"),
            "{}",
            r.errors[1]
        );
        assert!(!r.is_valid());
    }

    #[test]
    fn a_valid_scene_has_no_errors_and_the_first_error_is_the_loaders() {
        let r = check("<scene duration=\"2\"><walk velocity=\"1.2\"/></scene>");
        assert!(r.is_valid(), "{:?}", r.errors);
        let bad = "<scene>\n  <walk velocty=\"1.3\"/>\n</scene>";
        let r = check(bad);
        let loaded = crate::scene::parse(bad.as_bytes(), Path::new("s.xml"), Path::new("."))
            .expect_err("invalid");
        assert_eq!(r.errors.len(), 1);
        assert_eq!(r.errors[0].to_string(), loaded.to_string());
    }

    #[test]
    fn syntax_errors_and_other_documents_stop_the_check() {
        let r = check("<scene>\n  <walk velocity=\"1.3\">\n</scene>");
        assert_eq!(r.errors.len(), 1, "{:?}", r.errors);
        let r = check("<figure fps=\"x\"/>");
        assert_eq!(r.errors.len(), 1, "{:?}", r.errors);
        assert!(r.errors[0].message.contains("starts with <scene>"));
    }
}
