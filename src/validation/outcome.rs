//! What a validation check found: the numbers, the verdict, the source and the figures.

use crate::output::plot::LineFamily;

/// What a check found.
#[derive(Clone, Debug)]
pub struct CheckOutcome {
    /// The quantity checked, e.g. `terminal slip at α = 45°`.
    pub quantity: String,
    /// The run it was read from.
    pub run: String,
    /// The measured value, with its unit and statistical error where there is one.
    pub measured: String,
    /// The reference value.
    pub reference: String,
    /// The tolerance, as stated in the case.
    pub tolerance: String,
    /// Whether the measured value lies within the tolerance of the reference.
    pub pass: bool,
    /// Where the reference comes from.
    pub source: String,
    /// Further numbers worth reading beside the verdict.
    pub notes: Vec<String>,
    /// Figures, by file stem.
    pub figures: Vec<(String, LineFamily)>,
}
