//! Progress bars (indicatif) for the phases of `reduce`.

use std::sync::Mutex;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

use crate::eigen::{EigenPhase, EigenProgress};
use crate::pipeline::Observer;

/// A spinner per phase; the eigen phase shows converged / wanted pairs.
pub struct Bars {
    show: bool,
    current: Mutex<Option<ProgressBar>>,
}

impl Bars {
    /// Bars drawn on stderr when `show`, nothing otherwise.
    pub fn new(show: bool) -> Bars {
        Bars {
            show,
            current: Mutex::new(None),
        }
    }
}

impl Observer for Bars {
    fn begin(&self, phase: &'static str) {
        if !self.show {
            return;
        }
        let bar = ProgressBar::new_spinner();
        bar.set_style(
            ProgressStyle::with_template("{spinner} {prefix:<18} {elapsed:>4} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        bar.set_prefix(phase);
        bar.enable_steady_tick(Duration::from_millis(120));
        if let Ok(mut cur) = self.current.lock() {
            *cur = Some(bar);
        }
    }

    fn eigen(&self, p: EigenProgress) {
        if let Ok(cur) = self.current.lock() {
            if let Some(bar) = cur.as_ref() {
                let phase = match p.phase {
                    EigenPhase::Factorising => "factorising K̄ − σM̄".to_string(),
                    EigenPhase::Iterating => format!(
                        "restart {}, {}/{} eigenpairs converged",
                        p.iteration, p.converged, p.wanted
                    ),
                    EigenPhase::Finalising => "Rayleigh–Ritz clean-up".to_string(),
                };
                bar.set_message(phase);
            }
        }
    }

    fn end(&self, _phase: &'static str, time: Duration) {
        if let Ok(mut cur) = self.current.lock() {
            if let Some(bar) = cur.take() {
                bar.finish_with_message(format!("{:.2} s", time.as_secs_f64()));
            }
        }
    }
}
