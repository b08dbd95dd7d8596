//! The complete dynamic state of a simulation, for checkpoints that resume bitwise (issue 7).
//!
//! A step reads, besides the particles, the rates of the previous evaluation (first kick),
//! the renormalisation data, surface normals and shock-switch alphas gathered one step late,
//! the indenter layer's traction, the wavemaker face, dt and its floor, and the counters.
//! All of them are saved here, in the particles' current memory order (which fixes every
//! neighbour-sum order of the next step), so that a restored simulation takes exactly the
//! steps the uninterrupted one would have taken. Scratch buffers rebuilt by every evaluation
//! (halo, grid, permutation, pair outputs) are not saved.

use super::{RemovedParticle, Simulation, Stats};
use crate::output::bytes::{put_slice, Dec, Persist};
use crate::particles::{Kind, Particles};

/// The first `n` entries of a buffer, or all of it when it is shorter (an optional buffer
/// left empty: `Simulation::solid_buffers`).
fn head<T>(v: &[T], n: usize) -> &[T] {
    &v[..n.min(v.len())]
}

/// Owned particles (no halo): every per-particle field, in memory order.
fn put_particles(p: &Particles, b: &mut Vec<u8>) {
    let n = p.n_owned;
    put_slice(&p.x[..n], b);
    put_slice(&p.v[..n], b);
    put_slice(&p.rho[..n], b);
    put_slice(&p.mass[..n], b);
    let kinds: Vec<u8> = p.kind[..n].iter().map(|&k| k as u8).collect();
    kinds.put(b);
    put_slice(&p.id[..n], b);
    put_slice(&p.area0[..n], b);
    put_slice(head(&p.stress, n), b);
    put_slice(head(&p.eps_p, n), b);
    put_slice(head(&p.damage, n), b);
    put_slice(head(&p.failing, n), b);
}

fn get_particles(d: &mut Dec) -> Result<Particles, String> {
    let x: Vec<_> = d.get()?;
    let n = x.len();
    let kinds: Vec<u8>;
    let mut p = Particles {
        n_owned: n,
        x,
        v: d.get()?,
        rho: d.get()?,
        mass: d.get()?,
        kind: {
            kinds = d.get()?;
            kinds
                .iter()
                .map(|&k| Kind::from_code(k).ok_or_else(|| format!("unknown particle kind {k}")))
                .collect::<Result<_, _>>()?
        },
        id: d.get()?,
        area0: d.get()?,
        stress: d.get()?,
        eps_p: d.get()?,
        damage: d.get()?,
        failing: d.get()?,
        ..Particles::default()
    };
    let lens = [
        p.v.len(),
        p.rho.len(),
        p.mass.len(),
        p.kind.len(),
        p.id.len(),
        p.area0.len(),
    ];
    // the solid state: all four fields, or none (a liquid-only scene)
    let solid = [
        p.stress.len(),
        p.eps_p.len(),
        p.damage.len(),
        p.failing.len(),
    ];
    let solid_ok = solid.iter().all(|&l| l == n) || solid.iter().all(|&l| l == 0);
    if lens.iter().any(|&l| l != n) || !solid_ok {
        return Err("particle fields of different lengths".into());
    }
    p.halo_src.clear();
    Ok(p)
}

impl Persist for RemovedParticle {
    fn put(&self, b: &mut Vec<u8>) {
        self.id.put(b);
        self.x.put(b);
        self.time.put(b);
        self.mass.put(b);
        self.eps_p.put(b);
    }
    fn get(d: &mut Dec) -> Result<Self, String> {
        Ok(RemovedParticle {
            id: d.get()?,
            x: d.get()?,
            time: d.get()?,
            mass: d.get()?,
            eps_p: d.get()?,
        })
    }
}

impl Simulation {
    /// Appends the complete dynamic state (see the module doc).
    pub fn encode_state(&self, b: &mut Vec<u8>) {
        let n = self.parts.n_owned;
        put_particles(&self.parts, b);
        self.t.put(b);
        self.step.put(b);
        self.dt.put(b);
        self.dt_floor.put(b);
        (self.dt_cause == DT_FORCE).put(b);
        let s = self.stats;
        (
            s.pressure_clippings,
            s.axis_reflections,
            s.force_evaluations,
        )
            .put(b);
        self.layer_removed.put(b);
        self.setup.wavemaker.map(|w| w.face_radius).put(b);
        self.removed.put(b);
        self.spray_removed.put(b);
        put_slice(&self.v_eval[..n], b);
        put_slice(&self.rho_eval[..n], b);
        put_slice(&self.p[..n], b);
        put_slice(&self.c[..n], b);
        put_slice(&self.acc[..n], b);
        put_slice(&self.drho[..n], b);
        put_slice(head(&self.xsph_dv, n), b);
        put_slice(&self.alpha[..n], b);
        put_slice(&self.divv[..n], b);
        put_slice(&self.grad_rho[..n], b);
        put_slice(&self.lmat[..n], b);
        put_slice(&self.lambda[..n], b);
        put_slice(head(&self.shift_grad, n), b);
        put_slice(&self.grad_v, b);
        put_slice(head(&self.stress_eval, n), b);
        put_slice(head(&self.dstress, n), b);
        put_slice(head(&self.snormal, n), b);
        put_slice(head(&self.layer_acc, n), b);
        self.energy.last.put(b);
        self.energy.work.to_vec().put(b);
        self.contact_energy.put(b);
        self.pulses.is_some().put(b);
        if let Some(p) = &self.pulses {
            p.put_state(b);
        }
    }

    /// Replaces this simulation's dynamic state by one written by `encode_state` for the
    /// same case and resolution (the setup is rebuilt from the case; only its wavemaker face
    /// is dynamic). Every buffer of the saved state gets its saved contents.
    pub fn restore_state(&mut self, d: &mut Dec) -> Result<(), String> {
        let parts = get_particles(d)?;
        let n = parts.n_owned;
        if n > 0 && parts.stress.is_empty() == self.solid_buffers {
            return Err("solid state present in only one of case and checkpoint".into());
        }
        self.parts = parts;
        self.t = d.get()?;
        self.step = d.get()?;
        self.dt = d.get()?;
        self.dt_floor = d.get()?;
        self.dt_cause = if d.get::<bool>()? {
            DT_FORCE
        } else {
            DT_ACOUSTIC
        };
        let (a, b, c): (u64, u64, u64) = d.get()?;
        self.stats = Stats {
            pressure_clippings: a,
            axis_reflections: b,
            force_evaluations: c,
        };
        self.layer_removed = d.get()?;
        let face: Option<f64> = d.get()?;
        match (self.setup.wavemaker.as_mut(), face) {
            (Some(w), Some(f)) => w.face_radius = f,
            (None, None) => {}
            _ => return Err("wavemaker present in only one of case and checkpoint".into()),
        }
        self.removed = d.get()?;
        self.spray_removed = d.get()?;
        let owned = |name: &str, len: usize| {
            if len == n {
                Ok(())
            } else {
                Err(format!("{name}: {len} entries for {n} particles"))
            }
        };
        macro_rules! buffer {
            ($field:ident) => {{
                self.$field = d.get()?;
                owned(stringify!($field), self.$field.len())?;
            }};
            // a buffer that exists only with its physics (empty otherwise)
            ($field:ident, $present:expr) => {{
                self.$field = d.get()?;
                if $present {
                    owned(stringify!($field), self.$field.len())?;
                } else if !self.$field.is_empty() {
                    return Err(format!(
                        "{}: saved for a case without it",
                        stringify!($field)
                    ));
                }
            }};
        }
        let solid = self.solid_buffers;
        buffer!(v_eval);
        buffer!(rho_eval);
        buffer!(p);
        buffer!(c);
        buffer!(acc);
        buffer!(drho);
        buffer!(xsph_dv, self.setup.numerics.xsph != 0.0);
        buffer!(alpha);
        buffer!(divv);
        buffer!(grad_rho);
        buffer!(lmat);
        buffer!(lambda);
        buffer!(shift_grad, self.setup.numerics.shifting > 0.0);
        self.grad_v = d.get()?;
        if !self.grad_v.is_empty() {
            owned("grad_v", self.grad_v.len())?;
        }
        buffer!(stress_eval, solid);
        buffer!(dstress, solid);
        buffer!(snormal, solid);
        buffer!(layer_acc, solid);
        self.energy.last = d.get()?;
        let work: Vec<crate::simulation::KahanSum> = d.get()?;
        self.energy.work = work
            .try_into()
            .map_err(|_| "energy ledger: wrong number of terms".to_string())?;
        self.contact_energy = d.get()?;
        let has_pulses: bool = d.get()?;
        match (has_pulses, self.pulses.as_mut()) {
            (true, Some(p)) => p.get_state(d)?,
            (false, None) => {}
            _ => return Err("[pulses] present in only one of case and checkpoint".into()),
        }
        self.grid_current = false;
        // per-evaluation outputs sized for the owned particles (rebuilt by the next step)
        self.area.resize(n, 0.0);
        self.next_lmat.resize(n, [1.0, 0.0, 1.0]);
        self.next_grad.resize(n, Default::default());
        if solid {
            self.sigma.resize(n, Default::default());
            self.astress.resize(n, Default::default());
            self.snormal_next.resize(n, Default::default());
            self.layer_next.resize(n, Default::default());
        }
        Ok(())
    }
}

/// Names of the time-step limits (`Simulation::dt_cause`).
pub(super) const DT_ACOUSTIC: &str = "acoustic CFL";
pub(super) const DT_FORCE: &str = "force criterion 0.25 sqrt(h/|a|)";
