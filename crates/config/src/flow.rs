//! The `[flow]` table: one of the core's models, or a gridded file read by the edge.
//!
//! `kind` picks it: absent or `double_gyre` (and any other model of `flowguide_core::flow`)
//! is the core's own table; `gridded` is [`GriddedSpec`] (`flowguide-netcdf`). The model's
//! TOML and JSON are exactly the core's: a double gyre is written as its fields alone.

use serde::{Deserialize, Serialize};

use flowguide_core::flow::{Flow, FlowField, Place, Vec2};
use flowguide_core::frames::ModelFrame;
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

/// A flow made ready to run: the model, and for a file what was found in it.
#[derive(Debug, Clone)]
pub struct LoadedFlow {
    pub flow: Flow,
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

    /// The flow itself: the model, or the file opened in the model frame `frames` (its times
    /// read about `frames.epoch`, or the file's first time; `frames` gets that epoch).
    pub fn load(&self, frames: &mut ModelFrame) -> Result<LoadedFlow, NetcdfError> {
        match self {
            FlowSpec::Model(f) => Ok(LoadedFlow {
                flow: f.clone(),
                file: None,
            }),
            FlowSpec::Gridded(g) => {
                let opened = flowguide_netcdf::open(g, frames)?;
                frames.epoch = Some(opened.epoch);
                Ok(LoadedFlow {
                    flow: Flow::Gridded(opened.flow),
                    file: Some(opened.info),
                })
            }
        }
    }
}

/// Checks that `p` (the dotted `field`) is in the flow's water: inside its domain, not on
/// land.
pub fn check_water(flow: &Flow, field: &str, p: Vec2) -> Result<(), InvalidField> {
    let d = flow.domain();
    let name = match flow {
        Flow::Gridded(g) => g.layout().name.clone(),
        _ => "the flow".to_string(),
    };
    if !d.contains(p) {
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
