//! Declared ROS parameters with descriptions and ranges, as `ros2 param
//! describe` shows them.
//!
//! ros2-client's built-in parameter services describe every parameter as
//! "(description missing, not implemented)" with no range, so the nodes serve
//! the six `rcl_interfaces` services themselves (see
//! [`super::param_server`]) from this store. The store is pure: it checks
//! type, range and read-only rules; the node decides whether a value that
//! passes them is acceptable as a whole (for example `p_max <= p_min`).

use std::collections::BTreeMap;

use ros2_client::{
    ParameterValue,
    parameters::{ParameterType, raw},
};

/// The allowed numeric range of a parameter, inclusive at both ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// No numeric range.
    None,
    /// An integer in `[from, to]`.
    Integer {
        /// Smallest allowed value.
        from: i64,
        /// Largest allowed value.
        to: i64,
    },
    /// A double in `[from, to]`.
    Double {
        /// Smallest allowed value.
        from: f64,
        /// Largest allowed value.
        to: f64,
    },
}

/// One declared parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSpec {
    /// Parameter name.
    pub name: &'static str,
    /// What it does, with its unit.
    pub description: &'static str,
    /// Rules that the range cannot express (open bounds, relations to others).
    pub constraints: &'static str,
    /// Whether it can only be given at start-up.
    pub read_only: bool,
    /// Numeric range, if any.
    pub range: Range,
    /// Default value; fixes the type.
    pub default: ParameterValue,
}

/// Current parameter values and their declarations.
#[derive(Debug, Clone)]
pub struct ParamStore {
    specs: Vec<ParamSpec>,
    values: BTreeMap<String, ParameterValue>,
}

impl ParamStore {
    /// A store holding every spec at its default, plus the standard
    /// `use_sim_time` (a start-up parameter here: the node subscribes to
    /// `/clock` only when it starts with it true).
    pub fn new(mut specs: Vec<ParamSpec>) -> Self {
        specs.push(ParamSpec {
            name: "use_sim_time",
            description: "Stamp messages with the time on /clock (rosgraph_msgs/msg/Clock) instead of \
                          the wall clock; the time is 0 until the first /clock message",
            constraints: "set at start-up only",
            read_only: true,
            range: Range::None,
            default: ParameterValue::Boolean(false),
        });
        let values = specs
            .iter()
            .map(|s| (s.name.to_owned(), s.default.clone()))
            .collect();
        Self { specs, values }
    }

    /// A store at the defaults with the command line's and parameter files'
    /// overrides applied, each checked as a start-up value.
    ///
    /// As rclcpp: overrides for parameters this node does not declare (for
    /// example from a `/**` section meant for another node) are ignored with a
    /// warning.
    pub fn with_overrides(
        specs: Vec<ParamSpec>,
        overrides: &[(String, ParameterValue)],
    ) -> Result<Self, String> {
        let mut store = Self::new(specs);
        for (name, value) in overrides {
            if store.spec(name).is_none() {
                log::warn!("ignoring parameter '{name}': not declared by this node");
                continue;
            }
            let checked = store
                .check(name, value, true)
                .map_err(|e| format!("start-up parameter: {e}"))?;
            store.store(name, checked);
        }
        Ok(store)
    }

    /// The declaration of `name`.
    pub fn spec(&self, name: &str) -> Option<&ParamSpec> {
        self.specs.iter().find(|s| s.name == name)
    }

    /// The current value of `name`.
    pub fn get(&self, name: &str) -> Option<&ParameterValue> {
        self.values.get(name)
    }

    /// The current value as a double (integers widen).
    pub fn f64(&self, name: &str) -> Option<f64> {
        match self.values.get(name)? {
            ParameterValue::Double(d) => Some(*d),
            ParameterValue::Integer(i) => Some(*i as f64),
            _ => None,
        }
    }

    /// The current value as a bool.
    pub fn bool(&self, name: &str) -> Option<bool> {
        match self.values.get(name)? {
            ParameterValue::Boolean(b) => Some(*b),
            _ => None,
        }
    }

    /// The current value as an integer.
    pub fn i64(&self, name: &str) -> Option<i64> {
        match self.values.get(name)? {
            ParameterValue::Integer(i) => Some(*i),
            _ => None,
        }
    }

    /// The current value as a string.
    pub fn string(&self, name: &str) -> Option<&str> {
        match self.values.get(name)? {
            ParameterValue::String(s) => Some(s),
            _ => None,
        }
    }

    /// The current value as a string array.
    pub fn strings(&self, name: &str) -> Option<&[String]> {
        match self.values.get(name)? {
            ParameterValue::StringArray(s) => Some(s),
            _ => None,
        }
    }

    /// All names, sorted.
    pub fn names(&self) -> Vec<String> {
        self.values.keys().cloned().collect()
    }

    /// Checks one value against its declaration. `startup` allows read-only
    /// parameters (command line and parameter files).
    pub fn check(&self, name: &str, value: &ParameterValue, startup: bool) -> Result<ParameterValue, String> {
        let spec = self
            .spec(name)
            .ok_or_else(|| format!("parameter '{name}' is not declared by this node"))?;
        if spec.read_only && !startup {
            return Err(format!(
                "parameter '{name}' is read-only; set it at start-up with -p or --params-file"
            ));
        }
        // As rclcpp: a parameter keeps its declared type; an integer for a
        // double is refused (write 1.0, not 1).
        if value.to_parameter_type() != spec.default.to_parameter_type() {
            return Err(format!(
                "parameter '{name}' is {}; {} ({}) is refused",
                type_name(spec.default.to_parameter_type()),
                type_name(value.to_parameter_type()),
                display_value(value)
            ));
        }
        let out_of_range = match (spec.range, value) {
            (Range::Integer { from, to }, ParameterValue::Integer(i)) => *i < from || *i > to,
            (Range::Double { from, to }, ParameterValue::Double(d)) => !(*d >= from && *d <= to),
            _ => false,
        };
        if out_of_range {
            return Err(format!(
                "parameter '{name}' = {} is outside {}",
                display_value(value),
                self.declared_range(name)
            ));
        }
        Ok(value.clone())
    }

    /// How `name`'s declaration bounds it, as `ros2 param describe` shows
    /// it: the declared range and the constraints the range cannot express,
    /// e.g. "its declared range [0, 1] (constraints: (0, 1])". Empty for an
    /// undeclared name.
    pub fn declared_range(&self, name: &str) -> String {
        let Some(spec) = self.spec(name) else {
            return String::new();
        };
        let range = match spec.range {
            Range::None => String::new(),
            Range::Integer { from, to } => format!("its declared range [{from}, {to}]"),
            Range::Double { from, to } => format!(
                "its declared range [{}, {}]",
                display_value(&ParameterValue::Double(from)),
                display_value(&ParameterValue::Double(to))
            ),
        };
        match (range.is_empty(), spec.constraints.is_empty()) {
            (false, false) => format!("{range} (constraints: {})", spec.constraints),
            (false, true) => range,
            (true, false) => format!("its constraints: {}", spec.constraints),
            (true, true) => String::new(),
        }
    }

    /// Stores an already checked value.
    pub fn store(&mut self, name: &str, value: ParameterValue) {
        self.values.insert(name.to_owned(), value);
    }

    /// `rcl_interfaces/ParameterDescriptor` for `name` (an empty, NOT_SET one
    /// for unknown names, as rclcpp answers).
    pub fn describe(&self, name: &str) -> raw::ParameterDescriptor {
        let Some(spec) = self.spec(name) else {
            return raw::ParameterDescriptor {
                name: name.to_owned(),
                r#type: raw::ParameterType::NOT_SET,
                description: String::new(),
                additional_constraints: String::new(),
                read_only: false,
                dynamic_typing: false,
                floating_point_range: vec![],
                integer_range: vec![],
            };
        };
        let (floating_point_range, integer_range) = match spec.range {
            Range::None => (vec![], vec![]),
            Range::Integer { from, to } => (
                vec![],
                vec![raw::IntegerRange {
                    from_value: from,
                    to_value: to,
                    step: 0,
                }],
            ),
            Range::Double { from, to } => (
                vec![raw::FloatingPointRange {
                    from_value: from,
                    to_value: to,
                    step: 0.0,
                }],
                vec![],
            ),
        };
        raw::ParameterDescriptor {
            name: name.to_owned(),
            r#type: spec.default.to_parameter_type() as u8,
            description: spec.description.to_owned(),
            additional_constraints: spec.constraints.to_owned(),
            read_only: spec.read_only,
            dynamic_typing: false,
            floating_point_range,
            integer_range,
        }
    }

    /// Answers `ListParameters` like rclcpp: with no prefixes, names with fewer
    /// than `depth` dots (0 = any); otherwise names equal to or under a prefix.
    pub fn list(&self, prefixes: &[String], depth: u64) -> (Vec<String>, Vec<String>) {
        let within = |rest: &str| depth == 0 || (rest.matches('.').count() as u64) < depth;
        let mut names = Vec::new();
        let mut found_prefixes: Vec<String> = Vec::new();
        for name in self.values.keys() {
            let listed = if prefixes.is_empty() {
                within(name)
            } else {
                prefixes.iter().any(|p| {
                    name == p
                        || name
                            .strip_prefix(p.as_str())
                            .and_then(|r| r.strip_prefix('.'))
                            .is_some_and(within)
                })
            };
            if listed {
                names.push(name.clone());
                if let Some((ns, _)) = name.rsplit_once('.')
                    && !found_prefixes.iter().any(|p| p == ns)
                {
                    found_prefixes.push(ns.to_owned());
                }
            }
        }
        (names, found_prefixes)
    }
}

/// A parameter value as a user writes it (`0.02`, `500.0`, `paper`,
/// `[z_up/z, x_up/x]`), for log lines and messages.
pub fn display_value(v: &ParameterValue) -> String {
    fn double(d: f64) -> String {
        if d.is_finite() && d.fract() == 0.0 && d.abs() < 1e15 {
            format!("{d:.1}")
        } else {
            format!("{d}")
        }
    }
    fn list<T>(items: &[T], f: impl Fn(&T) -> String) -> String {
        format!("[{}]", items.iter().map(f).collect::<Vec<_>>().join(", "))
    }
    match v {
        ParameterValue::NotSet => "not set".to_owned(),
        ParameterValue::Boolean(b) => b.to_string(),
        ParameterValue::Integer(i) => i.to_string(),
        ParameterValue::Double(d) => double(*d),
        ParameterValue::String(s) => s.clone(),
        ParameterValue::ByteArray(b) => list(b, |x| x.to_string()),
        ParameterValue::BooleanArray(b) => list(b, |x| x.to_string()),
        ParameterValue::IntegerArray(a) => list(a, |x| x.to_string()),
        ParameterValue::DoubleArray(a) => list(a, |x| double(*x)),
        ParameterValue::StringArray(a) => list(a, Clone::clone),
    }
}

fn type_name(t: ParameterType) -> &'static str {
    match t {
        ParameterType::NotSet => "not set",
        ParameterType::Bool => "a bool",
        ParameterType::Integer => "an integer",
        ParameterType::Double => "a double",
        ParameterType::String => "a string",
        ParameterType::ByteArray => "a byte array",
        ParameterType::BoolArray => "a bool array",
        ParameterType::IntegerArray => "an integer array",
        ParameterType::DoubleArray => "a double array",
        ParameterType::StringArray => "a string array",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn store() -> ParamStore {
        ParamStore::new(vec![
            ParamSpec {
                name: "alpha",
                description: "significance",
                constraints: "",
                read_only: false,
                range: Range::Double { from: 0.0, to: 1.0 },
                default: ParameterValue::Double(0.5),
            },
            ParamSpec {
                name: "topics",
                description: "inputs",
                constraints: "",
                read_only: true,
                range: Range::None,
                default: ParameterValue::StringArray(vec!["/a".into()]),
            },
        ])
    }

    #[test]
    fn checks_type_range_and_read_only() {
        let s = store();
        let integer = s.check("alpha", &ParameterValue::Integer(1), false).unwrap_err();
        assert!(
            integer.contains("is a double; an integer (1) is refused"),
            "{integer}"
        );
        assert_eq!(
            s.check("alpha", &ParameterValue::Double(1.5), false).unwrap_err(),
            "parameter 'alpha' = 1.5 is outside its declared range [0.0, 1.0]"
        );
        assert!(
            s.check("alpha", &ParameterValue::Double(f64::NAN), false)
                .is_err()
        );
        assert!(
            s.check("alpha", &ParameterValue::String("x".into()), false)
                .unwrap_err()
                .contains("a double")
        );
        let v = ParameterValue::StringArray(vec!["/b".into()]);
        assert!(s.check("topics", &v, false).unwrap_err().contains("read-only"));
        assert!(s.check("topics", &v, true).is_ok());
        assert!(s.check("nope", &v, true).unwrap_err().contains("not declared"));
    }

    #[test]
    fn values_read_as_written() {
        assert_eq!(display_value(&ParameterValue::Double(0.02)), "0.02");
        assert_eq!(display_value(&ParameterValue::Double(500.0)), "500.0");
        assert_eq!(display_value(&ParameterValue::String("paper".into())), "paper");
        let combos = ParameterValue::StringArray(vec!["z_up/z".into(), "x_up/x".into()]);
        assert_eq!(display_value(&combos), "[z_up/z, x_up/x]");
    }

    #[test]
    fn describe_and_list() {
        let s = store();
        let d = s.describe("alpha");
        assert_eq!(d.description, "significance");
        assert_eq!(d.floating_point_range.len(), 1);
        assert_eq!(s.describe("nope").r#type, raw::ParameterType::NOT_SET);
        let (names, _) = s.list(&[], 0);
        assert_eq!(names, ["alpha", "topics", "use_sim_time"]);
    }
}
