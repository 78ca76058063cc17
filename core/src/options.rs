//! Self-documenting option structs: `#[derive(ancf_derive::Documented)]` records a
//! struct's doc comment and, per field, its key, type and doc comment, so that option
//! listings (`ancf variants`, the scene reference `docs/scenes.md`) are generated from the
//! declarations and cannot drift from them.

/// One documented field of an options struct.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldDoc {
    /// The key in scene files (the field name or its `serde` rename).
    pub key: &'static str,
    /// The Rust type as written in the declaration.
    pub ty: &'static str,
    /// The field's doc comment (lines joined with `\n`).
    pub doc: &'static str,
}

/// A struct whose fields are documented by `#[derive(ancf_derive::Documented)]`.
pub trait Documented {
    /// The struct's doc comment.
    const DOC: &'static str;
    /// Its fields in declaration order.
    const FIELDS: &'static [FieldDoc];
}
