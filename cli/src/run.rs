//! `shearcell run`: the paper's shear-cell scenarios.
use clap::Args;

/// Options of `shearcell run`.
#[derive(Args, Debug)]
pub struct RunArgs {}

/// Run a scenario.
pub fn run(_args: &RunArgs) -> Result<(), String> {
    Err("not yet".into())
}
