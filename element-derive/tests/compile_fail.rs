//! Compile-time behaviour of `interpolation!`: bad declarations are rejected with clear
//! messages, and the documented examples expand to working `Interpolation` impls.

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
    t.pass("tests/pass/*.rs");
}
