//! Scenes of three kinds as peers, each with its scene (parse, validate, memory), run and summary: [`periodic`] boxes, optionally sheared; [`couette`] channels between moving walls; [`chute`] flows down a bumpy incline. Beside them, [`AnyScene`] holds a scene of any kind.

mod bundled;
pub mod chute;
pub mod couette;
mod kind;
pub mod periodic;
pub mod spec;

pub use bundled::{BUNDLED, bundled};
pub use kind::{KindWork, SceneKind};
pub use spec::{Cost, Kind, Progress};

use crate::error::{Error, Result};
use crate::io::checkpoint::{Checkpoint, SceneText};
use chute::ChuteScene;
use couette::CouetteScene;
use periodic::PeriodicScene;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The scene a checkpoint came from, as resolved (file and overrides applied).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum AnyScene {
    /// A periodic or Lees–Edwards scene.
    Periodic(PeriodicScene),
    /// A wall-driven Couette scene.
    Couette(CouetteScene),
    /// A gravity-driven chute scene.
    Chute(ChuteScene),
}

impl AnyScene {
    /// The scene's name.
    pub fn name(&self) -> &str {
        match self {
            AnyScene::Periodic(s) => &s.name,
            AnyScene::Couette(s) => &s.name,
            AnyScene::Chute(s) => &s.name,
        }
    }

    /// The scene as TOML (the form a scene file has; a parsed scene reads back equal).
    pub fn to_toml(&self) -> Result<String> {
        Ok(self.text()?.toml)
    }

    /// Its kind.
    pub fn kind(&self) -> Kind {
        match self {
            AnyScene::Periodic(_) => Kind::Periodic,
            AnyScene::Couette(_) => Kind::Couette,
            AnyScene::Chute(_) => Kind::Chute,
        }
    }

    /// Reads and validates a scene of whichever kind `text` holds, with `key=value`
    /// overrides (`source_name` labels errors).
    pub fn parse(text: &str, source_name: &str, overrides: &[String]) -> Result<Self> {
        Ok(match Kind::of(text) {
            Kind::Periodic => {
                AnyScene::Periodic(PeriodicScene::parse(text, source_name, overrides)?)
            }
            Kind::Couette => AnyScene::Couette(CouetteScene::parse(text, source_name, overrides)?),
            Kind::Chute => AnyScene::Chute(ChuteScene::parse(text, source_name, overrides)?),
        })
    }

    /// Reads and validates a scene file of any kind.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text, &path.display().to_string(), overrides)
    }

    /// This scene with `key=value` overrides applied (through its TOML form), validated.
    pub fn with_overrides(&self, overrides: &[String]) -> Result<Self> {
        let text = self.to_toml()?;
        let scene = Self::parse(&text, "<the run's scene>", overrides)?;
        debug_assert_eq!(scene.kind(), self.kind());
        Ok(scene)
    }

    /// The scene of kind `kind` from TOML written by [`Self::to_toml`] (not validated).
    fn from_toml(kind: Kind, text: &str) -> std::result::Result<Self, String> {
        let e = |e: toml::de::Error| e.to_string();
        Ok(match kind {
            Kind::Periodic => AnyScene::Periodic(toml::from_str(text).map_err(e)?),
            Kind::Couette => AnyScene::Couette(toml::from_str(text).map_err(e)?),
            Kind::Chute => AnyScene::Chute(toml::from_str(text).map_err(e)?),
        })
    }

    /// The scene as a checkpoint records it.
    pub fn text(&self) -> Result<SceneText> {
        let (kind, name) = (self.kind(), self.name());
        match self {
            AnyScene::Periodic(s) => spec::text_of(kind, name, s),
            AnyScene::Couette(s) => spec::text_of(kind, name, s),
            AnyScene::Chute(s) => spec::text_of(kind, name, s),
        }
    }

    /// The scene a checkpoint recorded.
    pub fn of_checkpoint(checkpoint: &Checkpoint) -> Result<Self> {
        let s = &checkpoint.scene;
        Kind::from_code(s.kind)
            .ok_or_else(|| format!("unknown scene kind {}", s.kind))
            .and_then(|kind| Self::from_toml(kind, &s.toml))
            .map_err(|e| Error::Checkpoint {
                path: checkpoint.path.clone(),
                reason: format!("its scene does not read back ({e})"),
            })
    }

    /// The scene a run wrote into its folder `out` (`scene.toml`), if any.
    pub fn of_folder(out: &Path) -> Result<Option<Self>> {
        let Some((text, path)) = crate::io::checkpoint::read_scene(out)? else {
            return Ok(None);
        };
        Self::from_toml(Kind::of(&text), &text)
            .map(Some)
            .map_err(|e| Error::Input(format!("{}: {e}", path.display())))
    }

    /// Checks that `given` (the scene a user asks to resume with) is this one, the
    /// checkpoint's, except for the keys that may change on resume (see
    /// [`spec::check_same`]).
    pub fn check_same(&self, given: &AnyScene) -> Result<()> {
        spec::check_same(&self.text()?, &given.text()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> AnyScene {
        AnyScene::Periodic(PeriodicScene::system_i(&[]).unwrap())
    }

    #[test]
    fn every_bundled_scene_reads_back_equal() {
        for entry in std::fs::read_dir("data/scenes").unwrap() {
            let path = entry.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap();
            let name = path.display().to_string();
            let scene = AnyScene::parse(&text, &name, &[]).unwrap();
            let recorded = scene.text().unwrap();
            let back = AnyScene::from_toml(Kind::from_code(recorded.kind).unwrap(), &recorded.toml);
            assert_eq!(back.unwrap(), scene, "{name}");
            assert_eq!(Kind::of(&text), scene.kind(), "{name}");
        }
    }

    #[test]
    fn scene_differences_are_listed_by_key() {
        let a = scene();
        let b = AnyScene::Periodic(
            PeriodicScene::system_i(&[
                "collision.restitution=0.7".into(),
                "run.checkpoint_every=3".into(),
                "engine.max_events=1000".into(),
            ])
            .unwrap(),
        );
        let e = a.check_same(&b).unwrap_err().to_string();
        assert!(
            e.contains("`collision.restitution` = 0.6 in the checkpoint, 0.7 given"),
            "{e}"
        );
        assert!(!e.contains("`run.checkpoint_every`"), "{e}");
        assert!(!e.contains("`engine.max_events`"), "{e}");
        let c = AnyScene::Periodic(
            PeriodicScene::system_i(&[
                "run.checkpoint_every=3".into(),
                "engine.max_events=9".into(),
            ])
            .unwrap(),
        );
        a.check_same(&c).unwrap();
    }
}
