//! Kept worker threads of the batched stress evaluation (docs/theory.md §13.24): each output
//! of a run keeps its extra threads parked between batches instead of starting a scoped
//! thread per batch; a batch hands each worker one group of panels and waits until every
//! group is done before it returns, so the work may borrow the caller's data. The workers
//! end when the pool is dropped (the run's recorder history is dropped).

use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Mutex;
use std::thread::JoinHandle;

/// The work of one group, its borrows erased: valid until the batch that sent it has
/// received the worker's answer (see [`Workers::run`]).
struct Job(*mut (dyn FnMut() + Send));

// SAFETY: the pointee is `Send`, and the sender blocks until the worker is done with it.
unsafe impl Send for Job {}

/// One parked worker: where its jobs go, where its answers come from, its thread.
struct Worker {
    jobs: Option<Sender<Job>>,
    /// In a mutex so that a run holding the pool can be shared between threads (`Sync`).
    answers: Mutex<Receiver<std::thread::Result<()>>>,
    handle: Option<JoinHandle<()>>,
}

impl Worker {
    /// A new parked thread, or None if the system cannot start one.
    fn start() -> Option<Worker> {
        let (jobs, inbox) = channel::<Job>();
        let (reply, answers) = channel();
        let handle = std::thread::Builder::new()
            .name("flexbody-stress".into())
            .spawn(move || {
                for Job(work) in inbox {
                    // SAFETY: the batch that sent `work` waits for this answer before the
                    // borrowed data goes out of scope (Workers::run).
                    let done = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| unsafe {
                        (*work)()
                    }));
                    if reply.send(done).is_err() {
                        return;
                    }
                }
            })
            .ok()?;
        Some(Worker {
            jobs: Some(jobs),
            answers: Mutex::new(answers),
            handle: Some(handle),
        })
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.jobs = None; // the worker's loop ends
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// A pool of parked worker threads, started on the first batch that needs them.
#[derive(Default)]
pub(crate) struct Workers {
    workers: Vec<Worker>,
    /// True once starting a thread failed: the groups then run on the caller's thread.
    refused: bool,
}

impl std::fmt::Debug for Workers {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Workers({} parked)", self.workers.len())
    }
}

impl Clone for Workers {
    /// A clone starts its own threads when it first needs them.
    fn clone(&self) -> Workers {
        Workers::default()
    }
}

/// Waits for the answers of the jobs sent (also when the caller's own group unwinds), so
/// that no worker still holds a borrow when [`Workers::run`] returns or unwinds.
struct Pending<'a> {
    workers: &'a [Worker],
    panic: Option<Box<dyn std::any::Any + Send>>,
}

impl Pending<'_> {
    fn wait(&mut self) {
        for w in std::mem::take(&mut self.workers) {
            let answers = w.answers.lock().unwrap_or_else(|e| e.into_inner());
            match answers.recv() {
                Ok(Err(p)) => self.panic = self.panic.take().or(Some(p)),
                Ok(Ok(())) => {}
                // the worker's thread is gone: it can no longer touch the job
                Err(_) => {}
            }
        }
    }
}

impl Drop for Pending<'_> {
    fn drop(&mut self) {
        self.wait();
    }
}

impl Workers {
    /// Calls `work(g, &mut groups[g])` for every group g, group 0 on this thread and the
    /// others on parked workers at the same time, and returns when all are done (a panic of
    /// a group is passed on after every group has finished).
    pub(crate) fn run<S: Send>(
        &mut self,
        groups: &mut [S],
        work: &(impl Fn(usize, &mut S) + Sync),
    ) {
        let Some((first, others)) = groups.split_first_mut() else {
            return;
        };
        while !self.refused && self.workers.len() < others.len() {
            match Worker::start() {
                Some(w) => self.workers.push(w),
                None => self.refused = true,
            }
        }
        let parked = self.workers.len().min(others.len());
        let (sent, here) = others.split_at_mut(parked);
        // each group's job lives on this frame until Pending has its answer
        let mut jobs: Vec<Box<dyn FnMut() + Send + '_>> = sent
            .iter_mut()
            .enumerate()
            .map(|(g, s)| Box::new(move || work(g + 1, s)) as Box<dyn FnMut() + Send + '_>)
            .collect();
        let mut pending = Pending {
            workers: &[],
            panic: None,
        };
        for (i, (w, job)) in self.workers.iter().zip(jobs.iter_mut()).enumerate() {
            let ptr: *mut (dyn FnMut() + Send + '_) = &mut **job;
            // SAFETY: only the lifetime is erased; `pending` waits for the answer before
            // `jobs` (declared before it, so dropped after it) goes.
            let ptr: *mut (dyn FnMut() + Send + 'static) = unsafe { std::mem::transmute(ptr) };
            let sent = w.jobs.as_ref().is_some_and(|tx| tx.send(Job(ptr)).is_ok());
            if sent {
                // wait for workers 0 … i (one whose thread is gone answers at once)
                pending.workers = &self.workers[..=i];
            } else {
                (*job)(); // the worker is gone: its group here
            }
        }
        work(0, first);
        for (g, s) in here.iter_mut().enumerate() {
            work(parked + 1 + g, s);
        }
        pending.wait();
        if let Some(p) = pending.panic.take() {
            std::panic::resume_unwind(p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every group runs once with its own data, on as many threads as there are groups, the
    /// workers are kept from batch to batch, and a panic in a worker's group reaches the
    /// caller after the other groups finished.
    #[test]
    fn groups_run_once_each_on_kept_workers_and_panics_pass_on() {
        let mut pool = Workers::default();
        for batch in 0..5 {
            let mut groups: Vec<(usize, Option<std::thread::ThreadId>)> = vec![(0, None); 3];
            pool.run(&mut groups, &|g, s| {
                *s = (g * 10 + batch, Some(std::thread::current().id()));
            });
            assert_eq!(pool.workers.len(), 2);
            let ids: std::collections::HashSet<_> = groups.iter().map(|s| s.1).collect();
            assert_eq!(ids.len(), 3, "three threads");
            assert_eq!(groups[0].1, Some(std::thread::current().id()));
            let values: Vec<usize> = groups.iter().map(|s| s.0).collect();
            assert_eq!(values, vec![batch, 10 + batch, 20 + batch]);
        }
        let mut flags = vec![false; 3];
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            pool.run(&mut flags, &|g, f| {
                if g == 1 {
                    panic!("group 1");
                }
                *f = true;
            })
        }));
        assert!(caught.is_err());
        assert_eq!(flags, vec![true, false, true]);
        // the pool still works after a group's panic
        let mut again = vec![0; 3];
        pool.run(&mut again, &|g, s| *s = g + 1);
        assert_eq!(again, vec![1, 2, 3]);
    }
}
