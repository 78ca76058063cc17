use ancf_derive::interpolation;

interpolation! {
    pub struct Twice {
        monomials: [1, x, y, x*y] + [y*x],
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1), (0, 0)],
        dofs: [r],
    }
}

fn main() {}
