//! Writing corrections into loaned shared-memory samples, sparsely when the processor says which
//! vertices are nonzero.
//!
//! The corrections publisher recycles a small pool of samples. For each sample (known by its
//! payload address) the writer remembers which entries it left nonzero; when that sample comes
//! back it clears those and writes the new nonzero entries only, so a frame with few corrections
//! costs O(corrections), not O(vertices). A sample it has not seen (or a dense frame) is written
//! in full.

use crate::process::FrameOutput;
use iceoryx2::prelude::*;
use iceoryx2::sample_mut_uninit::SampleMutUninit;
use rustc_hash::FxHashMap;
use std::mem::MaybeUninit;
use untangle_proto::{CorrectionsHeader, VertexCorrection};

type Uninit = SampleMutUninit<ipc::Service, [MaybeUninit<VertexCorrection>], CorrectionsHeader>;
type Ready = iceoryx2::sample_mut::SampleMut<ipc::Service, [VertexCorrection], CorrectionsHeader>;

/// What a sample's payload holds, as far as the writer knows.
struct Known {
    len: usize,
    /// Entries that are nonzero; all others are zero.
    nonzero: Vec<u32>,
}

/// Remembers what each recycled sample holds.
#[derive(Default)]
pub struct CorrectionsWriter {
    known: FxHashMap<usize, Known>,
}

fn entry(o: &FrameOutput, i: usize) -> VertexCorrection {
    VertexCorrection {
        force: o.forces[i],
        velocity: o.velocities[i],
        displacement: o.displacements[i],
        flags: o.flags[i],
    }
}

impl CorrectionsWriter {
    /// Writes `out` (or nothing, for an error answer of length 0) into `sample`.
    pub fn write(&mut self, sample: Uninit, out: Option<&FrameOutput>) -> Ready {
        let n = sample.payload().len();
        let Some(o) = out.filter(|_| n > 0) else {
            return sample.write_from_fn(|_| VertexCorrection::default());
        };
        let key = sample.payload().as_ptr() as usize;
        let reusable = o.sparse && self.known.get(&key).is_some_and(|k| k.len == n);
        if !reusable {
            let ready = sample.write_from_fn(|i| entry(o, i));
            let known = self.known.entry(key).or_insert(Known {
                len: n,
                nonzero: Vec::new(),
            });
            known.len = n;
            known.nonzero.clear();
            if o.sparse {
                known.nonzero.extend_from_slice(&o.touched);
            } else {
                // Unknown content: the next use of this sample is written in full.
                self.known.remove(&key);
            }
            return ready;
        }
        let known = self.known.get_mut(&key).expect("checked above");
        let mut sample = sample;
        let payload = sample.payload_mut();
        for &i in &known.nonzero {
            if let Some(p) = payload.get_mut(i as usize) {
                p.write(VertexCorrection::default());
            }
        }
        for &i in &o.touched {
            let i = i as usize;
            if i < n {
                payload[i].write(entry(o, i));
            }
        }
        known.nonzero.clear();
        known.nonzero.extend_from_slice(&o.touched);
        // SAFETY: this is the zero-copy boundary. Every entry of this recycled sample was written
        // by this writer when the sample was last loaned (a full write, then sparse updates that
        // keep the `known` record exact), and `VertexCorrection` is plain data (f32s and a u32,
        // any bit pattern valid). Shared memory is not reset between loans and subscribers cannot
        // write to it, so the entries not written now still hold zeros from before.
        unsafe { sample.assume_init() }
    }
}
