//! `interpolation!`: ANCF interpolations generated from their Ciarlet triple.
//!
//! A finite element interpolation is the triple (space, nodes, functionals):
//!
//! * the polynomial space `P = span{m_1, ..., m_M}` of monomials `ξ^p η^q ζ^r` in the
//!   reference coordinates `(ξ, η, ζ) ∈ [-1, 1]³`;
//! * nodes `(ξ_n, η_n, ζ_n)` (on the midplane `ζ = 0` unless given explicitly);
//! * at every node, the functionals that are degrees of freedom:
//!   `φ_j(u) = ∂^{a+b+c} u / ∂ξ^a ∂η^b ∂ζ^c` evaluated at the node.
//!
//! # The dual matrix
//!
//! With the functionals ordered node-major (node 0's functionals in declared order, then
//! node 1, ...), the *dual matrix* is `D[j][m] = φ_j(m_m)`. The declaration is
//! *unisolvent* exactly when `D` is square and invertible; then the nodal basis
//! `N_i = Σ_m C[i][m] m_m` with `φ_j(N_i) = δ_ij` is given by `C · Dᵀ = I`, i.e.
//! `C = (D⁻¹)ᵀ`. The macro builds `D` and inverts it in exact rational arithmetic at
//! compile time, and emits `C` both as exact fractions and as correctly rounded `f64`.
//! A non-unisolvent declaration (counts differ, duplicated monomials, or a singular `D`)
//! is a compile error; for a singular `D` the message names a nonzero polynomial of the
//! space that every functional annihilates.
//!
//! Derivatives are taken with respect to the *reference* coordinates; the runtime scaling
//! by the element's half extents is `ancf_core::interpolation::shape_derivatives`'s job.
//!
//! # Dropping degrees of freedom
//!
//! `drop: [r_xy]` removes functionals *after* the nodal basis of the full space has been
//! computed: the emitted shape functions are the full basis functions belonging to the
//! remaining degrees of freedom. The reduced element therefore equals the full element
//! with the dropped degrees of freedom held at zero. `MONOMIALS` stays the full list.
//!
//! # Grammar
//!
//! ```text
//! interpolation! {
//!     #[attrs] vis struct Name {
//!         monomials: sum,            // required
//!         nodes: [node, ...],        // required
//!         dofs: [functional, ...],   // required, applied at every node in this order
//!         drop: [functional, ...],   // optional
//!         name: "string",            // optional, defaults to the struct name
//!     }
//! }
//! sum        := product ('+' product)*                   // concatenation
//! product    := group ('*' group)*                       // all products, left outer
//! group      := '[' monomial, ... ']' | 'tensor' '(' p ',' q [',' r] ')' | factor
//! monomial   := factor ('*' factor)*
//! factor     := '1' | ('x' | 'y' | 'z') ['^' k]          // x, y, z denote ξ, η, ζ
//! node       := '(' coord ',' coord [',' coord] ')'      // ζ = 0 if omitted
//! coord      := ['-'] int ['/' int]
//! functional := 'r' | 'r_' ('x' | 'y' | 'z')+            // e.g. r_x, r_xy, r_zz
//! ```
//!
//! `tensor(p, q)` is `{ξ^i η^j : 0 ≤ i ≤ p, 0 ≤ j ≤ q}` with `j` in the outer loop and `i`
//! in the inner loop; `tensor(p, q, r)` likewise with the `ζ` exponent outermost.

mod linalg;
mod parse;

use num_rational::BigRational;
use num_traits::{One, ToPrimitive, Zero};
use parse::{functional_name, monomial_name, Monomial, Spec};
use proc_macro2::{Literal, TokenStream};
use quote::quote;
use syn::{Error, Result};

/// Declare an ANCF interpolation by its polynomial space, nodes and nodal functionals.
///
/// Expands to a unit struct implementing `ancf_core::interpolation::Interpolation`. See
/// the crate documentation for the grammar and the meaning of the generated constants.
#[proc_macro]
pub fn interpolation(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    let spec = syn::parse_macro_input!(input as Spec);
    expand(&spec).unwrap_or_else(Error::into_compile_error).into()
}

/// Derive `ancf_core::options::Documented` for a struct with named fields: its doc
/// comment and, per field, the TOML key (the field name, or its `#[serde(rename)]`), the
/// Rust type and the field's doc comment. The registry's option listings, `ancf variants`
/// and the generated scene reference read these, so an option is documented once, where it
/// is declared.
#[proc_macro_derive(Documented)]
pub fn documented(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    let item = syn::parse_macro_input!(input as syn::DeriveInput);
    expand_documented(&item)
        .unwrap_or_else(Error::into_compile_error)
        .into()
}

fn expand_documented(item: &syn::DeriveInput) -> Result<TokenStream> {
    let syn::Data::Struct(data) = &item.data else {
        return Err(Error::new_spanned(
            &item.ident,
            "Documented is derived for structs only",
        ));
    };
    let syn::Fields::Named(fields) = &data.fields else {
        return Err(Error::new_spanned(&item.ident, "Documented needs named fields"));
    };
    let mut entries = Vec::new();
    for f in &fields.named {
        let ident = f.ident.as_ref().expect("named field");
        let mut key = ident.to_string();
        for attr in f.attrs.iter().filter(|a| a.path().is_ident("serde")) {
            let _ = attr.parse_nested_meta(|meta| {
                if meta.path.is_ident("rename") {
                    let lit: syn::LitStr = meta.value()?.parse()?;
                    key = lit.value();
                } else if meta.input.peek(syn::Token![=]) {
                    let _: syn::Expr = meta.value()?.parse()?;
                }
                Ok(())
            });
        }
        let ty = &f.ty;
        let ty = quote!(#ty).to_string().replace(' ', "");
        let doc = doc_text(&f.attrs);
        entries.push(quote!(::ancf_core::options::FieldDoc { key: #key, ty: #ty, doc: #doc }));
    }
    let doc = doc_text(&item.attrs);
    let ident = &item.ident;
    let (impl_generics, ty_generics, where_clause) = item.generics.split_for_impl();
    Ok(quote! {
        impl #impl_generics ::ancf_core::options::Documented for #ident #ty_generics #where_clause {
            const DOC: &'static str = #doc;
            const FIELDS: &'static [::ancf_core::options::FieldDoc] = &[#(#entries),*];
        }
    })
}

/// The whole doc comment: lines trimmed, paragraphs kept (blank lines).
fn doc_text(attrs: &[syn::Attribute]) -> String {
    doc_lines(attrs)
        .iter()
        .map(|l| l.trim())
        .collect::<Vec<_>>()
        .join("\n")
        .trim()
        .to_string()
}

fn doc_lines(attrs: &[syn::Attribute]) -> Vec<String> {
    let mut lines = Vec::new();
    for attr in attrs.iter().filter(|a| a.path().is_ident("doc")) {
        if let syn::Meta::NameValue(nv) = &attr.meta {
            if let syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }) = &nv.value
            {
                lines.extend(s.value().lines().map(str::to_string));
            }
        }
    }
    lines
}

/// Validate the declaration, compute the nodal basis and emit the impl.
fn expand(spec: &Spec) -> Result<TokenStream> {
    let basis = nodal_basis(spec)?;
    let ident = &spec.ident;
    let (attrs, vis, name) = (&spec.attrs, &spec.vis, &spec.name);
    let description = doc_summary(attrs);
    let n_nodes = spec.nodes.len();
    let n_shape = basis.len();
    let n_dofs = Literal::usize_unsuffixed(3 * n_shape);
    let n_shape_lit = Literal::usize_unsuffixed(n_shape);

    let nodes = spec
        .nodes
        .iter()
        .map(|node| {
            let coords = node
                .iter()
                .map(|c| to_f64(c).map(float_tokens))
                .collect::<Option<Vec<_>>>()
                .ok_or_else(|| Error::new(ident.span(), "node coordinate out of f64 range"))?;
            Ok(quote!([#(#coords),*]))
        })
        .collect::<Result<Vec<_>>>()?;
    let dofs = basis.iter().map(|(node, f, _)| {
        let [dx, dy, dz] = f.map(Literal::u8_unsuffixed);
        quote!(::ancf_core::interpolation::NodalDof {
            node: #node,
            functional: ::ancf_core::interpolation::Functional { dx: #dx, dy: #dy, dz: #dz },
        })
    });
    let monomials = spec.monomials.iter().map(|m| {
        let [a, b, c] = m.exps.map(Literal::u8_unsuffixed);
        quote!([#a, #b, #c])
    });
    let mut coeffs = Vec::new();
    let mut exact = Vec::new();
    for (node, f, row) in &basis {
        for (c, m) in row.iter().zip(&spec.monomials) {
            let (Some(num), Some(den), Some(v)) = (c.numer().to_i64(), c.denom().to_i64(), to_f64(c)) else {
                return Err(Error::new(
                    ident.span(),
                    format!(
                        "coefficient {c} of monomial `{}` in the shape function of `{}` at \
                         node {node} does not fit in i64",
                        monomial_name(&m.exps),
                        functional_name(f),
                    ),
                ));
            };
            coeffs.push(float_tokens(v));
            let (num, den) = (int_tokens(num), int_tokens(den));
            exact.push(quote!((#num, #den)));
        }
    }

    Ok(quote! {
        #(#attrs)*
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
        #vis struct #ident;

        impl ::ancf_core::interpolation::Interpolation for #ident {
            const NAME: &'static str = #name;
            const DESCRIPTION: &'static str = #description;
            const N_NODES: usize = #n_nodes;
            const N_SHAPE: usize = #n_shape_lit;
            type Shapes = ::ancf_core::nalgebra::Const<#n_shape_lit>;
            type Dofs = ::ancf_core::nalgebra::Const<#n_dofs>;
            const NODES: &'static [[f64; 3]] = &[#(#nodes),*];
            const DOFS: &'static [::ancf_core::interpolation::NodalDof] = &[#(#dofs),*];
            const MONOMIALS: &'static [[u8; 3]] = &[#(#monomials),*];
            const COEFFS: &'static [f64] = &[#(#coeffs),*];
            const COEFFS_EXACT: &'static [(i64, i64)] = &[#(#exact),*];
        }
    })
}

/// The first paragraph of the declaration's doc comment, on one line: the variant's
/// description and reference, as listed by the registry and the scene reference.
fn doc_summary(attrs: &[syn::Attribute]) -> String {
    let mut out = String::new();
    for line in doc_lines(attrs) {
        let line = line.trim();
        if line.is_empty() {
            if !out.is_empty() {
                break;
            }
            continue;
        }
        if !out.is_empty() {
            out.push(' ');
        }
        out.push_str(line);
    }
    // Intra-doc links read as plain code outside rustdoc: "[`Shell8`]" → "`Shell8`".
    out.replace("[`", "`").replace("`]", "`")
}

/// One emitted shape function: its node, its functional, and its monomial coefficients.
type ShapeRow = (usize, [u8; 3], Vec<BigRational>);

/// Check unisolvency and return the nodal basis, node-major, with dropped dofs removed.
fn nodal_basis(spec: &Spec) -> Result<Vec<ShapeRow>> {
    let monomials: Vec<Monomial> = spec.monomials.iter().map(|m| m.exps).collect();
    let functionals: Vec<[u8; 3]> = spec.dofs.iter().map(|f| f.orders).collect();
    let ident_span = spec.ident.span();

    if spec.nodes.is_empty() || monomials.is_empty() || functionals.is_empty() {
        return Err(Error::new(
            ident_span,
            "`monomials`, `nodes` and `dofs` must not be empty",
        ));
    }
    let mut seen = std::collections::HashSet::new();
    for m in &spec.monomials {
        if !seen.insert(m.exps) {
            return Err(m.error(format!(
                "not unisolvent: duplicated monomial `{}` (the monomials must be distinct)",
                monomial_name(&m.exps)
            )));
        }
    }
    for (i, f) in spec.dofs.iter().enumerate() {
        if functionals[..i].contains(&f.orders) {
            return Err(Error::new(
                f.span,
                format!("duplicated functional `{}`", functional_name(&f.orders)),
            ));
        }
    }
    for (i, f) in spec.drop.iter().enumerate() {
        if !functionals.contains(&f.orders) {
            return Err(Error::new(
                f.span,
                format!(
                    "cannot drop `{}`: it is not in `dofs`",
                    functional_name(&f.orders)
                ),
            ));
        }
        if spec.drop[..i].iter().any(|g| g.orders == f.orders) {
            return Err(Error::new(f.span, "functional dropped twice"));
        }
    }
    if spec.drop.len() == functionals.len() {
        return Err(Error::new(ident_span, "`drop` removes every degree of freedom"));
    }
    let n_func = spec.nodes.len() * functionals.len();
    if n_func != monomials.len() {
        return Err(Error::new(
            spec.monomials_span,
            format!(
                "not unisolvent: {} monomials but {n_func} functionals ({} nodes × {} dofs); \
                 the dual matrix must be square",
                monomials.len(),
                spec.nodes.len(),
                functionals.len(),
            ),
        ));
    }

    let dual = linalg::dual_matrix(&monomials, &spec.nodes, &functionals);
    let inverse = linalg::invert(&dual).map_err(|singular| {
        Error::new(
            ident_span,
            format!(
                "not unisolvent: the dual matrix (functionals × monomials) is singular \
                 (rank {} of {}); the nonzero polynomial `{}` is annihilated by every \
                 degree of freedom",
                singular.rank,
                monomials.len(),
                polynomial_name(&singular.null_vector, &monomials),
            ),
        )
    })?;
    let coeffs = linalg::transpose(&inverse);

    let dropped: Vec<[u8; 3]> = spec.drop.iter().map(|f| f.orders).collect();
    let labels = (0..spec.nodes.len()).flat_map(|n| functionals.iter().map(move |&f| (n, f)));
    Ok(labels
        .zip(coeffs)
        .filter(|((_, f), _)| !dropped.contains(f))
        .map(|((n, f), row)| (n, f, row))
        .collect())
}

/// Render `Σ c_m m` for error messages, e.g. `1 + -1/2*x^2`.
fn polynomial_name(coeffs: &[BigRational], monomials: &[Monomial]) -> String {
    coeffs
        .iter()
        .zip(monomials)
        .filter(|(c, _)| !c.is_zero())
        .map(|(c, m)| match (c.is_one(), m == &[0, 0, 0]) {
            (true, _) => monomial_name(m),
            (false, true) => c.to_string(),
            (false, false) => format!("{c}*{}", monomial_name(m)),
        })
        .collect::<Vec<_>>()
        .join(" + ")
}

/// The correctly rounded `f64` of an exact rational, if finite.
fn to_f64(c: &BigRational) -> Option<f64> {
    c.to_f64().filter(|v| v.is_finite())
}

/// A float literal, with a separate `-` token for negative values. `v` must be finite.
fn float_tokens(v: f64) -> TokenStream {
    let lit = Literal::f64_unsuffixed(v.abs());
    if v.is_sign_negative() {
        quote!(-#lit)
    } else {
        quote!(#lit)
    }
}

/// An integer literal, with a separate `-` token for negative values.
fn int_tokens(v: i64) -> TokenStream {
    let lit = Literal::u64_unsuffixed(v.unsigned_abs());
    if v < 0 {
        quote!(-#lit)
    } else {
        quote!(#lit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn basis(src: &str) -> Result<Vec<ShapeRow>> {
        nodal_basis(&syn::parse_str::<Spec>(src)?)
    }

    #[test]
    fn bilinear_partition_of_unity() {
        let rows =
            basis("struct Q4 { monomials: tensor(1, 1), nodes: [(-1,-1),(1,-1),(1,1),(-1,1)], dofs: [r] }")
                .unwrap();
        // N_i = (1 ± ξ)(1 ± η)/4: constant coefficient 1/4 each.
        for (_, _, row) in &rows {
            assert_eq!(row[0], BigRational::new(1.into(), 4.into()));
        }
    }

    #[test]
    fn drop_keeps_full_basis_rows() {
        let full =
            basis("struct A { monomials: [1, x, x^2, x^3], nodes: [(-1, 0), (1, 0)], dofs: [r, r_x] }")
                .unwrap();
        let dropped = basis(
            "struct A { monomials: [1, x, x^2, x^3], nodes: [(-1, 0), (1, 0)], dofs: [r, r_x], \
             drop: [r_x] }",
        )
        .unwrap();
        assert_eq!(dropped, vec![full[0].clone(), full[2].clone()]);
    }

    #[test]
    fn errors_are_reported() {
        let q4 = "nodes: [(-1,-1),(1,-1),(1,1),(-1,1)]";
        let cases = [
            (
                format!("monomials: [1, x, y, x*y], {q4}, dofs: [r_x]"),
                "singular (rank 2 of 4)",
            ),
            (
                format!("monomials: [1, x, y], {q4}, dofs: [r]"),
                "3 monomials but 4 functionals",
            ),
            (
                format!("monomials: [1, x] * [1, x], {q4}, dofs: [r]"),
                "duplicated monomial `x`",
            ),
            (
                format!("monomials: [1], {q4}, dofs: [q]"),
                "unknown functional `q`",
            ),
            (
                format!("monomials: [1], {q4}, dofs: [r, r], "),
                "duplicated functional `r`",
            ),
            (
                format!("monomials: [1], {q4}, dofs: [r], drop: [r_x]"),
                "not in `dofs`",
            ),
            (
                format!("monomials: [1], {q4}, dofs: [r], drop: [r]"),
                "every degree of freedom",
            ),
            (
                format!("monomials: [1], {q4}, dofs: [r], dofs: [r]"),
                "duplicate key `dofs`",
            ),
            ("monomials: [1], nodes: [(0, 0)]".into(), "missing key `dofs`"),
            (
                "monomials: [1], dofs: [r], colour: 1".into(),
                "unknown key `colour`",
            ),
            (
                "monomials: [x^0], nodes: [(0, 0)], dofs: [r]".into(),
                "at least 1",
            ),
            (
                "monomials: [w], nodes: [(0, 0)], dofs: [r]".into(),
                "unknown variable `w`",
            ),
            (
                "monomials: [2], nodes: [(0, 0)], dofs: [r]".into(),
                "expected `1`",
            ),
            (
                "monomials: tensor(1), nodes: [(0, 0)], dofs: [r]".into(),
                "tensor(p, q)",
            ),
            (
                "monomials: [1], nodes: [(1/0, 0)], dofs: [r]".into(),
                "zero denominator",
            ),
            (
                "monomials: [1], nodes: [(0)], dofs: [r]".into(),
                "node coordinates",
            ),
            (
                "monomials: [x^200] * [x^100], nodes: [(0, 0)], dofs: [r]".into(),
                "exceeds 255",
            ),
            (
                "monomials: [], nodes: [(0, 0)], dofs: [r]".into(),
                "must not be empty",
            ),
        ];
        for (body, expected) in cases {
            let err = basis(&format!("struct A {{ {body} }}")).unwrap_err().to_string();
            assert!(err.contains(expected), "`{body}`: got `{err}`");
        }
    }
}
