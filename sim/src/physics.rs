//! The Rapier 2D world: static colliders for walls and boxes plus one dynamic chassis body.
//!
//! This is the ONLY module that talks to rapier2d/parry2d (their API changes between releases;
//! rapier 0.36 uses glam `Vec2` in f32). Everything outside works in f64; the f32 conversions
//! happen here. Top-down view: the floor plane is Rapier's x–y plane (world x forward, y left),
//! gravity is off (wheel loads are modelled in [`crate::robot::dynamics`]), the chassis is a
//! disc of the robot's footprint radius centred on the axle midpoint (its centre of mass).

use rapier2d::prelude::{
    ColliderBuilder, ColliderHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle, Vector,
};

use crate::spec::world::WorldSpec;

/// A collision is counted when a contact point of the chassis is closer than this (Rapier's
/// solver also keeps speculative contacts of bodies still apart, which are not collisions).
const TOUCH_DIST_M: f32 = 1e-3;

/// Friction between the chassis and walls/boxes (the chassis slides along walls).
const WALL_FRICTION: f32 = 0.2;

/// Errors building the physics world.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PhysicsError {
    /// A physical parameter is out of range.
    #[error("physics: {0}")]
    Invalid(String),
}

/// Parameters of the dynamic chassis body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChassisParams {
    /// Mass, kg (> 0).
    pub mass_kg: f64,
    /// Footprint (collision disc) radius, metres (> 0).
    pub radius_m: f64,
    /// Start position x, metres.
    pub x_m: f64,
    /// Start position y, metres.
    pub y_m: f64,
    /// Start heading, radians.
    pub theta_rad: f64,
}

/// Planar rigid-body state of the chassis in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyState {
    /// Position x, metres.
    pub x_m: f64,
    /// Position y, metres.
    pub y_m: f64,
    /// Heading, radians in (−π, π].
    pub theta_rad: f64,
    /// World-frame velocity x, m/s.
    pub vx_mps: f64,
    /// World-frame velocity y, m/s.
    pub vy_mps: f64,
    /// Angular velocity (counter-clockwise), rad/s.
    pub omega_radps: f64,
}

/// The physics world.
pub struct Physics {
    world: PhysicsWorld,
    chassis: RigidBodyHandle,
    chassis_collider: ColliderHandle,
    mass_kg: f64,
    inertia_kgm2: f64,
    touching: bool,
    contacts_begun: u64,
}

fn v2(x: f64, y: f64) -> Vector {
    Vector::new(x as f32, y as f32)
}

impl Physics {
    /// Builds the world: one segment collider per wall segment (closing segment included for
    /// closed walls), one cuboid per box, and the chassis. `dt_s` is the fixed step.
    pub fn new(world: &WorldSpec, chassis: ChassisParams, dt_s: f64) -> Result<Self, PhysicsError> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !ok(chassis.mass_kg) || !ok(chassis.radius_m) || !ok(dt_s) {
            return Err(PhysicsError::Invalid(format!(
                "mass {} kg, radius {} m and dt {} s must be finite and > 0",
                chassis.mass_kg, chassis.radius_m, dt_s
            )));
        }
        let mut pw = PhysicsWorld::new();
        pw.gravity = Vector::ZERO;
        pw.integration_parameters.dt = dt_s as f32;
        for wall in &world.walls {
            let n = wall.points.len();
            let segs = if wall.closed && n > 2 {
                n
            } else {
                n.saturating_sub(1)
            };
            for i in 0..segs {
                let a = wall.points[i];
                let b = wall.points[(i + 1) % n];
                let c =
                    ColliderBuilder::segment(v2(a.0, a.1), v2(b.0, b.1)).friction(WALL_FRICTION);
                pw.insert_collider(c, None);
            }
        }
        for bx in &world.boxes {
            let c = ColliderBuilder::cuboid((bx.size.0 / 2.0) as f32, (bx.size.1 / 2.0) as f32)
                .translation(v2(bx.center.0, bx.center.1))
                .rotation(bx.yaw_deg.to_radians() as f32)
                .friction(WALL_FRICTION);
            pw.insert_collider(c, None);
        }
        let body = RigidBodyBuilder::dynamic()
            .translation(v2(chassis.x_m, chassis.y_m))
            .rotation(chassis.theta_rad as f32)
            .can_sleep(false)
            .ccd_enabled(true);
        let collider = ColliderBuilder::ball(chassis.radius_m as f32)
            .mass(chassis.mass_kg as f32)
            .friction(WALL_FRICTION);
        let (handle, ch) = pw.insert(body, collider);
        let b = &pw.bodies[handle];
        let mass_kg = f64::from(b.mass());
        let inv_i = f64::from(b.mass_properties().effective_world_inv_inertia);
        let inertia_kgm2 = if inv_i > 0.0 {
            1.0 / inv_i
        } else {
            0.5 * chassis.mass_kg * chassis.radius_m.powi(2)
        };
        Ok(Physics {
            world: pw,
            chassis: handle,
            chassis_collider: ch,
            mass_kg,
            inertia_kgm2,
            touching: false,
            contacts_begun: 0,
        })
    }

    /// Chassis mass as Rapier sees it, kg.
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// Chassis moment of inertia about its centre, kg·m².
    pub fn inertia_kgm2(&self) -> f64 {
        self.inertia_kgm2
    }

    /// Current pose and velocity of the chassis.
    pub fn state(&self) -> BodyState {
        let b = &self.world.bodies[self.chassis];
        let t = b.translation();
        let r = b.rotation();
        let v = b.linvel();
        BodyState {
            x_m: f64::from(t.x),
            y_m: f64::from(t.y),
            theta_rad: f64::from(r.im).atan2(f64::from(r.re)),
            vx_mps: f64::from(v.x),
            vy_mps: f64::from(v.y),
            omega_radps: f64::from(b.angvel()),
        }
    }

    /// Moves the chassis to (x, y, θ) at rest (a kidnap: no force, no contact on the way).
    pub fn teleport(&mut self, x_m: f64, y_m: f64, theta_rad: f64) {
        let b = &mut self.world.bodies[self.chassis];
        b.set_translation(v2(x_m, y_m), true);
        b.set_rotation(rapier2d::math::rotation_from_angle(theta_rad as f32), true);
        b.set_linvel(Vector::ZERO, true);
        b.set_angvel(0.0, true);
        self.touching = false;
    }

    /// Applies a world-frame impulse (N·s) at a world point (metres) on the chassis.
    pub fn apply_impulse_at_point(&mut self, impulse: (f64, f64), point: (f64, f64)) {
        let b = &mut self.world.bodies[self.chassis];
        b.apply_impulse_at_point(v2(impulse.0, impulse.1), v2(point.0, point.1), true);
    }

    /// Applies a world-frame impulse (N·s) through the centre and an angular impulse (N·m·s).
    pub fn apply_impulse(&mut self, impulse: (f64, f64), angular: f64) {
        let b = &mut self.world.bodies[self.chassis];
        b.apply_impulse(v2(impulse.0, impulse.1), true);
        b.apply_torque_impulse(angular as f32, true);
    }

    /// Advances the world by one fixed step (contacts with walls and boxes are resolved here),
    /// and counts a collision when the chassis touches a wall or box (a contact point within
    /// 1 mm) after a step in which it touched none.
    pub fn step(&mut self) {
        self.world.step();
        let touching = self
            .world
            .contact_pairs_with(self.chassis_collider)
            .any(|p| {
                p.manifolds()
                    .iter()
                    .any(|m| m.points.iter().any(|c| c.dist <= TOUCH_DIST_M))
            });
        if touching && !self.touching {
            self.contacts_begun += 1;
        }
        self.touching = touching;
    }

    /// Collisions so far: steps at which a chassis contact began (see [`Self::step`]).
    pub fn contacts_begun(&self) -> u64 {
        self.contacts_begun
    }

    /// True when the chassis currently touches a wall or a box.
    pub fn in_contact(&self) -> bool {
        self.world
            .contact_pairs_with(self.chassis_collider)
            .any(|p| p.has_any_active_contact())
    }
}
