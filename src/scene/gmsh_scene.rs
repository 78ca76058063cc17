//! Scenes on an imported Gmsh mesh: `[geometry] kind = "gmsh"`, `file = "x.msh"` (a path
//! relative to the scene file; [`crate::gmsh`]).
//!
//! The mesh's quadrilaterals become the elements, one variant for all of them with as many
//! nodes as the mesh's elements (4, 8 or 9: `shell4`, `shell8`, `shell9`, …, matched by
//! their declared reference positions); each element's map is the isoparametric
//! interpolation of its nodes with the directors averaged at shared nodes
//! ([`ancf_core::isoparametric`]), so shells take `r` and `r_z = h/2 d` at the nodes. The
//! physical groups are the node sets (single-node groups also points) for supports, loads
//! and outputs, besides `all`. Thin elements are refused: their in-plane nodal slopes are
//! shared between neighbours along the element axes, which an unstructured mesh does not
//! give.

use super::*;
use crate::gmsh;
use ancf_core::isoparametric::{averaged_directors, node_parameters, IsoparametricShell};
use ancf_core::system::StaticSystem;

impl SceneFile {
    /// Whether the scene's geometry is an imported Gmsh mesh.
    pub fn is_gmsh(&self) -> bool {
        self.scene.geometry.kind.get_ref() == "gmsh"
    }

    /// Build a scene on a Gmsh mesh (see the module docs); every name, option and the file
    /// checked with the reason on failure.
    pub(super) fn build_gmsh(&self, registry: &Registry) -> Result<BuiltScene, SceneError> {
        let g = &self.scene.geometry;
        let kind_span = g.kind.span();
        for (present, name) in [
            (g.lx.is_some(), "lx"),
            (g.ly.is_some(), "ly"),
            (g.aspect_ratio.is_some(), "aspect_ratio"),
            (g.thickness_east.is_some(), "thickness_east"),
            (g.inner_radius.is_some(), "inner_radius"),
            (g.outer_radius.is_some(), "outer_radius"),
            (g.radius.is_some(), "radius"),
            (g.length.is_some(), "length"),
            (g.width.is_some(), "width"),
            (g.twist.is_some(), "twist"),
            (g.angle_start.is_some(), "angle_start"),
            (g.angle_end.is_some(), "angle_end"),
            (g.latitude_start.is_some(), "latitude_start"),
            (g.latitude_end.is_some(), "latitude_end"),
        ] {
            if present {
                return self.err(
                    kind_span,
                    format!("geometry.{name} does not apply to kind = \"gmsh\" (the mesh file gives the geometry)"),
                );
            }
        }
        if self.scene.mesh.nx.span() != (0..0) {
            return self.err(
                self.scene.mesh.nx.span(),
                "[mesh] does not apply to geometry.kind = \"gmsh\": the elements come from geometry.file",
            );
        }
        let Some(file) = &g.file else {
            return self.err(
                kind_span,
                "geometry.kind = \"gmsh\" needs file (a .msh file, relative to the scene file)",
            );
        };
        let material = self.material()?;
        let variant = self.variant(registry)?;
        let options = self.element_options(variant.as_ref(), registry)?;
        let h = self.magnitude(&g.thickness, "geometry.thickness")?;
        let section = self.section(h)?;
        self.check_analysis(&material)?;
        self.check_output()?;
        if variant.has_in_plane_slopes() {
            return self.err(
                self.variant_span(),
                format!(
                    "element.variant = \"{}\": thin elements share in-plane nodal slopes between neighbours \
                     along their element axes, which an unstructured mesh does not give; use a shell variant \
                     with the mesh's nodes per element, or a [geometry] map",
                    variant.name()
                ),
            );
        }
        let base = self.path.parent().unwrap_or(Path::new("."));
        let path = base.join(file.get_ref());
        let what = format!("geometry.file = \"{}\"", file.get_ref());
        let text = std::fs::read_to_string(&path).or_else(|e| {
            self.err(
                file.span(),
                format!("{what}: cannot read {}: {e}", path.display()),
            )
        })?;
        let msh = gmsh::parse(&text).or_else(|m| self.err(file.span(), format!("{what}: {m}")))?;
        // The variant's nodes among the mesh element's, by reference position.
        let n_per = msh.quads[0].1.len();
        let params = node_parameters(n_per).unwrap_or(&[]);
        let layout = variant.nodes();
        let order: Option<Vec<usize>> = layout
            .iter()
            .map(|p| {
                params
                    .iter()
                    .position(|q| q[0] == p[0] && q[1] == p[1] && p[2] == 0.0)
            })
            .collect();
        let order = match order {
            Some(o) if layout.len() == n_per => o,
            _ => {
                return self.err(
                    self.variant_span(),
                    format!(
                        "element.variant = \"{}\" has {} nodes per element at its own reference positions; \
                         the mesh's quadrilaterals have {n_per} (choose a variant with {n_per} nodes in the \
                         midsurface, e.g. shell{n_per})",
                        variant.name(),
                        layout.len()
                    ),
                )
            }
        };
        let positions: Vec<Vector3<f64>> = msh.nodes.iter().map(|p| Vector3::from(*p)).collect();
        let element_nodes: Vec<Vec<usize>> = msh.quads.iter().map(|(_, q)| q.clone()).collect();
        let directors = averaged_directors(&positions, &element_nodes, &|e| {
            format!("Gmsh element {}", msh.quads[e].0)
        })
        .or_else(|m| self.err(file.span(), format!("{what}: {m}")))?;
        let mut mesh = QuadMesh {
            nodes: msh.nodes.iter().map(|p| [p[0], p[1]]).collect(),
            quads: msh.quads.iter().map(|(_, q)| [q[0], q[1], q[2], q[3]]).collect(),
            node_sets: msh.node_sets.clone(),
            points: BTreeMap::new(),
            element_nodes: if n_per > 4 {
                msh.quads
                    .iter()
                    .map(|(_, q)| order.iter().map(|&k| q[k]).collect())
                    .collect()
            } else {
                Vec::new()
            },
        };
        for (name, set) in &msh.node_sets {
            if set.len() == 1 {
                mesh.points.insert(name.clone(), set[0]);
            }
        }
        mesh.node_sets
            .entry("all".to_string())
            .or_insert_with(|| (0..msh.nodes.len()).collect());
        let v = Validated {
            material,
            variant: variant.clone(),
            options,
            shape: MeshShape {
                nx: msh.quads.len(),
                ny: 1,
                lx: 0.0,
                ly: 0.0,
                thickness: h,
                aspect_ratio: None,
                surface: None,
            },
            section,
            taper: None,
        };
        let mut b = ModelBuilder::new();
        for p in &msh.nodes {
            b.add_node(*p);
        }
        let (moments, edge_moments) = self.apply_supports_and_loads(&mesh, &v, &mut b)?;
        if let Some((i, ..)) = edge_moments.first() {
            return self.err(
                self.scene.loads[*i].kind.span(),
                format!(
                    "load[{i}]: moment_per_length on a Gmsh mesh is not supported yet (use point moments)"
                ),
            );
        }
        let mut built_elements: Vec<(&'static [ancf_core::interpolation::NodalDof], Vec<f64>)> = Vec::new();
        for (e, (tag, q)) in msh.quads.iter().enumerate() {
            let map = IsoparametricShell {
                nodes: q.iter().map(|&n| positions[n]).collect(),
                directors: q.iter().map(|&n| directors[n]).collect(),
                half_thickness: 0.5 * h,
            };
            let reference = ReferenceElement {
                map: &map,
                material: v.material,
                section: v.section.as_ref(),
            };
            let element = variant.build(&reference, &v.options, registry).or_else(|m| {
                self.err(
                    self.variant_span(),
                    format!("element {e} (Gmsh element {tag}): {m}"),
                )
            })?;
            if !moments.is_empty() {
                built_elements.push((element.dofs(), element.reference_coordinates().to_vec()));
            }
            b.add_element(element, mesh.nodes_of(e));
        }
        for (i, node, moment) in moments {
            self.add_moment(&mut b, &mesh, &built_elements, i, node, moment)?;
        }
        let model = b.build().or_else(|m| self.err(0..0, m))?;
        Ok(BuiltScene {
            model,
            mesh,
            thickness: h,
            variant,
            surface: None,
        })
    }

    /// The size of a Gmsh scene's model, counted on the built model (the file gives the
    /// element count, so there is nothing cheaper to estimate from).
    pub(super) fn estimate_gmsh(&self, registry: &Registry) -> Result<SizeEstimate, SceneError> {
        let built = self.build_gmsh(registry)?;
        let model = &built.model;
        let elements = model.n_elements();
        let coordinates = model.n_coordinates();
        let per_element = (0..elements).map(|e| model.element(e).n_dof()).max().unwrap_or(0);
        let element_bytes = 16 * per_element * per_element;
        let model_bytes = model.heap_bytes() as u64 + (elements * element_bytes) as u64;
        let matrix_bytes = 16 * model.pattern().col_idx.len() as u64 / 2 + 64 * coordinates as u64;
        let nodes = model.n_nodes();
        let per_node = coordinates as f64 / nodes.max(1) as f64;
        let n = nodes as f64;
        let factor_bytes = (8.0 * 4.0 * per_node * per_node * n * n.log2().max(1.0)) as u64;
        Ok(SizeEstimate {
            elements,
            nodes,
            coordinates,
            element_bytes,
            element_bytes_measured: false,
            shared_classes: None,
            model_bytes,
            matrix_bytes,
            factor_bytes,
            total_bytes: model_bytes + matrix_bytes + factor_bytes,
            build_seconds: 0.0,
            assembly_seconds: 0.0,
        })
    }
}
