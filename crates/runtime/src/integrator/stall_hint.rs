//! What to try when Newton fails after every step halving: the general advice, and for a
//! failure just above the tolerance the measured stall level and `newton.tolerance`.

/// A last Newton error (scaled, tolerance = 1) at most this large after every halving may be a
/// stall rather than a divergence: eight halvings of the step did not bring the increments
/// below a level this close to the tolerance, which round-off can set (a stiff full-order body
/// at large displacement: a 393-node blade with ‖K̄‖ ~ 1e10 N/m failed at 2.18 tolerances of the
/// default 1e-10 and converged at 1e-8 in 1.75 iterations per step). A motion that grows
/// without bound can fail this close too (the spin-kane-above case of docs/stability.md at
/// 1.12), so the hint names both.
pub const STALL_FACTOR: f64 = 100.0;

/// The hint of a Newton failure whose last scaled error is `error` (tolerance = 1) with the
/// relative Newton tolerance `tolerance` \[-\] (`[simulation.newton] tolerance`).
pub fn divergence_hint(error: f64, tolerance: f64) -> String {
    let general = "reduce the step, check that the joints do not over- or under-constrain a \
                   body, and that loads and stiffnesses are physical";
    if !(error.is_finite() && error > 1.0 && error <= STALL_FACTOR) {
        let mut s = general.to_string();
        s[..1].make_ascii_uppercase();
        return s;
    }
    let level = error * tolerance;
    // one decade above the stall level, as a round power of ten
    let suggest = 10f64.powf(level.log10().ceil() + 1.0);
    format!(
        "The last increment is only {error:.3} × the tolerance: if the increments stalled there \
         (stopped falling at {level:.3e} relative, a level the halvings did not lower: round-off \
         of a stiff full-order body at large displacement), the tolerance is out of reach — \
         loosen `[simulation.newton] tolerance` (now {tolerance:e}) above that level, e.g. \
         newton = {{ tolerance = {suggest:.0e} }} in [simulation]; if the motion grows instead \
         (a body softening without bound), {general}"
    )
}

#[cfg(test)]
mod tests {
    use super::divergence_hint;

    #[test]
    fn a_failure_just_above_the_tolerance_names_the_stall_level_and_the_key() {
        let h = divergence_hint(2.18, 1e-10);
        assert!(
            h.contains("at 2.180e-10 relative") && h.contains("2.180 × the tolerance"),
            "{h}"
        );
        assert!(
            h.contains("`[simulation.newton] tolerance` (now 1e-10)"),
            "{h}"
        );
        assert!(h.contains("tolerance = 1e-8"), "{h}");
        assert!(h.contains("reduce the step"), "{h}");
        for far in [1e5, f64::INFINITY, f64::NAN] {
            let h = divergence_hint(far, 1e-10);
            assert!(
                h.starts_with("Reduce the step") && !h.contains("stall"),
                "{h}"
            );
        }
    }
}
