//! `granular-edmd sweep collect`: a sweep folder's finished tasks merged into its tables.

use crate::Outcome;
use crate::sweep::report_sweep;
use granular_edmd::error::Result;
use granular_edmd::scenes::{KindWork, SceneKind};
use std::path::Path;

/// `granular-edmd sweep collect DIR`, for the kind of scene the sweep in `dir` ran.
pub(crate) fn collect_command(dir: &Path) -> Result<Outcome> {
    /// `collect` waiting for the type of the sweep's kind.
    struct Collect<'a>(&'a Path);
    impl KindWork for Collect<'_> {
        type Output = Result<Outcome>;
        fn run<K: SceneKind>(self) -> Result<Outcome> {
            report_sweep(self.0, &granular_edmd::runner::sweep::collect::<K>(self.0)?)
        }
    }
    granular_edmd::runner::sweep::kind_in(dir)?.work(Collect(dir))
}
