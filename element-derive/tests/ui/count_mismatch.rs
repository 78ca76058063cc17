use ancf_derive::interpolation;

interpolation! {
    pub struct TooFewMonomials {
        monomials: tensor(1, 1),
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
        dofs: [r, r_x],
    }
}

fn main() {}
