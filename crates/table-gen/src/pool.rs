//! The sweep: the plan's nodes solved on a rayon pool and handed, in node order, wave by wave, to
//! a writer thread.
//!
//! The pool's threads take the nodes to solve one at a time, in order, from a shared counter, so
//! no thread waits at the end of a wave for another's last node; the calling thread puts their
//! rows back in node order. A worker waits before a node more than a few waves past the last one
//! handed on, so the rows held out of order stay bounded whatever the writer's pace. Each node is
//! solved on its own (its seeds come from its own rows), so the rows are the same for any thread
//! count.

use std::collections::BTreeMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc;

use graspmap_table::{GraspRow, TableWriter};

use crate::output::{RunOutput, Tally};
use crate::plan::{WavePlan, WaveStep};
use crate::{GenError, Job, Progress, Sweeper};

/// What the sweep hands back: the table writer with every wave pushed, ready to finish.
pub struct Swept {
    /// The writer of the table in the staging directory.
    pub writer: TableWriter,
    /// Counts of the rows written.
    pub tally: Tally,
    /// Poses solved by this run (resumed waves not counted).
    pub solved: u64,
    /// Pool threads.
    pub threads: usize,
}

/// One wave of rows for the writer thread.
struct Wave {
    index: usize,
    rows: Vec<GraspRow>,
    /// Solved by this run (its checkpoint is written) rather than resumed.
    solved: bool,
}

/// Runs the plan's waves: resumed ones read from their checkpoints, solved ones computed on the
/// pool; a writer thread checkpoints each solved wave and pushes every wave's rows into the table
/// while the pool computes the next nodes. `progress` is called as nodes are done.
///
/// # Errors
///
/// The first error of reading a checkpoint or writing the table.
pub fn sweep(
    job: &Job,
    plan: &WavePlan,
    output: &RunOutput,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Swept, GenError> {
    let writer = output.table_writer()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(job.threads)
        .build()
        .expect("a thread pool");
    let threads = pool.current_num_threads();
    let sweeper = Sweeper::new(&job.robot.arm, job.robot.home(), &job.sampling, &job.solver);
    let n_orient = job.sampling.orientation_count() as usize;
    let work = &plan.nodes_to_solve;

    let done = AtomicU64::new(0);
    let reachable = AtomicU64::new(0);
    let tally_progress = |rows: &[GraspRow]| {
        let r = rows.iter().filter(|r| r.reachable()).count() as u64;
        done.fetch_add(rows.len() as u64, Ordering::Relaxed);
        reachable.fetch_add(r, Ordering::Relaxed);
        progress(Progress {
            done: done.load(Ordering::Relaxed),
            total: plan.total_poses,
            reachable: reachable.load(Ordering::Relaxed),
        });
    };

    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    // Nodes handed to the writer so far, and how far past them a worker may run.
    let consumed = AtomicUsize::new(0);
    let ahead = (job.wave_nodes as usize * 4).max(64);
    let (node_tx, node_rx) = mpsc::channel::<(usize, Vec<GraspRow>)>();
    let senders = Mutex::new(
        (0..threads)
            .map(|_| Some(node_tx.clone()))
            .collect::<Vec<_>>(),
    );
    drop(node_tx);
    let (wave_tx, wave_rx) = mpsc::sync_channel::<Wave>(1);
    let mut solved = 0u64;

    let (written, assembled) = std::thread::scope(|scope| {
        let writer_thread = scope.spawn(move || -> Result<(TableWriter, Tally), GenError> {
            let mut writer = writer;
            let mut tally = Tally::default();
            for wave in wave_rx {
                output.write_wave(&mut writer, wave.index, wave.rows, wave.solved, &mut tally)?;
            }
            Ok((writer, tally))
        });
        let assembled = pool.in_place_scope(|pool_scope| {
            pool_scope.spawn_broadcast(|_, ctx| {
                let Some(out) = senders.lock().expect("no worker panicked")[ctx.index()].take()
                else {
                    return;
                };
                let mut data = job.robot.arm.new_data();
                while !stop.load(Ordering::Relaxed) {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&id) = work.get(i) else { break };
                    while i >= consumed.load(Ordering::Acquire) + ahead {
                        if stop.load(Ordering::Relaxed) {
                            return;
                        }
                        std::thread::sleep(std::time::Duration::from_millis(1));
                    }
                    let node = job.sampling.grid.node(id).expect("node in range");
                    if out.send((i, sweeper.solve_node(&mut data, &node))).is_err() {
                        break;
                    }
                }
            });
            let result = (|| -> Result<(), GenError> {
                let mut pending: BTreeMap<usize, Vec<GraspRow>> = BTreeMap::new();
                let mut taken = 0usize;
                for step in &plan.steps {
                    let wave = match step {
                        WaveStep::Resume { wave } => {
                            let rows = output.read_checkpoint(*wave)?;
                            tally_progress(&rows);
                            Wave {
                                index: *wave,
                                rows,
                                solved: false,
                            }
                        }
                        WaveStep::Solve { wave, nodes } => {
                            let count = (nodes.end - nodes.start) as usize;
                            let mut rows = Vec::with_capacity(count * n_orient);
                            for _ in 0..count {
                                let node_rows = loop {
                                    if let Some(r) = pending.remove(&taken) {
                                        break r;
                                    }
                                    // Every worker gone before its nodes came: one panicked
                                    // (re-raised when the pool's scope ends).
                                    let Ok((i, r)) = node_rx.recv() else {
                                        return Ok(());
                                    };
                                    tally_progress(&r);
                                    pending.insert(i, r);
                                };
                                taken += 1;
                                consumed.store(taken, Ordering::Release);
                                rows.extend(node_rows);
                            }
                            solved += rows.len() as u64;
                            Wave {
                                index: *wave,
                                rows,
                                solved: true,
                            }
                        }
                    };
                    if wave_tx.send(wave).is_err() {
                        // The writer stopped on an error, reported below.
                        return Ok(());
                    }
                }
                Ok(())
            })();
            // Workers stop at their next node when this ended early.
            stop.store(true, Ordering::Relaxed);
            drop(wave_tx);
            result
        });
        let written = writer_thread
            .join()
            .expect("the writer thread does not panic");
        (written, assembled)
    });
    // A write error stops the assembly too, so it is the one to report.
    let (writer, tally) = written?;
    assembled?;
    Ok(Swept {
        writer,
        tally,
        solved,
        threads,
    })
}
