//! Smooth implicit surfaces Φ(p) = 0 of the tool point p (world coordinates, m).
//!
//! The paper's constraint Φ(q) = 0 (Bartolini, Ferrara, Punta 2000, §4 eq. 14; ALGORITHM.md
//! §3) is here `Φ(q) = φ(p_tool(q))` with a smooth scalar field φ of the tool point.
//! **Sign convention:** φ > 0 on the arm's side of the surface (free space), φ < 0 inside
//! the material, so that with `M q'' + C q' + g = τ + Jᵀ λ` the multiplier λ > 0 while the
//! tool presses onto the surface. The contact force on the tool is `λ ∇φ` (world): λ is in
//! newtons where |∇φ| = 1 (plane, sphere, cylinder — signed distances); for a quadric or a
//! height field the normal force is `λ |∇φ|` ([`SurfacePoint::gradient`]).
//!
//! Each kind gives φ, the gradient ∇φ and the Hessian ∇²φ in closed form; the constraint
//! layer turns them into J = ∇φᵀ J_p and the drift J'q' = ∇φ·(J_p' q') + (J_p q')ᵀ ∇²φ (J_p q')
//! (see [`crate::Constraint::terms`]). Every evaluation is allocation-free.
use std::fmt;
use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};

use crate::constraint::ConstraintError;
use crate::Plane;

/// φ, ∇φ and ∇²φ at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// φ(p): > 0 on the arm's side (m for the distance-like kinds).
    pub phi: f64,
    /// ∇φ(p) (world axes); points toward the arm's side.
    pub gradient: Vector3<f64>,
    /// ∇²φ(p), symmetric.
    pub hessian: Matrix3<f64>,
}

/// A user-supplied smooth implicit surface: φ, ∇φ and ∇²φ in closed form, with φ > 0 on the
/// arm's side. Called on the control path: must not allocate, block or panic.
pub trait SmoothSurface: Send + Sync + fmt::Debug {
    /// φ, ∇φ, ∇²φ at the point `p` (world, m).
    fn eval(&self, p: &Vector3<f64>) -> SurfacePoint;
}

/// A height function z = h(x, y) with its first and second derivatives in closed form.
/// Called on the control path: must not allocate, block or panic.
pub trait Height: Send + Sync + fmt::Debug {
    /// (h, [h_x, h_y], [[h_xx, h_xy], [h_xy, h_yy]]) at (x, y).
    fn height(&self, x: f64, y: f64) -> (f64, [f64; 2], [[f64; 2]; 2]);
}

/// Which side of a closed surface (sphere, cylinder) the arm is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The arm is outside (a ball, a convex cap, the outside of a pipe).
    Outside,
    /// The arm is inside (a bowl, the inside of a pipe).
    Inside,
}

impl Side {
    fn sign(self) -> f64 {
        match self {
            Side::Outside => 1.0,
            Side::Inside => -1.0,
        }
    }
}

fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Sphere: φ = s·(|p − c| − r), s = +1 with the arm outside, −1 inside. Not smooth at the
/// centre (NaN there).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre (world, m).
    pub center: Vector3<f64>,
    /// Radius (m), > 0.
    pub radius: f64,
    /// The arm's side.
    pub side: Side,
}

impl Sphere {
    /// A sphere; refuses a non-finite centre or a radius that is not finite and > 0.
    pub fn new(center: Vector3<f64>, radius: f64, side: Side) -> Result<Sphere, ConstraintError> {
        if !(finite3(&center) && radius.is_finite() && radius > 0.0) {
            return Err(ConstraintError::BadSurface(format!(
                "sphere: centre {:?} and radius {radius} must be finite, radius > 0",
                center.as_slice()
            )));
        }
        Ok(Sphere { center, radius, side })
    }

    fn eval(&self, p: &Vector3<f64>) -> SurfacePoint {
        let s = self.side.sign();
        let d = p - self.center;
        let rho = d.norm();
        let u = d / rho;
        SurfacePoint {
            phi: s * (rho - self.radius),
            gradient: u * s,
            hessian: (Matrix3::identity() - u * u.transpose()) * (s / rho),
        }
    }
}

/// Infinite circular cylinder about the line through `point` along the unit `axis`:
/// φ = s·(ρ − r) with ρ the distance from the axis. Not smooth on the axis (NaN there).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// A point of the axis (world, m).
    pub point: Vector3<f64>,
    /// Unit axis direction.
    pub axis: Vector3<f64>,
    /// Radius (m), > 0.
    pub radius: f64,
    /// The arm's side.
    pub side: Side,
}

impl Cylinder {
    /// A cylinder; the axis is normalised (refused if zero or non-finite).
    pub fn new(point: Vector3<f64>, axis: Vector3<f64>, radius: f64, side: Side) -> Result<Cylinder, ConstraintError> {
        let n = axis.norm();
        if !(finite3(&point) && n.is_finite() && n > 1e-12 && radius.is_finite() && radius > 0.0) {
            return Err(ConstraintError::BadSurface(format!(
                "cylinder: point {:?}, axis {:?}, radius {radius}: need finite values, a non-zero axis, radius > 0",
                point.as_slice(),
                axis.as_slice()
            )));
        }
        Ok(Cylinder { point, axis: axis / n, radius, side })
    }

    fn eval(&self, p: &Vector3<f64>) -> SurfacePoint {
        let s = self.side.sign();
        let a = &self.axis;
        let proj = Matrix3::identity() - a * a.transpose();
        let d = proj * (p - self.point);
        let rho = d.norm();
        let u = d / rho;
        SurfacePoint { phi: s * (rho - self.radius), gradient: u * s, hessian: (proj - u * u.transpose()) * (s / rho) }
    }
}

/// Quadric φ = pᵀ A p + bᵀ p + c (A symmetric): ellipsoids, paraboloids, saddles, planes.
/// The user chooses the signs so that φ > 0 on the arm's side. λ is scaled by |∇φ|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadric {
    /// Symmetric matrix A.
    pub a: Matrix3<f64>,
    /// Linear term b.
    pub b: Vector3<f64>,
    /// Constant c.
    pub c: f64,
}

impl Quadric {
    /// A quadric; A is symmetrised ((A + Aᵀ)/2); refused if non-finite or if A = 0 and b = 0.
    pub fn new(a: Matrix3<f64>, b: Vector3<f64>, c: f64) -> Result<Quadric, ConstraintError> {
        if !a.iter().all(|x| x.is_finite()) || !finite3(&b) || !c.is_finite() {
            return Err(ConstraintError::BadSurface("quadric: A, b and c must be finite".into()));
        }
        if a.amax() == 0.0 && b.amax() == 0.0 {
            return Err(ConstraintError::BadSurface("quadric: A = 0 and b = 0 is no surface".into()));
        }
        Ok(Quadric { a: (a + a.transpose()) * 0.5, b, c })
    }

    fn eval(&self, p: &Vector3<f64>) -> SurfacePoint {
        let ap = self.a * p;
        SurfacePoint { phi: p.dot(&ap) + self.b.dot(p) + self.c, gradient: ap * 2.0 + self.b, hessian: self.a * 2.0 }
    }
}

/// Height field: the surface z = h(x, y), arm above: φ = z − h(x, y),
/// ∇φ = (−h_x, −h_y, 1), ∇²φ = −[[h_xx, h_xy, 0], [h_xy, h_yy, 0], [0, 0, 0]].
/// λ is scaled by |∇φ| = √(1 + |∇h|²).
#[derive(Debug, Clone)]
pub struct HeightField {
    /// The height function.
    pub height: Arc<dyn Height>,
}

impl HeightField {
    /// A height field from any [`Height`].
    pub fn new(height: Arc<dyn Height>) -> HeightField {
        HeightField { height }
    }

    fn eval(&self, p: &Vector3<f64>) -> SurfacePoint {
        let (h, g, hh) = self.height.height(p.x, p.y);
        SurfacePoint {
            phi: p.z - h,
            gradient: Vector3::new(-g[0], -g[1], 1.0),
            hessian: Matrix3::new(-hh[0][0], -hh[0][1], 0.0, -hh[1][0], -hh[1][1], 0.0, 0.0, 0.0, 0.0),
        }
    }
}

impl PartialEq for HeightField {
    fn eq(&self, o: &HeightField) -> bool {
        Arc::ptr_eq(&self.height, &o.height)
    }
}

/// A corrugated sheet h = z0 + A·sin(kx·x + ky·y) (waves along (kx, ky), wavelength 2π/|k|).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineWave {
    /// Mean height (m).
    pub z0: f64,
    /// Amplitude (m).
    pub amplitude: f64,
    /// Wave numbers (rad/m).
    pub kx: f64,
    /// Wave numbers (rad/m).
    pub ky: f64,
}

impl Height for SineWave {
    fn height(&self, x: f64, y: f64) -> (f64, [f64; 2], [[f64; 2]; 2]) {
        let (s, c) = (self.kx * x + self.ky * y).sin_cos();
        let a = self.amplitude;
        let (kx, ky) = (self.kx, self.ky);
        (
            self.z0 + a * s,
            [a * kx * c, a * ky * c],
            [[-a * kx * kx * s, -a * kx * ky * s], [-a * kx * ky * s, -a * ky * ky * s]],
        )
    }
}

/// A Gaussian bump h = z0 + H·exp(−((x − cx)² + (y − cy)²) / (2σ²)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussianBump {
    /// Base height (m).
    pub z0: f64,
    /// Bump height H (m), may be negative (a dent).
    pub height: f64,
    /// Centre x (m).
    pub cx: f64,
    /// Centre y (m).
    pub cy: f64,
    /// Width σ (m), > 0.
    pub sigma: f64,
}

impl Height for GaussianBump {
    fn height(&self, x: f64, y: f64) -> (f64, [f64; 2], [[f64; 2]; 2]) {
        let (dx, dy) = (x - self.cx, y - self.cy);
        let s2 = self.sigma * self.sigma;
        let e = self.height * (-(dx * dx + dy * dy) / (2.0 * s2)).exp();
        let (gx, gy) = (-dx / s2 * e, -dy / s2 * e);
        let hxx = (dx * dx / s2 - 1.0) / s2 * e;
        let hyy = (dy * dy / s2 - 1.0) / s2 * e;
        let hxy = dx * dy / (s2 * s2) * e;
        (self.z0 + e, [gx, gy], [[hxx, hxy], [hxy, hyy]])
    }
}

/// One smooth surface for the tool point; [`Surface::eval`] gives φ, ∇φ, ∇²φ.
#[derive(Debug, Clone)]
pub enum Surface {
    /// A plane at any tilt (φ = n·p − d).
    Plane(Plane),
    /// A sphere.
    Sphere(Sphere),
    /// A circular cylinder.
    Cylinder(Cylinder),
    /// A quadric.
    Quadric(Quadric),
    /// A height field z = h(x, y).
    HeightField(HeightField),
    /// A user-supplied implicit surface.
    Custom(Arc<dyn SmoothSurface>),
}

impl Surface {
    /// φ, ∇φ, ∇²φ at `p` (world, m). Allocation-free.
    #[inline]
    pub fn eval(&self, p: &Vector3<f64>) -> SurfacePoint {
        match self {
            Surface::Plane(pl) => {
                SurfacePoint { phi: pl.normal.dot(p) - pl.offset, gradient: pl.normal, hessian: Matrix3::zeros() }
            }
            Surface::Sphere(s) => s.eval(p),
            Surface::Cylinder(c) => c.eval(p),
            Surface::Quadric(q) => q.eval(p),
            Surface::HeightField(h) => h.eval(p),
            Surface::Custom(c) => c.eval(p),
        }
    }

    /// Short name of the kind (plane, sphere, cylinder, quadric, height_field, custom).
    pub fn kind(&self) -> &'static str {
        match self {
            Surface::Plane(_) => "plane",
            Surface::Sphere(_) => "sphere",
            Surface::Cylinder(_) => "cylinder",
            Surface::Quadric(_) => "quadric",
            Surface::HeightField(_) => "height_field",
            Surface::Custom(_) => "custom",
        }
    }

    /// Parse one surface from a spec `KIND:v1,v2,...` (SI units):
    ///
    /// | spec | surface |
    /// |---|---|
    /// | `plane:nx,ny,nz,d` | n·p = d, unit n toward the arm |
    /// | `sphere:cx,cy,cz,r` / `sphere_inside:…` | arm outside / inside |
    /// | `cylinder:px,py,pz,ax,ay,az,r` / `cylinder_inside:…` | axis through p along a |
    /// | `quadric:a11,a12,a13,a22,a23,a33,b1,b2,b3,c` | pᵀAp + bᵀp + c |
    /// | `sine:z0,amplitude,kx,ky` | z = z0 + A sin(kx x + ky y) |
    /// | `bump:z0,height,cx,cy,sigma` | Gaussian bump |
    pub fn parse(spec: &str) -> Result<Surface, ConstraintError> {
        let bad = |m: String| ConstraintError::BadSurface(format!("'{spec}': {m}"));
        let (kind, rest) = spec.split_once(':').ok_or_else(|| bad("expected KIND:v1,v2,...".into()))?;
        let vals: Vec<f64> = rest
            .split(',')
            .map(|t| {
                let t = t.trim();
                t.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| bad(format!("'{t}' is not a finite number")))
            })
            .collect::<Result<_, _>>()?;
        let need = |n: usize| if vals.len() == n { Ok(()) } else { Err(bad(format!("{kind} needs {n} values, got {}", vals.len()))) };
        let v3 = |i: usize| Vector3::new(vals[i], vals[i + 1], vals[i + 2]);
        let wrap = |e: ConstraintError| match e {
            ConstraintError::BadSurface(m) => bad(m),
            other => bad(other.to_string()),
        };
        Ok(match kind.trim() {
            "plane" => {
                need(4)?;
                Surface::Plane(Plane::new(v3(0), vals[3]).map_err(wrap)?)
            }
            k @ ("sphere" | "sphere_inside") => {
                need(4)?;
                let side = if k == "sphere" { Side::Outside } else { Side::Inside };
                Surface::Sphere(Sphere::new(v3(0), vals[3], side).map_err(wrap)?)
            }
            k @ ("cylinder" | "cylinder_inside") => {
                need(7)?;
                let side = if k == "cylinder" { Side::Outside } else { Side::Inside };
                Surface::Cylinder(Cylinder::new(v3(0), v3(3), vals[6], side).map_err(wrap)?)
            }
            "quadric" => {
                need(10)?;
                let v = &vals;
                let a = Matrix3::new(v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5]);
                Surface::Quadric(Quadric::new(a, v3(6), v[9]).map_err(wrap)?)
            }
            "sine" => {
                need(4)?;
                Surface::HeightField(HeightField::new(Arc::new(SineWave { z0: vals[0], amplitude: vals[1], kx: vals[2], ky: vals[3] })))
            }
            "bump" => {
                need(5)?;
                if vals[4] <= 0.0 {
                    return Err(bad("sigma must be > 0".into()));
                }
                Surface::HeightField(HeightField::new(Arc::new(GaussianBump {
                    z0: vals[0],
                    height: vals[1],
                    cx: vals[2],
                    cy: vals[3],
                    sigma: vals[4],
                })))
            }
            other => {
                return Err(bad(format!(
                    "unknown surface kind '{other}' (plane, sphere, sphere_inside, cylinder, cylinder_inside, quadric, sine, bump)"
                )))
            }
        })
    }
}

impl From<Plane> for Surface {
    fn from(p: Plane) -> Surface {
        Surface::Plane(p)
    }
}
