//! Learning-parameter flags shared by the subcommands.
//!
//! Raw flags stay `Option`s here; [`LearningArgs::params`] applies the ones
//! given over the paper's defaults and runs the core's single validation.

use anyhow::Context;
use darling_grasp::core::{ImprovedRules, LearnerParams, LearnerValidParams, Variant};

/// Flags for every learning parameter; unset flags keep the paper's defaults.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct LearningArgs {
    /// Significance level α of the interval (eq. 2), in (0, 1). [default: 0.5]
    #[arg(long, value_name = "A")]
    pub alpha: Option<f64>,
    /// Accept a region when its lower bound p− exceeds this, in [0, 1]. [default: 0.6]
    #[arg(long, value_name = "P")]
    pub p_min: Option<f64>,
    /// Reject a region when its upper bound p+ is below this, in [0, p_min]. [default: 0.4]
    #[arg(long, value_name = "P")]
    pub p_max: Option<f64>,
    /// Forgetting rate τ (eq. 4), in (0, 1]. [default: 0.8]
    #[arg(long, value_name = "T")]
    pub tau: Option<f64>,
    /// Neighbourhood fraction β, m = max(1, ⌊β·N + 0.5⌋), in (0, 1]. [default: 0.01]
    #[arg(long, value_name = "B")]
    pub beta: Option<f64>,
    /// Delete an exemplar when its weight falls below θ, in (0, 1]. [default: 0.5]
    #[arg(long, value_name = "TH")]
    pub theta: Option<f64>,
    /// Observations between tree rebuilds, ≥ 1. [default: 100]
    #[arg(long, value_name = "R")]
    pub rebuild_every: Option<usize>,
    /// k-D bin size b: nodes split while they hold ≥ 2·b exemplars, ≥ 1. [default: 10]
    #[arg(long, value_name = "K")]
    pub bin_size: Option<usize>,
    /// Deepest level of the 2^k sub-trees, in [0, 32]. [default: 6]
    #[arg(long, value_name = "D")]
    pub max_depth: Option<u32>,
    /// Dimensions halved by one 2^k split (the widest ones), in [1, 8]. [default: 4]
    #[arg(long, value_name = "S")]
    pub max_split_dims: Option<usize>,
    /// Learning rules: `paper` (the 1993 algorithm) or `improved`. [default: paper]
    #[arg(long, value_name = "V")]
    pub variant: Option<Variant>,
    /// Improved variant: forgetting rate of a contradicted neighbour, in (0, 1]. [default: 0.5]
    #[arg(long, value_name = "T")]
    pub tau_contradicted: Option<f64>,
    /// Improved variant: stored trials nearest the query behind each answer, in [1, 64]. [default: 9]
    #[arg(long, value_name = "K")]
    pub answer_neighbours: Option<usize>,
    /// Improved variant: after a detected change, count only the trials since it
    /// when at least this many of the nearest are new, in [1, K]. [default: 3]
    #[arg(long, value_name = "N")]
    pub answer_min_new: Option<usize>,
    /// Improved variant: sets one constant of its change test, change alarm or
    /// neighbourhood size, e.g. `--rule alarm_z=5` (repeatable; `darling rules`
    /// lists them with their defaults and ranges).
    #[arg(long = "rule", value_name = "NAME=VALUE", value_parser = parse_rule)]
    pub rules: Vec<(String, f64)>,
}

/// One `--rule NAME=VALUE`, its name known and its value a number; the range
/// is checked with the other parameters.
fn parse_rule(text: &str) -> Result<(String, f64), String> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| format!("'{text}' is not NAME=VALUE"))?;
    if ImprovedRules::spec(name).is_none() {
        let names: Vec<&str> = ImprovedRules::SPECS.iter().map(|s| s.name).collect();
        return Err(format!(
            "no rule is called '{name}' (rules: {})",
            names.join(", ")
        ));
    }
    let value = value
        .parse::<f64>()
        .map_err(|_| format!("{name}: '{value}' is not a number"))?;
    Ok((name.to_string(), value))
}

impl LearningArgs {
    /// The checked parameters.
    pub fn params(&self) -> anyhow::Result<LearnerValidParams> {
        let mut p = LearnerParams::default();
        macro_rules! apply {
            ($($name:ident),*) => { $( if let Some(v) = self.$name { p = p.$name(v); } )* };
        }
        apply!(
            alpha,
            p_min,
            p_max,
            tau,
            beta,
            theta,
            rebuild_every,
            bin_size,
            max_depth,
            max_split_dims,
            variant,
            tau_contradicted,
            answer_neighbours,
            answer_min_new
        );
        let mut rules = ImprovedRules::default();
        for (name, value) in &self.rules {
            rules.set(name, *value).context("invalid rule")?;
        }
        p.rules(rules).check().context("invalid learning parameter")
    }
}
