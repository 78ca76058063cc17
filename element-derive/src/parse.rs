//! Parsing of the `interpolation!` input into a [`Spec`].
//!
//! Every malformed input becomes a [`syn::Error`] carrying the span of the offending
//! tokens; nothing here panics.

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Zero};
use proc_macro2::Span;
use syn::parse::{Parse, ParseStream};
use syn::punctuated::Punctuated;
use syn::{bracketed, parenthesized, token, Attribute, Error, Ident, LitInt, LitStr, Result, Token};

/// Exponents `(a, b, c)` of the monomial `ξ^a η^b ζ^c`.
pub type Monomial = [u8; 3];

/// Derivative orders `(dx, dy, dz)` of a nodal functional.
pub type Functional = [u8; 3];

/// A monomial together with the first and last span of the tokens that produced it.
#[derive(Clone, Debug)]
pub struct SpannedMonomial {
    pub exps: Monomial,
    pub span: (Span, Span),
}

impl SpannedMonomial {
    /// An error pointing at the tokens that produced this monomial.
    pub fn error(&self, msg: impl std::fmt::Display) -> Error {
        let tokens: proc_macro2::TokenStream = [Ident::new("a", self.span.0), Ident::new("b", self.span.1)]
            .into_iter()
            .map(proc_macro2::TokenTree::from)
            .collect();
        Error::new_spanned(tokens, msg)
    }
}

/// A functional together with the span of its name.
#[derive(Clone, Debug)]
pub struct SpannedFunctional {
    pub orders: Functional,
    pub span: Span,
}

/// The parsed declaration of one interpolation.
pub struct Spec {
    pub attrs: Vec<Attribute>,
    pub vis: syn::Visibility,
    pub ident: Ident,
    pub name: String,
    /// Span of the `monomials` key.
    pub monomials_span: Span,
    pub monomials: Vec<SpannedMonomial>,
    pub nodes: Vec<[BigRational; 3]>,
    pub dofs: Vec<SpannedFunctional>,
    pub drop: Vec<SpannedFunctional>,
}

/// Render a monomial in the input syntax: `1`, `x^2*y`, `x*y*z`.
pub fn monomial_name(m: &Monomial) -> String {
    let factors: Vec<String> = ["x", "y", "z"]
        .iter()
        .zip(m)
        .filter(|(_, &k)| k > 0)
        .map(|(v, &k)| if k == 1 { v.to_string() } else { format!("{v}^{k}") })
        .collect();
    if factors.is_empty() {
        "1".into()
    } else {
        factors.join("*")
    }
}

/// Render a functional in the input syntax: `r`, `r_x`, `r_xy`, ...
pub fn functional_name(f: &Functional) -> String {
    if f.iter().all(|&k| k == 0) {
        return "r".into();
    }
    let mut s = String::from("r_");
    for (v, &k) in ["x", "y", "z"].iter().zip(f) {
        s.push_str(&v.repeat(k as usize));
    }
    s
}

impl Parse for Spec {
    fn parse(input: ParseStream) -> Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let vis = input.parse()?;
        input.parse::<Token![struct]>()?;
        let ident: Ident = input.parse()?;
        let body;
        syn::braced!(body in input);
        if !input.is_empty() {
            return Err(input.error("unexpected tokens after the struct body"));
        }

        let mut name = None;
        let mut monomials = None;
        let mut nodes = None;
        let mut dofs = None;
        let mut drop = None;
        while !body.is_empty() {
            let key: Ident = body.parse()?;
            body.parse::<Token![:]>()?;
            let duplicate = || Error::new(key.span(), format!("duplicate key `{key}`"));
            match key.to_string().as_str() {
                "name" if name.is_none() => name = Some(body.parse::<LitStr>()?.value()),
                "monomials" if monomials.is_none() => monomials = Some((key.span(), parse_sum(&body)?)),
                "nodes" if nodes.is_none() => nodes = Some(parse_list(&body, parse_node)?),
                "dofs" if dofs.is_none() => dofs = Some(parse_list(&body, parse_functional)?),
                "drop" if drop.is_none() => drop = Some(parse_list(&body, parse_functional)?),
                "name" | "monomials" | "nodes" | "dofs" | "drop" => return Err(duplicate()),
                _ => {
                    return Err(Error::new(
                        key.span(),
                        format!(
                            "unknown key `{key}`; expected one of `monomials`, `nodes`, `dofs`, \
                             `drop`, `name`"
                        ),
                    ))
                }
            }
            if !body.is_empty() {
                body.parse::<Token![,]>()?;
            }
        }

        let missing = |k: &str| Error::new(ident.span(), format!("missing key `{k}`"));
        let (monomials_span, monomials) = monomials.ok_or_else(|| missing("monomials"))?;
        let nodes = nodes.ok_or_else(|| missing("nodes"))?;
        let dofs = dofs.ok_or_else(|| missing("dofs"))?;
        Ok(Spec {
            attrs,
            vis,
            name: name.unwrap_or_else(|| ident.to_string()),
            ident,
            monomials_span,
            monomials,
            nodes,
            dofs,
            drop: drop.unwrap_or_default(),
        })
    }
}

/// `[item, item, ...]` with an optional trailing comma.
fn parse_list<T>(input: ParseStream, item: fn(ParseStream) -> Result<T>) -> Result<Vec<T>> {
    let content;
    bracketed!(content in input);
    Ok(Punctuated::<T, Token![,]>::parse_terminated_with(&content, item)?
        .into_iter()
        .collect())
}

/// `sum := product ('+' product)*`: concatenation of groups.
fn parse_sum(input: ParseStream) -> Result<Vec<SpannedMonomial>> {
    let mut out = parse_product(input)?;
    while input.peek(Token![+]) {
        input.parse::<Token![+]>()?;
        out.extend(parse_product(input)?);
    }
    Ok(out)
}

/// `product := group ('*' group)*`: all pairwise products, left factor in the outer loop.
fn parse_product(input: ParseStream) -> Result<Vec<SpannedMonomial>> {
    let mut out = parse_group(input)?;
    while input.peek(Token![*]) {
        input.parse::<Token![*]>()?;
        let rhs = parse_group(input)?;
        let mut prod = Vec::with_capacity(out.len() * rhs.len());
        for a in &out {
            for b in &rhs {
                let span = (a.span.0, b.span.1);
                prod.push(SpannedMonomial {
                    exps: mul_exps(&a.exps, &b.exps, span.1)?,
                    span,
                });
            }
        }
        out = prod;
    }
    Ok(out)
}

/// `group := '[' monomial, ... ']' | 'tensor' '(' p, q [, r] ')' | factor`.
fn parse_group(input: ParseStream) -> Result<Vec<SpannedMonomial>> {
    if input.peek(token::Bracket) {
        return parse_list(input, parse_monomial);
    }
    if input.fork().parse::<Ident>().is_ok_and(|id| id == "tensor") {
        let kw: Ident = input.parse()?;
        let content;
        let paren = parenthesized!(content in input);
        let span = (kw.span(), paren.span.close());
        let degrees = Punctuated::<LitInt, Token![,]>::parse_terminated(&content)?;
        if !(2..=3).contains(&degrees.len()) {
            return Err(Error::new(
                kw.span(),
                "expected `tensor(p, q)` or `tensor(p, q, r)`",
            ));
        }
        let mut deg = [0u8; 3];
        for (d, lit) in deg.iter_mut().zip(&degrees) {
            *d = lit.base10_parse()?;
        }
        let mut out = Vec::new();
        for k in 0..=deg[2] {
            for j in 0..=deg[1] {
                for i in 0..=deg[0] {
                    out.push(SpannedMonomial {
                        exps: [i, j, k],
                        span,
                    });
                }
            }
        }
        return Ok(out);
    }
    Ok(vec![parse_factor(input)?])
}

/// `monomial := factor ('*' factor)*`.
fn parse_monomial(input: ParseStream) -> Result<SpannedMonomial> {
    let mut m = parse_factor(input)?;
    while input.peek(Token![*]) {
        input.parse::<Token![*]>()?;
        let f = parse_factor(input)?;
        m.exps = mul_exps(&m.exps, &f.exps, f.span.1)?;
        m.span.1 = f.span.1;
    }
    Ok(m)
}

/// `factor := '1' | ('x' | 'y' | 'z') ['^' k]`.
fn parse_factor(input: ParseStream) -> Result<SpannedMonomial> {
    if input.peek(LitInt) {
        let lit: LitInt = input.parse()?;
        if lit.base10_digits() != "1" {
            return Err(Error::new(lit.span(), "expected `1` or a power of `x`, `y`, `z`"));
        }
        return Ok(SpannedMonomial {
            exps: [0; 3],
            span: (lit.span(), lit.span()),
        });
    }
    let var: Ident = input
        .parse()
        .map_err(|e| Error::new(e.span(), "expected a monomial: `1`, `x`, `y`, `z`, `x^2`, ..."))?;
    let axis = match var.to_string().as_str() {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        _ => {
            return Err(Error::new(
                var.span(),
                format!("unknown variable `{var}`; monomials use `x`, `y`, `z`"),
            ))
        }
    };
    let mut power = 1u8;
    let mut last = var.span();
    if input.peek(Token![^]) {
        input.parse::<Token![^]>()?;
        let lit: LitInt = input.parse()?;
        last = lit.span();
        power = lit.base10_parse()?;
        if power == 0 {
            return Err(Error::new(lit.span(), "exponent must be at least 1"));
        }
    }
    let mut exps = [0; 3];
    exps[axis] = power;
    Ok(SpannedMonomial {
        exps,
        span: (var.span(), last),
    })
}

fn mul_exps(a: &Monomial, b: &Monomial, span: Span) -> Result<Monomial> {
    let mut out = [0; 3];
    for i in 0..3 {
        out[i] = a[i]
            .checked_add(b[i])
            .ok_or_else(|| Error::new(span, "monomial exponent exceeds 255"))?;
    }
    Ok(out)
}

/// `node := '(' coord ',' coord [',' coord] ')'`; ζ defaults to 0.
fn parse_node(input: ParseStream) -> Result<[BigRational; 3]> {
    let content;
    let paren = parenthesized!(content in input);
    let coords = Punctuated::<BigRationalLit, Token![,]>::parse_terminated(&content)?;
    let mut out = [BigRational::zero(), BigRational::zero(), BigRational::zero()];
    if !(2..=3).contains(&coords.len()) {
        return Err(Error::new(
            paren.span.join(),
            "expected node coordinates `(ξ, η)` or `(ξ, η, ζ)`",
        ));
    }
    for (o, c) in out.iter_mut().zip(coords) {
        *o = c.0;
    }
    Ok(out)
}

/// A coordinate literal: `[-]n` or `[-]n/d`.
struct BigRationalLit(BigRational);

impl Parse for BigRationalLit {
    fn parse(input: ParseStream) -> Result<Self> {
        let negative = input.parse::<Option<Token![-]>>()?.is_some();
        let num: LitInt = input.parse()?;
        let mut den = BigInt::one();
        if input.peek(Token![/]) {
            input.parse::<Token![/]>()?;
            let lit: LitInt = input.parse()?;
            den = lit.base10_parse()?;
            if den.is_zero() {
                return Err(Error::new(lit.span(), "zero denominator"));
            }
        }
        let num: BigInt = num.base10_parse()?;
        let value = BigRational::new(num, den);
        Ok(Self(if negative { -value } else { value }))
    }
}

/// A functional name: `r`, or `r_` followed by the letters `x`, `y`, `z` (in any order),
/// each letter adding one derivative order in that direction.
fn parse_functional(input: ParseStream) -> Result<SpannedFunctional> {
    let id: Ident = input.parse()?;
    let s = id.to_string();
    let unknown = || {
        Error::new(
            id.span(),
            format!(
                "unknown functional `{s}`; expected `r` or `r_` followed by the letters \
                 `x`, `y`, `z` (e.g. `r_x`, `r_xy`, `r_zz`)"
            ),
        )
    };
    let letters = match s.as_str() {
        "r" => "",
        _ => s
            .strip_prefix("r_")
            .filter(|l| !l.is_empty())
            .ok_or_else(unknown)?,
    };
    let mut orders = [0u8; 3];
    for c in letters.chars() {
        let axis = match c {
            'x' => 0,
            'y' => 1,
            'z' => 2,
            _ => return Err(unknown()),
        };
        orders[axis] = orders[axis].checked_add(1).ok_or_else(unknown)?;
    }
    Ok(SpannedFunctional {
        orders,
        span: id.span(),
    })
}
