//! Current models: the background flow `v(x, t)` a vehicle drifts in.
//!
//! Frame: model coordinates, `x` = east, `y` = north, dimensionless lengths and times
//! (the MAVLink edge scales them to metres and seconds; see `docs/frames.md`).
//!
//! Every model gives, analytically, the velocity `v`, its spatial Jacobian `dv/dx`
//! (`jac[i][j] = d v_i / d x_j`) and its second derivatives
//! (`hess[i][j][k] = d^2 v_i / d x_j d x_k`). The derivatives feed the exact sensitivities of
//! the discrete dynamics ([`crate::dynamics`]) and the exact Hessian of the MPC's Lagrangian.
//!
//! | module | model |
//! |---|---|
//! | [`double_gyre`] | the periodically forced double gyre of the seed paper (analytic) |
//! | [`gridded`] | a current on a grid (model output read from a file at the edge), interpolated |
//! | [`land`] | a grid's land for the planner: node distances to the coast or edge, the keep-out cost |
//! | [`eddies`] | a seeded random divergence-free eddy field (the part a forecast misses) |
//! | [`perturbed`] | a base flow shifted in time with eddies added: the truth beside a forecast |
//!
//! [`Flow`] is the one seam: every command takes its flow as a `Flow`, chosen by the config's
//! `[flow] kind` (default `double_gyre`). Adding a flow is one file here, one arm of [`Flow`]
//! and its validation beside it. A flow from data (`kind = "gridded"`) is built by the edge
//! from its file; its config is the edge's (`flowguide-netcdf`), not the core's.
//!
//! Flows with data bounded in time and space say so: [`FlowField::data_span`],
//! [`FlowField::cover`] (make a time span's data resident), [`FlowField::place`] (water, land,
//! outside the grid) and [`FlowField::keep_out`] (the planner's cost near land). Analytic flows
//! keep the defaults: everywhere water, always covered, nothing to keep out of.

pub mod double_gyre;
pub mod eddies;
pub mod gridded;
pub mod land;
pub mod perturbed;

pub use double_gyre::DoubleGyre;
pub use gridded::GriddedFlow;
pub use perturbed::{Perturbation, Perturbed};

use serde::{Deserialize, Serialize};

use crate::validate::InvalidField;

/// A point or vector in model coordinates: `[x (east), y (north)]`.
pub type Vec2 = [f64; 2];
/// A 2x2 matrix, row-major: `m[i][j]`.
pub type Mat2 = [[f64; 2]; 2];
/// Second derivatives of a 2-vector field: `h[i][j][k] = d^2 v_i / d x_j d x_k`.
pub type Hess2 = [[[f64; 2]; 2]; 2];

/// An axis-aligned rectangle in model coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    pub x_min: f64,
    pub x_max: f64,
    pub y_min: f64,
    pub y_max: f64,
}

impl Domain {
    /// Whether `p` lies in the closed rectangle.
    pub fn contains(&self, p: Vec2) -> bool {
        p[0] >= self.x_min && p[0] <= self.x_max && p[1] >= self.y_min && p[1] <= self.y_max
    }
}

/// Where a point lies in a flow with bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Place {
    Water,
    Land,
    OutsideGrid,
}

/// Why a flow cannot answer for a time span.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataEnd {
    /// The span `[t_from, t_to]` is not inside the data's `[start, end]` (model time).
    #[error("model times {t_from}..{t_to} are outside the data ({start}..{end})")]
    OutsideSpan {
        t_from: f64,
        t_to: f64,
        start: f64,
        end: f64,
    },
    /// A frame could not be read.
    #[error("cannot read frame {frame}: {message}")]
    ReadFailed { frame: usize, message: String },
}

/// A time-dependent 2-D velocity field with analytic first and second spatial derivatives.
///
/// Implementations are pure: the same `(p, t)` gives bitwise the same answer.
pub trait FlowField: Sync {
    /// Velocity `v(p, t)`.
    fn velocity(&self, p: Vec2, t: f64) -> Vec2;
    /// Velocity and its Jacobian `dv/dx` at `(p, t)`.
    fn velocity_jacobian(&self, p: Vec2, t: f64) -> (Vec2, Mat2);
    /// Velocity, Jacobian and second derivatives at `(p, t)`.
    fn velocity_jacobian_hessian(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2);
    /// Where the model is defined.
    fn domain(&self) -> Domain;
    /// The largest speed the field reaches (for scaling and sanity checks).
    fn max_speed(&self) -> f64;
    /// Advects passive drifters `(xs[i], ys[i])` in place from `t0` over `duration` by RK4
    /// with `ceil(|duration| / step)` equal steps. The default goes point by point; a model
    /// may override it with a faster batch kernel giving the same numbers to round-off.
    fn advect(&self, xs: &mut [f64], ys: &mut [f64], t0: f64, duration: f64, step: f64) {
        advect_pointwise(self, xs, ys, t0, duration, step)
    }
    /// The angular frequency of the flow's periodic forcing (rad / model time), if it has one
    /// (the double gyre's `omega`); analyses that compare a run with the forcing (orbit
    /// locking, spectra) need it.
    fn forcing_omega(&self) -> Option<f64> {
        None
    }
    /// The centre of the eddy a run's winding is counted around, if the flow has one (the
    /// double gyre: its right gyre).
    fn eddy_centre(&self) -> Option<Vec2> {
        None
    }
    /// Water, land or outside the grid at `p` (analytic flows: water everywhere).
    fn place(&self, _p: Vec2) -> Place {
        Place::Water
    }
    /// The planner's cost of being at `p` (1 / model time), with its gradient and Hessian, for
    /// a flow with places to keep out of (land); `None`: nothing to avoid.
    fn keep_out(&self, _p: Vec2) -> Option<(f64, Vec2, Mat2)> {
        None
    }
    /// The model times the data cover, if bounded (a file's time axis).
    fn data_span(&self) -> Option<(f64, f64)> {
        None
    }
    /// Makes the data for model times `[t_from, t_to]` resident (a gridded flow's window of
    /// frames), or says why not. Evaluation outside the resident data is NaN.
    fn cover(&mut self, _t_from: f64, _t_to: f64) -> Result<(), DataEnd> {
        Ok(())
    }
}

/// Advects passive drifters `(xs[i], ys[i])` in place through `flow` from `t0` over
/// `duration` by [`rk4_steps`](crate::integrate::rk4_steps), point by point (the default of [`FlowField::advect`]).
pub fn advect_pointwise<F: FlowField + ?Sized>(
    flow: &F,
    xs: &mut [f64],
    ys: &mut [f64],
    t0: f64,
    duration: f64,
    step: f64,
) {
    let (n, h) = crate::integrate::rk4_steps(duration, step);
    for (x, y) in xs.iter_mut().zip(ys.iter_mut()) {
        let p = crate::integrate::rk4([*x, *y], t0, h, n, |p, t| flow.velocity(*p, t));
        *x = p[0];
        *y = p[1];
    }
}

/// The current a command runs in: one of the flow models, chosen by `[flow] kind`.
///
/// In TOML and JSON the model's own fields sit beside `kind`; `kind` may be left out for the
/// double gyre (the default) and is written only for the other kinds, so a config of the
/// seed's era reads and writes unchanged.
#[derive(Debug, Clone, PartialEq)]
pub enum Flow {
    /// `kind = "double_gyre"`.
    DoubleGyre(DoubleGyre),
    /// `kind = "gridded"`: built by the edge from a file (it has no fields of its own in the
    /// core's TOML; `flowguide-netcdf` reads its config).
    Gridded(GriddedFlow),
}

impl Default for Flow {
    fn default() -> Self {
        Flow::DoubleGyre(DoubleGyre::default())
    }
}

impl Flow {
    /// The kind's name in configs.
    pub fn kind(&self) -> &'static str {
        match self {
            Flow::DoubleGyre(_) => "double_gyre",
            Flow::Gridded(_) => "gridded",
        }
    }

    /// Checks the model's parameters; the error names the field (`flow.*`).
    pub fn validate(&self) -> Result<(), InvalidField> {
        match self {
            Flow::DoubleGyre(g) => g.validate(),
            Flow::Gridded(g) => g.layout().validate(),
        }
    }

    /// The double gyre, if that is the kind.
    pub fn as_double_gyre(&self) -> Option<&DoubleGyre> {
        match self {
            Flow::DoubleGyre(g) => Some(g),
            _ => None,
        }
    }

    /// The gridded flow, if that is the kind.
    pub fn as_gridded(&self) -> Option<&GriddedFlow> {
        match self {
            Flow::Gridded(g) => Some(g),
            _ => None,
        }
    }

    /// The double gyre to change in place, if that is the kind.
    pub fn as_double_gyre_mut(&mut self) -> Option<&mut DoubleGyre> {
        match self {
            Flow::DoubleGyre(g) => Some(g),
            _ => None,
        }
    }
}

/// Dispatches every method to the model, once per call (the batch kernel included).
macro_rules! each_flow {
    ($self:ident, $f:ident => $e:expr) => {
        match $self {
            Flow::DoubleGyre($f) => $e,
            Flow::Gridded($f) => $e,
        }
    };
}

impl FlowField for Flow {
    #[inline]
    fn velocity(&self, p: Vec2, t: f64) -> Vec2 {
        each_flow!(self, f => f.velocity(p, t))
    }
    #[inline]
    fn velocity_jacobian(&self, p: Vec2, t: f64) -> (Vec2, Mat2) {
        each_flow!(self, f => f.velocity_jacobian(p, t))
    }
    #[inline]
    fn velocity_jacobian_hessian(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2) {
        each_flow!(self, f => f.velocity_jacobian_hessian(p, t))
    }
    fn domain(&self) -> Domain {
        each_flow!(self, f => f.domain())
    }
    fn max_speed(&self) -> f64 {
        each_flow!(self, f => f.max_speed())
    }
    fn advect(&self, xs: &mut [f64], ys: &mut [f64], t0: f64, duration: f64, step: f64) {
        each_flow!(self, f => f.advect(xs, ys, t0, duration, step))
    }
    fn forcing_omega(&self) -> Option<f64> {
        each_flow!(self, f => f.forcing_omega())
    }
    fn eddy_centre(&self) -> Option<Vec2> {
        each_flow!(self, f => f.eddy_centre())
    }
    fn place(&self, p: Vec2) -> Place {
        each_flow!(self, f => f.place(p))
    }
    fn keep_out(&self, p: Vec2) -> Option<(f64, Vec2, Mat2)> {
        each_flow!(self, f => f.keep_out(p))
    }
    fn data_span(&self) -> Option<(f64, f64)> {
        each_flow!(self, f => f.data_span())
    }
    fn cover(&mut self, t_from: f64, t_to: f64) -> Result<(), DataEnd> {
        each_flow!(self, f => f.cover(t_from, t_to))
    }
}

impl Serialize for Flow {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            // The default kind is written as before kinds existed: its fields alone.
            Flow::DoubleGyre(g) => g.serialize(s),
            // The file's config is the edge's to write (flowguide-netcdf's spec); the core
            // knows only the layout.
            Flow::Gridded(g) => {
                use serde::ser::SerializeMap;
                let l = g.layout();
                let mut m = s.serialize_map(Some(5))?;
                m.serialize_entry("kind", "gridded")?;
                m.serialize_entry("source", &l.name)?;
                m.serialize_entry("x", &l.x)?;
                m.serialize_entry("y", &l.y)?;
                m.serialize_entry("time", &l.t)?;
                m.end()
            }
        }
    }
}

impl<'de> Deserialize<'de> for Flow {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        crate::tagged::deserialize_tagged(d, "kind", "double_gyre", |kind, fields| {
            match kind {
            "double_gyre" => DoubleGyre::deserialize(fields).map(Flow::DoubleGyre),
            "gridded" => Err(serde::de::Error::custom(
                "a gridded flow is read from its file by the edge (flowguide-netcdf), not from a table",
            )),
            other => Err(serde::de::Error::unknown_variant(
                other,
                &["double_gyre", "gridded"],
            )),
        }
        })
    }
}
