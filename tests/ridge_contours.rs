//! Structures as the seed's code draws them: the contour of the min-max normalised field at a
//! level. On a field built by hand, sigma = r^2 about the domain's centre, the contour at
//! level L is the circle of radius sqrt(min + L (max - min)); crests are not asked of it.

use flowguide_core::flow::{DoubleGyre, FlowField};
use flowguide_core::lcs::ftle::{FtleField, Grid};
use flowguide_core::lcs::ridges::{extract, RidgeKind, RidgeSettings};

/// A contour point's radius may differ from the exact circle's by this fraction of a cell
/// (linear interpolation of r^2 along an edge).
const RADIUS_TOL_CELLS: f64 = 0.1;

#[test]
fn the_contour_of_a_radial_field_is_its_circle() {
    let g = DoubleGyre::default();
    let grid = Grid::over(g.domain(), 201, 101);
    let c = [1.0, 0.5];
    let mut sigma = Vec::with_capacity(grid.nx * grid.ny);
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            sigma.push((grid.x(i) - c[0]).powi(2) + (grid.y(j) - c[1]).powi(2));
        }
    }
    let (lo, hi) = (0.0, 1.25); // r^2 at the centre and at the corners
    let field = FtleField {
        grid,
        duration: 1.0,
        xi: vec![[1.0, 0.0]; sigma.len()],
        sigma,
    };
    let level = 0.15;
    let s = RidgeSettings {
        kind: RidgeKind::Contour { level },
        ..RidgeSettings::default()
    };
    let rings = extract(&field, &s);
    assert_eq!(rings.len(), 1, "one closed contour");
    let r0 = (lo + level * (hi - lo)).sqrt();
    let tol = RADIUS_TOL_CELLS * grid.dx();
    for p in &rings[0].points {
        let r = (p[0] - c[0]).hypot(p[1] - c[1]);
        assert!(
            (r - r0).abs() < tol,
            "point {p:?} at radius {r}, circle {r0}"
        );
    }
    // All the way round: about 2 pi r0 / dx edge crossings.
    assert!(rings[0].points.len() as f64 > 4.0 * r0 / grid.dx());
    // The same field has no crest (its second derivative is positive everywhere).
    assert!(extract(&field, &RidgeSettings::default()).is_empty());
}
