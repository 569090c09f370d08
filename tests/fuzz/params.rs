//! Target `params`: parameter sets (`ros2 param set`, `SetParameters`
//! requests as raw CDR bytes) and start-up overrides, through
//! [`ParamStore::check`] / [`ParamStore::with_overrides`] and the
//! feasibility node's joint check [`params::learner_params`], for both nodes.
//!
//! A set is applied the way the nodes apply one: every change checked, then
//! the learning parameters checked together, and only then stored. Each
//! verdict is compared with the declared type and range; a refusal names
//! the parameter and leaves every stored value as it was.

use darling_grasp::ros::feasibility::params;
use darling_grasp::ros::gripper_sim::params as sim_params;
use darling_grasp::ros::param_store::{ParamSpec, ParamStore, Range};
use proptest::prelude::*;
use ros2_client::ParameterValue;
use ros2_client::dds::rustdds::no_key::SerializerAdapter;
use ros2_client::dds::rustdds::serialization::{
    CDRSerializerAdapter, RepresentationIdentifier, deserialize_from_cdr_with_rep_id,
};
use ros2_client::rcl_interfaces::SetParametersRequest;

use crate::generators::{apply_byte_edits, byte_edits, hostile_f64, hostile_name, random_bytes};
use crate::{check, check_reason, cut, fuzz};

/// Every name either node declares, plus the standard one.
const NAMES: &[&str] = &[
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
    "change_z",
    "change_size",
    "alarm_z",
    "alarm_window",
    "episode_gap",
    "reached_window",
    "answer_split",
    "answer_reach",
    "departure_z",
    "outcome_topics",
    "feasibility_service",
    "map_topic_prefix",
    "map_image_size_m",
    "map_image_pixels",
    "max_sources",
    "max_unlearned",
    "rate_hz",
    "p_flip",
    "jam_after_trials",
    "eval_every",
    "eval_objects",
    "max_trials",
    "seed",
    "source",
    "combinations",
    "urdf_path",
    "outcome_topic",
    "error_topic",
    "plot_dir",
    "startup_timeout_s",
    "use_sim_time",
];

fn hostile_i64() -> impl Strategy<Value = i64> {
    prop_oneof![
        3 => -4i64..2048,
        1 => prop::sample::select(vec![i64::MIN, i64::MAX, -1, 0, 1, 1 << 30, (1 << 30) + 1, 1 << 53, u32::MAX as i64]),
        1 => any::<i64>(),
    ]
}

fn value() -> impl Strategy<Value = ParameterValue> {
    use ParameterValue as V;
    let doubles = prop_oneof![3 => 0.0f64..1.0, 2 => hostile_f64()];
    prop_oneof![
        1 => Just(V::NotSet),
        1 => any::<bool>().prop_map(V::Boolean),
        4 => hostile_i64().prop_map(V::Integer),
        4 => doubles.prop_map(V::Double),
        2 => hostile_name(NAMES).prop_map(V::String),
        1 => random_bytes().prop_map(V::ByteArray),
        1 => prop::collection::vec(any::<bool>(), 0..8).prop_map(V::BooleanArray),
        1 => prop::collection::vec(hostile_i64(), 0..8).prop_map(V::IntegerArray),
        1 => prop::collection::vec(hostile_f64(), 0..8).prop_map(V::DoubleArray),
        2 => prop::collection::vec(hostile_name(&["z_up/z", "x_up/y", "/grasp_outcomes", "/a"]), 0..6)
            .prop_map(V::StringArray),
    ]
}

fn changes() -> impl Strategy<Value = Vec<(String, ParameterValue)>> {
    prop::collection::vec((hostile_name(NAMES), value()), 0..6)
}

/// A set as it arrives: decoded changes, or `SetParameters` bytes.
#[derive(Debug, Clone)]
enum Set {
    Changes(Vec<(String, ParameterValue)>),
    Bytes(Vec<u8>),
}

fn encode(changes: &[(String, ParameterValue)]) -> Vec<u8> {
    let request = SetParametersRequest {
        parameter: changes
            .iter()
            .map(|(name, value)| {
                ros2_client::Parameter {
                    name: name.clone(),
                    value: value.clone(),
                }
                .into()
            })
            .collect(),
    };
    CDRSerializerAdapter::<SetParametersRequest>::to_bytes(&request)
        .expect("a request encodes")
        .to_vec()
}

fn set() -> impl Strategy<Value = Set> {
    prop_oneof![
        6 => changes().prop_map(Set::Changes),
        2 => (changes(), byte_edits()).prop_map(|(c, e)| Set::Bytes(apply_byte_edits(encode(&c), &e))),
        1 => random_bytes().prop_map(Set::Bytes),
    ]
}

/// Whether `value` may be stored under `spec` (the declared rules).
fn allowed(spec: &ParamSpec, value: &ParameterValue, startup: bool) -> bool {
    if spec.read_only && !startup {
        return false;
    }
    // As rclcpp: the declared type only (an integer for a double is refused).
    let value = value.clone();
    if std::mem::discriminant(&value) != std::mem::discriminant(&spec.default) {
        return false;
    }
    match (spec.range, value) {
        (Range::Integer { from, to }, ParameterValue::Integer(i)) => from <= i && i <= to,
        (Range::Double { from, to }, ParameterValue::Double(d)) => from <= d && d <= to,
        _ => true,
    }
}

fn values(store: &ParamStore) -> Vec<(String, String)> {
    store
        .names()
        .into_iter()
        .map(|n| {
            let v = format!("{:?}", store.get(&n));
            (n, v)
        })
        .collect()
}

/// Applies one set as the nodes do; checks every verdict.
fn apply(
    store: &mut ParamStore,
    learning: bool,
    changes: &[(String, ParameterValue)],
) -> Result<(), TestCaseError> {
    let before = values(store);
    let mut checked = Vec::new();
    let mut refused = false;
    for (name, value) in changes {
        let verdict = store.check(name, value, false);
        let want = store.spec(name).is_some_and(|s| allowed(s, value, false));
        check(verdict.is_ok() == want, || {
            format!(
                "check({:?}, {value:?}) = {verdict:?}, expected allowed = {want}",
                cut(name)
            )
        })?;
        match verdict {
            Ok(v) => checked.push((name.clone(), v)),
            Err(reason) => {
                check_reason(&reason, &[&format!("'{name}'")])?;
                refused = true;
                break;
            }
        }
    }
    let mut joint = None;
    if !refused && learning {
        match params::learner_params(store, &checked) {
            Ok(p) => joint = Some(p),
            Err(reason) => {
                check_reason(&reason, &params::learning_names())?;
                refused = true;
            }
        }
    }
    if refused {
        return check(values(store) == before, || {
            "a refused set changed stored values".into()
        });
    }
    for (name, value) in checked {
        store.store(&name, value);
    }
    if let Some(p) = joint {
        // What the learner was given is what the store now holds.
        let stored = params::learner_params(store, &[]).map_err(TestCaseError::fail)?;
        check(format!("{p:?}") == format!("{stored:?}"), || {
            "learner and store disagree".into()
        })?;
    }
    Ok(())
}

/// Every stored value obeys its declaration.
fn sound(store: &ParamStore) -> Result<(), TestCaseError> {
    for name in store.names() {
        let spec = store.spec(&name).expect("stored names are declared");
        let value = store.get(&name).expect("listed");
        check(allowed(spec, value, true), || {
            format!("{name} = {value:?} breaks its declaration")
        })?;
    }
    Ok(())
}

#[test]
fn params() {
    let strategy = (
        any::<bool>(),
        changes(),
        prop::collection::vec(set(), 1..6),
        prop::collection::vec(hostile_name(NAMES), 0..3),
        any::<u64>(),
    );
    fuzz(
        "params",
        strategy,
        |(feasibility, overrides, sets, prefixes, depth)| {
            let specs = if feasibility {
                params::specs()
            } else {
                sim_params::specs()
            };
            let mut store = match ParamStore::with_overrides(specs, &overrides) {
                Ok(store) => store,
                Err(reason) => {
                    let named: Vec<String> = overrides.iter().map(|(n, _)| format!("'{n}'")).collect();
                    let named: Vec<&str> = named.iter().map(String::as_str).collect();
                    check_reason(&reason, &named)?;
                    return check(reason.starts_with("start-up parameter"), || cut(&reason));
                }
            };
            sound(&store)?;
            if feasibility && let Err(reason) = params::learner_params(&store, &[]) {
                // The node refuses to start on these; nothing to set.
                return check_reason(&reason, &params::learning_names());
            }
            for set in sets {
                let changes: Vec<(String, ParameterValue)> = match set {
                    Set::Changes(c) => c,
                    Set::Bytes(bytes) => {
                        match deserialize_from_cdr_with_rep_id::<SetParametersRequest>(
                            &bytes,
                            RepresentationIdentifier::CDR_LE,
                        ) {
                            Ok((req, _)) => req
                                .parameter
                                .into_iter()
                                .map(|p| {
                                    let p: ros2_client::Parameter = p.into();
                                    (p.name, p.value)
                                })
                                .collect(),
                            Err(_) => continue,
                        }
                    }
                };
                apply(&mut store, feasibility, &changes)?;
                sound(&store)?;
                if feasibility {
                    check(params::learner_params(&store, &[]).is_ok(), || {
                        "stored learning parameters fail their joint check".into()
                    })?;
                }
            }
            // Read-only services on any names never fail.
            for name in &prefixes {
                let _ = store.describe(name);
            }
            let _ = store.list(&prefixes, depth % 4);
            Ok(())
        },
    );
}
