//! The constant parameters of a run, derived once from the case: kernel, scaled inertia, sound
//! speed, equation of state, materials, boundaries and the reference scales of the flow.
use serde::{Deserialize, Serialize};

use crate::case::{BoundaryVelocity, Case, ConductionForm, DomainKind, InitialTemperature, LossEdges, SchemeKind, ThermalWalls, ToolThermal, CELSIUS_TO_KELVIN};
use crate::domain::WallShape;
use crate::kernel::Kernel;
use crate::material::{Thermal, ViscosityLaw};
use crate::neighbors::Periodicity;
use crate::physics::laplacian_moment::lattice_moment;
use crate::physics::pressure::Eos;
use crate::physics::viscous_cleary::kappa;
use crate::tool::ToolMotion;
use crate::vec2::V2;

/// The rigid pin: motion program and radius of its effective wall.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Pin {
    pub motion: ToolMotion,
    pub radius: f64,
}

#[derive(Clone, Debug)]
pub struct Model {
    pub dim: usize,
    pub dx: f64,
    pub h: f64,
    pub kernel: Kernel,
    /// eta^2 = 0.01 h^2, regularisation of 1/r^2 in the pair terms.
    pub eta2: f64,
    /// Factor on every conduction pair coefficient: 1 / m_L, the inverse of the Cleary-Monaghan
    /// sum's second moment on the case's lattice (`thermal.conduction = "lattice-normalised"`,
    /// `physics/laplacian_moment.rs`), or 1 (`"cleary-monaghan"`).
    pub conduction_scale: f64,
    /// Inertia scaling s (>= 1): a = F / (s m).
    pub s: f64,
    pub eos: Eos,
    /// Wave speed of the scaled system (m/s): sqrt(dP/drho / s).
    pub c_eff: f64,
    pub alpha_av: f64,
    pub xsph: f64,
    /// delta+-SPH shifting coefficient of the explicit scheme (0: off).
    pub particle_shifting: f64,
    /// delta of the delta-SPH density diffusion (0: off; `physics/density_diffusion.rs`).
    pub density_diffusion: f64,
    /// Density by continuity or by kernel summation (explicit scheme).
    pub density: crate::case::DensityKind,
    pub kappa: f64,
    pub viscous_form: crate::case::ViscousForm,
    pub boundary_velocity: BoundaryVelocity,
    pub law: ViscosityLaw,
    pub work_thermal: Thermal,
    /// The tool's thermal properties when it conducts heat.
    pub tool_thermal: Option<Thermal>,
    pub beta: f64,
    /// Ambient and initial temperature (K).
    pub t0: f64,
    /// Melting temperature (K), for warnings.
    pub t_melt: f64,
    pub h_edge: f64,
    pub h_face: f64,
    pub thickness: f64,
    pub body_force: V2,
    pub walls: Option<WallShape>,
    pub pin: Option<Pin>,
    /// The flow zone of the coupled model (`schemes/quasi_static/zone.rs`); None: the whole
    /// workpiece flows.
    pub zone: Option<crate::schemes::quasi_static::zone::FlowZone>,
    pub periodic: Periodicity,
    /// Box outside which a workpiece particle has escaped.
    pub bounds: [V2; 2],
    pub u_ref: f64,
    pub l_ref: f64,
    pub mu_ref: f64,
    pub cfl_acoustic: f64,
    pub cfl_viscous: f64,
    pub cfl_thermal: f64,
    pub cfl_force: f64,
    /// false: thermal-only run (particles fixed, only the energy equation integrated).
    pub flow: bool,
    /// Whether the scheme carries inertia (wcsph-verlet). The quasi-static scheme has none: its
    /// particle velocities are the solved creeping flow, and they store no kinetic energy.
    pub inertia: bool,
    /// Second material of a box: particles that start at x < interface_x carry it.
    pub second: Option<(f64, Thermal)>,
    /// Temperature (K) of fixed (Dirichlet) walls; None: adiabatic walls.
    pub wall_temp: Option<f64>,
    pub loss_edges: LossEdges,
    pub initial: InitialField,
    /// Moving Gaussian line source (None when its power is 0).
    pub source: Option<crate::case::Source>,
}

/// The initial temperature field (K).
#[derive(Clone, Copy, Debug)]
pub struct InitialField {
    pub kind: InitialTemperature,
    pub t_init: f64,
    pub centre: V2,
    pub radius: f64,
    pub interface_x: f64,
}

impl InitialField {
    pub fn at(&self, p: V2, t0: f64) -> f64 {
        match self.kind {
            InitialTemperature::Ambient => t0,
            InitialTemperature::Uniform => self.t_init,
            InitialTemperature::Gaussian => {
                let r2 = (p[0] - self.centre[0]).powi(2) + (p[1] - self.centre[1]).powi(2);
                t0 + (self.t_init - t0) * (-r2 / (self.radius * self.radius)).exp()
            }
            InitialTemperature::Step => {
                if p[0] < self.interface_x {
                    self.t_init
                } else {
                    t0
                }
            }
        }
    }
}

impl Model {
    /// Heat per unit volume (W/m3) of the moving source at point p and time t (0 without one).
    #[inline(always)]
    pub fn source_density(&self, p: V2, t: f64) -> f64 {
        match &self.source {
            Some(s) => {
                let dx = p[0] - (s.x0 + s.speed * t);
                let dy = p[1] - s.y0;
                let r2s = s.radius * s.radius;
                s.power / (std::f64::consts::PI * r2s) * (-(dx * dx + dy * dy) / r2s).exp()
            }
            None => 0.0,
        }
    }

    /// Thermal properties of the material a particle that started at `x0` is made of.
    #[inline(always)]
    pub fn thermal_at(&self, x0: V2) -> Thermal {
        match self.second {
            Some((xi, th)) if x0[0] < xi => th,
            _ => self.work_thermal,
        }
    }

    pub fn from_case(case: &Case) -> Model {
        let dim = 2;
        let p = &case.particles;
        let dx = p.dx;
        let h = p.h_over_dx * dx;
        let kernel = Kernel::new(p.kernel, dim, h);
        let m = &case.material;
        let t0 = case.thermal.t0_c + CELSIUS_TO_KELVIN;
        let mut law = ViscosityLaw::from_case(m);
        if let ViscosityLaw::RadialPower(l) = &mut law {
            l.centre = [case.tool.x0, case.tool.y0];
        }
        let d = &case.domain;
        let t = &case.tool;
        let rho0 = m.density;
        let s = case.solver.inertia_scaling;
        let body_force = [d.body_force_x, 0.0];

        let pin_motion = ToolMotion { centre0: [t.x0, t.y0], velocity: [t.travel_speed, 0.0], omega: t.angular_velocity };
        let (walls, pin, periodic, u_ref0, l_ref) = match d.kind {
            DomainKind::FswPlate => (
                Some(WallShape::Rect { x0: 0.0, x1: d.length, y0: 0.0, y1: d.width }),
                Some(Pin { motion: pin_motion, radius: t.radius }),
                Periodicity::none(),
                t.angular_velocity.abs() * t.radius + t.travel_speed.abs(),
                t.radius,
            ),
            DomainKind::Channel => (
                Some(WallShape::Slab { y0: 0.0, y1: d.width }),
                None,
                Periodicity::periodic_x(0.0, d.length),
                d.top_wall_velocity.abs(),
                d.width,
            ),
            DomainKind::Annulus => (
                Some(WallShape::Circle { c: [t.x0, t.y0], r: d.outer_radius }),
                Some(Pin { motion: ToolMotion { velocity: [0.0, 0.0], ..pin_motion }, radius: t.radius }),
                Periodicity::none(),
                t.angular_velocity.abs() * t.radius,
                d.outer_radius - t.radius,
            ),
            DomainKind::Box => (
                Some(WallShape::Rect { x0: 0.0, x1: d.length, y0: 0.0, y1: d.width }),
                None,
                Periodicity::none(),
                d.top_wall_velocity.abs(),
                d.length.min(d.width),
            ),
        };
        let eps_guess = if l_ref > 0.0 { (u_ref0 / l_ref).max(1e-12) } else { 1.0 };
        let mu_ref = law.mu_upper_bound(t0, eps_guess);
        // A body-force-driven channel: the Poiseuille centre velocity F W^2 / (8 nu).
        let u_body = body_force[0].abs() * l_ref * l_ref * rho0 / (8.0 * mu_ref);
        let u_ref = u_ref0.max(u_body).max(1e-12);
        let delta = case.solver.density_variation;
        let nu_s = mu_ref / (rho0 * s);
        let c_eff = (u_ref / case.solver.mach_max)
            .max((nu_s * u_ref / (l_ref * delta)).sqrt())
            .max((body_force[0].abs() / s * l_ref / delta).sqrt());
        let eos = Eos { kind: case.solver.equation_of_state, c2: s * c_eff * c_eff, rho0 };

        let (bmin, bmax) = match d.kind {
            DomainKind::FswPlate | DomainKind::Channel | DomainKind::Box => ([0.0, 0.0], [d.length, d.width]),
            DomainKind::Annulus => (
                [t.x0 - d.outer_radius, t.y0 - d.outer_radius],
                [t.x0 + d.outer_radius, t.y0 + d.outer_radius],
            ),
        };
        let pad = 2.0 * kernel.support_radius();
        let eta2 = 0.01 * h * h;
        let bounds = [[bmin[0] - pad, bmin[1] - pad], [bmax[0] + pad, bmax[1] + pad]];

        Model {
            dim,
            dx,
            h,
            kernel,
            eta2,
            conduction_scale: match case.thermal.conduction {
                ConductionForm::LatticeNormalised => 1.0 / lattice_moment(&kernel, dx, eta2),
                ConductionForm::ClearyMonaghan => 1.0,
            },
            s,
            eos,
            c_eff,
            alpha_av: case.solver.artificial_viscosity,
            xsph: case.solver.xsph,
            particle_shifting: case.solver.particle_shifting,
            density_diffusion: case.solver.density_diffusion,
            density: case.solver.density,
            kappa: kappa(case.solver.viscous_form, dim),
            viscous_form: case.solver.viscous_form,
            boundary_velocity: case.solver.boundary_velocity,
            law,
            work_thermal: Thermal { density: rho0, specific_heat: m.specific_heat, conductivity: m.conductivity },
            tool_thermal: match t.thermal {
                ToolThermal::Adiabatic => None,
                ToolThermal::Conducting => Some(Thermal { density: t.density, specific_heat: t.specific_heat, conductivity: t.conductivity }),
            },
            beta: m.beta,
            t0,
            t_melt: m.t_melt_c + CELSIUS_TO_KELVIN,
            h_edge: case.thermal.h_edge,
            h_face: case.thermal.h_face,
            thickness: case.thermal.thickness,
            body_force,
            walls,
            pin,
            zone: if case.coupling.enabled { Some(crate::schemes::quasi_static::zone::FlowZone::new(case.coupling.zone_radius, kernel.support_radius())) } else { None },
            periodic,
            bounds,
            u_ref,
            l_ref,
            mu_ref,
            cfl_acoustic: case.solver.cfl_acoustic,
            cfl_viscous: case.solver.cfl_viscous,
            cfl_thermal: case.solver.cfl_thermal,
            cfl_force: case.solver.cfl_force,
            flow: case.solver.flow,
            inertia: case.solver.scheme != SchemeKind::QuasiStatic,
            second: if d.kind == DomainKind::Box && d.interface_x > 0.0 {
                let m2 = &m.second;
                Some((d.interface_x, Thermal { density: m2.density, specific_heat: m2.specific_heat, conductivity: m2.conductivity }))
            } else {
                None
            },
            wall_temp: match case.thermal.walls {
                ThermalWalls::Adiabatic => None,
                ThermalWalls::Fixed => Some(case.thermal.wall_t_c + CELSIUS_TO_KELVIN),
            },
            loss_edges: case.thermal.edges,
            source: if case.source.power != 0.0 { Some(case.source.clone()) } else { None },
            initial: InitialField {
                kind: case.thermal.initial,
                t_init: case.thermal.t_init_c + CELSIUS_TO_KELVIN,
                centre: case.thermal.initial_centre,
                radius: case.thermal.initial_radius,
                interface_x: d.interface_x,
            },
        }
    }

    /// Mach number U_ref / c_eff of the scaled system.
    pub fn mach(&self) -> f64 {
        self.u_ref / self.c_eff
    }

    /// Scaled Reynolds number s rho U_ref L_ref / mu.
    pub fn reynolds(&self, mu: f64) -> f64 {
        self.s * self.work_thermal.density * self.u_ref * self.l_ref / mu
    }
}
