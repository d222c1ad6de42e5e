//! Contact-point force basis (Koolen et al. 2016; DESIGN §4): each point's friction cone
//! is approximated by 4 unit vectors (μ cos θ_k, μ sin θ_k, 1)/√(1+μ²), θ_k = kπ/2, in the
//! contact frame, and ρ holds their non-negative magnitudes. The contact wrench at a
//! reference point c is Q ρ with column [β; (p − c) × β] (linear first).

use nalgebra::{Matrix3, Vector3};

pub const BASIS_PER_POINT: usize = 4;

/// The basis vectors in the contact frame.
pub fn friction_basis_local(mu: f64) -> [Vector3<f64>; BASIS_PER_POINT] {
    let norm = (1.0 + mu * mu).sqrt();
    std::array::from_fn(|k| {
        let theta = k as f64 * std::f64::consts::FRAC_PI_2;
        Vector3::new(mu * theta.cos(), mu * theta.sin(), 1.0) / norm
    })
}

/// The basis vectors in world, for a contact frame with rotation `world_r_contact`
/// (its z axis is the contact normal).
pub fn friction_basis_world(
    mu: f64,
    world_r_contact: &Matrix3<f64>,
) -> [Vector3<f64>; BASIS_PER_POINT] {
    friction_basis_local(mu).map(|b| world_r_contact * b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_vectors_lie_on_the_friction_cone_surface() {
        let mu = 0.8;
        for b in friction_basis_local(mu) {
            assert!((b.norm() - 1.0).abs() < 1e-15);
            let tangential = (b.x * b.x + b.y * b.y).sqrt();
            assert!((tangential / b.z - mu).abs() < 1e-12);
        }
        // The four are symmetric: their sum is purely normal.
        let sum: Vector3<f64> = friction_basis_local(mu).iter().sum();
        assert!(sum.x.abs() < 1e-15 && sum.y.abs() < 1e-15);
    }
}
