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

interpolation! {
    /// Bilinear 4-node shear and thickness deformable element: position and transverse
    /// slope interpolated with the same bilinear basis (thesis eq. 16.44), nodal `r, r_z`
    /// (24 dof).
    pub struct Shell4 {
        monomials: [1, x, y, x*y] * [1, z],
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
        dofs: [r, r_z],
        name: "shell4",
    }
}

interpolation! {
    /// Quadratic 8-node serendipity shear and thickness deformable element (thesis
    /// eq. 16.44–16.48): the serendipity polynomial of eq. 16.46 for the midplane and the
    /// transverse slope, nodes corners then midsides as in eq. 16.48, nodal `r, r_z` (48 dof).
    pub struct Shell8 {
        monomials: [1, x, y, x^2, x*y, y^2, x^2*y, x*y^2] * [1, z],
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1), (0, -1), (1, 0), (0, 1), (-1, 0)],
        dofs: [r, r_z],
        name: "shell8",
    }
}

interpolation! {
    /// Quadratic 9-node Lagrange shear and thickness deformable element (thesis Fig. 26):
    /// the biquadratic space, the nodes of [`Shell8`] plus the centre, nodal `r, r_z` (54 dof).
    pub struct Shell9 {
        monomials: tensor(2, 2) * [1, z],
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1), (0, -1), (1, 0), (0, 1), (-1, 0), (0, 0)],
        dofs: [r, r_z],
        name: "shell9",
    }
}

interpolation! {
    /// Cubic 12-node serendipity shear and thickness deformable element: the 12-term cubic
    /// serendipity space (Zienkiewicz and Taylor, *The Finite Element Method*, Vol. 1,
    /// Section 6.5) for the midplane and the transverse slope, corners then two nodes per
    /// edge at the thirds, nodal `r, r_z` (72 dof).
    pub struct Shell12 {
        monomials: [1, x, y, x^2, x*y, y^2, x^3, x^2*y, x*y^2, y^3, x^3*y, x*y^3] * [1, z],
        nodes: [
            (-1, -1), (1, -1), (1, 1), (-1, 1),
            (-1/3, -1), (1/3, -1), (1, -1/3), (1, 1/3),
            (1/3, 1), (-1/3, 1), (-1, 1/3), (-1, -1/3),
        ],
        dofs: [r, r_z],
        name: "shell12",
    }
}

interpolation! {
    /// Bicubic 16-node Lagrange shear and thickness deformable element: the tensor-product
    /// cubic space on the 4 × 4 grid of nodes at `ξ, η ∈ {−1, −⅓, ⅓, 1}` (the cubic member
    /// of the Lagrange family of the thesis's 9-node element, Fig. 26), nodal `r, r_z`
    /// (96 dof).
    pub struct Shell16 {
        monomials: tensor(3, 3) * [1, z],
        nodes: [
            (-1, -1), (1, -1), (1, 1), (-1, 1),
            (-1/3, -1), (1/3, -1), (1, -1/3), (1, 1/3),
            (1/3, 1), (-1/3, 1), (-1, 1/3), (-1, -1/3),
            (-1/3, -1/3), (1/3, -1/3), (1/3, 1/3), (-1/3, 1/3),
        ],
        dofs: [r, r_z],
        name: "shell16",
    }
}

interpolation! {
    /// The 8-node serendipity element with a quadratic through-thickness field, nodal
    /// `r, r_z, r_zz` (72 dof; the `r_zz` extension discussed for thickness locking, thesis
    /// Section 19.3).
    pub struct Shell8Q {
        monomials: [1, x, y, x^2, x*y, y^2, x^2*y, x*y^2] * [1, z, z^2],
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1), (0, -1), (1, 0), (0, 1), (-1, 0)],
        dofs: [r, r_z, r_zz],
        name: "shell8q",
    }
}

interpolation! {
    /// Fully parameterized 4-node element (thesis Section 4; Ebel et al. 2017, Chrono's
    /// `ChElementShellANCF_3443`): nodal `r, r_x, r_y, r_z` (48 dof); the midplane is the
    /// incomplete quartic field of [`Thin36C0`], the transverse slope `z` times a bilinear
    /// field.
    pub struct ShellFp48 {
        monomials: [1, x, y, x^2, x*y, y^2, x^3, x^2*y, x*y^2, y^3, x^3*y, x*y^3] + [1, x, y, x*y] * [z],
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
        dofs: [r, r_x, r_y, r_z],
        name: "fp48",
    }
}
