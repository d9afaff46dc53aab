use super::OdeSystem;
use nalgebra::SVector;

/// One classical fourth-order Runge–Kutta step of size `h` from `(t, x)`.
#[inline]
pub fn rk4_step<const N: usize, S: OdeSystem<N> + ?Sized>(
    sys: &S,
    t: f64,
    x: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    let k1 = sys.rhs(t, x);
    let k2 = sys.rhs(t + 0.5 * h, &(x + k1 * (0.5 * h)));
    let k3 = sys.rhs(t + 0.5 * h, &(x + k2 * (0.5 * h)));
    let k4 = sys.rhs(t + h, &(x + k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// Harmonic oscillator x'' = −x, exact solution (cos t, −sin t).
    fn oscillator(_t: f64, x: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(x[1], -x[0])
    }

    fn error_at_one(n: usize) -> f64 {
        let h = 1.0 / n as f64;
        let mut x = Vector2::new(1.0, 0.0);
        for i in 0..n {
            x = rk4_step(&oscillator, i as f64 * h, &x, h);
        }
        (x - Vector2::new(1f64.cos(), -1f64.sin())).norm()
    }

    #[test]
    fn converges_at_fourth_order() {
        let e1 = error_at_one(20);
        let e2 = error_at_one(40);
        let order = (e1 / e2).log2();
        assert!((order - 4.0).abs() < 0.1, "observed order {order}");
    }
}
