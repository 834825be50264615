//! Writing corrections into loaned shared-memory samples, sparsely: the processor lists the
//! nonzero corrections, and only those are written.
//!
//! The corrections publisher recycles a small pool of samples. For each sample (known by its
//! payload address) the writer remembers which entries it left nonzero; when that sample comes
//! back it clears those and writes the new nonzero entries only, so a frame with few corrections
//! costs O(corrections), not O(vertices). A sample it has not seen is zeroed in full first.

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

impl CorrectionsWriter {
    /// Writes `out` (or nothing, for an error answer of length 0) into `sample`.
    pub fn write(&mut self, sample: Uninit, out: Option<&FrameOutput>) -> Ready {
        let n = sample.payload().len();
        let Some(o) = out.filter(|_| n > 0) else {
            return sample.write_from_fn(|_| VertexCorrection::default());
        };
        let key = sample.payload().as_ptr() as usize;
        let known = self.known.entry(key).or_insert(Known {
            len: 0,
            nonzero: Vec::new(),
        });
        let mut sample = if known.len == n {
            let mut sample = sample;
            for &i in &known.nonzero {
                if let Some(p) = sample.payload_mut().get_mut(i as usize) {
                    p.write(VertexCorrection::default());
                }
            }
            // SAFETY: this is the zero-copy boundary. Every entry of this recycled sample was
            // written by this writer when the sample was last loaned (zeroed in full, then sparse
            // updates that keep the `known` record exact), and the entries it left nonzero were
            // just cleared. `VertexCorrection` is plain data (f32s and a u32, any bit pattern
            // valid). Shared memory is not reset between loans and subscribers cannot write to
            // it, so every entry now holds zero.
            unsafe { sample.assume_init() }
        } else {
            known.len = n;
            sample.write_from_fn(|_| VertexCorrection::default())
        };
        let payload = sample.payload_mut();
        known.nonzero.clear();
        for c in &o.corrections {
            if let Some(p) = payload.get_mut(c.vertex as usize) {
                *p = c.value;
                known.nonzero.push(c.vertex);
            }
        }
        sample
    }
}
