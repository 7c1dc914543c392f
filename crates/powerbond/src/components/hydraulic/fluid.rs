//! Fluid properties shared by the hydraulic components.

use crate::components::{ComponentDef, ParamDef};
use crate::spec::ModelError;
use crate::units::Dimension;

/// `fluid`: density, viscosity and bulk modulus of the oil, referred to by every
/// hydraulic component through its `fluid` field (default: the instance named `fluid`).
pub static FLUID: ComponentDef = ComponentDef {
    type_name: "fluid",
    category: "hydraulic",
    summary: "hydraulic fluid properties (density, viscosity, bulk modulus)",
    doc: "Declares the fluid properties as parameters `NAME.rho`, `NAME.nu`, `NAME.mu`, \
`NAME.beta`, `NAME.p_vap`. No ports. The dynamic viscosity defaults to `rho * nu`. \
Defaults: the mineral oil of Arvani et al. (2011): rho = 867 kg/m^3, nu = 27 cSt, \
beta = 1.5 GPa.",
    ports: &[],
    params: &[
        ParamDef {
            name: "rho",
            unit: "kg/m^3",
            dim: Dimension::DENSITY,
            default: Some("867 kg/m^3"),
            description: "density",
        },
        ParamDef {
            name: "nu",
            unit: "m^2/s",
            dim: Dimension::KINEMATIC_VISCOSITY,
            default: Some("27 cSt"),
            description: "kinematic viscosity",
        },
        ParamDef {
            name: "mu",
            unit: "Pa s",
            dim: Dimension::DYNAMIC_VISCOSITY,
            default: Some("rho * nu"),
            description: "dynamic viscosity",
        },
        ParamDef {
            name: "beta",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("1.5 GPa"),
            description: "bulk modulus",
        },
        ParamDef {
            name: "p_vap",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("-1e5 Pa"),
            description: "vapour pressure (gauge)",
        },
    ],
    inputs: &[],
    outputs: &[],
    uses_fluid: false,
    expand,
};

fn expand(ex: &mut crate::components::Expansion<'_>) -> Result<(), ModelError> {
    // Values written as literals must be physical (expressions are checked when used).
    let pos = |v: f64| v > 0.0;
    super::cylinder::check(ex, "rho", "kg/m^3", pos, "positive")?;
    super::cylinder::check(ex, "nu", "m^2/s", pos, "positive")?;
    super::cylinder::check(ex, "mu", "Pa s", pos, "positive")?;
    super::cylinder::check(ex, "beta", "Pa", pos, "positive")?;
    Ok(())
}
