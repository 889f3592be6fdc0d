//! Control laws: what turns the reference and the readings of one control
//! period into side duties and recruitment.
//!
//! [`ControlLaw`] is the interface; [`Law`] is the enum the controller holds
//! (static dispatch, no heap), one variant per [`ControllerKind`]. To add a
//! law: a struct implementing [`ControlLaw`], a `ControllerKind` variant and a
//! `Law` variant, and the two `match`es below.

pub mod interface;
pub mod model_based;
pub mod paper;

pub use interface::{ControlLaw, LawInput, LawOutput};
pub use model_based::ModelLaw;
pub use paper::PaperLaw;

use crate::config::{ControlConfig, ControllerKind};

/// The law the controller runs, chosen by [`ControllerKind`].
///
/// The variants differ in size (the model-based law carries its holding-duty
/// table, drive constants and estimator, ≈ 600 bytes): there is no heap to box it on, and the
/// controller holds exactly one law.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Law {
    /// [`ControllerKind::Paper`].
    Paper(PaperLaw),
    /// [`ControllerKind::ModelBased`].
    ModelBased(ModelLaw),
}

impl Law {
    /// The law `config.controller` names, fresh.
    pub fn new(config: &ControlConfig) -> Self {
        match config.controller {
            ControllerKind::Paper => Law::Paper(PaperLaw::new(config)),
            ControllerKind::ModelBased => Law::ModelBased(ModelLaw::new(config)),
        }
    }

    /// Which kind this is.
    pub fn kind(&self) -> ControllerKind {
        match self {
            Law::Paper(_) => ControllerKind::Paper,
            Law::ModelBased(_) => ControllerKind::ModelBased,
        }
    }
}

impl ControlLaw for Law {
    fn reset(&mut self, config: &ControlConfig) {
        if self.kind() == config.controller {
            match self {
                Law::Paper(law) => law.reset(config),
                Law::ModelBased(law) => law.reset(config),
            }
        } else {
            *self = Law::new(config);
        }
    }

    fn update(&mut self, input: &LawInput<'_>) -> LawOutput {
        match self {
            Law::Paper(law) => law.update(input),
            Law::ModelBased(law) => law.update(input),
        }
    }
}
