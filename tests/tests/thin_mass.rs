//! Mass matrix and generalized gravity forces of the thin elements (thesis eq. 6.13).

use ancf_core::element::{Element, ElementLoad};
use ancf_core::geometry::BilinearQuad;
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::{DMatrix, Vector3};
use ancf_elements::{thin_plate, Thin36C0, Thin36C1, Thin48C1, ThinPlateOptions};
use ancf_tests::{AnnularSector, Reference};

fn references() -> Vec<Reference> {
    vec![
        Reference::Rectangle {
            length: 0.7,
            width: 1.3,
        },
        Reference::Quad(BilinearQuad {
            corners: [
                Vector3::new(0.0, 0.0, 0.0),
                Vector3::new(1.1, 0.1, 0.0),
                Vector3::new(1.0, 0.9, 0.0),
                Vector3::new(-0.1, 1.0, 0.0),
            ],
            half_thickness: 0.0,
        }),
        Reference::Sector(AnnularSector {
            r_in: 2.0,
            width: 0.5,
            theta0: 0.2,
            span: 0.4,
        }),
    ]
}

/// Exact area of each reference (bilinear quads by the shoelace formula, sectors in closed form).
fn exact_area(r: &Reference) -> f64 {
    match r {
        Reference::Rectangle { length, width } => length * width,
        Reference::Quad(q) => {
            let c = &q.corners;
            let mut a = 0.0;
            for k in 0..4 {
                a += c[k].x * c[(k + 1) % 4].y - c[(k + 1) % 4].x * c[k].y;
            }
            0.5 * a
        }
        Reference::Sector(s) => 0.5 * s.span * ((s.r_in + s.width).powi(2) - s.r_in.powi(2)),
        Reference::Cylinder(c) => c.length * c.width,
    }
}

fn check<I: Interpolation>() {
    let (rho, h) = (7800.0, 0.01);
    let material = Elastic::new(2.1e11, 0.3, rho).unwrap();
    for r in references() {
        let (l, w) = r.size();
        let el = thin_plate::<I>(
            material,
            h,
            l,
            w,
            r.nodal_coordinates::<I>(h),
            ThinPlateOptions::default(),
        )
        .unwrap();
        let m = el.scalar_mass_matrix(rho);
        let ns = I::N_SHAPE;
        let area = exact_area(&r);
        // Σ over the position dofs of the translational mass: ρ h A.
        let pos: Vec<usize> = (0..ns)
            .filter(|&i| I::DOFS[i].functional.dx + I::DOFS[i].functional.dy == 0)
            .collect();
        let total: f64 = pos
            .iter()
            .flat_map(|&i| pos.iter().map(move |&j| (i, j)))
            .map(|(i, j)| m[i * ns + j])
            .sum();
        // Exact for straight-sided elements; a curved sector's interpolated geometry only
        // approximates the annulus (thesis Section 11), hence its looser check.
        let target = rho * h * area;
        let tol = if matches!(r, Reference::Sector(_)) {
            1e-4
        } else {
            1e-12
        };
        assert!(
            (total - target).abs() <= tol * target,
            "{}: Σm = {total}, ρhA = {target}",
            I::NAME
        );
        // Symmetric and positive definite (Cholesky of the scalar mass matrix: the shape
        // functions are linearly independent, so ∫ρ (Σ c_I N_I)² dV > 0 for every c ≠ 0).
        for i in 0..ns {
            for j in 0..ns {
                assert!((m[i * ns + j] - m[j * ns + i]).abs() <= 1e-15 * target);
            }
        }
        assert!(
            DMatrix::from_row_slice(ns, ns, &m).cholesky().is_some(),
            "{}: mass matrix not positive definite",
            I::NAME
        );
        // Gravity: total generalized force on positions equals the weight.
        let g = Vector3::new(0.0, 0.0, -9.81);
        let f = el.generalized_force(&ElementLoad::Gravity {
            acceleration: g,
            density: rho,
        });
        let fz: f64 = pos.iter().map(|&i| f[3 * i + 2]).sum();
        assert!(
            (fz - total * g.z).abs() <= 1e-12 * (total * g.z).abs(),
            "{}: gravity {fz} vs {}",
            I::NAME,
            total * g.z
        );
        // A uniform surface load sums to load × area the same way.
        let fs = el.generalized_force(&ElementLoad::Surface {
            force_per_area: Vector3::new(0.0, 0.0, 2.0),
        });
        let sz: f64 = pos.iter().map(|&i| fs[3 * i + 2]).sum();
        assert!((sz - 2.0 * total / (rho * h)).abs() <= 1e-12 * sz.abs());
    }
}

#[test]
fn mass_sums_to_rho_h_a_and_gravity_to_the_weight() {
    check::<Thin48C1>();
    check::<Thin36C1>();
    check::<Thin36C0>();
}
