//! Hybrid data-enabled extremum seeking H_DES (docs/model.md §6.3, (6.4)-(6.6)): the law and
//! its flow map; its parameters are in [`params`], its recorded data and their richness check in
//! [`data`].

mod data;
mod params;

use crate::controller::by_lane_kernel;
use data::exponents;
pub(crate) use data::rank;
pub use data::{check_richness, grid, DesError, PoorData};
use params::MAX_WEIGHTS;
pub use params::{weights_for_order, Acceleration, BarrierModel, DesParams, MAX_ORDER};

use crate::geometry::{State, Vec2};
use crate::{FlowLaw, Logic, Mode, ObstacleId, Setting};
use hybrid_core::param::ParamError;

/// The recorded-data term of (6.5), in the plane for one logic state (q, r) and in space
/// (10.14): M = sum_k Psi(z_k) b(z_k)^T (n x n, row-major) and v = sum_k Psi(z_k) y_k, over the
/// points where y_k is finite, summed in the data's order.
#[derive(Debug, Clone, Default)]
pub(crate) struct DataTerm {
    m: Vec<f64>,
    v: Vec<f64>,
}

impl DataTerm {
    /// No points yet, at n weights.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            m: vec![0.0; n * n],
            v: vec![0.0; n],
        }
    }

    /// Adds the point whose n basis values are `b` and whose reading is `y`.
    pub(crate) fn add(&mut self, b: &[f64], y: f64) {
        let n = self.v.len();
        let scale = psi_factor(b);
        for (i, row) in self.m.chunks_exact_mut(n).enumerate() {
            let psi = b[i] * scale;
            self.v[i] += psi * y;
            for (mij, bj) in row.iter_mut().zip(b) {
                *mij += psi * bj;
            }
        }
    }

    /// (M w - v)_i, the data's pull on the weight w_i.
    #[inline(always)]
    pub(crate) fn residual(&self, i: usize, w: &[f64]) -> f64 {
        let n = self.v.len();
        let row = &self.m[i * n..(i + 1) * n];
        let mw: f64 = row.iter().zip(w).map(|(a, b)| a * b).sum();
        mw - self.v[i]
    }
}

/// The DES law over a continuous state (z1, z2, w_1 .. w_n), N = 2 + n.
///
/// - dz/dt = kappa (-z + P_F(z - grad_b(z)^T w) - epsilon s(z))
/// - dw/dt = -gamma [alpha1 Psi(z) (b(z)^T w - y) + alpha2 sum_k Psi(z_k) (b(z_k)^T w - y_k)]
/// - Psi(v) = b(v) / (1 + b(v)^T b(v))^2
///
/// The recorded sum is precomputed for every logic state it can see (no barrier, and each
/// obstacle stored in each mode), so a flow evaluation costs O(n^2) and allocates nothing.
#[derive(Debug, Clone)]
pub struct DesLaw<const N: usize> {
    params: DesParams,
    scale: f64,
    exps: Vec<(i32, i32)>,
    data: Vec<Vec2>,
    terms: Vec<DataTerm>,
}

/// Something to do with a DES law, whatever state dimension N = 2 + n its order needs: the
/// engine is monomorphised over N, and [`with_des_law`] picks it from the order at run time.
pub trait WithDesLaw {
    /// What it gives.
    type Output;
    /// Does it with `law`.
    fn call<const N: usize>(self, law: DesLaw<N>) -> Self::Output;
}

/// Builds the DES law of `params.order` (state dimension 2 + (m + 1)(m + 2) / 2) and hands it to
/// `f`.
pub fn with_des_law<F: WithDesLaw>(
    params: DesParams,
    data: Vec<Vec2>,
    setting: &Setting,
    f: F,
) -> Result<F::Output, DesError> {
    params.validate()?;
    Ok(match (params.order, params.velocity_states()) {
        (1, 0) => f.call(DesLaw::<5>::new(params, data, setting)?),
        (2, 0) => f.call(DesLaw::<8>::new(params, data, setting)?),
        (3, 0) => f.call(DesLaw::<12>::new(params, data, setting)?),
        (4, 0) => f.call(DesLaw::<17>::new(params, data, setting)?),
        (5, 0) => f.call(DesLaw::<23>::new(params, data, setting)?),
        (6, 0) => f.call(DesLaw::<30>::new(params, data, setting)?),
        (7, 0) => f.call(DesLaw::<38>::new(params, data, setting)?),
        (_, 0) => f.call(DesLaw::<47>::new(params, data, setting)?),
        (1, _) => f.call(DesLaw::<7>::new(params, data, setting)?),
        (2, _) => f.call(DesLaw::<10>::new(params, data, setting)?),
        (3, _) => f.call(DesLaw::<14>::new(params, data, setting)?),
        (4, _) => f.call(DesLaw::<19>::new(params, data, setting)?),
        (5, _) => f.call(DesLaw::<25>::new(params, data, setting)?),
        (6, _) => f.call(DesLaw::<32>::new(params, data, setting)?),
        (7, _) => f.call(DesLaw::<40>::new(params, data, setting)?),
        (_, _) => f.call(DesLaw::<49>::new(params, data, setting)?),
    })
}

impl<const N: usize> DesLaw<N> {
    /// Builds the law for `setting` from the recorded points `data`; fails if a gain is out of
    /// range, if N is not 2 plus the number of weights of the order, or if the data are not
    /// sufficiently rich.
    pub fn new(params: DesParams, data: Vec<Vec2>, setting: &Setting) -> Result<Self, DesError> {
        params.validate()?;
        params.validate_setting(setting)?;
        let n = weights_for_order(params.order);
        let dim = n + 2 + params.velocity_states();
        if N != dim {
            return Err(ParamError::new(
                "order",
                format!(
                    "order {} needs a state of dimension {dim}, not {N}",
                    params.order
                ),
            )
            .into());
        }
        check_richness(&params, &data)?;
        let mut law = Self {
            params,
            scale: params.scale(),
            exps: exponents(params.order),
            data,
            terms: Vec::new(),
        };
        let mut terms = vec![law.term(setting, None, Mode::Below)];
        let learned = params.barrier == BarrierModel::Learned;
        for i in (0..setting.obstacles.len()).filter(|_| learned) {
            for q in [Mode::Below, Mode::Above] {
                terms.push(law.term(setting, Some(ObstacleId(i)), q));
            }
        }
        law.terms = terms;
        Ok(law)
    }

    /// Number of weights n.
    pub fn weights(&self) -> usize {
        self.exps.len()
    }

    /// The weights of the state `x` converted to the unscaled monomials z1^i z2^j (about the
    /// navigation centre), in the basis order 1, z1, z2, z1^2, z1 z2, z2^2, ...
    pub fn unscaled_weights(&self, x: &State<N>) -> Vec<f64> {
        self.exps
            .iter()
            .enumerate()
            .map(|(i, (a, b))| x[2 + i] / self.scale.powi(a + b))
            .collect()
    }

    /// The powers u1^k and u2^k, k = 0..=m, of u = (z - z_c) / scale.
    fn powers(&self, z: &Vec2) -> ([f64; MAX_ORDER + 1], [f64; MAX_ORDER + 1]) {
        let u = (z - self.params.nav_center) / self.scale;
        let mut pu = [1.0; MAX_ORDER + 1];
        let mut pv = [1.0; MAX_ORDER + 1];
        for k in 1..=self.params.order {
            pu[k] = pu[k - 1] * u[0];
            pv[k] = pv[k - 1] * u[1];
        }
        (pu, pv)
    }

    /// b(z) into `out[..n]`.
    fn basis(&self, z: &Vec2, out: &mut [f64; MAX_WEIGHTS]) {
        let (pu, pv) = self.powers(z);
        for (o, &(i, j)) in out.iter_mut().zip(&self.exps) {
            *o = pu[i as usize] * pv[j as usize];
        }
    }

    /// grad_z (b(z)^T w).
    fn gradient(&self, z: &Vec2, w: &[f64]) -> Vec2 {
        let s = self.scale;
        let (pu, pv) = self.powers(z);
        let mut g = Vec2::zeros();
        for (wi, &(i, j)) in w.iter().zip(&self.exps) {
            if i > 0 {
                g[0] += wi * i as f64 * pu[i as usize - 1] * pv[j as usize];
            }
            if j > 0 {
                g[1] += wi * j as f64 * pu[i as usize] * pv[j as usize - 1];
            }
        }
        g / s
    }

    fn term(&self, setting: &Setting, stored: Option<ObstacleId>, q: Mode) -> DataTerm {
        let n = self.weights();
        let logic = Logic {
            held: None,
            q,
            stored,
            c: setting.sensor.c0,
        };
        let mut term = DataTerm::new(n);
        let mut b = [0.0; MAX_WEIGHTS];
        for z in &self.data {
            let y = match self.params.barrier {
                BarrierModel::Known => setting.signal.value(0.0, z),
                BarrierModel::Learned => setting.localization_at(0.0, z, q, &logic),
            };
            if !y.is_finite() {
                continue;
            }
            self.basis(z, &mut b);
            term.add(&b[..n], y);
        }
        term
    }

    fn term_for(&self, logic: &Logic) -> &DataTerm {
        match (self.params.barrier, logic.stored) {
            (BarrierModel::Learned, Some(ObstacleId(i))) => {
                &self.terms[1 + 2 * i + usize::from(logic.q == Mode::Above)]
            }
            _ => &self.terms[0],
        }
    }

    /// Central-difference gradient of the known barrier term at z (zero without an obstacle).
    fn barrier_gradient(&self, t: f64, z: &Vec2, logic: &Logic, setting: &Setting) -> Vec2 {
        if logic.stored.is_none() {
            return Vec2::zeros();
        }
        let h = 1e-7;
        let f =
            |dx: f64, dy: f64| setting.barrier_term(t, &(z + Vec2::new(dx, dy)), logic.q, logic);
        Vec2::new(
            (f(h, 0.0) - f(-h, 0.0)) / (2.0 * h),
            (f(0.0, h) - f(0.0, -h)) / (2.0 * h),
        )
    }

    /// P_F(v): the projection onto the disc F.
    fn project(&self, v: &Vec2) -> Vec2 {
        let c = self.params.nav_center;
        let d = (v - c).norm();
        if d <= self.params.nav_radius {
            *v
        } else {
            c + (v - c) * (self.params.nav_radius / d)
        }
    }
}

/// The factor of Psi(v) = b(v) / (1 + b(v)^T b(v))^2 (docs/model.md §6.3, (6.6)) for the basis
/// values `b`.
pub(crate) fn psi_factor(b: &[f64]) -> f64 {
    let bb: f64 = b.iter().map(|x| x * x).sum();
    1.0 / ((1.0 + bb) * (1.0 + bb))
}

/// The weights' names in logs, w0 .. w44 (also the space law's, §10.8).
pub(crate) const WEIGHT_NAMES: [&str; MAX_WEIGHTS] = [
    "w0", "w1", "w2", "w3", "w4", "w5", "w6", "w7", "w8", "w9", "w10", "w11", "w12", "w13", "w14",
    "w15", "w16", "w17", "w18", "w19", "w20", "w21", "w22", "w23", "w24", "w25", "w26", "w27",
    "w28", "w29", "w30", "w31", "w32", "w33", "w34", "w35", "w36", "w37", "w38", "w39", "w40",
    "w41", "w42", "w43", "w44",
];

impl<const N: usize> FlowLaw<N> for DesLaw<N> {
    by_lane_kernel!(N);

    /// The position is (x1, x2) of the state.
    const POSITION_IS_STATE: bool = true;

    fn flow_map(&self, t: f64, x: &State<N>, logic: &Logic, setting: &Setting) -> State<N> {
        let p = &self.params;
        let n = N - 2 - p.velocity_states();
        let z = Vec2::new(x[0], x[1]);
        let w = &x.as_slice()[2..2 + n];
        let mut b = [0.0; MAX_WEIGHTS];
        self.basis(&z, &mut b);
        let psi_scale = psi_factor(&b[..n]);
        let known = self.params.barrier == BarrierModel::Known;
        let y = if known {
            setting.signal_measured(t, &z)
        } else {
            setting.localization(t, &z, logic.q, logic)
        };
        let err: f64 = b[..n].iter().zip(w).map(|(bi, wi)| bi * wi).sum::<f64>() - y;
        let term = self.term_for(logic);
        let mut dx = State::<N>::zeros();
        for i in 0..n {
            let now = p.alpha1 * b[i] * psi_scale * err;
            dx[2 + i] = -p.gamma * (now + p.alpha2 * term.residual(i, w));
        }
        let mut grad = self.gradient(&z, w);
        if known {
            grad +=
                self.barrier_gradient(t, &setting.perturbation.measured_at(t, &z), logic, setting);
        }
        let target = self.project(&(z - grad));
        let e = setting.perturbation.velocity(t, &z);
        let force = target - z - e;
        let dz = match p.acceleration {
            Acceleration::None => force * p.kappa,
            Acceleration::HeavyBall | Acceleration::Nesterov => {
                let v = Vec2::new(x[N - 2], x[N - 1]);
                let dv = force * (p.stiffness * p.stiffness) - v * p.damping_at(t);
                dx[N - 2] = dv[0];
                dx[N - 1] = dv[1];
                v
            }
        };
        dx[0] = dz[0];
        dx[1] = dz[1];
        dx
    }

    #[inline]
    fn position(&self, _t: f64, x: &State<N>) -> Vec2 {
        Vec2::new(x[0], x[1])
    }

    /// z(0) = x0, w(0) = 0 (and v(0) = 0).
    fn initial_state(&self, start: &Vec2, _setting: &Setting) -> State<N> {
        let mut x = State::<N>::zeros();
        x[0] = start[0];
        x[1] = start[1];
        x
    }

    fn state_names(&self) -> Vec<&'static str> {
        let mut v = vec!["x", "y"];
        v.extend_from_slice(&WEIGHT_NAMES[..N - 2 - self.params.velocity_states()]);
        if self.params.velocity_states() > 0 {
            v.extend_from_slice(&["v_x", "v_y"]);
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Signal;

    fn setting() -> Setting {
        Setting::new(Signal::default(), vec![])
    }

    #[test]
    fn weight_counts() {
        assert_eq!([2, 4, 6, 8].map(weights_for_order), [6, 15, 28, 45]);
    }

    #[test]
    fn basis_and_gradient_agree_with_finite_differences() {
        let p = DesParams {
            order: 4,
            ..Default::default()
        };
        let law = DesLaw::<17>::new(p, p.default_grid(), &setting()).unwrap();
        let w: Vec<f64> = (0..15).map(|i| (i as f64 * 0.37).sin()).collect();
        let f = |z: &Vec2| {
            let mut b = [0.0; MAX_WEIGHTS];
            law.basis(z, &mut b);
            b[..15].iter().zip(&w).map(|(a, b)| a * b).sum::<f64>()
        };
        let z = Vec2::new(0.7, -1.3);
        let g = law.gradient(&z, &w);
        let h = 1e-6;
        let gx = (f(&(z + Vec2::new(h, 0.0))) - f(&(z - Vec2::new(h, 0.0)))) / (2.0 * h);
        let gy = (f(&(z + Vec2::new(0.0, h))) - f(&(z - Vec2::new(0.0, h)))) / (2.0 * h);
        assert!(
            (g[0] - gx).abs() < 1e-6 && (g[1] - gy).abs() < 1e-6,
            "{g:?} vs {gx} {gy}"
        );
    }

    #[test]
    fn poor_data_is_rejected_with_the_rank() {
        let p = DesParams::default();
        // Four points on a line: rank 3 (1, t, t^2 along the line) of 6 needed.
        let line: Vec<Vec2> = (0..4).map(|i| Vec2::new(i as f64, 0.0)).collect();
        let e = DesLaw::<8>::new(p, line, &setting()).unwrap_err();
        assert_eq!(
            e,
            DesError::PoorData(PoorData {
                rank: 3,
                needed: 6,
                points: 4
            })
        );
        // A state dimension that does not fit the order, and a gain out of range.
        let e = DesLaw::<9>::new(p, p.default_grid(), &setting()).unwrap_err();
        assert!(matches!(e, DesError::Param(ParamError { ref field, .. }) if field == "order"));
        let bad = DesParams { gamma: 0.0, ..p };
        let e = DesLaw::<8>::new(bad, p.default_grid(), &setting()).unwrap_err();
        assert!(matches!(e, DesError::Param(ParamError { ref field, .. }) if field == "gamma"));
        assert!(DesLaw::<8>::new(p, p.default_grid(), &setting()).is_ok());
        let p8 = DesParams { order: 8, ..p };
        assert!(DesLaw::<47>::new(p8, p8.default_grid(), &setting()).is_ok());
    }

    #[test]
    fn projection_keeps_the_navigation_set() {
        let p = DesParams::default();
        let law = DesLaw::<8>::new(p, p.default_grid(), &setting()).unwrap();
        assert_eq!(law.project(&Vec2::new(1.0, 1.0)), Vec2::new(1.0, 1.0));
        let q = law.project(&Vec2::new(10.0, 0.0));
        assert!((q - Vec2::new(5.0, 0.0)).norm() < 1e-12);
    }
}
