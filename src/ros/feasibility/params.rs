//! The feasibility node's ROS parameters: the learning parameters of the
//! core (checked together by [`LearnerParams::check`]) and the node's wiring.

use ros2_client::ParameterValue;

use super::state::{DEFAULT_MAX_SOURCES, MAX_UNLEARNED};
use crate::core::params::{ANSWER_NEIGHBOURS_LIMIT, COUNT_LIMIT, MAX_DEPTH_LIMIT, MAX_SPLIT_DIMS_LIMIT};
use crate::core::{ImprovedRules, LearnerParams, LearnerValidParams, RuleSpec, Variant};
use crate::ros::param_store::{ParamSpec, ParamStore, Range, display_value};

/// The node's learning rules unless `variant` is set: the improved variant,
/// whose answers reflect every outcome learned before them (docs/IMPROVED.md;
/// results in docs/LEARNING.md); the library's own default stays the paper's
/// algorithm.
pub const NODE_VARIANT: Variant = Variant::Improved;

/// Whether the parameter called `name` feeds [`LearnerParams`]; a change to
/// any of them relabels every map (rebuild in the background).
pub fn is_learning(name: &str) -> bool {
    LEARNING.contains(&name) || ImprovedRules::spec(name).is_some()
}

/// Names of every parameter that feeds [`LearnerParams`], the rule
/// constants included: a refusal of the joint check names one of them.
pub fn learning_names() -> Vec<&'static str> {
    LEARNING
        .iter()
        .copied()
        .chain(ImprovedRules::SPECS.iter().map(|s| s.name))
        .collect()
}

/// Names of the parameters that feed [`LearnerParams`], besides the
/// improved variant's rule constants ([`ImprovedRules::SPECS`]).
const LEARNING: [&str; 14] = [
    "alpha",
    "p_min",
    "p_max",
    "tau",
    "beta",
    "theta",
    "rebuild_every",
    "bin_size",
    "max_depth",
    "max_split_dims",
    "variant",
    "tau_contradicted",
    "answer_neighbours",
    "answer_min_new",
];

fn double(
    name: &'static str,
    default: f64,
    from: f64,
    to: f64,
    description: &'static str,
    constraints: &'static str,
) -> ParamSpec {
    ParamSpec {
        name,
        description,
        constraints,
        read_only: false,
        range: Range::Double { from, to },
        default: ParameterValue::Double(default),
    }
}

fn integer(name: &'static str, default: i64, from: i64, to: i64, description: &'static str) -> ParamSpec {
    ParamSpec {
        name,
        description,
        constraints: "",
        read_only: false,
        range: Range::Integer { from, to },
        default: ParameterValue::Integer(default),
    }
}

fn read_only(name: &'static str, default: ParameterValue, description: &'static str) -> ParamSpec {
    ParamSpec {
        name,
        description,
        constraints: "set at start-up only",
        read_only: true,
        range: Range::None,
        default,
    }
}

/// Every declared parameter, at the core's defaults (the paper's §3.1 values).
pub fn specs() -> Vec<ParamSpec> {
    let d = LearnerValidParams::default();
    vec![
        double(
            "alpha",
            d.alpha(),
            0.0,
            1.0,
            "Significance level of the Wilson interval (confidence 1 - alpha)",
            "open interval (0, 1)",
        ),
        double(
            "p_min",
            d.p_min(),
            0.0,
            1.0,
            "A region is feasible when its lower success bound exceeds p_min",
            "p_max <= p_min",
        ),
        double(
            "p_max",
            d.p_max(),
            0.0,
            1.0,
            "A region is infeasible when its upper success bound is below p_max",
            "p_max <= p_min",
        ),
        double(
            "tau",
            d.tau(),
            0.0,
            1.0,
            "Forgetting rate: weight factor of a coincident neighbour per new observation",
            "(0, 1]",
        ),
        double(
            "beta",
            d.beta(),
            0.0,
            1.0,
            "Fraction of the store decayed by each observation (m = max(1, round(beta * N)))",
            "(0, 1]",
        ),
        double(
            "theta",
            d.theta(),
            0.0,
            1.0,
            "Exemplars whose weight falls below theta are deleted",
            "(0, 1]",
        ),
        integer(
            "rebuild_every",
            d.rebuild_every().get() as i64,
            1,
            COUNT_LIMIT as i64,
            "Rebuild a map's tree (in the background) after this many new outcomes for it",
        ),
        integer(
            "bin_size",
            d.bin_size().get() as i64,
            1,
            COUNT_LIMIT as i64,
            "k-D tree leaves hold bin_size to 2*bin_size-1 exemplars",
        ),
        integer(
            "max_depth",
            i64::from(d.max_depth()),
            0,
            i64::from(MAX_DEPTH_LIMIT),
            "Deepest 2^k subdivision of an undecided k-D leaf",
        ),
        integer(
            "max_split_dims",
            d.max_split_dims().get() as i64,
            1,
            MAX_SPLIT_DIMS_LIMIT as i64,
            "A 2^k split divides at most this many of the widest dimensions",
        ),
        ParamSpec {
            name: "variant",
            description: "Learning rules: improved (default: outcome-aware forgetting, a change alarm, \
                          answers from the nearest stored trials) or paper (the 1993 algorithm)",
            constraints: "paper or improved",
            read_only: false,
            range: Range::None,
            default: ParameterValue::String(NODE_VARIANT.name().into()),
        },
        double(
            "tau_contradicted",
            d.tau_contradicted(),
            0.0,
            1.0,
            "Improved variant: forgetting rate of a neighbour whose outcome the new one contradicts",
            "(0, 1]",
        ),
        integer(
            "answer_neighbours",
            d.answer_neighbours() as i64,
            1,
            ANSWER_NEIGHBOURS_LIMIT as i64,
            "Improved variant: stored trials nearest the query behind each answer",
        ),
        ParamSpec {
            name: "answer_min_new",
            description: "Improved variant: after a detected change, an answer counts only the trials since \
                          the change when at least this many of the answer_neighbours nearest are new",
            constraints: "[1, answer_neighbours]",
            read_only: false,
            range: Range::Integer {
                from: 1,
                to: ANSWER_NEIGHBOURS_LIMIT as i64,
            },
            default: ParameterValue::Integer(d.answer_min_new() as i64),
        },
    ]
    .into_iter()
    .chain(ImprovedRules::SPECS.iter().map(rule_spec))
    .chain(wiring())
    .collect()
}

/// A rule constant of the improved variant ([`ImprovedRules`]) as a ROS parameter.
fn rule_spec(rule: &'static RuleSpec) -> ParamSpec {
    ParamSpec {
        name: rule.name,
        description: rule.description,
        constraints: rule.range,
        read_only: false,
        range: if rule.count {
            Range::Integer {
                from: rule.low as i64,
                to: rule.high as i64,
            }
        } else {
            Range::Double {
                from: rule.low,
                to: rule.high,
            }
        },
        default: if rule.count {
            ParameterValue::Integer(rule.default as i64)
        } else {
            ParameterValue::Double(rule.default)
        },
    }
}

/// The node's wiring: topics, state, images; none of them changes learning.
fn wiring() -> Vec<ParamSpec> {
    vec![
        double(
            "departure_z",
            crate::core::fleet::FleetParams::default().z_raise,
            2.0,
            100.0,
            "Fleet sensitivity: a source departs from the fleet on a map when its misses over its last \
             outcomes exceed the other sources' miss rate by more than this many standard deviations \
             (larger: fewer false alarms, later detection)",
            "> 2 (a departure clears below 2)",
        ),
        read_only(
            "outcome_topics",
            ParameterValue::StringArray(vec!["grasp_outcomes".into()]),
            "Grasp-outcome topics to learn from (darling_grasp_msgs/msg/GraspOutcome), e.g. one per robot; \
             relative names resolve in the node's namespace",
        ),
        read_only(
            "feasibility_service",
            ParameterValue::String("grasp_feasibility".into()),
            "Name of the feasibility service (darling_grasp_msgs/srv/GraspFeasibility), relative to the node's namespace \
             unless it starts with /",
        ),
        read_only(
            "map_topic_prefix",
            ParameterValue::String("selection_maps".into()),
            "Selection-map images are published on <prefix>/<orientation>/<approach> (sensor_msgs/msg/Image)",
        ),
        read_only(
            "state_dir",
            ParameterValue::String(String::new()),
            "Directory of the durable state (journal and snapshots); empty: \
             $XDG_DATA_HOME/darling_grasp/<node> (~/.local/share/darling_grasp/<node> without XDG_DATA_HOME)",
        ),
        read_only(
            "persist",
            ParameterValue::Boolean(true),
            "Commit every accepted outcome to state_dir before learning it and restore on start; \
             false: learn in memory only",
        ),
        ParamSpec {
            name: "snapshot_every",
            description: "Journal entries between snapshots of the learned state (restarts replay at most this many)",
            constraints: "set at start-up only",
            read_only: true,
            range: Range::Integer {
                from: 1,
                to: COUNT_LIMIT as i64,
            },
            default: ParameterValue::Integer(50_000),
        },
        ParamSpec {
            name: "commit_interval",
            description: "Least time in seconds from the start of one journal commit to the start of the \
                          next: outcomes arriving meanwhile share one fsync; 0: commit as fast as the disk syncs",
            constraints: "set at start-up only",
            read_only: true,
            range: Range::Double { from: 0.0, to: 1.0 },
            default: ParameterValue::Double(DEFAULT_COMMIT_INTERVAL_S),
        },
        ParamSpec {
            name: "max_unlearned",
            description: "Most outcomes taken and not learned yet (waiting for their commit or to be \
                          learned); while this many wait the node takes no more, so the outcome reader \
                          fills and the publishers are pushed back",
            constraints: "set at start-up only",
            read_only: true,
            range: Range::Integer {
                from: 1,
                to: 1_000_000,
            },
            default: ParameterValue::Integer(MAX_UNLEARNED as i64),
        },
        ParamSpec {
            name: "max_sources",
            description: "Sources (the GraspOutcome source names) whose trial ids are kept for duplicate \
                          detection; an outcome from a new source is refused once this many are known",
            constraints: "set at start-up only",
            read_only: true,
            range: Range::Integer {
                from: 1,
                to: 1_000_000,
            },
            default: ParameterValue::Integer(DEFAULT_MAX_SOURCES.get() as i64),
        },
        ParamSpec {
            name: "map_image_size_m",
            description: "Extent of the selection-map images along each attribute axis, in meters",
            constraints: "set at start-up only",
            read_only: true,
            range: Range::Double {
                from: 0.001,
                to: 10.0,
            },
            default: ParameterValue::Double(0.08),
        },
        ParamSpec {
            name: "map_image_pixels",
            description: "Width and height of the selection-map images, in pixels",
            constraints: "set at start-up only",
            read_only: true,
            range: Range::Integer { from: 8, to: 1024 },
            default: ParameterValue::Integer(160),
        },
    ]
}

/// Default `commit_interval`: 50 ms, twenty fsyncs a second at most. A
/// grasp trial takes seconds, so an outcome learned 50 ms later changes
/// nothing for the robot; in the soak test 10 ms still left the service's
/// p99 above 1.2× idle in two of five runs, 50 ms in none of three.
pub const DEFAULT_COMMIT_INTERVAL_S: f64 = 0.05;

/// `commit_interval` as the writer takes it. The store checked its range
/// (0 to 1 s) when it was set, so the conversion cannot fail.
pub fn commit_interval(store: &ParamStore) -> std::time::Duration {
    let s = store.f64("commit_interval").unwrap_or(DEFAULT_COMMIT_INTERVAL_S);
    std::time::Duration::try_from_secs_f64(s).unwrap_or(std::time::Duration::ZERO)
}

/// `max_sources` as the state takes it. The store checked its range when
/// it was set; this only changes its type.
pub fn max_sources(store: &ParamStore) -> Result<std::num::NonZeroUsize, String> {
    store
        .i64("max_sources")
        .and_then(|v| usize::try_from(v).ok())
        .and_then(std::num::NonZeroUsize::new)
        .ok_or_else(|| {
            format!(
                "max_sources must be at least 1, got {:?}",
                store.get("max_sources")
            )
        })
}

/// The fleet's departure test from the store's `departure_z`, with
/// `changes` applied on top.
pub fn fleet_params(
    store: &ParamStore,
    changes: &[(String, ParameterValue)],
) -> Result<crate::core::fleet::FleetValidParams, String> {
    let z = changes
        .iter()
        .rev()
        .find(|(n, _)| n == "departure_z")
        .and_then(|(_, v)| match v {
            ParameterValue::Double(d) => Some(*d),
            ParameterValue::Integer(i) => Some(*i as f64),
            _ => None,
        })
        .or_else(|| store.f64("departure_z"))
        .unwrap_or(f64::NAN);
    super::state::fleet::node_fleet_params(z).map_err(|e| format!("departure_z = {z}: {e}"))
}

/// Builds learning parameters from the store, with `changes` applied on top,
/// and checks them together.
pub fn learner_params(
    store: &ParamStore,
    changes: &[(String, ParameterValue)],
) -> Result<LearnerValidParams, String> {
    let get_f = |name: &str| -> f64 {
        changes
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .and_then(|(_, v)| match v {
                ParameterValue::Double(d) => Some(*d),
                ParameterValue::Integer(i) => Some(*i as f64),
                _ => None,
            })
            .or_else(|| store.f64(name))
            .unwrap_or(f64::NAN)
    };
    let get_i = |name: &str| -> i64 {
        changes
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .and_then(|(_, v)| match v {
                ParameterValue::Integer(i) => Some(*i),
                _ => None,
            })
            .or_else(|| store.i64(name))
            .unwrap_or(0)
    };
    let count = |name: &str| usize::try_from(get_i(name)).unwrap_or(0);
    let variant = changes
        .iter()
        .rev()
        .find(|(n, _)| n == "variant")
        .map(|(_, v)| match v {
            ParameterValue::String(s) => s.as_str(),
            _ => "",
        })
        .or_else(|| store.string("variant"))
        .unwrap_or("")
        .parse::<Variant>()
        .map_err(|e| e.to_string())?;
    let mut rules = ImprovedRules::default();
    for rule in ImprovedRules::SPECS {
        let value = if rule.count {
            get_i(rule.name) as f64
        } else {
            get_f(rule.name)
        };
        rules.set(rule.name, value).map_err(|e| e.to_string())?;
    }
    LearnerParams::default()
        .alpha(get_f("alpha"))
        .p_min(get_f("p_min"))
        .p_max(get_f("p_max"))
        .tau(get_f("tau"))
        .beta(get_f("beta"))
        .theta(get_f("theta"))
        .rebuild_every(count("rebuild_every"))
        .bin_size(count("bin_size"))
        .max_depth(u32::try_from(get_i("max_depth")).unwrap_or(u32::MAX))
        .max_split_dims(count("max_split_dims"))
        .variant(variant)
        .tau_contradicted(get_f("tau_contradicted"))
        .answer_neighbours(count("answer_neighbours"))
        .answer_min_new(count("answer_min_new"))
        .rules(rules)
        .check()
        .map_err(|e| {
            // The core's reason, then how each changed parameter is declared,
            // so the refusal and `ros2 param describe` say the same.
            let declared: Vec<String> = changes
                .iter()
                .map(|(n, v)| format!("'{n}' = {}: {}", display_value(v), store.declared_range(n)))
                .collect();
            format!("{e} ({})", declared.join("; "))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(name: &str, value: ParameterValue) -> Result<LearnerValidParams, String> {
        learner_params(&ParamStore::new(specs()), &[(name.to_string(), value)])
    }

    #[test]
    fn variant_defaults_to_improved_and_is_validated_with_the_others() {
        let store = ParamStore::new(specs());
        assert_eq!(learner_params(&store, &[]).unwrap().variant(), Variant::Improved);
        let paper = with("variant", ParameterValue::String("paper".into())).unwrap();
        assert_eq!(paper.variant(), Variant::Paper);
        assert_eq!(
            with("variant", ParameterValue::String("fast".into())).unwrap_err(),
            "variant must be one of paper, improved, got \"fast\""
        );
        assert_eq!(
            with("tau_contradicted", ParameterValue::Double(0.0)).unwrap_err(),
            "tau_contradicted must be in (0, 1], got 0 ('tau_contradicted' = 0.0: its declared range \
             [0.0, 1.0] (constraints: (0, 1]))"
        );
        // Out of the declared range: the store refuses it, quoting that range.
        let store = ParamStore::new(specs());
        assert_eq!(
            store
                .check("beta", &ParameterValue::Double(2.0), false)
                .unwrap_err(),
            "parameter 'beta' = 2.0 is outside its declared range [0.0, 1.0] (constraints: (0, 1])"
        );
        assert!(store.check("tau", &ParameterValue::Integer(1), false).is_err());
    }

    #[test]
    fn max_sources_defaults_to_the_state_limit_and_refuses_zero_at_start_up() {
        assert_eq!(
            max_sources(&ParamStore::new(specs())).unwrap(),
            DEFAULT_MAX_SOURCES
        );
        let set = |v: i64| {
            ParamStore::with_overrides(specs(), &[("max_sources".into(), ParameterValue::Integer(v))])
        };
        assert_eq!(max_sources(&set(3).unwrap()).unwrap().get(), 3);
        let err = set(0).expect_err("0 is out of range");
        assert!(err.contains("max_sources"), "{err}");
    }

    #[test]
    fn departure_z_sets_the_fleet_test_and_refuses_the_clear_threshold() {
        let store = ParamStore::new(specs());
        assert_eq!(
            fleet_params(&store, &[]).unwrap().z_raise(),
            crate::core::fleet::FleetParams::default().z_raise
        );
        let set = |v: f64| fleet_params(&store, &[("departure_z".into(), ParameterValue::Double(v))]);
        assert_eq!(set(8.5).unwrap().z_raise(), 8.5);
        // In the declared range, but not above the clear threshold.
        let err = set(2.0).unwrap_err();
        assert!(err.contains("departure_z = 2"), "{err}");
        assert!(
            store
                .check("departure_z", &ParameterValue::Double(1.0), false)
                .is_err()
        );
    }
}
