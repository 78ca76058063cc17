//! What a user crate does to add an element variant and an enhanced-strain space without
//! editing the `ancf` workspace: declare the interpolation (its Ciarlet triple), declare
//! the EAS modes as data, and register both beside the standard ones.
//!
//! The declarations here re-state the bilinear shell of thesis eq. 16.44 and the 5-mode
//! space of Yamashita et al. (2015) under new names, so that the test can hold the user
//! path to the built-in one bit for bit.

use ancf_elements::continuum::{EasMode, EasSpace};
use ancf_elements::registry::{Registry, RegistryError, ShellFamily};

ancf_derive::interpolation! {
    /// A user's bilinear 4-node shear and thickness deformable shell (thesis eq. 16.44),
    /// nodal `r, r_z`.
    pub struct MyShell4 {
        monomials: [1, x, y, x*y] * [1, z],
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
        dofs: [r, r_z],
        name: "my-shell4",
    }
}

/// The in-plane modes of Andelfinger and Ramm (1993): `E₁₁: ξ`, `E₂₂: η`, `2E₁₂: ξ, η`.
const IN_PLANE: [EasMode; 4] = [
    EasMode {
        component: 0,
        powers: [1, 0, 0],
        factor: 1.0,
    },
    EasMode {
        component: 1,
        powers: [0, 1, 0],
        factor: 1.0,
    },
    EasMode {
        component: 3,
        powers: [1, 0, 0],
        factor: 0.5,
    },
    EasMode {
        component: 3,
        powers: [0, 1, 0],
        factor: 0.5,
    },
];

/// A user's enhanced-strain space: the in-plane modes and the linear thickness mode
/// `E₃₃: ζ`, as in Yamashita et al. (2015).
pub const MY_EAS: EasSpace = EasSpace {
    name: "my-eas5",
    description: "a user's copy of the 5-mode space of Yamashita et al. (2015)",
    modes: &[
        IN_PLANE[0],
        IN_PLANE[1],
        IN_PLANE[2],
        IN_PLANE[3],
        EasMode {
            component: 2,
            powers: [0, 0, 1],
            factor: 1.0,
        },
    ],
};

/// A 4-mode space (the in-plane modes only): a size the standard spaces do not have.
pub const MY_INPLANE_EAS: EasSpace = EasSpace {
    name: "my-inplane4",
    description: "the in-plane modes of Andelfinger and Ramm (1993)",
    modes: &IN_PLANE,
};

/// The standard registry with this crate's variant and spaces added.
pub fn registry() -> Result<Registry, RegistryError> {
    let mut r = Registry::standard();
    r.register::<MyShell4, ShellFamily>()?;
    r.register_eas(MY_EAS)?;
    r.register_eas(MY_INPLANE_EAS)?;
    Ok(r)
}
