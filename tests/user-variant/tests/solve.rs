//! The user's variant and EAS space solve a cantilever scene through the library API
//! (`SceneFile::build_with` on the extended registry) exactly as the built-in `shell4` with
//! `yamashita5` does, and a space of a size the standard ones lack builds and solves.

use ancf::run::solve;
use ancf::scene::SceneFile;
use ancf_user_variant::registry;
use std::path::Path;

fn scene(variant: &str, eas: &str) -> SceneFile {
    let text = format!(
        r#"
[geometry]
kind = "rectangle"
lx = 1.0
ly = 0.1
thickness = 0.01

[mesh]
nx = 8
ny = 2

[element]
variant = "{variant}"
energy = "continuum"
ans_shear = true
thickness_ans = true
eas = "{eas}"

[material]
young = 2.1e11
poisson = 0.3

[[support]]
at = "west"
kinds = ["all"]

[[load]]
kind = "line"
at = "east"
force_per_length = [0.0, 0.0, -10.0]

[output]
points = ["ne"]
vtu = false
"#
    );
    SceneFile::parse(Path::new("user.toml"), text).expect("valid scene")
}

fn tip(variant: &str, eas: &str) -> f64 {
    let registry = registry().expect("the user's names are new");
    let file = scene(variant, eas);
    let built = file.build_with(&registry).unwrap_or_else(|e| panic!("{e}"));
    let (r, _) = solve(&file, &built, 0.0, None);
    assert!(r.converged, "{variant} {eas}: {:?}", r.error);
    r.points["ne"].displacement[2]
}

#[test]
fn user_variant_and_eas_space_equal_the_builtin_ones() {
    let user = tip("my-shell4", "my-eas5");
    let builtin = tip("shell4", "yamashita5");
    assert_eq!(
        user.to_bits(),
        builtin.to_bits(),
        "user {user:e}, built-in {builtin:e}"
    );
    // And the physics: a narrow strip (b/L = 0.1, free long edges) under a tip force
    // P = 1 N bends as an Euler–Bernoulli beam, P L³ / (3 E I), I = b h³/12; the coarse
    // 8 × 2 bilinear ANS + EAS mesh measures 1.9 % stiffer, asserted within 2.5 %.
    let (e, b, h, p, l) = (2.1e11, 0.1, 0.01, 1.0, 1.0);
    let i = b * h * h * h / 12.0;
    let beam = p * l * l * l / (3.0 * e * i);
    assert!(
        (-user / beam - 1.0).abs() < 0.025,
        "tip {user:e} vs beam {beam:e}"
    );
}

#[test]
fn a_user_space_of_a_new_size_builds_and_solves() {
    let w = tip("my-shell4", "my-inplane4");
    assert!(w < 0.0 && w.is_finite());
    let unknown = registry().unwrap();
    let e = scene("my-shell4", "my-eas7")
        .build_with(&unknown)
        .err()
        .expect("unknown space");
    assert!(e.to_string().contains("unknown EAS space \"my-eas7\""), "{e}");
    // Registering a name twice is refused.
    let mut r = registry().unwrap();
    assert!(r.register_eas(ancf_user_variant::MY_EAS).is_err());
}
