//! `/engine`: the block's mass, inertia and mounts, and whether the mounts hold it.

use super::super::error::{Checker, Rule, ValidationError};
use super::super::ranges::*;
use super::super::wire::EngineDto;
use crate::domain::{Block, Mount};
use crate::units::{KG_MM2, MM, euler_zyx_deg};
use nalgebra::{Matrix3, Vector3};

pub(super) fn check_engine(ck: &mut Checker, e: &EngineDto) -> Block {
    ck.within("/engine/mass_kg", e.mass_kg, &MASS_KG);
    ck.within_all("/engine/cog_mm", &e.cog_mm, &COORDINATE_MM);
    let i = &e.inertia_kg_mm2;
    for (name, v) in [("xx", i.xx), ("yy", i.yy), ("zz", i.zz)] {
        ck.within(
            &format!("/engine/inertia_kg_mm2/{name}"),
            v,
            &INERTIA_KG_MM2,
        );
    }
    for (name, v) in [("xy", i.xy), ("yz", i.yz), ("zx", i.zx)] {
        ck.within(
            &format!("/engine/inertia_kg_mm2/{name}"),
            v,
            &INERTIA_PRODUCT_KG_MM2,
        );
    }
    let inertia = Matrix3::new(
        i.xx, -i.xy, -i.zx, //
        -i.xy, i.yy, -i.yz, //
        -i.zx, -i.yz, i.zz,
    ) * KG_MM2;
    if e.mounts.is_empty() {
        ck.fail("/engine/mounts", "at least one mount is required");
    }
    let mounts = e
        .mounts
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let at = format!("/engine/mounts/{k}");
            ck.within_all(&format!("{at}/position_mm"), &m.position_mm, &COORDINATE_MM);
            ck.within_all(
                &format!("{at}/stiffness_n_per_mm"),
                &m.stiffness_n_per_mm,
                &STIFFNESS_N_PER_MM,
            );
            ck.within_all(
                &format!("{at}/damping_n_s_per_mm"),
                &m.damping_n_s_per_mm,
                &DAMPING_N_S_PER_MM,
            );
            ck.within_all(
                &format!("{at}/orientation_deg"),
                &m.orientation_deg,
                &ANGLE_DEG,
            );
            Mount {
                position: Vector3::from(m.position_mm) * MM - Vector3::from(e.cog_mm) * MM,
                stiffness: Vector3::from(m.stiffness_n_per_mm) / MM,
                damping: Vector3::from(m.damping_n_s_per_mm) / MM,
                rotation: euler_zyx_deg(m.orientation_deg),
            }
        })
        .collect();
    Block {
        mass: e.mass_kg,
        cog: Vector3::from(e.cog_mm) * MM,
        inertia,
        mounts,
    }
}

/// The block on its mounts must have a positive definite mass matrix and be held in all
/// six degrees of freedom: checked by assembling M and K.
pub(super) fn check_block(block: &Block) -> Result<(), ValidationError> {
    use crate::vibration::VibrationError as V;
    let Err(e) = crate::vibration::System::assemble(block) else {
        return Ok(());
    };
    let (rule, pointer) = match e {
        V::NoMounts | V::RigidBodyModeFree { .. } | V::IndefiniteStiffness { .. } => {
            (Rule::MountsHoldBlock, "/engine/mounts")
        }
        V::MassNotPositiveDefinite { .. } => (Rule::MassMatrix, "/engine/inertia_kg_mm2"),
        _ => (Rule::SiOverflow, "/engine"),
    };
    let mut ck = Checker::default();
    ck.cross(rule, pointer, e.to_string());
    ck.finish(|| ())
}
