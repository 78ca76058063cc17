use ancf_derive::interpolation;

interpolation! {
    pub struct Typo {
        monomials: tensor(1, 1),
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
        dofs: [r_w],
    }
}

fn main() {}
