//! The loop's side of the live view and the server's, joined by wait-free single-producer
//! single-consumer rings (`rtrb`): samples out, commands in, outcomes out. The loop only ever
//! pushes or pops without blocking; when a ring is full the sample is dropped (and counted)
//! or the command refused on the server's side, never waited for.

use cosim::steer::{Change, Steering};
use rtrb::{Consumer, Producer, RingBuffer};
use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use experiment::board::Board;

/// Columns a sample carries after its time.
pub const MAX_COLUMNS: usize = 15;

/// One row's live columns: `v[0]` the time, then `n` values.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    /// How many values follow the time in `v`.
    pub n: u8,
    /// The time \[s\], then the values (in the variables' units); NaN past `n`.
    pub v: [f64; MAX_COLUMNS + 1],
}

/// A validated change the page asked for (STOP does not queue: it sets the stop flag).
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Apply `change` at the next communication point.
    Change {
        /// The server's number of the command, which its [`Outcome`] carries back.
        id: u64,
        /// The reference step or ramp, or the parameter's new value.
        change: Change,
    },
}

/// What became of command `id` at time `t`.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The command's [`Command::Change`] id.
    pub id: u64,
    /// The communication point it was applied at (or refused) \[s\].
    pub t: f64,
    /// What the master did (as results.csv's `live_change` logs it), or why it refused.
    pub result: Result<String, String>,
}

/// Rows the rings hold: seconds of samples at 1 kHz, far more commands than the rate limit
/// lets through between two periods.
const SAMPLE_RING: usize = 1 << 14;
const COMMAND_RING: usize = 256;

/// The loop's ends.
pub struct LoopEnd {
    /// The row observer that feeds the samples.
    pub tap: SampleTap,
    /// The master's steering that takes the page's commands.
    pub steering: LiveSteering,
}

/// The server's ends.
pub struct ServerEnd {
    /// The recorded rows' live columns, oldest first.
    pub samples: Consumer<Sample>,
    /// The page's checked commands, to the loop.
    pub commands: Producer<Command>,
    /// What became of each command, from the loop.
    pub outcomes: Consumer<Outcome>,
    /// Samples the loop dropped because the ring was full.
    pub dropped: Arc<AtomicU64>,
}

/// The rings for a run whose rows carry the live columns at `columns` (indices into a row,
/// time at 0) and the axis errors of `axes` (output, reference index pairs).
pub fn channel(
    columns: Vec<usize>,
    axes: Vec<(usize, usize)>,
    board: Arc<Board>,
) -> (LoopEnd, ServerEnd) {
    let (sp, sc) = RingBuffer::new(SAMPLE_RING);
    let (cp, cc) = RingBuffer::new(COMMAND_RING);
    let (op, oc) = RingBuffer::new(COMMAND_RING);
    let dropped = Arc::new(AtomicU64::new(0));
    (
        LoopEnd {
            tap: SampleTap {
                samples: sp,
                columns,
                axes,
                board,
                dropped: dropped.clone(),
                errors: Vec::new(),
            },
            steering: LiveSteering {
                commands: cc,
                outcomes: op,
                ids: VecDeque::new(),
            },
        },
        ServerEnd {
            samples: sc,
            commands: cp,
            outcomes: oc,
            dropped,
        },
    )
}

/// The row observer: each recorded row's live columns into the ring, its axis errors onto
/// the board.
pub struct SampleTap {
    samples: Producer<Sample>,
    columns: Vec<usize>,
    axes: Vec<(usize, usize)>,
    board: Arc<Board>,
    dropped: Arc<AtomicU64>,
    errors: Vec<f64>,
}

impl SampleTap {
    /// One recorded row (time first): never blocks; a full ring drops the sample and counts it.
    pub fn row(&mut self, row: &[f64]) {
        let mut s = Sample {
            n: self.columns.len().min(MAX_COLUMNS) as u8,
            v: [f64::NAN; MAX_COLUMNS + 1],
        };
        s.v[0] = row[0];
        for (slot, &c) in s.v[1..].iter_mut().zip(&self.columns) {
            *slot = row.get(c).copied().unwrap_or(f64::NAN);
        }
        if self.samples.push(s).is_err() {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
        self.errors.clear();
        self.errors
            .extend(self.axes.iter().map(|&(y, r)| row[y] - row[r]));
        self.board.row(row[0], &self.errors);
    }
}

/// The page's changes as the master's [`Steering`]; each outcome goes back to the page.
pub struct LiveSteering {
    commands: Consumer<Command>,
    outcomes: Producer<Outcome>,
    /// Ids of the changes handed to the master and not yet answered, in order.
    ids: VecDeque<u64>,
}

impl Steering for LiveSteering {
    fn next(&mut self, _t: f64) -> Option<Change> {
        let Command::Change { id, change } = self.commands.pop().ok()?;
        self.ids.push_back(id);
        Some(change)
    }

    fn outcome(&mut self, t: f64, _change: &Change, result: &Result<String, String>) {
        if let Some(id) = self.ids.pop_front() {
            // A full ring (no page reading) loses the outcome, not the loop's time; the
            // change itself is in results.csv.
            let _ = self.outcomes.push(Outcome {
                id,
                t,
                result: result.clone(),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_flow_and_a_full_ring_drops_instead_of_waiting() {
        let board = Arc::new(Board::default());
        let (mut lp, mut srv) = channel(vec![2, 1], vec![(1, 2)], board.clone());
        lp.tap.row(&[0.5, 10.0, 4.0]);
        let s = srv.samples.pop().unwrap();
        assert_eq!((s.n, &s.v[..3]), (2, &[0.5, 4.0, 10.0][..]));
        let r = board.read();
        assert_eq!((r.time, r.errors[0]), (0.5, 6.0));
        for k in 0..SAMPLE_RING + 10 {
            lp.tap.row(&[k as f64, 0.0, 0.0]);
        }
        assert_eq!(srv.dropped.load(Ordering::Relaxed), 10);
    }

    #[test]
    fn commands_become_changes_and_outcomes_keep_their_ids() {
        let (mut lp, mut srv) = channel(vec![], vec![], Arc::new(Board::default()));
        let change = Change::Set {
            variable: "controller.k".into(),
            value: 2.0,
        };
        srv.commands
            .push(Command::Change {
                id: 7,
                change: change.clone(),
            })
            .unwrap();
        assert_eq!(lp.steering.next(1.0), Some(change.clone()));
        assert_eq!(lp.steering.next(1.0), None);
        lp.steering.outcome(1.0, &change, &Err("no".into()));
        assert_eq!(
            srv.outcomes.pop().unwrap(),
            Outcome {
                id: 7,
                t: 1.0,
                result: Err("no".into())
            }
        );
    }
}
