//! How a run starts on the plane: the holding torque applied before the controller takes
//! over.
use arm::{compute_gravity, compute_tool_jacobian, Data, Model, Plane};

/// The torque that holds the arm at rest at `q0` while pressing the plane with `preload`
/// newtons, from the given (nominal) model: `τ = g(q0) − J(q0)ᵀ·preload` with the
/// constraint row `J = nᵀ J_lin` (ALGORITHM.md §3 eq. 14: `M q'' + C q' + g = τ + Jᵀλ`,
/// so at rest with λ = preload the joints need τ = g − Jᵀλ). `preload = 0` gives g(q0).
/// Writes n entries into `out`.
pub fn holding_torque(model: &Model, data: &mut Data, plane: &Plane, q0: &[f64], preload: f64, out: &mut [f64]) {
    let n = model.nv().min(out.len());
    let g = compute_gravity(model, data, q0);
    for (o, gi) in out.iter_mut().zip(g.iter()).take(n) {
        *o = *gi;
    }
    if preload != 0.0 {
        compute_tool_jacobian(model, data, q0);
        let (j, nr) = (&data.tool_jacobian, &plane.normal);
        for (c, o) in out.iter_mut().enumerate().take(n) {
            *o -= (nr.x * j[(0, c)] + nr.y * j[(1, c)] + nr.z * j[(2, c)]) * preload;
        }
    }
}
