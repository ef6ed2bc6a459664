//! Named data arrays attached to the points, the cells or the whole data set of a `.vtu`.

/// A named array of `f64` tuples: `values` holds `components` numbers per tuple, tuple after
/// tuple (e.g. `x₀ y₀ z₀ x₁ …` for a 3-component point vector). Units are the caller's (SI
/// in flexbody); name them in the field name or the docs.
#[derive(Clone, Copy, Debug)]
pub struct Field<'a> {
    /// Array name shown in ParaView / the key in meshio (non-empty, unique per section).
    pub name: &'a str,
    /// Components per tuple: 1 scalar, 3 vector, 6 symmetric tensor (xx yy zz xy yz xz), …
    pub components: usize,
    /// The numbers, `components` per tuple.
    pub values: &'a [f64],
}

impl<'a> Field<'a> {
    /// A field `name` of `components` numbers per tuple.
    pub fn new(name: &'a str, components: usize, values: &'a [f64]) -> Field<'a> {
        Field {
            name,
            components,
            values,
        }
    }

    /// Number of tuples (`values.len() / components`).
    pub fn tuples(&self) -> usize {
        self.values.len().checked_div(self.components).unwrap_or(0)
    }
}

/// All data arrays of one `.vtu` file beyond the geometry.
#[derive(Clone, Copy, Debug, Default)]
pub struct VtuData<'a> {
    /// One tuple per point.
    pub point: &'a [Field<'a>],
    /// One tuple per cell.
    pub cell: &'a [Field<'a>],
    /// Whole-data-set values (any number of tuples), e.g. a scale factor or a frequency.
    pub field: &'a [Field<'a>],
}

/// Checks the arrays of one section: names non-empty and unique, a component count ≥ 1 that
/// divides the length, and (if `tuples` is given) that many tuples. Returns the name of the
/// array at fault and what is wrong.
pub(super) fn check_section(
    fields: &[Field<'_>],
    tuples: Option<(usize, &str)>,
) -> Result<(), (String, String)> {
    for (i, f) in fields.iter().enumerate() {
        let fail = |reason: String| Err((f.name.to_string(), reason));
        if f.name.is_empty() {
            return fail("the name is empty; give every array a name".into());
        }
        if f.name.chars().any(char::is_control) {
            return fail("the name contains a control character; XML cannot hold it".into());
        }
        if fields[..i].iter().any(|g| g.name == f.name) {
            return fail("the name is used twice; names must be unique".into());
        }
        if f.components == 0 {
            return fail("0 components; give at least 1".into());
        }
        if f.values.len() % f.components != 0 {
            return fail(format!(
                "{} values are not a multiple of {} components",
                f.values.len(),
                f.components
            ));
        }
        if let Some((n, what)) = tuples {
            if f.tuples() != n {
                return fail(format!(
                    "{} tuples of {} components, but the mesh has {n} {what}",
                    f.tuples(),
                    f.components
                ));
            }
        }
    }
    Ok(())
}
