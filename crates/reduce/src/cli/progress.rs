//! Progress of the phases of `reduce` on stderr: redrawn lines (indicatif) on a terminal, plain
//! lines as each step and phase ends otherwise, nothing with `--quiet`.
//!
//! A phase (`read mesh and assemble`, `mode basis`, …, `write body file`) is made of steps
//! (`read mesh`, `assemble M̄, K̄`, `ordering + symbolic factor`, `numeric factor`,
//! `eigen iterations`, …). Each shows its elapsed time; the eigen iterations also the converged
//! and wanted eigenpairs and an ETA extrapolated from the rate at which pairs converged so far.

use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

use crate::eigen::{EigenPhase, EigenProgress};
use crate::pipeline::Observer;

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Nothing (`--quiet`, or the MPI ranks other than 0).
    Quiet,
    /// One redrawn line per phase (stderr is a terminal).
    Bars,
    /// Plain lines as each step and phase ends (stderr is a file or a pipe).
    Lines,
}

/// What the display knows about the running phase.
#[derive(Default)]
struct State {
    phase: &'static str,
    bar: Option<ProgressBar>,
    /// Current step and when it started.
    step: Option<(&'static str, Instant)>,
    /// Start of the eigen iterations and the pairs converged then (locked known rigid modes).
    iterations: Option<(Instant, usize)>,
    /// Converged count of the last line printed (plain lines only).
    last_converged: usize,
}

/// The progress display of one `reduce` run.
pub struct Progress {
    style: Style,
    state: Mutex<State>,
}

impl Progress {
    /// A display in `style`.
    pub fn new(style: Style) -> Progress {
        Progress {
            style,
            state: Mutex::new(State::default()),
        }
    }

    fn line(&self, text: String) {
        if self.style == Style::Lines {
            eprintln!("reduce: {text}");
        }
    }

    /// Ends the current step (a plain line with its time) and starts `next`.
    fn switch_step(&self, st: &mut State, next: Option<&'static str>) {
        if let Some((name, t)) = st.step.take() {
            self.line(format!(
                "{}: {name} done in {:.2} s",
                st.phase,
                t.elapsed().as_secs_f64()
            ));
        }
        if let Some(name) = next {
            st.step = Some((name, Instant::now()));
            if let Some(bar) = &st.bar {
                bar.set_message(name);
            }
        }
    }

    fn with_state(&self, f: impl FnOnce(&mut State)) {
        if self.style == Style::Quiet {
            return;
        }
        if let Ok(mut st) = self.state.lock() {
            f(&mut st);
        }
    }
}

/// Step name of an eigen-solver phase.
fn step_name(p: EigenPhase) -> &'static str {
    match p {
        EigenPhase::Ordering => "ordering + symbolic factor of K̄ − σM̄",
        EigenPhase::Factorising => "numeric factor",
        EigenPhase::Iterating => "eigen iterations",
        EigenPhase::Finalising => "Rayleigh–Ritz clean-up",
        EigenPhase::StaticSolves => "static modes (interface solves)",
        EigenPhase::Orthonormalising => "residuals + orthonormalisation",
    }
}

/// Seconds left at the rate pairs converged since `start` (`None` before the first one).
fn eta(start: Instant, at_start: usize, converged: usize, wanted: usize) -> Option<f64> {
    let done = converged.checked_sub(at_start).filter(|&d| d > 0)?;
    let rate = start.elapsed().as_secs_f64() / done as f64;
    Some(rate * wanted.saturating_sub(converged) as f64)
}

fn eta_text(eta: Option<f64>) -> String {
    match eta {
        Some(s) => format!("ETA ≈ {s:.0} s"),
        None => "ETA –".to_string(),
    }
}

impl Observer for Progress {
    fn begin(&self, phase: &'static str) {
        let bars = self.style == Style::Bars;
        self.with_state(|st| {
            *st = State {
                phase,
                ..State::default()
            };
            if bars {
                let bar = ProgressBar::new_spinner();
                bar.set_style(
                    ProgressStyle::with_template("{spinner} {prefix:<24} {elapsed:>4} {msg}")
                        .unwrap_or_else(|_| ProgressStyle::default_spinner()),
                );
                bar.set_prefix(phase);
                bar.enable_steady_tick(Duration::from_millis(120));
                st.bar = Some(bar);
            }
        });
    }

    fn step(&self, what: &'static str) {
        self.with_state(|st| self.switch_step(st, Some(what)));
    }

    fn eigen(&self, p: EigenProgress) {
        self.with_state(|st| {
            let name = step_name(p.phase);
            if st.step.map(|(s, _)| s) != Some(name) {
                self.switch_step(st, Some(name));
            }
            match p.phase {
                EigenPhase::Iterating => {
                    let (start, at_start) =
                        *st.iterations.get_or_insert((Instant::now(), p.converged));
                    let text = format!(
                        "restart {}, {}/{} eigenpairs converged, {}",
                        p.iteration,
                        p.converged,
                        p.wanted,
                        eta_text(eta(start, at_start, p.converged, p.wanted))
                    );
                    if let Some(bar) = &st.bar {
                        bar.set_message(format!("{name}: {text}"));
                    }
                    if p.converged > st.last_converged && p.iteration > 0 {
                        st.last_converged = p.converged;
                        self.line(format!("{}: {text}", st.phase));
                    }
                }
                EigenPhase::StaticSolves => {
                    if let Some(bar) = &st.bar {
                        bar.set_message(format!("{name}: {}/{} columns", p.converged, p.wanted));
                    }
                }
                _ => {}
            }
        });
    }

    fn end(&self, phase: &'static str, time: Duration) {
        self.with_state(|st| {
            self.switch_step(st, None);
            self.line(format!("{phase} done in {:.2} s", time.as_secs_f64()));
            if let Some(bar) = st.bar.take() {
                bar.finish_with_message(format!("{:.2} s", time.as_secs_f64()));
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eta_extrapolates_the_rate_of_converged_pairs() {
        let start = Instant::now() - Duration::from_secs(10);
        // 5 pairs in 10 s since the start (6 rigid ones locked before): 10 left → ≈ 20 s
        let left = eta(start, 6, 11, 21).expect("a rate is known");
        assert!((left - 20.0).abs() < 0.5, "{left}");
        assert_eq!(eta(start, 6, 6, 21), None);
        assert_eq!(eta_text(None), "ETA –");
    }
}
