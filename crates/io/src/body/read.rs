//! Reading a body file, whole or by part: [`BodyReader`] opens the file and checks the
//! format markers; each method loads one group so a runtime reads only what it needs.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

use hdf5::{File, Group};

use super::error::BodyError;
use super::h5read::Ctx;
use super::names::*;
use super::schema::*;
use super::validate::{check_csr, validate};
use crate::mesh::ElementKind;

/// An open body file. Cheap to open: only the root attributes are read.
pub struct BodyReader {
    pub(super) file: File,
    pub(super) ctx: Ctx,
}

/// Reads a whole body file and checks its consistency (as [`write_body`](super::write_body)
/// does before writing).
pub fn read_body(path: &Path) -> Result<BodyFile, BodyError> {
    let reader = BodyReader::open(path)?;
    let body = BodyFile {
        meta: reader.meta()?,
        mesh: reader.mesh()?,
        materials: reader.materials()?,
        fe: reader.fe()?,
        modes: reader.modes()?,
        reduced: reader.reduced()?,
        interfaces: reader.interfaces()?,
        ffrf_invariants: reader.ffrf_invariants()?,
        ffrf_lumped: reader.ffrf_lumped()?,
        gcms: reader.gcms()?,
        stress: reader.stress()?,
        stress_recovery: reader.stress_recovery()?,
        geometric_stiffness: reader.geometric_stiffness()?,
        geometric_stiffness_nodal: reader.nodal_geometric_stiffness()?,
        nonlinear: reader.nonlinear()?,
    };
    validate(&body).map_err(|p| reader.ctx.bad(&p.dataset, p.reason))?;
    Ok(body)
}

/// True if the file carries the HDF5 signature at offset 0, 512, 1024, 2048, … (userblock).
fn has_hdf5_signature(path: &Path) -> Result<bool, BodyError> {
    const SIGNATURE: &[u8; 8] = b"\x89HDF\r\n\x1a\n";
    let io_err = |source| BodyError::Io {
        path: path.to_path_buf(),
        action: "cannot read the body file",
        source,
    };
    let mut f = std::fs::File::open(path).map_err(io_err)?;
    let len = f.metadata().map_err(io_err)?.len();
    let mut offset = 0u64;
    let mut buf = [0u8; 8];
    while offset + 8 <= len {
        use std::io::Seek;
        f.seek(std::io::SeekFrom::Start(offset)).map_err(io_err)?;
        f.read_exact(&mut buf).map_err(io_err)?;
        if &buf == SIGNATURE {
            return Ok(true);
        }
        offset = if offset == 0 { 512 } else { offset * 2 };
    }
    Ok(false)
}

impl BodyReader {
    /// Opens `path` and checks the root attributes `format`, `version` (major), `units`
    /// and `dof_order`.
    pub fn open(path: &Path) -> Result<BodyReader, BodyError> {
        if !has_hdf5_signature(path)? {
            return Err(BodyError::NotHdf5 {
                path: path.to_path_buf(),
            });
        }
        let file = crate::h5file::open_read(path).map_err(|e| BodyError::Damaged {
            path: path.to_path_buf(),
            detail: e.to_string(),
        })?;
        let reader = BodyReader {
            file,
            ctx: Ctx::new(path),
        };
        reader.check_format()?;
        Ok(reader)
    }

    /// Path of the file.
    pub fn path(&self) -> &Path {
        &self.ctx.path
    }

    pub(super) fn root_string(&self, name: &'static str) -> Result<Option<String>, BodyError> {
        let abs = format!("/@{name}");
        match self.ctx.optional_attr(&self.file, name) {
            Some(a) => self.ctx.attr_string(&a, &abs).map(Some),
            None => Ok(None),
        }
    }

    fn check_format(&self) -> Result<(), BodyError> {
        let path = self.ctx.path.clone();
        let format = self.root_string(ATTR_FORMAT)?;
        if format.as_deref() != Some(FORMAT_NAME) {
            return Err(BodyError::NotABody {
                path,
                found: format.map_or("missing".to_string(), |f| format!("{f:?}")),
            });
        }
        let version =
            match self.ctx.optional_attr(&self.file, ATTR_VERSION) {
                None => None,
                Some(a) => Some(self.ctx.attr_i64(&a, "/@version").map_err(|_| {
                    BodyError::BadConvention {
                        path: path.clone(),
                        attr: ATTR_VERSION,
                        found: "not an integer".to_string(),
                        expected: format!("the integer {FORMAT_VERSION}"),
                    }
                })?),
            };
        match version {
            Some(FORMAT_VERSION) => {}
            Some(v) if v > FORMAT_VERSION => {
                return Err(BodyError::NewerVersion {
                    path,
                    found: v,
                    supported: FORMAT_VERSION,
                })
            }
            found => {
                return Err(BodyError::BadConvention {
                    path,
                    attr: ATTR_VERSION,
                    found: found.map_or("missing".to_string(), |v| v.to_string()),
                    expected: format!("the integer {FORMAT_VERSION}"),
                })
            }
        }
        for (attr, expected) in [(ATTR_UNITS, UNITS), (ATTR_DOF_ORDER, DOF_ORDER)] {
            let found = self.root_string(attr)?;
            if found.as_deref() != Some(expected) {
                return Err(BodyError::BadConvention {
                    path: path.clone(),
                    attr,
                    found: found.map_or("missing".to_string(), |f| format!("{f:?}")),
                    expected: format!("{expected:?}"),
                });
            }
        }
        Ok(())
    }

    /// Provenance: `created_by`, `source_sha256`, `source_name`, `uses`, `mass_kind`,
    /// `added_masses`.
    pub fn meta(&self) -> Result<BodyMeta, BodyError> {
        let get = |name: &'static str| {
            self.root_string(name)?
                .ok_or_else(|| self.ctx.missing(&format!("/@{name}")))
        };
        Ok(BodyMeta {
            created_by: get(ATTR_CREATED_BY)?,
            source_sha256: get(ATTR_SOURCE_SHA256)?,
            source_name: get(ATTR_SOURCE_NAME)?,
            uses: self.uses()?,
            mass_kind: self.root_string(ATTR_MASS_KIND)?,
            added_masses: self
                .root_string(ATTR_ADDED_MASSES)?
                .map(|s| s.split(';').map(str::to_string).collect())
                .unwrap_or_default(),
        })
    }

    fn mesh_group(&self) -> Result<Group, BodyError> {
        self.ctx.group(&self.file, MESH, "/mesh")
    }

    /// Number of nodes n (from the shape of `/mesh/nodes`, no data read).
    pub fn node_count(&self) -> Result<usize, BodyError> {
        let ds = self
            .ctx
            .dataset(&self.mesh_group()?, NODES, "/mesh/nodes")?;
        let shape = self.ctx.shape(&ds, 2, "/mesh/nodes")?;
        Ok(shape[0])
    }

    /// Number of modes m, or `None` if the file has no mode basis (no data read).
    pub fn mode_count(&self) -> Result<Option<usize>, BodyError> {
        let Some(g) = self.ctx.optional_group(&self.file, MODES, "/modes")? else {
            return Ok(None);
        };
        let ds = self.ctx.dataset(&g, BASIS, "/modes/basis")?;
        Ok(Some(self.ctx.shape(&ds, 2, "/modes/basis")?[1]))
    }

    /// The frequencies of every column of the mode basis, `/modes/frequencies_hz` \[Hz\] (in
    /// column order: ascending), or `None` if the file has no mode basis. Reads that one
    /// dataset only (not the basis).
    pub fn mode_frequencies_hz(&self) -> Result<Option<Vec<f64>>, BodyError> {
        let Some(g) = self.ctx.optional_group(&self.file, MODES, "/modes")? else {
            return Ok(None);
        };
        let abs = "/modes/frequencies_hz";
        let ds = self.ctx.dataset(&g, FREQUENCIES_HZ, abs)?;
        let basis = self.ctx.dataset(&g, BASIS, "/modes/basis")?;
        let m = self.ctx.shape(&basis, 2, "/modes/basis")?[1];
        let f = self.ctx.floats_1d(&ds, abs)?;
        leading(&self.ctx, f, m, m, abs).map(Some)
    }

    /// Names of the node sets, sorted.
    pub fn node_set_names(&self) -> Result<Vec<String>, BodyError> {
        let sets = self
            .ctx
            .group(&self.mesh_group()?, NODE_SETS, "/mesh/node_sets")?;
        let mut names = sets
            .member_names()
            .map_err(self.ctx.h5("/mesh/node_sets"))?;
        names.sort();
        Ok(names)
    }

    /// Node indices of node set `name`; the error lists the sets there are.
    pub fn node_set(&self, name: &str) -> Result<Vec<u32>, BodyError> {
        let sets = self
            .ctx
            .group(&self.mesh_group()?, NODE_SETS, "/mesh/node_sets")?;
        let abs = format!("/mesh/node_sets/{name}");
        if name.is_empty() || name.contains('/') || !sets.link_exists(name) {
            return Err(BodyError::NoSuchNodeSet {
                path: self.ctx.path.clone(),
                name: name.to_string(),
                available: self.node_set_names()?,
            });
        }
        let ds = self.ctx.dataset(&sets, name, &abs)?;
        Ok(self.ctx.ints::<u32>(&ds, 1, &abs)?.0)
    }

    /// Every node's coordinates \[m\] (`/mesh/nodes` in one read, without the rest of `/mesh`).
    pub fn all_node_coordinates(&self) -> Result<Vec<[f64; 3]>, BodyError> {
        let ctx = &self.ctx;
        let ds = ctx.dataset(&self.mesh_group()?, NODES, "/mesh/nodes")?;
        let (flat, _, cols) = ctx.floats_2d(&ds, "/mesh/nodes")?;
        if cols != 3 {
            return Err(ctx.bad(
                "/mesh/nodes",
                format!("has {cols} columns, expected 3 (x, y, z)"),
            ));
        }
        Ok(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    }

    /// The whole `/mesh` group.
    pub fn mesh(&self) -> Result<BodyMesh, BodyError> {
        let g = self.mesh_group()?;
        let ctx = &self.ctx;
        let ds = ctx.dataset(&g, NODES, "/mesh/nodes")?;
        let (flat, _, cols) = ctx.floats_2d(&ds, "/mesh/nodes")?;
        if cols != 3 {
            return Err(ctx.bad(
                "/mesh/nodes",
                format!("has {cols} columns, expected 3 (x, y, z)"),
            ));
        }
        let nodes = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let ds = ctx.dataset(&g, NODE_TAGS, "/mesh/node_tags")?;
        let node_tags = ctx.ints::<i64>(&ds, 1, "/mesh/node_tags")?.0;
        let ds = ctx.dataset(&g, SURFACE, "/mesh/surface")?;
        let (flat, shape) = ctx.ints::<u32>(&ds, 2, "/mesh/surface")?;
        if shape[1] != 3 {
            return Err(ctx.bad(
                "/mesh/surface",
                format!("has {} columns, expected 3", shape[1]),
            ));
        }
        let surface = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let elements = self.elements(&g)?;
        let mut node_sets = BTreeMap::new();
        for name in self.node_set_names()? {
            let set = self.node_set(&name)?;
            node_sets.insert(name, set);
        }
        Ok(BodyMesh {
            nodes,
            node_tags,
            surface,
            elements,
            node_sets,
        })
    }

    fn elements(&self, mesh: &Group) -> Result<Vec<(ElementKind, Vec<u32>)>, BodyError> {
        let ctx = &self.ctx;
        let g = ctx.group(mesh, ELEMENTS, "/mesh/elements")?;
        let mut names = g.member_names().map_err(ctx.h5("/mesh/elements"))?;
        names.sort();
        let mut out = Vec::with_capacity(names.len());
        for name in names {
            let abs = format!("/mesh/elements/{name}");
            let kind = ElementKind::from_name(&name).ok_or_else(|| {
                ctx.bad(
                    &abs,
                    "is not an element kind flexbody knows (tet4, tet10, hex8, …)",
                )
            })?;
            let ds = ctx.dataset(&g, &name, &abs)?;
            let (conn, shape) = ctx.ints::<u32>(&ds, 2, &abs)?;
            if shape[1] != kind.node_count() {
                return Err(ctx.bad(
                    &abs,
                    format!(
                        "has {} columns, a {name} has {} nodes",
                        shape[1],
                        kind.node_count()
                    ),
                ));
            }
            out.push((kind, conn));
        }
        out.sort_by_key(|(k, _)| *k);
        Ok(out)
    }

    /// Materials of all regions (`/material/<region>`), sorted by region name.
    pub fn materials(&self) -> Result<Vec<RegionMaterial>, BodyError> {
        let ctx = &self.ctx;
        let g = ctx.group(&self.file, MATERIAL, "/material")?;
        let mut names = g.member_names().map_err(ctx.h5("/material"))?;
        names.sort();
        let mut out = Vec::with_capacity(names.len());
        for region in names {
            let abs = format!("/material/{region}");
            let r = ctx.group(&g, &region, &abs)?;
            let value = |name: &str| {
                let a_abs = format!("{abs}@{name}");
                let a = ctx.attr(&r, name, &a_abs)?;
                ctx.attr_f64(&a, &a_abs)
            };
            out.push(RegionMaterial {
                youngs_modulus: value(ATTR_E)?,
                poisson_ratio: value(ATTR_NU)?,
                density: value(ATTR_RHO)?,
                region,
            });
        }
        Ok(out)
    }

    /// The CSR matrix `name` of group `parent` (absolute path `parent_abs`, e.g. `/fe`).
    pub(super) fn csr(
        &self,
        parent: &Group,
        parent_abs: &str,
        name: &str,
    ) -> Result<Csr, BodyError> {
        let ctx = &self.ctx;
        let fe = parent;
        let abs = format!("{parent_abs}/{name}");
        let g = ctx.group(fe, name, &abs)?;
        let shape_abs = format!("{abs}@{ATTR_SHAPE}");
        let a = ctx.attr(&g, ATTR_SHAPE, &shape_abs)?;
        ctx.expect_class(&a, super::h5read::Class::Int, &shape_abs)?;
        let shape = a.read_raw::<u64>().map_err(ctx.h5(&shape_abs))?;
        let [nrows, ncols] = shape[..] else {
            return Err(ctx.bad(&shape_abs, format!("is {shape:?}, expected [nrows, ncols]")));
        };
        let read = |part: &str| {
            let p = format!("{abs}/{part}");
            let ds = ctx.dataset(&g, part, &p)?;
            Ok::<_, BodyError>((ds, p))
        };
        let (ds, p) = read(INDPTR)?;
        let indptr = ctx.ints::<usize>(&ds, 1, &p)?.0;
        let (ds, p) = read(INDICES)?;
        let indices = ctx.ints::<usize>(&ds, 1, &p)?.0;
        let (ds, p) = read(DATA)?;
        let data = ctx.floats_1d(&ds, &p)?;
        let to_usize = |v: u64| usize::try_from(v).map_err(|_| ctx.bad(&shape_abs, "too large"));
        let csr = Csr {
            nrows: to_usize(nrows)?,
            ncols: to_usize(ncols)?,
            indptr,
            indices,
            data,
        };
        check_csr(&abs, &csr, csr.nrows, csr.ncols).map_err(|p| ctx.bad(&p.dataset, p.reason))?;
        Ok(csr)
    }

    /// Full-order matrices (`/fe`), or `None` if the file has none.
    pub fn fe(&self) -> Result<Option<FeMatrices>, BodyError> {
        let ctx = &self.ctx;
        let Some(g) = ctx.optional_group(&self.file, FE, "/fe")? else {
            return Ok(None);
        };
        let a = ctx.attr(&g, ATTR_MASS_KIND, "/fe@mass_kind")?;
        let kind = ctx.attr_string(&a, "/fe@mass_kind")?;
        let mass_kind = MassKind::parse(&kind).ok_or_else(|| {
            ctx.bad(
                "/fe@mass_kind",
                format!("is {kind:?}, expected \"consistent\" or \"lumped\""),
            )
        })?;
        Ok(Some(FeMatrices {
            mass_scalar: self.csr(&g, "/fe", MASS_SCALAR)?,
            stiffness: self.csr(&g, "/fe", STIFFNESS)?,
            mass_kind,
        }))
    }

    /// The whole mode basis (`/modes`), or `None` if the file has none.
    pub fn modes(&self) -> Result<Option<ModeBasis>, BodyError> {
        match self.mode_count()? {
            None => Ok(None),
            Some(m) => self.leading_modes(m).map(Some),
        }
    }

    /// The first `k` modes (columns of Ψ and rows of the table); reads only those columns.
    pub fn leading_modes(&self, k: usize) -> Result<ModeBasis, BodyError> {
        let ctx = &self.ctx;
        let g = ctx.group(&self.file, MODES, "/modes")?;
        let ds = ctx.dataset(&g, BASIS, "/modes/basis")?;
        ctx.expect_class(&ds, super::h5read::Class::Float, "/modes/basis")?;
        let shape = ctx.shape(&ds, 2, "/modes/basis")?;
        let (n_dofs, m) = (shape[0], shape[1]);
        if k > m {
            return Err(BodyError::TooFewModes {
                path: ctx.path.clone(),
                requested: k,
                available: m,
            });
        }
        let basis = if k == m {
            ds.read_raw::<f64>().map_err(ctx.h5("/modes/basis"))?
        } else {
            let a = ds
                .read_slice_2d::<f64, _>((.., 0..k))
                .map_err(ctx.h5("/modes/basis"))?;
            a.as_standard_layout().iter().copied().collect()
        };
        let column = |name: &str| -> Result<Vec<f64>, BodyError> {
            let abs = format!("/modes/{name}");
            let v = ctx.floats_1d(&ctx.dataset(&g, name, &abs)?, &abs)?;
            leading(ctx, v, m, k, &abs)
        };
        let eigenvalues = column(EIGENVALUES)?;
        let frequencies_hz = column(FREQUENCIES_HZ)?;
        let residuals = column(RESIDUALS)?;
        let table = self.table(&g, m, k)?;
        let kind_abs = "/modes@basis_kind";
        let kind = ctx.attr_string(&ctx.attr(&g, ATTR_BASIS_KIND, kind_abs)?, kind_abs)?;
        let basis_kind = BasisKind::parse(&kind).ok_or_else(|| {
            ctx.bad(
                kind_abs,
                format!("is {kind:?}, expected free-free, clamped or craig-bampton"),
            )
        })?;
        let fixed_abs = "/modes@fixed_node_set";
        let fixed_node_set = match ctx.optional_attr(&g, ATTR_FIXED_NODE_SET) {
            Some(a) => Some(ctx.attr_string(&a, fixed_abs)?),
            None => None,
        };
        let rigid_abs = "/modes@rigid_modes_removed";
        let rigid = ctx.attr_i64(
            &ctx.attr(&g, ATTR_RIGID_MODES_REMOVED, rigid_abs)?,
            rigid_abs,
        )?;
        let rigid_modes_removed = u32::try_from(rigid)
            .map_err(|_| ctx.bad(rigid_abs, format!("is {rigid}, expected a count ≥ 0")))?;
        let precision_abs = "/modes@factor_precision";
        let factor_precision = match ctx.optional_attr(&g, ATTR_FACTOR_PRECISION) {
            Some(a) => Some(ctx.attr_string(&a, precision_abs)?),
            None => None,
        };
        if let Some(p) = factor_precision.as_deref() {
            if !matches!(p, "double" | "single") {
                return Err(ctx.bad(
                    precision_abs,
                    format!("is {p:?}, expected double or single"),
                ));
            }
        }
        let mut craig_bampton = super::modes_cb::read_cb(ctx, &g, m)?;
        if let Some(cb) = craig_bampton.as_mut() {
            cb.truncate_columns(m, k);
        }
        Ok(ModeBasis {
            n_dofs,
            n_modes: k,
            basis,
            eigenvalues,
            frequencies_hz,
            residuals,
            table,
            basis_kind,
            fixed_node_set,
            rigid_modes_removed,
            craig_bampton,
            factor_precision,
        })
    }

    fn table(&self, modes: &Group, m: usize, k: usize) -> Result<Vec<ModeRow>, BodyError> {
        let ctx = &self.ctx;
        let g = ctx.group(modes, TABLE, "/modes/table")?;
        let abs = |c: &str| format!("/modes/table/{c}");
        let kinds = ctx.strings_1d(
            &ctx.dataset(&g, TABLE_KIND, &abs(TABLE_KIND))?,
            &abs(TABLE_KIND),
        )?;
        let kinds = leading(ctx, kinds, m, k, &abs(TABLE_KIND))?;
        let ifaces = ctx.strings_1d(
            &ctx.dataset(&g, TABLE_INTERFACE, &abs(TABLE_INTERFACE))?,
            &abs(TABLE_INTERFACE),
        )?;
        let ifaces = leading(ctx, ifaces, m, k, &abs(TABLE_INTERFACE))?;
        let dofs = ctx
            .ints::<i32>(
                &ctx.dataset(&g, TABLE_DOF, &abs(TABLE_DOF))?,
                1,
                &abs(TABLE_DOF),
            )?
            .0;
        let dofs = leading(ctx, dofs, m, k, &abs(TABLE_DOF))?;
        let freqs = ctx.floats_1d(
            &ctx.dataset(&g, TABLE_FREQ_HZ, &abs(TABLE_FREQ_HZ))?,
            &abs(TABLE_FREQ_HZ),
        )?;
        let freqs = leading(ctx, freqs, m, k, &abs(TABLE_FREQ_HZ))?;
        // optional: files written before labels existed have none
        let labels = match ctx.optional_dataset(&g, TABLE_LABEL, &abs(TABLE_LABEL))? {
            Some(ds) => {
                let v = ctx.strings_1d(&ds, &abs(TABLE_LABEL))?;
                leading(ctx, v, m, k, &abs(TABLE_LABEL))?
                    .into_iter()
                    .map(|l| (!l.is_empty()).then_some(l))
                    .collect()
            }
            None => vec![None; k],
        };
        let rows = kinds
            .into_iter()
            .zip(ifaces)
            .zip(dofs)
            .zip(freqs)
            .zip(labels)
            .map(|((((kind, iface), dof), freq_hz), label)| ModeRow {
                kind,
                interface: (!iface.is_empty()).then_some(iface),
                dof: (dof >= 0).then_some(dof),
                freq_hz,
                label,
            })
            .collect();
        Ok(rows)
    }

    /// Reduced matrices (`/reduced`), or `None` if the file has none.
    pub fn reduced(&self) -> Result<Option<ReducedMatrices>, BodyError> {
        let ctx = &self.ctx;
        let Some(g) = ctx.optional_group(&self.file, REDUCED, "/reduced")? else {
            return Ok(None);
        };
        let square = |name: &str, ds: &hdf5::Dataset| -> Result<(Vec<f64>, usize), BodyError> {
            let abs = format!("/reduced/{name}");
            let (v, r, c) = ctx.floats_2d(ds, &abs)?;
            if r != c {
                return Err(ctx.bad(&abs, format!("is {r}×{c}, expected square")));
            }
            Ok((v, r))
        };
        let (mass, m) = square(MASS, &ctx.dataset(&g, MASS, "/reduced/mass")?)?;
        let (stiffness, mk) = square(
            STIFFNESS,
            &ctx.dataset(&g, STIFFNESS, "/reduced/stiffness")?,
        )?;
        if mk != m {
            return Err(ctx.bad(
                "/reduced/stiffness",
                format!("is {mk}×{mk} but /reduced/mass is {m}×{m}"),
            ));
        }
        let damping = match ctx.optional_dataset(&g, DAMPING, "/reduced/damping")? {
            None => None,
            Some(ds) => {
                let (d, md) = square(DAMPING, &ds)?;
                if md != m {
                    return Err(ctx.bad(
                        "/reduced/damping",
                        format!("is {md}×{md} but /reduced/mass is {m}×{m}"),
                    ));
                }
                Some(d)
            }
        };
        for (name, values) in [
            (MASS, Some(&mass)),
            (STIFFNESS, Some(&stiffness)),
            (DAMPING, damping.as_ref()),
        ] {
            if let Some(values) = values {
                let abs = format!("/reduced/{name}");
                super::validate::check_finite(&abs, values)
                    .map_err(|p| ctx.bad(&p.dataset, p.reason))?;
            }
        }
        Ok(Some(ReducedMatrices {
            m,
            mass,
            stiffness,
            damping,
        }))
    }
}

/// The first `k` of `values`, which must hold one entry per mode (`m`).
fn leading<T>(
    ctx: &Ctx,
    mut values: Vec<T>,
    m: usize,
    k: usize,
    abs: &str,
) -> Result<Vec<T>, BodyError> {
    if values.len() != m {
        return Err(ctx.bad(
            abs,
            format!("length {}, expected {m} (one per mode)", values.len()),
        ));
    }
    values.truncate(k);
    Ok(values)
}
