//! Builds the initial particle sets of a case: the workpiece on a regular lattice (or on rings
//! for the annulus), the tool as a filled disc of rigid boundary particles whose outer ring sits
//! half a spacing inside the nominal radius (so the effective wall is at the radius), and wall
//! particles continuing the lattice behind the clamped edges, enough layers to fill the kernel
//! support.
use crate::case::{Case, DomainKind};
use crate::model::Model;
use crate::particles::lattice::{lattice_points, layers_for_support, rings};
use crate::particles::ParticleSet;
use crate::vec2::{norm, sub, V2};

pub struct InitialSets {
    pub work: ParticleSet,
    pub tool: ParticleSet,
    pub wall: ParticleSet,
}

pub fn build_sets(case: &Case, model: &Model) -> InitialSets {
    let d = &case.domain;
    let dx = model.dx;
    let t0 = model.t0;
    let n_layers = layers_for_support(model.kernel.support_radius(), dx);
    let joint = d.joint_y;
    let mut next_id = 0u64;
    let mut work = ParticleSet::default();
    let mut wall = ParticleSet::default();
    let mut tool = ParticleSet::default();
    let side = |p: V2| if p[1] > joint { 1 } else { 0 };

    // Density from the material at the point; temperature from the initial field (walls: their
    // fixed temperature, if any, set below).
    let add = |set: &mut ParticleSet, p: V2, area: f64, id: &mut u64| {
        let rho = model.thermal_at(p).density;
        set.push(*id, p, rho * area, rho, model.initial.at(p, t0), side(p));
        *id += 1;
    };

    match d.kind {
        DomainKind::FswPlate | DomainKind::Channel | DomainKind::Box => {
            let nx = ((d.length / dx).round() as i64).max(1);
            let ny = ((d.width / dx).round() as i64).max(1);
            let (hx, hy) = (d.length / nx as f64, d.width / ny as f64);
            let area = hx * hy;
            let pin = model.pin;
            for p in lattice_points([0.0, 0.0], hx, hy, 0..nx, 0..ny) {
                let inside_pin = pin.map(|pin| norm(sub(p, pin.motion.centre0)) < pin.radius).unwrap_or(false);
                if !inside_pin {
                    add(&mut work, p, area, &mut next_id);
                }
            }
            let nl = n_layers as i64;
            let (ir, jr) = if d.kind != DomainKind::Channel { (-nl..nx + nl, -nl..ny + nl) } else { (0..nx, -nl..ny + nl) };
            for p in lattice_points([0.0, 0.0], hx, hy, ir, jr) {
                let outside = p[0] < 0.0 || p[0] > d.length || p[1] < 0.0 || p[1] > d.width;
                if outside {
                    add(&mut wall, p, area, &mut next_id);
                    if matches!(d.kind, DomainKind::Channel | DomainKind::Box) && p[1] > d.width {
                        let k = wall.len() - 1;
                        wall.v[k] = [d.top_wall_velocity, 0.0];
                    }
                }
            }
        }
        DomainKind::Annulus => {
            let pin = model.pin.expect("annulus has a pin");
            let c = pin.motion.centre0;
            let (pos, areas) = rings(c, pin.radius, d.outer_radius, dx, 0.0);
            for (p, a) in pos.into_iter().zip(areas) {
                add(&mut work, p, a, &mut next_id);
            }
            let n_out = n_layers as f64;
            let (pos, areas) = rings(c, d.outer_radius, d.outer_radius + n_out * dx, dx, 0.0);
            for (p, a) in pos.into_iter().zip(areas) {
                add(&mut wall, p, a, &mut next_id);
            }
        }
    }

    if let Some(pin) = model.pin {
        let (pos, areas) = rings([0.0, 0.0], 0.0, pin.radius, dx, 0.0);
        for (b, a) in pos.into_iter().zip(areas) {
            let p = pin.motion.place(0.0, b);
            add(&mut tool, p, a, &mut next_id);
            let k = tool.len() - 1;
            tool.x_body[k] = b;
            tool.v[k] = pin.motion.velocity_at(0.0, p);
        }
    }
    for k in 0..tool.len() {
        tool.temp[k] = t0;
    }
    for k in 0..wall.len() {
        wall.temp[k] = model.wall_temp.unwrap_or(t0);
    }
    InitialSets { work, tool, wall }
}
