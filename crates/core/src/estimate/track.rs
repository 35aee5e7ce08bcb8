//! Dead reckoning from the last fix through one candidate's model, and the segment a new fix
//! closes: `x̂(t) = Phi(z_0; u_k, h_k ...)`, the residual `r = z_1 - x̂(t_1)` (model length).

use crate::dynamics::step;
use crate::flow::{FlowField, Vec2};

/// A thrust `u` held from model time `t` for `h`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    pub u: Vec2,
    pub t: f64,
    pub h: f64,
    /// RK4 substeps of the dead reckoning.
    pub substeps: usize,
}

/// From one fix to the next: where the vehicle was, what it did, where it was found, and what
/// the model that dead-reckoned it got wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub z0: Vec2,
    pub t0: f64,
    pub pieces: Vec<Piece>,
    pub z1: Vec2,
    /// The pieces' total time (model time).
    pub duration: f64,
    /// `z_1` less the dead reckoning (model length).
    pub residual: Vec2,
}

impl Segment {
    /// Where `model` takes the vehicle from `z_0` over the pieces.
    pub fn predict<M: FlowField + ?Sized>(&self, model: &M, substeps: Option<usize>) -> Vec2 {
        self.pieces.iter().fold(self.z0, |x, p| {
            step(model, x, p.u, p.t, p.h, substeps.unwrap_or(p.substeps))
        })
    }

    /// The segment's middle, in place and time (where its mean velocity error belongs).
    pub fn middle(&self) -> (Vec2, f64) {
        (
            [
                0.5 * (self.z0[0] + self.z1[0]),
                0.5 * (self.z0[1] + self.z1[1]),
            ],
            self.t0 + 0.5 * self.duration,
        )
    }
}

/// The last fix and the dead reckoning since.
#[derive(Debug, Clone, Default)]
pub struct Track {
    anchor: Option<(Vec2, f64)>,
    x: Option<Vec2>,
    pieces: Vec<Piece>,
    elapsed: f64,
}

impl Track {
    /// Starts from the fix `z` at `t`.
    pub fn anchor(&mut self, z: Vec2, t: f64) {
        self.anchor = Some((z, t));
        self.x = Some(z);
        self.pieces.clear();
        self.elapsed = 0.0;
    }

    /// Forgets the fix and the dead reckoning.
    pub fn forget(&mut self) {
        *self = Self::default();
    }

    /// The dead-reckoned position (`None` before a fix).
    pub fn state(&self) -> Option<Vec2> {
        self.x
    }

    /// The model time of the fix dead-reckoned from (`None` before a fix).
    pub fn anchor_time(&self) -> Option<f64> {
        self.anchor.map(|(_, t)| t)
    }

    /// The time dead-reckoned since the fix, if there is one (a fix now would close a segment
    /// of this length).
    pub fn segment_time(&self) -> Option<f64> {
        self.anchor.map(|_| self.elapsed)
    }

    /// Holds `u` from `t` for `h` in `model`.
    pub fn advance<M: FlowField + ?Sized>(
        &mut self,
        model: &M,
        u: Vec2,
        t: f64,
        h: f64,
        substeps: usize,
    ) {
        if let Some(x) = self.x {
            self.x = Some(step(model, x, u, t, h, substeps));
            self.pieces.push(Piece { u, t, h, substeps });
            self.elapsed += h;
        }
    }

    /// The fix `z` at `t`: the segment it closes (`None` if there was no fix before), and the
    /// dead reckoning starts again from it.
    pub fn fix(&mut self, z: Vec2, t: f64) -> Option<Segment> {
        let seg = match (self.anchor, self.x) {
            (Some((z0, t0)), Some(x)) => Some(Segment {
                z0,
                t0,
                pieces: std::mem::take(&mut self.pieces),
                z1: z,
                duration: self.elapsed,
                residual: [z[0] - x[0], z[1] - x[1]],
            }),
            _ => None,
        };
        self.anchor(z, t);
        seg
    }
}
