//! The FMI 2.0 form of an FMU ([`super::fmu`]): `modelDescription.xml` with
//! `ScalarVariable`s and the wrapper `sources/fmi2.c` (template `fmi2.c.in`).

use super::c::CCode;
use super::fmu::{
    default_experiment, guid_of, ints_c, nominals_c, stepper, xml_escape, FmuFiles, FmuOptions,
    Kind, Layout,
};
use crate::graph::Model;
use std::fmt::Write as _;

/// The description and wrapper of an FMI 2.0 FMU.
pub(super) fn files(model: &Model, code: CCode, lay: &Layout, opts: &FmuOptions) -> FmuFiles {
    let z = code.sizes;
    let pf = code.prefix.clone();
    let n = z.states;
    let mut x = String::new();
    let guid = guid_of(&format!("{}|{}|{}", code.header, code.source, opts.step));
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{guid}\" description=\"{}\" generationTool=\"powerbond {}\" variableNamingConvention=\"flat\" numberOfEventIndicators=\"{}\">",
        xml_escape(&model.name),
        xml_escape(&model.description),
        env!("CARGO_PKG_VERSION"),
        z.roots
    );
    // (FMI 2.0 allows providesDirectionalDerivative on both kinds; the wrapper's
    // fmi2GetDirectionalDerivative takes states as knowns in either)
    let caps = "canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" providesDirectionalDerivative=\"true\"";
    if opts.kind != Kind::CoSimulation {
        let _ = writeln!(x, "  <ModelExchange modelIdentifier=\"{pf}\" {caps}/>");
    }
    if opts.kind != Kind::ModelExchange {
        let _ = writeln!(
            x,
            "  <CoSimulation modelIdentifier=\"{pf}\" canHandleVariableCommunicationStepSize=\"true\" {caps}/>"
        );
    }
    x.push_str(&lay.units_xml());
    x.push_str(&default_experiment(model));
    x.push_str("  <ModelVariables>\n");
    for (k, var) in lay.vars.iter().enumerate() {
        let _ = write!(
            x,
            "    <!-- {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{k}\"",
            k + 1,
            xml_escape(&var.name)
        );
        if !var.description.is_empty() {
            let _ = write!(x, " description=\"{}\"", xml_escape(&var.description));
        }
        let _ = write!(
            x,
            " causality=\"{}\" variability=\"{}\"",
            var.causality, var.variability
        );
        if let Some(i) = var.initial {
            let _ = write!(x, " initial=\"{i}\"");
        }
        x.push_str(">\n      <Real");
        if let Some(u) = &var.unit {
            let _ = write!(x, " unit=\"{}\"", xml_escape(u));
        }
        if let Some(s) = var.start {
            let _ = write!(x, " start=\"{s:?}\"");
        }
        if let Some(d) = var.derivative {
            let _ = write!(x, " derivative=\"{d}\"");
        }
        if let Some(n) = var.nominal {
            let _ = write!(x, " nominal=\"{n:?}\"");
        }
        x.push_str("/>\n    </ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let unknowns = |x: &mut String, tag: &str, list: &[(usize, Vec<usize>)]| {
        if list.is_empty() {
            return;
        }
        let _ = writeln!(x, "    <{tag}>");
        for (idx, d) in list {
            let _ = writeln!(
                x,
                "      <Unknown index=\"{}\" dependencies=\"{}\"/>",
                idx + 1,
                lay.dep_text(d)
            );
        }
        let _ = writeln!(x, "    </{tag}>");
    };
    unknowns(&mut x, "Outputs", &lay.outs);
    unknowns(&mut x, "Derivatives", &lay.ders);
    if !lay.init.is_empty() {
        x.push_str("    <InitialUnknowns>\n");
        for k in &lay.init {
            let _ = writeln!(x, "      <Unknown index=\"{}\"/>", k + 1);
        }
        x.push_str("    </InitialUnknowns>\n");
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    let _ = n;
    let (kind, index) = lay.kinds(z.params, z.states);
    let wrapper = FMI2_TEMPLATE
        .replace("@PF@", &pf)
        .replace("@GUID@", &guid)
        .replace("@NVARS@", &lay.vars.len().to_string())
        .replace("@KIND@", &ints_c(&kind))
        .replace("@INDEX@", &ints_c(&index))
        .replace("@NOMINALS@", &nominals_c(&lay.nominals))
        .replace("@STEP_VR@", &z.params.to_string())
        .replace("@STEP@", &super::emit::lit(opts.step))
        .replace("@STEPPER@", stepper(opts));
    FmuFiles {
        description: x,
        code,
        wrapper,
        wrapper_name: "fmi2.c".into(),
        build_description: None,
    }
}

const FMI2_TEMPLATE: &str = include_str!("fmi2.c.in");
