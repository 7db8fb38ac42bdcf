//! ByteTrack's (and SORT's/DeepSORT's) constant-velocity Kalman filter on boxes, state
//! (cx, cy, a, h) and their velocities, a = width / height.
//!
//! Written by hand rather than with `adskalman`/`nalgebra`: in this model the motion matrix
//! only couples each coordinate with its own velocity, the observation picks the four
//! coordinates, and every noise covariance is diagonal, so a covariance that starts diagonal
//! stays block-diagonal with four independent 2×2 (position, velocity) blocks. The 8×8 filter
//! is therefore *exactly* four scalar 2-state filters, a few lines each, with no matrix
//! inverse (the innovation covariance is diagonal); a generic linear-algebra crate would bring
//! a large dependency for arithmetic that is this small.
//!
//! Noise follows ByteTrack: standard deviations proportional to the box height (position
//! `std_weight_position`, velocity `std_weight_velocity`), fixed small values for the aspect
//! ratio. Computation is in f64; heights used for noise are floored at one pixel so a
//! degenerate prediction cannot produce a zero variance.

/// Box in the filter's measurement space: centre x, centre y, aspect (w / h), height.
pub type Xyah = [f64; 4];

/// The noise weights the filter is run with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanWeights {
    pub position: f64,
    pub velocity: f64,
}

/// One coordinate's (position, velocity) mean and 2×2 covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    pos: f64,
    vel: f64,
    /// var(pos), cov(pos, vel), var(vel).
    p00: f64,
    p01: f64,
    p11: f64,
}

/// A track's filter state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanBox {
    axes: [Axis; 4],
}

/// Aspect-ratio noise (absolute, not scaled by height), ByteTrack's constants.
const ASPECT_STD_POS: f64 = 1e-2;
const ASPECT_STD_VEL: f64 = 1e-5;
const ASPECT_STD_MEASURE: f64 = 1e-1;

impl KalmanBox {
    /// A new track at `z` with zero velocity and ByteTrack's initial uncertainty (twice the
    /// position noise, ten times the velocity noise).
    pub fn initiate(z: Xyah, w: KalmanWeights) -> Self {
        let h = noise_height(z[3]);
        let pos_std = [
            2.0 * w.position * h,
            2.0 * w.position * h,
            ASPECT_STD_POS,
            2.0 * w.position * h,
        ];
        let vel_std = [
            10.0 * w.velocity * h,
            10.0 * w.velocity * h,
            ASPECT_STD_VEL,
            10.0 * w.velocity * h,
        ];
        let axes = std::array::from_fn(|i| Axis {
            pos: z[i],
            vel: 0.0,
            p00: pos_std[i] * pos_std[i],
            p01: 0.0,
            p11: vel_std[i] * vel_std[i],
        });
        Self { axes }
    }

    /// One frame of constant-velocity motion: x ← F x, P ← F P Fᵀ + Q.
    pub fn predict(&mut self, w: KalmanWeights) {
        let h = noise_height(self.axes[3].pos);
        let q_pos = [
            w.position * h,
            w.position * h,
            ASPECT_STD_POS,
            w.position * h,
        ];
        let q_vel = [
            w.velocity * h,
            w.velocity * h,
            ASPECT_STD_VEL,
            w.velocity * h,
        ];
        for (i, a) in self.axes.iter_mut().enumerate() {
            a.pos += a.vel;
            a.p00 += 2.0 * a.p01 + a.p11 + q_pos[i] * q_pos[i];
            a.p01 += a.p11;
            a.p11 += q_vel[i] * q_vel[i];
        }
    }

    /// ByteTrack stops a lost track's height from growing or shrinking (it zeroes the height
    /// velocity before predicting a track that is not currently tracked).
    pub fn freeze_height(&mut self) {
        self.axes[3].vel = 0.0;
    }

    /// Measurement noise variances for the current state.
    fn measurement_var(&self, w: KalmanWeights) -> [f64; 4] {
        let h = noise_height(self.axes[3].pos);
        let s = [
            w.position * h,
            w.position * h,
            ASPECT_STD_MEASURE,
            w.position * h,
        ];
        s.map(|v| v * v)
    }

    /// Correct with a measured box.
    pub fn update(&mut self, z: Xyah, w: KalmanWeights) {
        let r = self.measurement_var(w);
        for (i, a) in self.axes.iter_mut().enumerate() {
            let s = a.p00 + r[i];
            let innovation = z[i] - a.pos;
            let k0 = a.p00 / s;
            let k1 = a.p01 / s;
            a.pos += k0 * innovation;
            a.vel += k1 * innovation;
            // P − K S Kᵀ, written out for the 2×2 block.
            let (p00, p01, p11) = (a.p00, a.p01, a.p11);
            a.p00 = p00 - k0 * p00;
            a.p01 = p01 - k0 * p01;
            a.p11 = p11 - k1 * p01;
        }
    }

    /// Squared Mahalanobis distance of a measured box from the projected state (all four
    /// coordinates; compare with 9.4877, the 95 % chi-square quantile for 4 dof).
    pub fn mahalanobis_sq(&self, z: Xyah, w: KalmanWeights) -> f64 {
        let r = self.measurement_var(w);
        self.axes
            .iter()
            .zip(r)
            .zip(z)
            .map(|((a, r), z)| {
                let d = z - a.pos;
                d * d / (a.p00 + r)
            })
            .sum()
    }

    /// The mean box, (cx, cy, a, h).
    pub fn mean(&self) -> Xyah {
        self.axes.map(|a| a.pos)
    }

    /// The mean velocity, per frame, of (cx, cy, a, h).
    #[cfg(test)]
    pub fn velocity(&self) -> Xyah {
        self.axes.map(|a| a.vel)
    }

    /// The mean box as `[x1, y1, x2, y2]` (may be degenerate if the filter diverged; callers
    /// treat a non-positive size as "no overlap").
    pub fn tlbr(&self) -> [f32; 4] {
        xyah_to_tlbr(self.mean())
    }
}

fn noise_height(h: f64) -> f64 {
    if h.is_finite() { h.max(1.0) } else { 1.0 }
}

/// `[x1, y1, x2, y2]` → (cx, cy, w / h, h). Callers pass only boxes with positive size.
pub fn tlbr_to_xyah(b: [f32; 4]) -> Xyah {
    let [x1, y1, x2, y2] = b.map(f64::from);
    let (w, h) = (x2 - x1, y2 - y1);
    [(x1 + x2) / 2.0, (y1 + y2) / 2.0, w / h, h]
}

/// (cx, cy, a, h) → `[x1, y1, x2, y2]`.
pub fn xyah_to_tlbr(m: Xyah) -> [f32; 4] {
    let [cx, cy, a, h] = m;
    let w = a * h;
    [cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0].map(|v| v as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: KalmanWeights = KalmanWeights {
        position: 1.0 / 20.0,
        velocity: 1.0 / 160.0,
    };

    /// The block-diagonal filter must agree with the full 8×8 formulation. This writes the
    /// 8×8 matrices out naively and compares a few predict/update cycles.
    #[test]
    #[allow(clippy::needless_range_loop)] // matrix code reads best with indices
    fn matches_full_8x8_filter() {
        type M = [[f64; 8]; 8];
        fn mul(a: &M, b: &M) -> M {
            let mut c = [[0.0; 8]; 8];
            for i in 0..8 {
                for j in 0..8 {
                    for k in 0..8 {
                        c[i][j] += a[i][k] * b[k][j];
                    }
                }
            }
            c
        }
        fn transpose(a: &M) -> M {
            let mut t = [[0.0; 8]; 8];
            for i in 0..8 {
                for j in 0..8 {
                    t[i][j] = a[j][i];
                }
            }
            t
        }
        let z0 = [100.0, 50.0, 0.5, 40.0];
        let mut f = KalmanBox::initiate(z0, W);
        // Full-state reference.
        let h0 = z0[3];
        let s0 = [
            2.0 * W.position * h0,
            2.0 * W.position * h0,
            1e-2,
            2.0 * W.position * h0,
            10.0 * W.velocity * h0,
            10.0 * W.velocity * h0,
            1e-5,
            10.0 * W.velocity * h0,
        ];
        let mut x = [z0[0], z0[1], z0[2], z0[3], 0.0, 0.0, 0.0, 0.0];
        let mut p: M = [[0.0; 8]; 8];
        for i in 0..8 {
            p[i][i] = s0[i] * s0[i];
        }
        let mut fm: M = [[0.0; 8]; 8];
        for i in 0..8 {
            fm[i][i] = 1.0;
        }
        for i in 0..4 {
            fm[i][i + 4] = 1.0;
        }
        let zs = [
            [104.0, 51.0, 0.52, 41.0],
            [109.0, 50.5, 0.49, 42.5],
            [113.0, 52.0, 0.5, 42.0],
        ];
        for z in zs {
            // predict
            let h = x[3];
            let q = [
                W.position * h,
                W.position * h,
                1e-2,
                W.position * h,
                W.velocity * h,
                W.velocity * h,
                1e-5,
                W.velocity * h,
            ];
            let mut nx = [0.0; 8];
            for i in 0..8 {
                for k in 0..8 {
                    nx[i] += fm[i][k] * x[k];
                }
            }
            x = nx;
            p = mul(&mul(&fm, &p), &transpose(&fm));
            for i in 0..8 {
                p[i][i] += q[i] * q[i];
            }
            f.predict(W);
            // update: S = P[0..4,0..4] + R; K = P[:,0..4] S^-1 (S is diagonal here: check).
            let h = x[3];
            let r = [W.position * h, W.position * h, 1e-1, W.position * h];
            for i in 0..4 {
                for j in 0..4 {
                    if i != j {
                        assert!(p[i][j].abs() < 1e-12, "S not diagonal");
                    }
                }
            }
            let s: Vec<f64> = (0..4).map(|i| p[i][i] + r[i] * r[i]).collect();
            let mut k = [[0.0; 4]; 8];
            for i in 0..8 {
                for j in 0..4 {
                    k[i][j] = p[i][j] / s[j];
                }
            }
            let y: Vec<f64> = (0..4).map(|i| z[i] - x[i]).collect();
            for i in 0..8 {
                for j in 0..4 {
                    x[i] += k[i][j] * y[j];
                }
            }
            let mut np = p;
            for i in 0..8 {
                for j in 0..8 {
                    for m in 0..4 {
                        np[i][j] -= k[i][m] * s[m] * k[j][m];
                    }
                }
            }
            p = np;
            f.update(z, W);
            let mean = f.mean();
            let vel = f.velocity();
            for i in 0..4 {
                assert!(
                    (mean[i] - x[i]).abs() < 1e-9,
                    "mean {i}: {} vs {}",
                    mean[i],
                    x[i]
                );
                assert!(
                    (vel[i] - x[i + 4]).abs() < 1e-9,
                    "vel {i}: {} vs {}",
                    vel[i],
                    x[i + 4]
                );
                assert!((f.axes[i].p00 - p[i][i]).abs() < 1e-9);
                assert!((f.axes[i].p01 - p[i][i + 4]).abs() < 1e-9);
                assert!((f.axes[i].p11 - p[i + 4][i + 4]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn learns_constant_velocity() {
        let mut f = KalmanBox::initiate([0.0, 0.0, 1.0, 20.0], W);
        for t in 1..=10 {
            f.predict(W);
            f.update([5.0 * f64::from(t), 0.0, 1.0, 20.0], W);
        }
        let v = f.velocity();
        assert!((v[0] - 5.0).abs() < 0.5, "vx {}", v[0]);
        f.predict(W);
        assert!((f.mean()[0] - 55.0).abs() < 3.0, "x {}", f.mean()[0]);
        assert!(f.mahalanobis_sq([55.0, 0.0, 1.0, 20.0], W) < 9.4877);
        assert!(f.mahalanobis_sq([95.0, 0.0, 1.0, 20.0], W) > 9.4877);
    }

    #[test]
    fn box_conversions_round_trip() {
        let b = [10.0, 20.0, 40.0, 80.0];
        let back = xyah_to_tlbr(tlbr_to_xyah(b));
        for i in 0..4 {
            assert!((back[i] - b[i]).abs() < 1e-4);
        }
    }
}
