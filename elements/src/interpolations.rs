//! The interpolations of the thesis, each a declaration of its Ciarlet triple.
//!
//! Reference coordinates `(ξ, η, ζ) ∈ [-1, 1]³`, written `x, y, z` in the monomials; the
//! physical slopes scale with the element's half length, width and thickness at run time.

use ancf_derive::interpolation;

interpolation! {
    /// Thin 48-dof C¹ element of Dmitrochenko and Pogorelov: the crossed-beam bicubic
    /// Hermite interpolation with nodal `r, r_x, r_y, r_xy` (thesis eq. 8.38–8.39).
    pub struct Thin48C1 {
        monomials: tensor(3, 3),
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
        dofs: [r, r_x, r_y, r_xy],
        name: "thin48-c1",
    }
}

interpolation! {
    /// Thin 36-dof C¹ element: the bicubic Hermite space of [`Thin48C1`] with the twist
    /// vectors `r_xy` dropped (the last term of eq. 8.39 omitted, thesis Section 8).
    pub struct Thin36C1 {
        monomials: tensor(3, 3),
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
        dofs: [r, r_x, r_y, r_xy],
        drop: [r_xy],
        name: "thin36-c1",
    }
}

interpolation! {
    /// Thin 36-dof C⁰ element of Dufva and Shabana: the incomplete quartic polynomial of
    /// thesis eq. 8.41 with nodal `r, r_x, r_y` (eq. 8.40).
    pub struct Thin36C0 {
        monomials: [1, x, y, x^2, x*y, y^2, x^3, x^2*y, x*y^2, y^3, x^3*y, x*y^3],
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
        dofs: [r, r_x, r_y],
        name: "thin36-c0",
    }
}
