//! Documentation generated from the registry and the option declarations: the listing of
//! `ancf variants`, the commented starting scene of `ancf init` and the scene-format
//! reference `docs/scenes.md` (`ancf reference`; a test fails when the file is stale).

use crate::scene::{
    AnalysisSpec, GeometrySpec, LoadSpec, MaterialSpec, MeshSpec, OutputSpec, Scene, SupportSpec,
};
use ancf_core::options::{Documented, FieldDoc};
use ancf_elements::registry::{Registry, RegistryError, Variant};
use ancf_solvers::NewtonOptions;
use std::fmt::Write;

/// A JSON value written as TOML (inline tables and arrays), for defaults and examples.
pub fn toml_literal(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => "(unset)".into(),
        serde_json::Value::Bool(b) => b.to_string(),
        serde_json::Value::Number(n) => n.to_string(),
        serde_json::Value::String(s) => format!("\"{s}\""),
        serde_json::Value::Array(a) => {
            format!("[{}]", a.iter().map(toml_literal).collect::<Vec<_>>().join(", "))
        }
        serde_json::Value::Object(o) => format!(
            "{{ {} }}",
            o.iter()
                .map(|(k, v)| format!("{k} = {}", toml_literal(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A doc comment on one line (paragraph breaks become spaces).
fn one_line(doc: &str) -> String {
    doc.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn functionals(v: &dyn Variant) -> String {
    v.functionals()
        .iter()
        .map(|f| f.name())
        .collect::<Vec<_>>()
        .join(", ")
}

fn default_of(v: &dyn Variant, key: &str) -> String {
    toml_literal(v.default_options().get(key).unwrap_or(&serde_json::Value::Null))
}

/// The listing of `ancf variants`: every registered variant with its nodes, nodal
/// vectors, family, options (defaults and meaning) and reference; then the EAS spaces.
pub fn variants_text(registry: &Registry) -> String {
    let mut s = String::new();
    let mut family = "";
    for v in registry.variants() {
        if v.family() != family {
            if !family.is_empty() {
                let _ = writeln!(s);
            }
            family = v.family();
            let _ = writeln!(s, "family {family}: {}", v.family_description());
            let _ = writeln!(s, "  options (in [element], besides variant):");
            for f in v.option_fields() {
                let _ = writeln!(
                    s,
                    "    {} (default {}): {}",
                    f.key,
                    default_of(v, f.key),
                    one_line(f.doc)
                );
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(
            s,
            "  {:<10} {:>2} nodes, nodal {}: {}",
            v.name(),
            v.nodes().len(),
            functionals(v),
            v.description()
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "EAS spaces (eas = \"…\" with energy = \"continuum\"):");
    for e in registry.eas_spaces() {
        let _ = writeln!(s, "  {:<16} {:>2} parameters: {}", e.name, e.len(), e.description);
    }
    s
}

/// A commented starting scene for a variant: a cantilever strip clamped at `x = 0` with a
/// tip load, every option of the variant's family listed (commented) with its default and
/// meaning. Its output passes `ancf check` for every registered variant (test).
pub fn init_scene(registry: &Registry, variant: &str) -> Result<String, RegistryError> {
    let v = registry.get(variant)?;
    let mut s = String::new();
    let _ = writeln!(s, "# A starting scene for {} ({}).", v.name(), v.description());
    let _ = writeln!(
        s,
        "# Every field is documented in docs/scenes.md; `ancf variants` lists the variants."
    );
    let _ = writeln!(
        s,
        "# A cantilever strip clamped at x = 0 under a tip load; check it with `ancf check`."
    );
    let _ = writeln!(s, "title = \"cantilever strip, {}\"", v.name());
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "[geometry]\nkind = \"rectangle\"\nlx = 1.0\nly = 0.1\nthickness = 0.01\n"
    );
    let _ = writeln!(s, "[mesh]\nnx = 8\nny = 1\n");
    let _ = writeln!(s, "[element]\nvariant = \"{}\"", v.name());
    let _ = writeln!(
        s,
        "# The options of the {} family, shown with their defaults:",
        v.family()
    );
    for f in v.option_fields() {
        for line in textwrap(&one_line(f.doc), 86) {
            let _ = writeln!(s, "#   {line}");
        }
        let d = v
            .default_options()
            .get(f.key)
            .cloned()
            .unwrap_or(serde_json::Value::Null);
        if d.is_null() {
            let _ = writeln!(s, "# {} = …", f.key);
        } else {
            let _ = writeln!(s, "# {} = {}", f.key, toml_literal(&d));
        }
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "[material]\nyoung = 2.1e11\npoisson = 0.3\n");
    let _ = writeln!(s, "# Clamped end: every nodal vector of the west edge fixed.");
    let _ = writeln!(s, "[[support]]\nat = \"west\"\nkinds = [\"all\"]\n");
    let _ = writeln!(
        s,
        "[[load]]\nkind = \"line\"\nat = \"east\"\nforce_per_length = [0.0, 0.0, -10.0]\n"
    );
    let _ = writeln!(s, "[analysis]\nkind = \"static\"\n");
    let _ = writeln!(s, "[output]\npoints = [\"ne\", \"se\"]\nvtu = true");
    Ok(s)
}

fn textwrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split_whitespace() {
        let last = lines.last_mut().expect("one line");
        if !last.is_empty() && last.len() + 1 + word.len() > width {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}

fn section<T: Documented>(s: &mut String, heading: &str) {
    let _ = writeln!(s, "## {heading}\n");
    if !T::DOC.is_empty() {
        let _ = writeln!(s, "{}\n", one_line(T::DOC));
    }
    fields_table(s, T::FIELDS, |_| String::new());
}

fn fields_table(s: &mut String, fields: &[FieldDoc], default: impl Fn(&str) -> String) {
    let _ = writeln!(s, "| key | type | default | meaning |\n|---|---|---|---|");
    for f in fields {
        let ty =
            f.ty.replace("Spanned<", "")
                .replace('>', "")
                .replace("Option<", "");
        let ty = ty.trim_end_matches('>').replace("Vec<", "list of ");
        let _ = writeln!(
            s,
            "| `{}` | `{}` | {} | {} |",
            f.key,
            ty,
            default(f.key),
            one_line(f.doc).replace('|', "\\|")
        );
    }
    let _ = writeln!(s);
}

/// The scene-format reference, `docs/scenes.md`, generated from the scene declarations,
/// the registry's variants, families and EAS spaces, and their doc comments.
pub fn scene_reference(registry: &Registry) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Scene files\n\n<!-- Generated by `ancf reference > docs/scenes.md` from the scene declarations and the \
         variant registry; a test fails when this file is stale. -->\n"
    );
    let _ = writeln!(s, "{}\n", one_line(Scene::DOC));
    let _ = writeln!(
        s,
        "A scene is a TOML file; unknown or missing fields are errors that name the field and the line. \
         `ancf init --variant V` writes a commented starting scene, `ancf check SCENE` validates one.\n"
    );
    fields_table(&mut s, Scene::FIELDS, |_| String::new());
    section::<GeometrySpec>(&mut s, "`[geometry]`");
    section::<MeshSpec>(&mut s, "`[mesh]`");
    let _ = writeln!(s, "## `[element]`\n");
    let _ = writeln!(
        s,
        "`variant` names a registered variant; the other keys are the options of its family (anything else is \
         an error that lists the family's options).\n"
    );
    let _ = writeln!(
        s,
        "| variant | family | nodes | nodal vectors | description |\n|---|---|---|---|---|"
    );
    for v in registry.variants() {
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} |",
            v.name(),
            v.family(),
            v.nodes().len(),
            functionals(v),
            v.description()
        );
    }
    let _ = writeln!(s);
    let mut seen: Vec<&str> = Vec::new();
    for v in registry.variants() {
        if seen.contains(&v.family()) {
            continue;
        }
        seen.push(v.family());
        let _ = writeln!(
            s,
            "### Options of the `{}` family\n\n{}\n",
            v.family(),
            v.family_description()
        );
        fields_table(&mut s, v.option_fields(), |k| format!("`{}`", default_of(v, k)));
    }
    let _ = writeln!(
        s,
        "### EAS spaces\n\n| `eas` | parameters | description |\n|---|---|---|"
    );
    for e in registry.eas_spaces() {
        let _ = writeln!(s, "| `{}` | {} | {} |", e.name, e.len(), e.description);
    }
    let _ = writeln!(s);
    section::<MaterialSpec>(&mut s, "`[material]`");
    section::<SupportSpec>(&mut s, "`[[support]]`");
    section::<LoadSpec>(&mut s, "`[[load]]`");
    section::<crate::scene::ConstraintSpec>(&mut s, "`[[constraint]]`");
    section::<AnalysisSpec>(&mut s, "`[analysis]`");
    let _ = writeln!(
        s,
        "### `[analysis.newton]`\n\nThe fields of `ancf_solvers::NewtonOptions` (see its documentation), with their \
         defaults:\n\n```toml\n[analysis.newton]"
    );
    if let Ok(serde_json::Value::Object(o)) = serde_json::to_value(NewtonOptions::default()) {
        for (k, v) in &o {
            if !v.is_object() {
                let _ = writeln!(s, "{k} = {}", toml_literal(v));
            }
        }
        for (k, v) in &o {
            if let serde_json::Value::Object(inner) = v {
                let _ = writeln!(s, "\n[analysis.newton.{k}]");
                for (ik, iv) in inner {
                    let _ = writeln!(s, "{ik} = {}", toml_literal(iv));
                }
            }
        }
    }
    let _ = writeln!(s, "```\n");
    let _ = writeln!(
        s,
        "### `[analysis.eigen]`\n\nWith `kind = \"eigen\"`: the fields of `ancf_solvers::eigen::EigenOptions` (see its \
         documentation), with their defaults (`shift` omitted: the lowest modes):\n\n```toml\n[analysis.eigen]"
    );
    if let Ok(serde_json::Value::Object(o)) =
        serde_json::to_value(ancf_solvers::eigen::EigenOptions::default())
    {
        for (k, v) in o.iter().filter(|(_, v)| !v.is_null()) {
            let _ = writeln!(s, "{k} = {}", toml_literal(v));
        }
    }
    let _ = writeln!(s, "```\n");
    let _ = writeln!(
        s,
        "### `[analysis.dynamic]`\n\nWith `kind = \"dynamic\"`: the fields of `ancf_solvers::dynamics::DynamicsOptions` \
         (see its documentation), with their defaults; `scheme` is `generalized_alpha` or `energy_momentum` \
         (`ancf_solvers::energy_momentum`: momenta conserved exactly, no constraints):\n\n```toml\n[analysis.dynamic]"
    );
    if let Ok(serde_json::Value::Object(o)) =
        serde_json::to_value(ancf_solvers::dynamics::DynamicsOptions::default())
    {
        for (k, v) in o.iter().filter(|(_, v)| !v.is_null()) {
            let _ = writeln!(s, "{k} = {}", toml_literal(v));
        }
    }
    let _ = writeln!(s, "```\n");
    let _ = writeln!(
        s,
        "Adaptive steps (generalized-α; `ancf_solvers::dynamics::AdaptiveStepping`): `time_step` is then the \
         first step, each step's local error estimate `(β − 1/6) h² (a_{{n+1}} − a_n)` must stay below `tolerance` \
         times the largest displacement from the reference configuration plus `absolute_tolerance` (in the units of the unknowns; for \
         a body starting at rest in its reference configuration), else the step is repeated smaller:\n\n```toml\n\
         [analysis.dynamic.adaptive]\ntolerance = 1e-4   # required, in (0, 1)\n\
         absolute_tolerance = 0.0   # default 0\n\
         min_step = 1e-6    # s; default time_step / 1000\nmax_step = 0.1     # s; default end_time / 10\n```\n"
    );
    section::<crate::ale_run::AleSpec>(&mut s, "`[analysis.ale]`");
    let _ = writeln!(
        s,
        "With `kind = \"ale\"`: `integrator` holds the fields of `ancf_solvers::lagrangian::LagrangianOptions` \
         (generalized-α for coordinate-dependent inertia; see its documentation), with their defaults:\n\n\
         ```toml\n[analysis.ale.integrator]"
    );
    if let Ok(serde_json::Value::Object(o)) =
        serde_json::to_value(ancf_solvers::lagrangian::LagrangianOptions::default())
    {
        for (k, v) in &o {
            let _ = writeln!(s, "{k} = {}", toml_literal(v));
        }
    }
    let _ = writeln!(s, "```\n");
    section::<OutputSpec>(&mut s, "`[output]`");
    let _ = writeln!(s, "{}", crate::stress_output::REFERENCE);
    s
}
