//! How a problem's variables become postures of one arm-hand, and the spheres at a posture.

use autodiff::Scalar;
pub use robot_model::SPHERE_NAMES;
use robot_model::{ArmModel, CarriedObject, Vec3, N_JOINTS};

/// Which joints the variables are.
#[derive(Clone, Debug)]
pub enum Layout {
    /// A final posture problem (Pa): the variables are the 7 arm joints; the hand joints
    /// (spread, three flexions) are fixed at `hand`.
    Final {
        /// theta_8..theta_11 (rad).
        hand: [f64; 4],
    },
    /// A bounce posture problem (Pb): the variables are the bounce posture of the 7 arm joints
    /// and, with `free_hand`, of the spread and of one flexion common to the three fingers
    /// (n_j = 9); without, the hand has no back-and-forth movement (n_j = 7).
    Bounce {
        /// Start posture.
        theta0: [f64; N_JOINTS],
        /// Final posture.
        thetaf: [f64; N_JOINTS],
        /// Whether the hand joints have a bounce posture of their own.
        free_hand: bool,
        /// The direct profile at each sample, index 0..=n_t.
        direct: Vec<f64>,
        /// The bounce profile at each sample.
        bounce: Vec<f64>,
    },
}

/// One arm-hand in a problem: its model, what it carries, and how variables map to postures.
#[derive(Clone, Debug)]
pub struct ArmKin {
    /// The arm's kinematic model.
    pub model: ArmModel,
    /// An object held in the hand, whose spheres move with frame 7.
    pub carried: Option<CarriedObject>,
    /// The variables.
    pub layout: Layout,
}

impl ArmKin {
    /// Number of variables.
    pub fn n_vars(&self) -> usize {
        match &self.layout {
            Layout::Final { .. } => 7,
            Layout::Bounce { free_hand, .. } => {
                if *free_hand {
                    9
                } else {
                    7
                }
            }
        }
    }

    /// The 11-joint posture at sample `step` (ignored by a final posture problem).
    #[inline]
    pub fn posture<S: Scalar>(&self, step: usize, x: &[S]) -> [S; N_JOINTS] {
        match &self.layout {
            Layout::Final { hand } => {
                std::array::from_fn(|j| if j < 7 { x[j] } else { S::cst(hand[j - 7]) })
            }
            Layout::Bounce {
                theta0,
                thetaf,
                free_hand,
                direct,
                bounce,
            } => {
                let (g, b) = (direct[step], bounce[step]);
                std::array::from_fn(|j| {
                    let xb = if j < 7 {
                        x[j]
                    } else if *free_hand {
                        x[if j == 7 { 7 } else { 8 }]
                    } else {
                        S::cst(theta0[j])
                    };
                    crate::motion::trajectory::joint_at(theta0[j], thetaf[j], xb, g, b)
                })
            }
        }
    }

    /// Sphere centres at posture `q`: the arm-hand's 15, then the carried object's.
    #[inline]
    pub fn spheres<S: Scalar>(&self, q: &[S; N_JOINTS]) -> Vec<Vec3<S>> {
        match &self.carried {
            None => self.model.sphere_centres(q).to_vec(),
            Some(obj) => {
                let pose = self.model.forward(q);
                let mut v = pose.spheres.to_vec();
                v.extend(obj.sphere_centres(&pose.frames[7]));
                v
            }
        }
    }

    /// The held object whose lowest point the table rows measure (issue 11: a held cylinder
    /// or box, [`CarriedObject::has_lowest`]), if the hand holds one. Its first covering sphere
    /// (sphere `N_SPHERES` of [`ArmKin::spheres`]) carries that row; the others' are constant.
    pub fn lowest_held(&self) -> Option<&CarriedObject> {
        self.carried.as_ref().filter(|o| o.has_lowest())
    }

    /// The lowest point (mm, its height) of the held object `o` ([`ArmKin::lowest_held`]) from
    /// the sphere centres `p` of a posture ([`ArmKin::spheres`]), smoothed by `smoothing`
    /// ([`CarriedObject::lowest`]; 0: exact).
    pub fn held_lowest<S: Scalar>(o: &CarriedObject, p: &[Vec3<S>], smoothing: f64) -> S {
        let n = robot_model::N_SPHERES;
        o.lowest(&p[n..n + o.count], smoothing)
    }

    /// Radii in the order of [`ArmKin::spheres`].
    pub fn radii(&self) -> Vec<f64> {
        let mut r = self.model.sphere_radii().to_vec();
        if let Some(o) = &self.carried {
            r.extend(std::iter::repeat_n(o.radius, o.count));
        }
        r
    }

    /// Sphere names in the order of [`ArmKin::spheres`].
    pub fn sphere_names(&self) -> Vec<String> {
        let mut n: Vec<String> = SPHERE_NAMES.iter().map(|s| s.to_string()).collect();
        if let Some(o) = &self.carried {
            n.extend((0..o.count).map(|i| format!("object{}", i + 1)));
        }
        n
    }

    /// Variable values of this layout for a full 11-joint posture.
    pub fn vars_of(&self, q: &[f64; N_JOINTS]) -> Vec<f64> {
        let mut v = q[..7].to_vec();
        if self.n_vars() == 9 {
            v.push(q[7]);
            v.push(q[8]);
        }
        v
    }

    /// The variables of posture `q`, moved into `[lo, hi]` where they are outside (a start
    /// posture inside the joint limits but within the planner's margin of them).
    pub fn start_within(&self, q: &[f64; N_JOINTS], lo: &[f64], hi: &[f64]) -> Vec<f64> {
        let v = self.vars_of(q);
        v.iter()
            .zip(lo.iter().zip(hi))
            .map(|(&v, (&l, &h))| v.clamp(l, h))
            .collect()
    }

    /// Lower and upper bounds of the variables.
    pub fn var_bounds(&self, margin: f64) -> (Vec<f64>, Vec<f64>) {
        let (lo, hi) = (self.model.lower(), self.model.upper());
        let pick = |a: &[f64; N_JOINTS], s: f64| {
            let mut v: Vec<f64> = a[..7].iter().map(|x| x + s * margin).collect();
            if self.n_vars() == 9 {
                v.push(a[7]);
                v.push(a[8]);
            }
            v
        };
        (pick(&lo, 1.0), pick(&hi, -1.0))
    }
}
