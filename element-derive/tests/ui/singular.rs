use ancf_derive::interpolation;

interpolation! {
    /// Only slopes: the constant is invisible to every degree of freedom.
    pub struct OnlySlopes {
        monomials: [1, x, y, x*y],
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
        dofs: [r_x],
    }
}

fn main() {}
