//! The `[flow]` table: one of the core's models, or a gridded file read by the edge.
//!
//! `kind` picks it: absent or `double_gyre` (and any other model of `flowguide_core::flow`)
//! is the core's own table; `gridded` is [`GriddedSpec`] (`flowguide-netcdf`). The model's
//! TOML and JSON are exactly the core's: a double gyre is written as its fields alone.

use serde::{Deserialize, Serialize};

use flowguide_core::flow::{Flow, FlowField, Perturbation, Perturbed, Place, Vec2};
use flowguide_core::frames::{ModelFrame, UtcTime};
use flowguide_core::tagged::{deserialize_tagged, Any};
use flowguide_core::validate::{invalid, InvalidField};
use flowguide_netcdf::read::FileInfo;
use flowguide_netcdf::{GriddedSpec, NetcdfError};

/// The current a config runs in, as written in the file.
#[derive(Debug, Clone, PartialEq)]
pub enum FlowSpec {
    /// One of the core's models (the double gyre by default).
    Model(Flow),
    /// `kind = "gridded"`: a CF NetCDF file.
    Gridded(GriddedSpec),
}

impl Default for FlowSpec {
    fn default() -> Self {
        FlowSpec::Model(Flow::default())
    }
}

/// A flow made ready to run: the model, the epoch its times are about, and for a file what
/// was found in it.
#[derive(Debug, Clone)]
pub struct LoadedFlow {
    pub flow: Flow,
    /// The UTC instant of model time 0 the flow was read about: the epoch asked for, or a
    /// file's first time if none was (`None` for a model with no epoch given).
    pub epoch: Option<UtcTime>,
    pub file: Option<FileInfo>,
}

impl FlowSpec {
    /// The kind's name.
    pub fn kind(&self) -> &'static str {
        match self {
            FlowSpec::Model(f) => f.kind(),
            FlowSpec::Gridded(_) => "gridded",
        }
    }

    /// The model, if this is one of the core's (no file to read).
    pub fn model(&self) -> Option<&Flow> {
        match self {
            FlowSpec::Model(f) => Some(f),
            FlowSpec::Gridded(_) => None,
        }
    }

    /// The model to change in place (the double-gyre flags), if this is one of the core's.
    pub fn model_mut(&mut self) -> Option<&mut Flow> {
        match self {
            FlowSpec::Model(f) => Some(f),
            FlowSpec::Gridded(_) => None,
        }
    }

    /// Checks what can be checked without the file; the error names the field.
    pub fn validate(&self) -> Result<(), InvalidField> {
        match self {
            FlowSpec::Model(f) => f.validate(),
            FlowSpec::Gridded(g) => g.validate(),
        }
    }

    /// The flow itself, the one loader of every flow: the model, or the file opened in the
    /// model frame `frames` with its times read about `epoch` (model time 0; `None`: the
    /// file's own first time). The epoch used is returned with the flow; nothing else changes.
    pub fn load(
        &self,
        frames: &ModelFrame,
        epoch: Option<UtcTime>,
    ) -> Result<LoadedFlow, NetcdfError> {
        match self {
            FlowSpec::Model(f) => Ok(LoadedFlow {
                flow: f.clone(),
                epoch,
                file: None,
            }),
            FlowSpec::Gridded(g) => {
                let opened = flowguide_netcdf::open(g, frames, epoch)?;
                Ok(LoadedFlow {
                    flow: Flow::Gridded(opened.flow),
                    epoch: Some(opened.epoch),
                    file: Some(opened.info),
                })
            }
        }
    }
}

/// Checks that `p` (the dotted `field`) is in the flow's water: inside its domain (a grid's
/// edge within rounding, relative to its step), not on land.
pub fn check_water(flow: &Flow, field: &str, p: Vec2) -> Result<(), InvalidField> {
    let d = flow.domain();
    let (name, inside) = match flow {
        Flow::Gridded(g) => (g.layout().name.clone(), g.covers(p)),
        _ => ("the flow".to_string(), d.contains(p)),
    };
    if !inside {
        return Err(invalid(
            field,
            format!(
                "{p:?} is outside {name}'s domain [{}, {}] x [{}, {}]",
                d.x_min, d.x_max, d.y_min, d.y_max
            ),
        ));
    }
    match flow.place(p) {
        Place::Water => Ok(()),
        Place::Land => Err(invalid(field, format!("{p:?} is on land in {name}"))),
        Place::OutsideGrid => Err(invalid(field, format!("{p:?} is outside {name}'s grid"))),
    }
}

impl Serialize for FlowSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            FlowSpec::Model(f) => f.serialize(s),
            FlowSpec::Gridded(g) => {
                #[derive(Serialize)]
                struct Tagged<'a> {
                    kind: &'static str,
                    #[serde(flatten)]
                    spec: &'a GriddedSpec,
                }
                Tagged {
                    kind: "gridded",
                    spec: g,
                }
                .serialize(s)
            }
        }
    }
}

impl<'de> Deserialize<'de> for FlowSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        deserialize_tagged(d, "kind", "double_gyre", |kind, fields| {
            if kind == "gridded" {
                return GriddedSpec::deserialize(fields).map(FlowSpec::Gridded);
            }
            let Any::Map(mut kv) = fields else {
                return Err(serde::de::Error::custom("expected a table"));
            };
            kv.push(("kind".into(), Any::Str(kind.to_string())));
            Flow::deserialize(Any::Map(kv)).map(FlowSpec::Model)
        })
    }
}

/// `[plant_flow]`: the truth the vehicle drifts in, when it is not the forecast `[flow]`.
///
/// The table is a flow table of its own (any kind, the same keys as `[flow]`) plus the keys
/// of [`Perturbation`] (`time_shift`, `displacement`, `drift`, `speed_scale`,
/// `[plant_flow.eddies]`: [`Perturbation::KEYS`]), and `known`
/// (default false): `true` tells the planner the truth, the perfect-forecast run a study
/// measures a wrong forecast against. A table with no flow keys (only perturbation keys and
/// `known`) perturbs the `[flow]` itself:
///
/// ```toml
/// [plant_flow]            # the truth: the forecast's gyre, 10 % faster, one time unit late
/// omega = 0.6911503837897545
/// time_shift = 1.0
/// [plant_flow.eddies]     # plus eddies it does not have (RMS 20 % of the gyre's peak speed)
/// rms = 0.0628
/// seed = 3
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlantFlowSpec {
    /// The truth's own flow; `None`: the `[flow]`.
    pub base: Option<FlowSpec>,
    /// How the truth differs from `base`.
    pub perturbation: Perturbation,
    /// The planner plans in the truth (the perfect forecast), not in `[flow]`.
    pub known: bool,
}

/// The key of `[plant_flow]` that tells the planner the truth.
const KNOWN: &str = "known";

impl PlantFlowSpec {
    /// Checks what can be checked without a file; fields are named `plant_flow.*`.
    pub fn validate(&self) -> Result<(), InvalidField> {
        if let Some(b) = &self.base {
            b.validate().map_err(|e| InvalidField {
                field: e.field.replacen("flow.", "plant_flow.", 1),
                ..e
            })?;
        }
        self.perturbation.validate("plant_flow")
    }

    /// The truth: `base` loaded (a file opened in `frames`, its times read about the
    /// forecast's `epoch`, never its own first time) or the `forecast`, perturbed.
    pub fn load(
        &self,
        forecast: &LoadedFlow,
        frames: &ModelFrame,
    ) -> Result<Perturbed<Flow>, NetcdfError> {
        let base = match &self.base {
            Some(spec) => spec.load(frames, forecast.epoch)?.flow,
            None => forecast.flow.clone(),
        };
        Ok(Perturbed::new(base, &self.perturbation))
    }
}

impl Serialize for PlantFlowSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::Error;
        let mut table = match &self.base {
            Some(b) => match toml::Value::try_from(b).map_err(S::Error::custom)? {
                toml::Value::Table(t) => t,
                _ => return Err(S::Error::custom("a flow is a table")),
            },
            None => toml::Table::new(),
        };
        if let toml::Value::Table(p) =
            toml::Value::try_from(self.perturbation).map_err(S::Error::custom)?
        {
            table.extend(p);
        }
        table.insert(KNOWN.into(), toml::Value::Boolean(self.known));
        table.serialize(s)
    }
}

impl<'de> Deserialize<'de> for PlantFlowSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let mut table = toml::Table::deserialize(d)?;
        let known = match table.remove(KNOWN) {
            None => false,
            Some(toml::Value::Boolean(b)) => b,
            Some(other) => {
                return Err(D::Error::custom(format!(
                    "`{KNOWN}` must be true or false, got {other}"
                )))
            }
        };
        let mut pert = toml::Table::new();
        for k in Perturbation::KEYS {
            if let Some(v) = table.remove(k) {
                pert.insert(k.to_string(), v);
            }
        }
        let perturbation: Perturbation = toml::Value::Table(pert)
            .try_into()
            .map_err(|e: toml::de::Error| D::Error::custom(e.message().to_string()))?;
        let base = if table.is_empty() {
            None
        } else {
            Some(
                toml::Value::Table(table)
                    .try_into::<FlowSpec>()
                    .map_err(|e| D::Error::custom(e.message().to_string()))?,
            )
        };
        Ok(Self {
            base,
            perturbation,
            known,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flowguide_core::flow::eddies::EddySettings;

    /// `Perturbation::KEYS` names every field a perturbation serializes (a field added
    /// without its key would be read as the flow's and refused as unknown there).
    #[test]
    fn perturbation_keys_are_its_fields() {
        let full = Perturbation {
            time_shift: 1.0,
            displacement: [0.1, 0.0],
            drift: [0.0, 0.01],
            speed_scale: 1.1,
            eddies: Some(EddySettings::default()),
        };
        let toml::Value::Table(t) = toml::Value::try_from(full).unwrap() else {
            panic!("a perturbation serializes as a table");
        };
        let mut keys: Vec<&str> = t.keys().map(String::as_str).collect();
        let mut want = Perturbation::KEYS.to_vec();
        keys.sort_unstable();
        want.sort_unstable();
        assert_eq!(keys, want);
    }
}
