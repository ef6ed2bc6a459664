//! Helpers shared by the benchmark binaries (`bench-reduce`, `bench-cb`, `bench-pendulum`, `bench-full`): generated meshes,
//! JSON exchange with the measuring subprocesses and the Python peers, table formatting.

use std::path::{Path, PathBuf};
use std::process::Command;

use std::time::{Duration, Instant};

use serde_json::{json, Value};

/// The tet10 block mesh of size `h` in `out` (`block_tet10_h{h}.msh`), generated with
/// `scripts/gen-block.py` if it does not exist yet.
pub fn block_mesh(python: &Path, out: &Path, h: f64) -> Result<PathBuf, String> {
    let mesh = out.join(format!("block_tet10_h{h}.msh"));
    if mesh.exists() {
        return Ok(mesh);
    }
    eprintln!("generating {}", mesh.display());
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let st = Command::new(python)
        .arg(root.join("scripts/gen-block.py"))
        .args(["--size", &h.to_string(), "--order", "2", "--binary", "-o"])
        .arg(&mesh)
        .status()
        .map_err(|e| format!("{}: {e}", python.display()))?;
    if !st.success() {
        return Err(format!("gen-block.py failed for size {h}"));
    }
    Ok(mesh)
}

/// Read a JSON file written by a measuring subprocess or a peer script.
pub fn read_json(p: &Path) -> Result<Value, String> {
    let t = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
    serde_json::from_str(&t).map_err(|e| format!("{}: {e}", p.display()))
}

/// Seconds with two decimals, or `–`.
pub fn secs(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.2}")).unwrap_or_else(|| "–".into())
}

/// The numbers of a JSON array (non-numbers skipped; empty if not an array).
pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default()
}

/// Peak resident memory of this process in MiB (Linux `VmHWM`), NaN if unknown.
pub fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|x| x.parse::<f64>().ok())
            })
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

/// Runs a measuring process (child or peer) with a wall-clock limit of `timeout_s` seconds; its
/// JSON written to `json_path`, or a status record (`status` = error | timeout).
pub fn run_limited(mut cmd: Command, timeout_s: f64, json_path: &Path) -> Result<Value, String> {
    let _ = std::fs::remove_file(json_path);
    let t0 = Instant::now();
    let mut child = cmd.spawn().map_err(|e| format!("peer: {e}"))?;
    loop {
        if let Some(st) = child.try_wait().map_err(|e| e.to_string())? {
            if st.success() {
                return read_json(json_path);
            }
            return Ok(json!({"status": "error", "error": format!("exited with {st}")}));
        }
        if t0.elapsed().as_secs_f64() > timeout_s {
            let _ = child.kill();
            let _ = child.wait();
            return Ok(json!({"status": "timeout", "timeout_s": timeout_s}));
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// CPU time of this process so far \[s\] (all threads, `CLOCK_PROCESS_CPUTIME_ID`): unlike the
/// wall clock it does not count the time the process waits for a core on a loaded machine.
pub fn process_cpu_seconds() -> f64 {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    /// Linux's `CLOCK_PROCESS_CPUTIME_ID`.
    const CLOCK_PROCESS_CPUTIME_ID: i32 = 2;
    let mut t = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec (two 64-bit fields on 64-bit Linux) into `t`.
    let rc = unsafe { clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    if rc != 0 {
        return f64::NAN;
    }
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
}
