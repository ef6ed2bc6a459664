//! The writer of an animation: two threads in a pipeline. The *encoder* evaluates each
//! frame (modal shapes from the state it is sent) into one of a few [`FrameTemplate`]
//! buffers of its body; the *saver* writes the buffer to its `.vtu` file, lists it in the
//! body's throttled `.pvd` series and hands the buffer back. On two cores evaluating one
//! frame overlaps writing the previous one (and the integration).

use std::path::PathBuf;
use std::sync::mpsc::{channel, sync_channel, Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;

use flexbody_io::vtu::{FrameTemplate, PvdSeries};

use super::modal::ModalKernel;
use super::{AnimationError, BodyFrame, BodyShape, ShapeMotion};

/// The point arrays of every frame, in file order, with their components.
pub(super) const POINT_FIELDS: [(&str, usize); 3] = [
    ("displacement", 3),
    ("displacement_local", 3),
    ("velocity", 3),
];

/// The point arrays added to the frames of a body with stress data (after [`POINT_FIELDS`]):
/// von Mises stress \[Pa\] and the stress tensor \[Pa\], body axes, in VTK's symmetric-tensor
/// order xx yy zz xy yz xz (ParaView shows it as a tensor).
pub(super) const STRESS_FIELDS: [(&str, usize); 2] = [("von_mises", 1), ("stress", 6)];

/// Least wall time between two rewrites of a body's `.pvd` during a run \[s\]; it is also
/// rewritten after the first frame and at the end.
const PVD_INTERVAL: std::time::Duration = std::time::Duration::from_millis(200);

/// Frame buffers per body: one being filled, one being saved, one waiting.
const BUFFERS: usize = 3;

/// What the writer needs for one frame of one body.
pub(super) enum Payload {
    /// The body's coordinates and velocities: the encoder evaluates the modal shape.
    State {
        /// Coordinates q of the body.
        q: Vec<f64>,
        /// Velocities v of the body.
        v: Vec<f64>,
    },
    /// A frame evaluated by the observer (nodal shapes, whose formulation stays there).
    Frame(BodyFrame),
}

/// A frame handed to the writer.
pub(super) struct Job {
    /// Index of the body (and its shape).
    pub body: usize,
    /// Step number (file name).
    pub step: usize,
    /// Time \[s\] (the `.pvd` time step).
    pub time: f64,
    /// The state or the evaluated frame.
    pub payload: Payload,
    /// Bodies with stress data: the stress of every drawn point, 6 values per point in
    /// [`STRESS_FIELDS`]'s tensor order \[Pa\]; `None` for the others.
    pub stress: Option<Vec<f64>>,
}

/// A filled frame on its way to the saver.
struct Filled {
    body: usize,
    time: f64,
    file: String,
    template: FrameTemplate,
}

/// Evaluates and writes the frames of all bodies.
pub(super) struct Writer {
    /// The animation folder.
    dir: PathBuf,
    /// The shapes, one per body.
    shapes: Arc<[BodyShape]>,
    /// Evaluation of each modal shape (`None` for a nodal one).
    kernels: Vec<Option<ModalKernel>>,
    /// Free frame buffers of each body.
    pools: Vec<Vec<FrameTemplate>>,
}

/// The von Mises stress of each point of `stress` (6 values per point, VTK tensor order
/// xx yy zz xy yz xz) \[Pa\].
fn von_mises_of(stress: &[f64]) -> Vec<f64> {
    stress
        .chunks_exact(6)
        .map(|t| crate::stress::von_mises(&[t[0], t[1], t[2], t[4], t[5], t[3]]))
        .collect()
}

impl Writer {
    /// The writer of `shapes` into folder `dir` (`<body>_<step>.vtu`, `<body>.pvd`); the
    /// frames of the bodies with `stressed[b]` also carry [`STRESS_FIELDS`].
    pub(super) fn new(
        dir: PathBuf,
        shapes: Arc<[BodyShape]>,
        stressed: &[bool],
    ) -> Result<Writer, AnimationError> {
        let mut kernels = Vec::with_capacity(shapes.len());
        let mut pools = Vec::with_capacity(shapes.len());
        for (s, &stressed) in shapes.iter().zip(stressed) {
            let (n, kernel) = match &s.motion {
                ShapeMotion::Modal {
                    points,
                    mode_rows,
                    modes,
                    frame,
                } => (
                    points.len(),
                    Some(ModalKernel::new(points, mode_rows, *modes, *frame)),
                ),
                ShapeMotion::Nodal { nodes } => (nodes.len(), None),
            };
            let pvd = dir.join(format!("{}.pvd", s.name));
            let mut fields = POINT_FIELDS.to_vec();
            if stressed {
                fields.extend_from_slice(&STRESS_FIELDS);
            }
            let template = FrameTemplate::new(&pvd, &s.cells, n, &fields)?;
            kernels.push(kernel);
            pools.push(vec![template; BUFFERS]);
        }
        Ok(Writer {
            dir,
            shapes,
            kernels,
            pools,
        })
    }

    /// Writes the jobs until the channel closes, then lists every frame written in the
    /// series; returns the number of `.vtu` files written.
    pub(super) fn run(mut self, jobs: Receiver<Job>) -> Result<usize, AnimationError> {
        let (to_saver, saver_jobs) = sync_channel::<Filled>(BUFFERS * self.shapes.len().max(1));
        let (give_back, returned) = channel::<(usize, FrameTemplate)>();
        let saver = Saver {
            dir: self.dir.clone(),
            names: self.shapes.iter().map(|s| s.name.clone()).collect(),
            series: self.shapes.iter().map(|_| None).collect(),
        };
        let saver: JoinHandle<Result<usize, AnimationError>> = std::thread::Builder::new()
            .name("vtu-saver".into())
            .spawn(move || saver.run(saver_jobs, give_back))
            .map_err(|source| AnimationError::Thread { source })?;
        let mut result = Ok(());
        let mut last_step = 0;
        for job in jobs {
            let Some(mut template) = self.buffer(job.body, &returned) else {
                break; // the saver stopped: its error is reported below
            };
            let file = format!("{}_{:06}.vtu", self.shapes[job.body].name, job.step);
            if let Err(e) = self.fill(&mut template, &job, &file) {
                result = Err(e);
                break;
            }
            let filled = Filled {
                body: job.body,
                time: job.time,
                file,
                template,
            };
            if to_saver.send(filled).is_err() {
                break;
            }
            last_step = job.step;
        }
        drop(to_saver);
        let saved = saver
            .join()
            .unwrap_or(Err(AnimationError::WriterGone { step: last_step }));
        result.and(saved)
    }

    /// A free buffer of `body`, waiting for the saver to return one if needed; `None` if
    /// the saver has stopped.
    fn buffer(
        &mut self,
        body: usize,
        returned: &Receiver<(usize, FrameTemplate)>,
    ) -> Option<FrameTemplate> {
        while let Ok((b, t)) = returned.try_recv() {
            self.pools[b].push(t);
        }
        loop {
            if let Some(t) = self.pools[body].pop() {
                return Some(t);
            }
            let (b, t) = returned.recv().ok()?;
            self.pools[b].push(t);
        }
    }

    /// Sets `template` to the frame of `job`, to be saved as `file`.
    fn fill(
        &self,
        template: &mut FrameTemplate,
        job: &Job,
        file: &str,
    ) -> Result<(), AnimationError> {
        let path = self.dir.join(file);
        let stress = job.stress.as_deref().map(|s| (von_mises_of(s), s));
        match (&job.payload, &self.kernels[job.body]) {
            (Payload::State { q, v }, Some(kernel)) => template.fill_with(&path, |f| {
                let mut at = 0;
                kernel.eval(q, v, |r, [d, u, vel]| {
                    let k = r.len();
                    match &stress {
                        Some((vm, s)) => {
                            f.push_many(r, &[d, u, vel, &vm[at..at + k], &s[6 * at..6 * (at + k)]])
                        }
                        None => f.push_many(r, &[d, u, vel]),
                    }
                    at += k;
                })
            })?,
            (Payload::Frame(f), _) => {
                let mut fields: Vec<&[f64]> =
                    vec![&f.displacement, &f.displacement_local, &f.velocity];
                if let Some((vm, s)) = &stress {
                    fields.push(vm);
                    fields.push(s);
                }
                template.fill(&path, &f.points, &fields)?
            }
            // the observer sends states only for modal shapes
            (Payload::State { .. }, None) => {
                return Err(AnimationError::WriterGone { step: job.step })
            }
        }
        Ok(())
    }
}

/// The saving end of the pipeline: files and series.
struct Saver {
    dir: PathBuf,
    names: Vec<String>,
    series: Vec<Option<PvdSeries>>,
}

impl Saver {
    fn save(&mut self, f: &Filled) -> Result<(), AnimationError> {
        f.template.save(&self.dir.join(&f.file))?;
        let series = match &mut self.series[f.body] {
            Some(s) => s,
            slot => {
                let pvd = self.dir.join(format!("{}.pvd", self.names[f.body]));
                slot.insert(PvdSeries::create_throttled(&pvd, PVD_INTERVAL)?)
            }
        };
        series.append(f.time, &f.file)?;
        Ok(())
    }

    /// Saves the frames in order, handing each buffer back, then flushes the series.
    fn run(
        mut self,
        frames: Receiver<Filled>,
        give_back: Sender<(usize, FrameTemplate)>,
    ) -> Result<usize, AnimationError> {
        let mut written = 0;
        let mut result = Ok(());
        for f in frames {
            if let Err(e) = self.save(&f) {
                result = Err(e);
                break;
            }
            written += 1;
            let _ = give_back.send((f.body, f.template));
        }
        // list every frame written, also after an error
        for s in self.series.iter_mut().flatten() {
            let flushed = s.flush();
            if result.is_ok() {
                result = flushed.map_err(AnimationError::from);
            }
        }
        result.map(|()| written)
    }
}
