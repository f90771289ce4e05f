//! Data-enabled extremum seeking in space (docs/model.md §10.8, (10.12)-(10.17)): the plane's
//! DES law (§6.3, (6.4)-(6.6)) with a basis of monomials in three variables, the projection on
//! a navigation ball and the exact gradient of the stored sphere's barrier on the prisms.

mod params;

use params::exponents3;
pub use params::{
    check_richness3, grid3, weights_for_order3, Des3Params, MAX_ORDER3, MAX_WEIGHTS3,
};

use super::controller::position;
use super::{Setting3, SpaceController, SpaceLaw, Vec3};
use crate::des::{psi_factor, DataTerm, WEIGHT_NAMES};
use crate::geometry::State;
use crate::{DesError, Logic};
use hybrid_core::param::ParamError;
use hybrid_core::{ByLane, LaneFlow, Real};

/// The DES law in space over the continuous state (z1, z2, z3, w_1 .. w_n), N = 3 + n
/// (docs/model.md §10.8):
///
/// - dz/dt = kappa (-z + P_F(z - grad(b(z)^T w) - grad B(z)) - e(z))      (10.13)
/// - dw/dt = -gamma [alpha1 Psi(z) (b(z)^T w - y) + alpha2 (M w - v)]      (10.14)
/// - Psi(v) = b(v) / (1 + b(v)^T b(v))^2
///
/// with y = J(z), P_F the projection onto the navigation ball, grad B the exact gradient of the
/// stored sphere's barrier ([`Setting3::barrier_gradient`]) and e the tube's velocity (10.7).
/// The recorded sums M and v are precomputed: a flow evaluation costs O(n^2) and allocates
/// nothing.
#[derive(Debug, Clone)]
pub struct Des3Law<const N: usize> {
    params: Des3Params,
    scale: f64,
    exps: Vec<[usize; 3]>,
    data: Vec<Vec3>,
    term: DataTerm,
}

/// Something to do with a DES law in space, whatever state dimension N = 3 + n its order needs:
/// [`with_des3_law`] picks N from the order at run time.
pub trait WithDes3Law {
    /// What it gives.
    type Output;
    /// Does it with `law`.
    fn call<const N: usize>(self, law: Des3Law<N>) -> Self::Output;
}

/// Builds the DES law in space of `params.plane.order` (state dimension 3 + n: 7, 13 or 23 for
/// m = 1, 2, 3) from the recorded points `data`, and hands it to `f`.
pub fn with_des3_law<F: WithDes3Law>(
    params: Des3Params,
    data: Vec<Vec3>,
    setting: &Setting3,
    f: F,
) -> Result<F::Output, DesError> {
    params.validate()?;
    Ok(match params.order() {
        1 => f.call(Des3Law::<7>::new(params, data, setting)?),
        2 => f.call(Des3Law::<13>::new(params, data, setting)?),
        _ => f.call(Des3Law::<23>::new(params, data, setting)?),
    })
}

impl<const N: usize> Des3Law<N> {
    /// Builds the law for `setting` from the recorded points `data`; fails if a gain is out of
    /// range or a variant unsupported, if N is not 3 plus the number of weights of the order,
    /// or if the data are not sufficiently rich (10.16).
    pub fn new(params: Des3Params, data: Vec<Vec3>, setting: &Setting3) -> Result<Self, DesError> {
        params.validate()?;
        let n = weights_for_order3(params.order());
        if N != n + 3 {
            let m = format!(
                "order {} in space needs a state of dimension {}, not {N}",
                params.order(),
                n + 3
            );
            return Err(ParamError::new("order", m).into());
        }
        check_richness3(&params, &data)?;
        let mut law = Self {
            params,
            scale: params.scale(),
            exps: exponents3(params.order()),
            data,
            term: DataTerm::default(),
        };
        law.term = law.data_term(setting);
        Ok(law)
    }

    /// Number of weights n.
    pub fn weights(&self) -> usize {
        self.exps.len()
    }

    /// The gains.
    pub fn params(&self) -> &Des3Params {
        &self.params
    }

    /// The recorded points.
    pub fn data(&self) -> &[Vec3] {
        &self.data
    }

    /// The weights of the state `x` converted to the unscaled monomials z1^i z2^j z3^k about
    /// the navigation centre, in the basis order 1, z1, z2, z3, z1^2, z1 z2, z1 z3, z2^2, ...
    pub fn unscaled_weights(&self, x: &State<N>) -> Vec<f64> {
        let s = self.scale;
        let w = |(i, e): (usize, &[usize; 3])| x[3 + i] / s.powi((e[0] + e[1] + e[2]) as i32);
        self.exps.iter().enumerate().map(w).collect()
    }

    /// The powers u_c^k, k = 0..=m, of each coordinate of u = (z - z_c) / scale.
    fn powers(&self, z: &Vec3) -> [[f64; MAX_ORDER3 + 1]; 3] {
        let u = (z - self.params.nav_center) / self.scale;
        let mut p = [[1.0; MAX_ORDER3 + 1]; 3];
        for (c, pc) in p.iter_mut().enumerate() {
            for k in 1..=self.params.order() {
                pc[k] = pc[k - 1] * u[c];
            }
        }
        p
    }

    /// b(z) into `out[..n]` (10.12).
    pub fn basis(&self, z: &Vec3, out: &mut [f64; MAX_WEIGHTS3]) {
        let p = self.powers(z);
        for (o, e) in out.iter_mut().zip(&self.exps) {
            *o = p[0][e[0]] * p[1][e[1]] * p[2][e[2]];
        }
    }

    /// grad_z (b(z)^T w) for the weights `w` (n of them).
    pub fn gradient(&self, z: &Vec3, w: &[f64]) -> Vec3 {
        let p = self.powers(z);
        let mut g = Vec3::zeros();
        for (wi, e) in w.iter().zip(&self.exps) {
            for c in 0..3 {
                if e[c] == 0 {
                    continue;
                }
                let mut t = wi * e[c] as f64;
                for (a, pa) in p.iter().enumerate() {
                    t *= pa[if a == c { e[a] - 1 } else { e[a] }];
                }
                g[c] += t;
            }
        }
        g / self.scale
    }

    /// P_F(v): the projection onto the navigation ball of centre z_c and radius r_ns (10.13).
    pub fn project(&self, v: &Vec3) -> Vec3 {
        let c = self.params.nav_center;
        let r = self.params.plane.nav_radius;
        let d = (v - c).norm();
        match d <= r {
            true => *v,
            false => c + (v - c) * (r / d),
        }
    }

    /// M and v of (10.14) over the recorded points, y_k = J(z_k), summed in the data's order.
    fn data_term(&self, setting: &Setting3) -> DataTerm {
        let n = self.weights();
        let mut term = DataTerm::new(n);
        let mut b = [0.0; MAX_WEIGHTS3];
        for z in &self.data {
            let y = setting.signal.value(z);
            if !y.is_finite() {
                continue;
            }
            self.basis(z, &mut b);
            term.add(&b[..n], y);
        }
        term
    }

    /// dw/dt of (10.14) into `dx[3..]`, at the basis values `b` and the weights `w`.
    fn weight_rates(&self, b: &[f64], w: &[f64], y: f64, dx: &mut State<N>) {
        let p = &self.params.plane;
        let n = w.len();
        let psi_scale = psi_factor(b);
        let err: f64 = b.iter().zip(w).map(|(bi, wi)| bi * wi).sum::<f64>() - y;
        for i in 0..n {
            let now = p.alpha1 * b[i] * psi_scale * err;
            dx[3 + i] = -p.gamma * (now + p.alpha2 * self.term.residual(i, w));
        }
    }
}

impl<const N: usize> SpaceLaw<N> for Des3Law<N> {
    /// z(0) = x0, w(0) = 0.
    fn initial_state(&self, start: &Vec3, _setting: &Setting3) -> State<N> {
        let mut x = State::<N>::zeros();
        x[0] = start[0];
        x[1] = start[1];
        x[2] = start[2];
        x
    }

    /// (10.13)-(10.14), with y = J(z) and grad B of the stored sphere.
    #[inline]
    fn flow_map(&self, t: f64, x: &State<N>, d: &Logic, setting: &Setting3) -> State<N> {
        let z = position(x);
        let w = &x.as_slice()[3..];
        let n = w.len();
        let mut b = [0.0; MAX_WEIGHTS3];
        self.basis(&z, &mut b);
        let mut dx = State::<N>::zeros();
        self.weight_rates(&b[..n], w, setting.signal.value(&z), &mut dx);
        let grad = self.gradient(&z, w) + setting.barrier_gradient(t, &z, d);
        let target = self.project(&(z - grad));
        let e = setting.perturbation.velocity(&z);
        let dz = (target - z - e) * self.params.plane.kappa;
        dx[0] = dz[0];
        dx[1] = dz[1];
        dx[2] = dz[2];
        dx
    }

    /// "x", "y", "z", then w0 .. w(n-1).
    fn state_names(&self) -> [&'static str; N] {
        const XYZ: [&str; 3] = ["x", "y", "z"];
        std::array::from_fn(|i| if i < 3 { XYZ[i] } else { WEIGHT_NAMES[i - 3] })
    }
}

/// The kernel (docs/model.md §1.4): the lanes one by one, each through the scalar flow map.
impl<const N: usize> LaneFlow<N> for SpaceController<Des3Law<N>> {
    type Kernel<'a, R: Real> = ByLane<'a, N, Self>;

    #[inline]
    fn kernel<'a, R: Real>(sys: &[&'a Self], d: &[&'a Logic]) -> Self::Kernel<'a, R> {
        ByLane::new(sys, d)
    }
}
