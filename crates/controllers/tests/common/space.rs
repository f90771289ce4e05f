//! Shared fixtures of the tests in space (docs/model.md §10).

use controllers::space::{SpaceController, SpaceLaw, Sphere, Vec3};
use controllers::{JumpKind, Logic};
use hybrid_core::{F64x4, Job, LaneFlow, Observer, Sample, SimConfig};
use std::ops::ControlFlow;

/// The two obstacles of docs/model.md §2 lifted off the plane (§10.6): the centres of the plane
/// at the heights 3/7 and 5/28, on the straight segment from (-0.5, 0.5, 0.5) to (3, 0, 0).
pub fn two_spheres() -> Vec<Sphere> {
    vec![
        Sphere::new(Vec3::new(0.0, 3.0 / 7.0, 3.0 / 7.0), 0.1),
        Sphere::new(Vec3::new(1.75, 5.0 / 28.0, 5.0 / 28.0), 0.1),
    ]
}

/// Every step's time and state folded into one number, with the steps and the jumps: two runs
/// agree to the bit where their fingerprints do.
#[derive(Default, Debug, PartialEq)]
pub struct Fingerprint {
    pub hash: u64,
    pub steps: u64,
    pub jumps: Vec<(u64, JumpKind)>,
}

impl<const N: usize> Observer<N, Logic, JumpKind> for Fingerprint {
    fn on_step(&mut self, s: Sample<'_, N, Logic>) -> ControlFlow<()> {
        for v in std::iter::once(s.time.t).chain(s.x.iter().copied()) {
            self.hash = (self.hash ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3);
        }
        self.steps += 1;
        ControlFlow::Continue(())
    }
    fn on_jump(&mut self, b: Sample<'_, N, Logic>, _a: Sample<'_, N, Logic>, e: &JumpKind) {
        self.jumps.push((b.time.t.to_bits(), *e));
    }
}

/// docs/model.md §1.4 in space: each controller's flow kernel, alone (`simulate_fused`) and
/// four at a time in lockstep, gives the run of the scalar flow map (`simulate`), step for step
/// and bit for bit. The number of jumps of the batch's scalar runs.
pub fn kernel_and_lockstep_give_the_scalar_run<L>(
    batch: &[SpaceController<L>],
    sim: &SimConfig,
) -> usize
where
    L: SpaceLaw<6>,
    SpaceController<L>: LaneFlow<6, Discrete = Logic, Event = JumpKind>,
{
    let mut lanes = Vec::new();
    hybrid_core::simulate_lockstep::<6, 4, F64x4, _, _, _>(
        batch.iter().map(|c| {
            let (x0, d0) = c.initial();
            Job {
                sys: c,
                x0,
                d0,
                cfg: sim,
                obs: Fingerprint::default(),
            }
        }),
        |i, r| lanes.push((i, r.unwrap().1)),
    );
    lanes.sort_by_key(|l| l.0);
    assert_eq!(lanes.len(), batch.len());
    let mut jumps = 0;
    for (c, (_, lane)) in batch.iter().zip(&lanes) {
        let (x0, d0) = c.initial();
        let mut scalar = Fingerprint::default();
        hybrid_core::simulate(c, x0, d0, sim, &mut scalar).unwrap();
        let mut fused = Fingerprint::default();
        hybrid_core::simulate_fused(c, x0, d0, sim, &mut fused).unwrap();
        jumps += scalar.jumps.len();
        assert_eq!(fused, scalar);
        assert_eq!(lane, &scalar);
    }
    jumps
}
