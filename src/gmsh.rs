//! Reading Gmsh meshes: the MSH 4.1 ASCII format (`$MeshFormat`, `$PhysicalNames`,
//! `$Entities`, `$Nodes`, `$Elements`; other sections are skipped) with 4-, 8- and 9-node
//! quadrilaterals (Gmsh element types 3, 16, 10) and physical groups as named node sets.
//!
//! A physical group of any dimension becomes the node set of its name (`$PhysicalNames`;
//! `physical-<tag>` for an unnamed group): the nodes of the elements of the entities that
//! carry it (points, lines or quadrilaterals); a group of a single node is also a point.
//! Lines (types 1, 8) and points (type 15) only define groups. Triangles, volumes and the
//! older formats are refused with the reason. (The `mshio` crate reads the same format but
//! skips `$PhysicalNames`, which this reader needs, so the few sections are parsed here.)

use std::collections::{BTreeMap, BTreeSet};

/// A quadrilateral shell mesh read from a `.msh` file.
#[derive(Clone, Debug, PartialEq)]
pub struct GmshMesh {
    /// Node positions (nodes numbered from 0 in the file's order).
    pub nodes: Vec<[f64; 3]>,
    /// Each quadrilateral's nodes in Gmsh's order (corners counter-clockwise, midsides
    /// south, east, north, west, centre), and its element tag in the file.
    pub quads: Vec<(usize, Vec<usize>)>,
    /// Physical groups by name: their nodes, sorted.
    pub node_sets: BTreeMap<String, Vec<usize>>,
}

/// The name of a Gmsh element type.
fn type_name(t: i64) -> String {
    match t {
        1 => "2-node line".into(),
        2 => "3-node triangle".into(),
        3 => "4-node quadrilateral".into(),
        4 => "4-node tetrahedron".into(),
        5 => "8-node hexahedron".into(),
        8 => "3-node line".into(),
        9 => "6-node triangle".into(),
        10 => "9-node quadrilateral".into(),
        15 => "1-node point".into(),
        16 => "8-node quadrilateral".into(),
        other => format!("element type {other}"),
    }
}

/// Nodes per element of the types read.
fn nodes_of_type(t: i64) -> Option<usize> {
    match t {
        15 => Some(1),
        1 => Some(2),
        8 => Some(3),
        3 => Some(4),
        16 => Some(8),
        10 => Some(9),
        _ => None,
    }
}

struct Lines<'a> {
    lines: Vec<(usize, &'a str)>,
    at: usize,
}

impl<'a> Lines<'a> {
    fn next(&mut self, what: &str) -> Result<(usize, &'a str), String> {
        let l = self
            .lines
            .get(self.at)
            .copied()
            .ok_or_else(|| format!("the file ends inside {what}"))?;
        self.at += 1;
        Ok(l)
    }
    /// The next line as numbers.
    fn numbers<T: std::str::FromStr>(
        &mut self,
        what: &str,
        at_least: usize,
    ) -> Result<(usize, Vec<T>), String> {
        let (n, l) = self.next(what)?;
        let v: Result<Vec<T>, _> = l.split_whitespace().map(str::parse).collect();
        match v {
            Ok(v) if v.len() >= at_least => Ok((n, v)),
            _ => Err(format!(
                "line {n}: {what}: expected at least {at_least} numbers, found \"{l}\""
            )),
        }
    }
}

/// Parse the text of a `.msh` file (see the module docs).
pub fn parse(text: &str) -> Result<GmshMesh, String> {
    let mut lines = Lines {
        lines: text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty())
            .collect(),
        at: 0,
    };
    let mut names: BTreeMap<(i64, i64), String> = BTreeMap::new();
    // (dim, entity tag) → physical tags.
    let mut entity_groups: BTreeMap<(i64, i64), Vec<i64>> = BTreeMap::new();
    let mut node_index: BTreeMap<i64, usize> = BTreeMap::new();
    let mut nodes: Vec<[f64; 3]> = Vec::new();
    // (dim, entity tag, element tag, node tags, type).
    let mut elements: Vec<(i64, i64, i64, Vec<i64>, i64)> = Vec::new();
    let mut format_seen = false;
    let (mut nodes_seen, mut elements_seen) = (false, false);
    while lines.at < lines.lines.len() {
        let (n, header) = lines.next("the file")?;
        let Some(section) = header.strip_prefix('$') else {
            return Err(format!(
                "line {n}: expected a section header ($MeshFormat, $Nodes, …), found \"{header}\""
            ));
        };
        if !format_seen && section != "MeshFormat" {
            return Err(format!(
                "line {n}: a .msh file starts with $MeshFormat, found ${section}"
            ));
        }
        let end = format!("$End{section}");
        match section {
            "MeshFormat" => {
                let (n, l) = lines.next("$MeshFormat")?;
                let f: Vec<&str> = l.split_whitespace().collect();
                let version = f.first().copied().unwrap_or("");
                if !version.starts_with("4.") {
                    return Err(format!(
                        "line {n}: MSH format version {version}: ancf reads version 4.1 ASCII (in Gmsh: \
                         Mesh.MshFileVersion = 4.1, or File > Export > Version 4 ASCII)"
                    ));
                }
                if f.get(1) != Some(&"0") {
                    return Err(format!(
                        "line {n}: a binary .msh file: ancf reads the ASCII format (Mesh.Binary = 0)"
                    ));
                }
                format_seen = true;
            }
            "PhysicalNames" => {
                let (_, count) = lines.numbers::<usize>("$PhysicalNames", 1)?;
                for _ in 0..count[0] {
                    let (n, l) = lines.next("$PhysicalNames")?;
                    let mut it = l.splitn(3, char::is_whitespace);
                    let dim = it.next().and_then(|x| x.parse::<i64>().ok());
                    let tag = it.next().and_then(|x| x.parse::<i64>().ok());
                    let name = it.next().map(|s| s.trim().trim_matches('"').to_string());
                    match (dim, tag, name) {
                        (Some(d), Some(t), Some(name)) if !name.is_empty() => {
                            names.insert((d, t), name);
                        }
                        _ => {
                            return Err(format!(
                                "line {n}: $PhysicalNames: expected `dim tag \"name\"`, found \"{l}\""
                            ))
                        }
                    }
                }
            }
            "Entities" => {
                let (_, counts) = lines.numbers::<usize>("$Entities", 4)?;
                for (dim, &count) in counts[..4].iter().enumerate() {
                    for _ in 0..count {
                        let (n, v) = lines.numbers::<f64>("$Entities", 1)?;
                        // Points: tag x y z nPhys tags…; others: tag box(6) nPhys tags… nBound …
                        let at = if dim == 0 { 4 } else { 7 };
                        let n_phys = v.get(at).copied().unwrap_or(-1.0);
                        if n_phys < 0.0 || v.len() < at + 1 + n_phys as usize {
                            return Err(format!("line {n}: $Entities: a malformed entity line"));
                        }
                        let tags = v[at + 1..at + 1 + n_phys as usize]
                            .iter()
                            .map(|t| *t as i64)
                            .collect();
                        entity_groups.insert((dim as i64, v[0] as i64), tags);
                    }
                }
            }
            "Nodes" => {
                let (_, head) = lines.numbers::<usize>("$Nodes", 4)?;
                let (blocks, total) = (head[0], head[1]);
                for _ in 0..blocks {
                    let (n, b) = lines.numbers::<i64>("$Nodes", 4)?;
                    if b[2] != 0 {
                        return Err(format!(
                            "line {n}: parametric nodes are not read (save without Mesh.SaveParametric)"
                        ));
                    }
                    let count = b[3] as usize;
                    let mut tags = Vec::with_capacity(count);
                    for _ in 0..count {
                        tags.push(lines.numbers::<i64>("$Nodes", 1)?.1[0]);
                    }
                    for tag in tags {
                        let (n, x) = lines.numbers::<f64>("$Nodes", 3)?;
                        if x[..3].iter().any(|c| !c.is_finite()) {
                            return Err(format!(
                                "line {n}: node {tag} has a coordinate that is not finite"
                            ));
                        }
                        if node_index.insert(tag, nodes.len()).is_some() {
                            return Err(format!("line {n}: node {tag} is given twice"));
                        }
                        nodes.push([x[0], x[1], x[2]]);
                    }
                }
                if nodes.len() != total {
                    return Err(format!(
                        "$Nodes announces {total} nodes but lists {}",
                        nodes.len()
                    ));
                }
                nodes_seen = true;
            }
            "Elements" => {
                let (_, head) = lines.numbers::<usize>("$Elements", 4)?;
                for _ in 0..head[0] {
                    let (n, b) = lines.numbers::<i64>("$Elements", 4)?;
                    let (dim, entity, kind, count) = (b[0], b[1], b[2], b[3] as usize);
                    let Some(per) = nodes_of_type(kind) else {
                        let hint = if dim == 2 {
                            " (ancf takes 4-, 8- and 9-node quadrilaterals: recombine the mesh, e.g. \
                             Mesh.RecombineAll = 1, and Mesh.SecondOrderIncomplete = 1 for 8 nodes)"
                        } else {
                            " (ancf takes shell meshes: quadrilaterals, with lines and points for groups)"
                        };
                        return Err(format!(
                            "line {n}: {} elements are not supported{hint}",
                            type_name(kind)
                        ));
                    };
                    for _ in 0..count {
                        let (n, v) = lines.numbers::<i64>("$Elements", 1 + per)?;
                        if v.len() != 1 + per {
                            return Err(format!(
                                "line {n}: element {} of type {} needs {per} nodes, {} given",
                                v[0],
                                type_name(kind),
                                v.len() - 1
                            ));
                        }
                        elements.push((dim, entity, v[0], v[1..].to_vec(), kind));
                    }
                }
                elements_seen = true;
            }
            _ => {
                // Skipped: its lines up to the end marker.
                while lines.next(&format!("${section}"))?.1 != end {}
                continue;
            }
        }
        let (n, l) = lines.next(&format!("${section}"))?;
        if l != end {
            return Err(format!("line {n}: expected {end}, found \"{l}\""));
        }
    }
    if !format_seen {
        return Err("not a .msh file: no $MeshFormat section".into());
    }
    if !nodes_seen || !elements_seen {
        return Err("the file has no $Nodes or no $Elements section".into());
    }
    let index = |tag: i64, e: i64| {
        node_index
            .get(&tag)
            .copied()
            .ok_or_else(|| format!("element {e} refers to node {tag}, which $Nodes does not list"))
    };
    let mut quads = Vec::new();
    let mut sets: BTreeMap<String, BTreeSet<usize>> = BTreeMap::new();
    for (dim, entity, tag, node_tags, kind) in &elements {
        let idx: Vec<usize> = node_tags
            .iter()
            .map(|t| index(*t, *tag))
            .collect::<Result<_, _>>()?;
        if matches!(kind, 3 | 10 | 16) {
            quads.push((*tag as usize, idx.clone()));
        }
        for phys in entity_groups.get(&(*dim, *entity)).into_iter().flatten() {
            let name = names
                .get(&(*dim, *phys))
                .cloned()
                .unwrap_or_else(|| format!("physical-{phys}"));
            sets.entry(name).or_default().extend(idx.iter().copied());
        }
    }
    if quads.is_empty() {
        return Err("the mesh has no quadrilateral elements".into());
    }
    let n_per = quads[0].1.len();
    if let Some((tag, q)) = quads.iter().find(|(_, q)| q.len() != n_per) {
        return Err(format!(
            "element {tag} has {} nodes but element {} has {n_per}: one element type per mesh",
            q.len(),
            quads[0].0
        ));
    }
    Ok(GmshMesh {
        nodes,
        quads,
        node_sets: sets
            .into_iter()
            .map(|(k, v)| (k, v.into_iter().collect()))
            .collect(),
    })
}

/// Write a structured quadrilateral mesh of a surface as MSH 4.1 ASCII: `point(u, v)` over
/// `[0, 1]²` on `nu × nv` elements of `order` 4, 8 or 9 nodes, with the physical curves
/// `west` (`u = 0`), `east`, `south` (`v = 0`), `north`, the physical points `sw`, `se`, `ne`,
/// `nw` and the physical surface `shell`. For bundled example meshes and tests.
pub fn write_structured(point: &dyn Fn(f64, f64) -> [f64; 3], nu: usize, nv: usize, order: usize) -> String {
    use std::fmt::Write;
    // Nodes on the (2 nu + 1) × (2 nv + 1) half-step grid; 4-node meshes use every other.
    let (gu, gv) = (2 * nu + 1, 2 * nv + 1);
    let used = |i: usize, j: usize| match order {
        4 => i.is_multiple_of(2) && j.is_multiple_of(2),
        8 => i.is_multiple_of(2) || j.is_multiple_of(2),
        _ => true,
    };
    let mut tag = BTreeMap::new();
    let mut node_text = String::new();
    for j in 0..gv {
        for i in 0..gu {
            if used(i, j) {
                let t = tag.len() + 1;
                tag.insert((i, j), t);
                let p = point(i as f64 / (gu - 1) as f64, j as f64 / (gv - 1) as f64);
                let _ = writeln!(node_text, "{:.17e} {:.17e} {:.17e}", p[0], p[1], p[2]);
            }
        }
    }
    let n_nodes = tag.len();
    let mut s = String::from("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n9\n");
    for (d, t, name) in [
        (0, 1, "sw"),
        (0, 2, "se"),
        (0, 3, "ne"),
        (0, 4, "nw"),
        (1, 5, "south"),
        (1, 6, "east"),
        (1, 7, "north"),
        (1, 8, "west"),
        (2, 9, "shell"),
    ] {
        let _ = writeln!(s, "{d} {t} \"{name}\"");
    }
    s.push_str("$EndPhysicalNames\n$Entities\n4 4 1 0\n");
    let corner = [(0, 0), (gu - 1, 0), (gu - 1, gv - 1), (0, gv - 1)];
    for (k, c) in corner.iter().enumerate() {
        let p = point(c.0 as f64 / (gu - 1) as f64, c.1 as f64 / (gv - 1) as f64);
        let _ = writeln!(
            s,
            "{} {:.17e} {:.17e} {:.17e} 1 {}",
            k + 1,
            p[0],
            p[1],
            p[2],
            k + 1
        );
    }
    for k in 0..4 {
        let _ = writeln!(
            s,
            "{} 0 0 0 0 0 0 1 {} 2 {} -{}",
            k + 1,
            k + 5,
            k + 1,
            (k + 1) % 4 + 1
        );
    }
    s.push_str("1 0 0 0 0 0 0 1 9 4 1 2 3 4\n$EndEntities\n");
    let _ = write!(s, "$Nodes\n1 {n_nodes} 1 {n_nodes}\n2 1 0 {n_nodes}\n");
    for t in 1..=n_nodes {
        let _ = writeln!(s, "{t}");
    }
    s.push_str(&node_text);
    s.push_str("$EndNodes\n");
    // Elements: 4 points, the edge lines, the quadrilaterals.
    let (line_type, quad_type) = match order {
        4 => (1, 3),
        8 => (8, 16),
        _ => (8, 10),
    };
    let line = |a: (usize, usize), b: (usize, usize)| -> Vec<usize> {
        let mid = ((a.0 + b.0) / 2, (a.1 + b.1) / 2);
        if order == 4 {
            vec![tag[&a], tag[&b]]
        } else {
            vec![tag[&a], tag[&b], tag[&mid]]
        }
    };
    let mut blocks: Vec<(usize, usize, usize, Vec<Vec<usize>>)> = Vec::new();
    for (k, c) in corner.iter().enumerate() {
        blocks.push((0, k + 1, 15, vec![vec![tag[c]]]));
    }
    let edge = |from: (usize, usize), step: (usize, usize), n: usize, reverse: bool| -> Vec<Vec<usize>> {
        let mut v: Vec<Vec<usize>> = (0..n)
            .map(|k| {
                let a = (from.0 + 2 * k * step.0, from.1 + 2 * k * step.1);
                let b = (a.0 + 2 * step.0, a.1 + 2 * step.1);
                if reverse {
                    line(b, a)
                } else {
                    line(a, b)
                }
            })
            .collect();
        if reverse {
            v.reverse();
        }
        v
    };
    blocks.push((1, 1, line_type, edge((0, 0), (1, 0), nu, false)));
    blocks.push((1, 2, line_type, edge((gu - 1, 0), (0, 1), nv, false)));
    blocks.push((1, 3, line_type, edge((0, gv - 1), (1, 0), nu, true)));
    blocks.push((1, 4, line_type, edge((0, 0), (0, 1), nv, true)));
    let mut quads = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            let (x, y) = (2 * i, 2 * j);
            let mut q = vec![
                tag[&(x, y)],
                tag[&(x + 2, y)],
                tag[&(x + 2, y + 2)],
                tag[&(x, y + 2)],
            ];
            if order >= 8 {
                q.extend([
                    tag[&(x + 1, y)],
                    tag[&(x + 2, y + 1)],
                    tag[&(x + 1, y + 2)],
                    tag[&(x, y + 1)],
                ]);
            }
            if order == 9 {
                q.push(tag[&(x + 1, y + 1)]);
            }
            quads.push(q);
        }
    }
    blocks.push((2, 1, quad_type, quads));
    let total: usize = blocks.iter().map(|b| b.3.len()).sum();
    let _ = writeln!(s, "$Elements\n{} {total} 1 {total}", blocks.len());
    let mut e = 0;
    for (dim, entity, kind, list) in &blocks {
        let _ = writeln!(s, "{dim} {entity} {kind} {}", list.len());
        for nodes in list {
            e += 1;
            let _ = writeln!(
                s,
                "{e} {}",
                nodes.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(" ")
            );
        }
    }
    s.push_str("$EndElements\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_written_mesh_reads_back_with_its_groups() {
        for order in [4, 8, 9] {
            let text = write_structured(&|u, v| [2.0 * u, v, u * v], 3, 2, order);
            let m = parse(&text).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(m.quads.len(), 6);
            assert!(m.quads.iter().all(|(_, q)| q.len() == order));
            let per_side = |n: usize| if order == 4 { n + 1 } else { 2 * n + 1 };
            assert_eq!(m.node_sets["south"].len(), per_side(3));
            assert_eq!(m.node_sets["west"].len(), per_side(2));
            assert_eq!(m.node_sets["sw"].len(), 1);
            assert_eq!(m.nodes[m.node_sets["ne"][0]], [2.0, 1.0, 1.0]);
        }
    }

    #[test]
    fn bad_files_say_why() {
        let good = write_structured(&|u, v| [u, v, 0.0], 1, 1, 4);
        let e = parse(&good.replace("4.1 0 8", "2.2 0 8")).unwrap_err();
        assert!(e.contains("version 2.2") && e.contains("4.1"), "{e}");
        let e = parse(&good.replace("2 1 3 1", "2 1 2 1")).unwrap_err();
        assert!(e.contains("3-node triangle elements are not supported"), "{e}");
        let e = parse("hello").unwrap_err();
        assert!(e.contains("section header"), "{e}");
        let e = parse(&good.replace("$EndNodes", "")).unwrap_err();
        assert!(e.contains("$EndNodes") || e.contains("expected"), "{e}");
    }
}
