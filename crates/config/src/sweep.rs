//! Parameter sweeps: the cross product of axes over a base configuration, one closed-loop run
//! per point, one row per run.
//!
//! A sweep file (TOML, unknown keys refused):
//!
//! ```toml
//! base = "../paper.toml"        # optional, relative to this file; default: the paper's config
//! [[axis]]
//! param = "mpc.horizon"         # any dotted config field that `flowguide simulate` reads
//! linear = { start = 0.5, stop = 10.0, step = 0.5 }   # start + k step, k = 0.. while <= stop
//! [[axis]]
//! param = "mpc.r_over_q"
//! log10 = { start = -2.0, step = 0.04, count = 100 }  # 10^(start + k step), k = 0..count-1
//! [[axis]]
//! param = "flow.omega"
//! values = [0.6283185307179586]  # or an explicit list (numbers, strings, arrays)
//! [[axis]]
//! param = "case"                # cases: several fields set together, the row keyed by name
//! cases = [
//!   { name = "lag 0.5", set = { "plant_flow.time_shift" = 0.5 } },
//!   { name = "omega +10%", set = { "plant_flow.omega" = 0.6911503837897545 } },
//! ]
//! ```
//!
//! Points are numbered in row-major order of the axes (the last axis varies fastest); the
//! index is the row's key for resuming, sharding and merging. A point's config is the base
//! with each axis' value written into its field (an integer field takes an integral number),
//! then validated; a point that fails validation or whose run panics becomes a row with its
//! error. A row of a run holds every swept value, the run's [`Summary`] and its
//! [`RunFeatures`].

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use flowguide_core::analysis::features;
use flowguide_core::analysis::row::{ParamValue, Row};
use std::sync::Arc;

use flowguide_core::mpc::{Clock, TerminalKind, ValueKey, ValueTable};

use crate::{invalid, Config, InvalidField};

/// `start + k step` for `k = 0, 1, ...` while `<= stop` (with a 1e-9 relative slack).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Linear {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

/// `10^(start + k step)` for `k = 0..count`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Log10 {
    pub start: f64,
    pub step: f64,
    pub count: usize,
}

/// One case of a `cases` axis: its name (the row's value) and the fields it sets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: String,
    /// Dotted config fields and their values.
    pub set: toml::Table,
}

impl Case {
    /// The case as an axis value: a table `{ name, set }` (no config field takes a table, so
    /// a table value is always a case).
    fn value(&self) -> toml::Value {
        let mut t = toml::Table::new();
        t.insert("name".into(), toml::Value::String(self.name.clone()));
        t.insert("set".into(), toml::Value::Table(self.set.clone()));
        toml::Value::Table(t)
    }

    /// A case back from its axis value, if the value is one.
    fn of(v: &toml::Value) -> Option<(&str, &toml::Table)> {
        let t = v.as_table()?;
        Some((t.get("name")?.as_str()?, t.get("set")?.as_table()?))
    }
}

/// One swept parameter: exactly one of `values`, `linear`, `log10`, `cases`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// Dotted config field, e.g. `mpc.horizon`, `flow.omega`, `scenario.goal`; for `cases`,
    /// the name of the rows' column that holds the case's name.
    pub param: String,
    #[serde(default)]
    pub values: Option<Vec<toml::Value>>,
    #[serde(default)]
    pub linear: Option<Linear>,
    #[serde(default)]
    pub log10: Option<Log10>,
    #[serde(default)]
    pub cases: Option<Vec<Case>>,
}

/// Most points a sweep may have.
pub const MAX_POINTS: usize = 10_000_000;

impl Axis {
    /// The axis' values, or the reason it has none.
    pub fn values(&self, k: usize) -> Result<Vec<toml::Value>, InvalidField> {
        let field = |f: &str| format!("axis[{k}].{f}");
        let given = [
            self.values.is_some(),
            self.linear.is_some(),
            self.log10.is_some(),
            self.cases.is_some(),
        ];
        if given.iter().filter(|&&g| g).count() != 1 {
            return Err(invalid(
                &field("param"),
                format!(
                    "`{}` needs exactly one of `values`, `linear`, `log10`, `cases`",
                    self.param
                ),
            ));
        }
        let out: Vec<toml::Value> = if let Some(c) = &self.cases {
            c.iter().map(Case::value).collect()
        } else if let Some(v) = &self.values {
            if v.iter().any(toml::Value::is_table) {
                return Err(invalid(&field("values"), "a value cannot be a table"));
            }
            v.clone()
        } else if let Some(l) = &self.linear {
            for (f, v) in [("start", l.start), ("stop", l.stop), ("step", l.step)] {
                if !v.is_finite() {
                    return Err(invalid(&field(&format!("linear.{f}")), "must be finite"));
                }
            }
            if l.step <= 0.0 {
                return Err(invalid(&field("linear.step"), "must be > 0"));
            }
            let n = ((l.stop - l.start) / l.step * (1.0 + 1e-9) + 1e-9).floor();
            if n < 0.0 {
                return Err(invalid(&field("linear.stop"), "must be >= start"));
            }
            if n >= MAX_POINTS as f64 {
                return Err(invalid(&field("linear.step"), "too many values"));
            }
            (0..=n as usize)
                .map(|i| toml::Value::Float(l.start + i as f64 * l.step))
                .collect()
        } else {
            let l = self.log10.as_ref().expect("one of three is given");
            if !(l.start.is_finite() && l.step.is_finite()) {
                return Err(invalid(&field("log10"), "start and step must be finite"));
            }
            if l.count > MAX_POINTS {
                return Err(invalid(&field("log10.count"), "too many values"));
            }
            (0..l.count)
                .map(|i| toml::Value::Float(10f64.powf(l.start + i as f64 * l.step)))
                .collect()
        };
        if out.is_empty() {
            return Err(invalid(&field("param"), "the axis has no values"));
        }
        Ok(out)
    }
}

/// A sweep file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Base config, relative to the sweep file. Default: the paper's config.
    #[serde(default)]
    pub base: Option<String>,
    pub axis: Vec<Axis>,
}

/// One point of the cross product.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    pub index: usize,
    /// `(param, value)` in axis order.
    pub values: Vec<(String, toml::Value)>,
}

impl SweepPoint {
    /// The point's values as a row's `params`.
    pub fn params(&self) -> BTreeMap<String, ParamValue> {
        self.values
            .iter()
            .map(|(k, v)| match Case::of(v) {
                Some((name, _)) => (k.clone(), ParamValue::Text(name.to_string())),
                None => (k.clone(), param_value(v)),
            })
            .collect()
    }
}

/// A sweep ready to run: the base and every axis' values.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub base: Config,
    pub axes: Vec<(String, Vec<toml::Value>)>,
}

impl Sweep {
    /// Checks the axes against `base`: known, distinct fields, and every value accepted.
    pub fn new(base: Config, spec: &SweepSpec) -> Result<Self, InvalidField> {
        if spec.axis.is_empty() {
            return Err(invalid("axis", "a sweep needs at least one [[axis]]"));
        }
        let mut axes = Vec::new();
        for (k, a) in spec.axis.iter().enumerate() {
            if axes.iter().any(|(p, _): &(String, _)| p == &a.param) {
                return Err(invalid(
                    &format!("axis[{k}].param"),
                    format!("`{}` is swept twice", a.param),
                ));
            }
            let values = a.values(k)?;
            // The field must exist and take the first value; every case's fields must exist.
            if a.cases.is_some() {
                for (j, v) in values.iter().enumerate() {
                    set_point(&base, &a.param, v)
                        .map_err(|e| invalid(&format!("axis[{k}].cases[{j}]"), e))?;
                }
            } else {
                set_param(&base, &a.param, &values[0])
                    .map_err(|e| invalid(&format!("axis[{k}].param"), e))?;
            }
            axes.push((a.param.clone(), values));
        }
        axes.iter()
            .try_fold(1usize, |n, (_, v)| n.checked_mul(v.len()))
            .filter(|&n| n <= MAX_POINTS)
            .ok_or_else(|| invalid("axis", format!("more than {MAX_POINTS} points")))?;
        Ok(Self { base, axes })
    }

    /// Points in the cross product.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|(_, v)| v.len()).product()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The point with this index (row-major, last axis fastest).
    pub fn point(&self, index: usize) -> SweepPoint {
        let mut rest = index;
        let mut values = vec![(String::new(), toml::Value::Boolean(false)); self.axes.len()];
        for (k, (p, v)) in self.axes.iter().enumerate().rev() {
            values[k] = (p.clone(), v[rest % v.len()].clone());
            rest /= v.len();
        }
        SweepPoint { index, values }
    }

    /// The point's validated config.
    pub fn config(&self, p: &SweepPoint) -> Result<Config, String> {
        let mut cfg = self.base.clone();
        for (param, value) in &p.values {
            cfg = set_point(&cfg, param, value)?;
        }
        cfg.validate().map_err(|e| e.to_string())?;
        Ok(cfg)
    }

    /// Runs one point to its row.
    pub fn run_point(&self, p: &SweepPoint, clock: &dyn Clock) -> Row {
        self.run_point_with(p, clock, &[])
    }

    /// The key of the value table the point needs (`None`: `mpc.terminal.kind = "none"`).
    pub fn value_key(&self, p: &SweepPoint) -> Result<Option<ValueKey>, String> {
        let cfg = self.config(p)?;
        if cfg.mpc.terminal.kind == TerminalKind::None {
            return Ok(None);
        }
        let flow = cfg.load_flow().map_err(|e| e.to_string())?.flow;
        Ok(Some(ValueKey::new(&flow, &cfg.mpc, cfg.scenario.goal)))
    }

    /// [`SweepSpec::run_point`] with the value tables built for the sweep
    /// (`[mpc.terminal] kind = "value"`): the point's is the one of its key.
    pub fn run_point_with(
        &self,
        p: &SweepPoint,
        clock: &dyn Clock,
        tables: &[Arc<ValueTable>],
    ) -> Row {
        let params = p.params();
        let outcome = self.config(p).and_then(|cfg| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let forecast = cfg.load_flow().map_err(|e| e.to_string())?;
                let table = match cfg.mpc.terminal.kind {
                    TerminalKind::None => None,
                    TerminalKind::Value => {
                        let key = ValueKey::new(&forecast.flow, &cfg.mpc, cfg.scenario.goal);
                        let t = tables.iter().find(|t| *t.key() == key).cloned();
                        Some(t.ok_or("no value table was built for this point")?)
                    }
                };
                let cl = cfg
                    .run_closed_loop_with(forecast, table, clock, false, &mut |_, _| {})
                    .map_err(|e| e.to_string())?;
                let f = features(&cl.run.records, cfg.scenario.goal, &cl.flow, cfg.mpc.umax);
                Ok((cl.run.summary, f))
            }))
            .map_err(|e| {
                let msg = e
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown panic".into());
                format!("the run panicked: {msg}")
            })
            .and_then(|r| r)
            .and_then(|(s, f)| {
                if s.j_total.is_finite() && s.final_state.iter().all(|v| v.is_finite()) {
                    Ok((s, f))
                } else {
                    Err(format!(
                        "the run produced a non-finite result: j_total {}",
                        s.j_total
                    ))
                }
            })
        });
        match outcome {
            Ok((summary, features)) => Row {
                index: p.index,
                params,
                summary: Some(summary),
                features: Some(features),
                error: None,
            },
            Err(e) => Row {
                index: p.index,
                params,
                summary: None,
                features: None,
                error: Some(e),
            },
        }
    }
}

/// A swept value from the sweep file as a row's [`ParamValue`].
fn param_value(v: &toml::Value) -> ParamValue {
    match v {
        toml::Value::Boolean(b) => ParamValue::Bool(*b),
        toml::Value::Integer(i) => ParamValue::Int(*i),
        toml::Value::Float(x) => ParamValue::Float(*x),
        toml::Value::String(s) => ParamValue::Text(s.clone()),
        toml::Value::Array(a) => ParamValue::List(a.iter().map(param_value).collect()),
        other => ParamValue::Text(other.to_string()),
    }
}

/// `cfg` with one axis' value set: a case's fields, or the field `param`.
fn set_point(cfg: &Config, param: &str, value: &toml::Value) -> Result<Config, String> {
    match Case::of(value) {
        Some((_, set)) => set
            .iter()
            .try_fold(cfg.clone(), |c, (k, v)| set_param(&c, k, v)),
        None => set_param(cfg, param, value),
    }
}

/// `cfg` with the dotted field `param` set to `value`; the error says why not.
///
/// The config is edited through its serialised form; a field that form leaves out (a table or
/// value at its default is not written) is added there, and the config's own parsing (which
/// refuses unknown fields) says whether it is one.
pub fn set_param(cfg: &Config, param: &str, value: &toml::Value) -> Result<Config, String> {
    let mut root = toml::Value::try_from(cfg).map_err(|e| format!("cannot encode config: {e}"))?;
    let parts: Vec<&str> = param.split('.').collect();
    let not_a_field = || format!("`{param}` is not a config field");
    let mut slot = &mut root;
    let mut added = false;
    for (i, part) in parts.iter().enumerate() {
        let table = slot.as_table_mut().ok_or_else(not_a_field)?;
        if !table.contains_key(*part) {
            let fresh = if i + 1 == parts.len() {
                value.clone()
            } else {
                toml::Value::Table(toml::Table::new())
            };
            table.insert(part.to_string(), fresh);
            added = true;
        }
        slot = table.get_mut(*part).ok_or_else(not_a_field)?;
    }
    if slot.is_table() {
        return Err(format!("`{param}` is a section, not a field"));
    }
    *slot = match (&*slot, value) {
        (toml::Value::Integer(_), toml::Value::Float(f)) if f.fract() == 0.0 && f.abs() < 9e15 => {
            toml::Value::Integer(*f as i64)
        }
        (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(*i as f64),
        _ => value.clone(),
    };
    root.try_into::<Config>().map_err(|e| {
        if added && e.message().contains("unknown field") {
            format!("{}: {}", not_a_field(), e.message())
        } else {
            format!("`{param}` = {value}: {}", e.message())
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cases axis sets each case's fields together, and its rows carry the case's name.
    #[test]
    fn a_cases_axis_sets_fields_together() {
        let s = spec(
            "[[axis]]\nparam = \"case\"\ncases = [\n\
             { name = \"late\", set = { \"plant_flow.time_shift\" = 0.5, \"mpc.horizon\" = 3.0 } },\n\
             { name = \"fast\", set = { \"plant_flow.omega\" = 0.7 } },\n]\n",
        );
        let sw = Sweep::new(Config::default(), &s).unwrap();
        assert_eq!(sw.len(), 2);
        let p = sw.point(0);
        let cfg = sw.config(&p).unwrap();
        assert_eq!(cfg.mpc.horizon, 3.0);
        assert_eq!(cfg.plant_flow.unwrap().perturbation.time_shift, 0.5);
        assert_eq!(p.params()["case"], ParamValue::Text("late".into()));
        let bad = spec(
            "[[axis]]\nparam = \"case\"\ncases = [{ name = \"x\", set = { \"mpc.nope\" = 1.0 } }]\n",
        );
        let e = Sweep::new(Config::default(), &bad).unwrap_err();
        assert_eq!(e.field, "axis[0].cases[0]");
    }

    /// A field at its default (left out of the serialised config) can be swept; a name that
    /// is no field is refused naming it.
    #[test]
    fn a_field_at_its_default_can_be_swept() {
        let cfg = Config::default();
        let c = set_param(
            &cfg,
            "mpc.correction.kalman.bias_noise",
            &toml::Value::Float(0.2),
        )
        .unwrap();
        assert_eq!(c.mpc.correction.kalman.bias_noise, 0.2);
        let c = set_param(
            &cfg,
            "scenario.sensing.fix_every",
            &toml::Value::Integer(10),
        )
        .unwrap();
        assert_eq!(c.scenario.sensing.fix_every, 10);
        let c = set_param(&cfg, "plant_flow.time_shift", &toml::Value::Float(0.5)).unwrap();
        assert_eq!(c.plant_flow.unwrap().perturbation.time_shift, 0.5);
        let e = set_param(&cfg, "mpc.correction.nonsense", &toml::Value::Float(1.0)).unwrap_err();
        assert!(
            e.contains("`mpc.correction.nonsense` is not a config field"),
            "{e}"
        );
    }

    fn spec(text: &str) -> SweepSpec {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn the_seeds_r_axis_and_a_linear_axis_expand_as_written() {
        let s = spec(
            "[[axis]]\nparam = \"mpc.horizon\"\nlinear = { start = 0.5, stop = 10.0, step = 0.5 }\n\
             [[axis]]\nparam = \"mpc.r_over_q\"\nlog10 = { start = -2.0, step = 0.04, count = 100 }\n",
        );
        let sw = Sweep::new(Config::default(), &s).unwrap();
        assert_eq!(sw.axes[0].1.len(), 20);
        assert_eq!(sw.len(), 2000);
        let last_r = sw.axes[1].1[99].as_float().unwrap();
        assert!((last_r - 10f64.powf(1.96)).abs() < 1e-12);
        let p = sw.point(101); // horizon index 1, r index 1
        assert_eq!(p.values[0].1.as_float(), Some(1.0));
        assert_eq!(p.values[1].1.as_float(), Some(10f64.powf(-1.96)));
        let cfg = sw.config(&p).unwrap();
        assert_eq!(cfg.mpc.horizon, 1.0);
        assert_eq!(cfg.mpc.r_over_q, 10f64.powf(-1.96));
    }

    #[test]
    fn integer_string_and_array_fields_take_their_values() {
        let s = spec(
            "[[axis]]\nparam = \"scenario.plant_substeps\"\nvalues = [1.0, 4]\n\
             [[axis]]\nparam = \"mpc.mode\"\nvalues = [\"rti\"]\n\
             [[axis]]\nparam = \"scenario.goal\"\nvalues = [[0.4, 0.6]]\n",
        );
        let sw = Sweep::new(Config::default(), &s).unwrap();
        let c = sw.config(&sw.point(1)).unwrap();
        assert_eq!(c.scenario.plant_substeps, 4);
        assert_eq!(c.scenario.goal, [0.4, 0.6]);
        assert_eq!(c.mpc.mode, flowguide_core::mpc::Mode::Rti);
    }

    #[test]
    fn bad_axes_name_their_field() {
        let bad = |t: &str| Sweep::new(Config::default(), &spec(t)).unwrap_err();
        let e = bad("[[axis]]\nparam = \"mpc.horizn\"\nvalues = [1.0]\n");
        assert_eq!(e.field, "axis[0].param");
        assert!(e.reason.contains("mpc.horizn"), "{e}");
        let e =
            bad("[[axis]]\nparam = \"mpc.dt\"\nlinear = { start = 1.0, stop = 0.0, step = 0.1 }\n");
        assert_eq!(e.field, "axis[0].linear.stop");
        let e = bad("[[axis]]\nparam = \"mpc.dt\"\nvalues = [0.1]\nlog10 = { start = 0.0, step = 1.0, count = 2 }\n");
        assert!(e.reason.contains("exactly one"), "{e}");
        let e = bad("[[axis]]\nparam = \"mpc\"\nvalues = [1.0]\n");
        assert!(e.reason.contains("section"), "{e}");
        let e = bad("[[axis]]\nparam = \"mpc.mode\"\nvalues = [\"fast\"]\n");
        assert_eq!(e.field, "axis[0].param");
    }

    #[test]
    fn an_invalid_point_is_an_error_row_not_a_crash() {
        let s = spec("[[axis]]\nparam = \"mpc.dt\"\nvalues = [-1.0]\n");
        let sw = Sweep::new(Config::default(), &s).unwrap();
        let row = sw.run_point(&sw.point(0), &flowguide_core::mpc::NoClock);
        assert!(row.summary.is_none());
        assert!(row.error.unwrap().contains("mpc.dt"));
    }
}
