//! The FMI 3.0 form of an FMU ([`super::fmu`]): `modelDescription.xml` with `Float64`
//! variables, the independent variable `time` and the event indicators as variables,
//! `sources/buildDescription.xml`, and the wrapper `sources/fmi3.c` (template `fmi3.c.in`).
//!
//! Value references: 0 is `time`; the variables of the [`Layout`] follow from 1 (so the
//! layout's 1-based numbers are the value references), then the event indicators
//! `eventIndicator.K` (K = 1, 2, ...), the switching functions.

use super::c::CCode;
use super::fmu::{
    default_experiment, guid_of, ints_c, nominals_c, stepper, xml_escape, FmuFiles, FmuOptions,
    Kind, Layout,
};
use crate::graph::Model;
use std::fmt::Write as _;

/// The description, build description and wrapper of an FMI 3.0 FMU.
pub(super) fn files(model: &Model, code: CCode, lay: &Layout, opts: &FmuOptions) -> FmuFiles {
    let z = code.sizes;
    let pf = code.prefix.clone();
    let nv = lay.vars.len();
    let token = guid_of(&format!(
        "fmi3|{}|{}|{}",
        code.header, code.source, opts.step
    ));
    // event indicator names, unique among the variables
    let taken: std::collections::HashSet<&str> = lay.vars.iter().map(|v| v.name.as_str()).collect();
    let mut ev_prefix = String::from("eventIndicator");
    while (1..=z.roots).any(|k| taken.contains(format!("{ev_prefix}.{k}").as_str())) {
        ev_prefix.push('_');
    }
    let ev_base = nv + 1;

    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{}\" instantiationToken=\"{token}\" description=\"{}\" generationTool=\"powerbond {}\" variableNamingConvention=\"flat\">",
        xml_escape(&model.name),
        xml_escape(&model.description),
        env!("CARGO_PKG_VERSION"),
    );
    // (directional derivatives by the states are a model-exchange matter: co-simulation
    // would take them by inputs, and powerbond models have none)
    let state = "canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\"";
    if opts.kind != Kind::CoSimulation {
        let _ = writeln!(
            x,
            "  <ModelExchange modelIdentifier=\"{pf}\" {state} providesDirectionalDerivatives=\"true\"/>"
        );
    }
    if opts.kind != Kind::ModelExchange {
        let _ = writeln!(
            x,
            "  <CoSimulation modelIdentifier=\"{pf}\" {state} canHandleVariableCommunicationStepSize=\"true\"/>"
        );
    }
    x.push_str(&lay.units_xml());
    x.push_str(&default_experiment(model));
    x.push_str("  <ModelVariables>\n");
    x.push_str("    <Float64 name=\"time\" valueReference=\"0\" description=\"simulation time\" causality=\"independent\" variability=\"continuous\" unit=\"s\"/>\n");
    for (k, var) in lay.vars.iter().enumerate() {
        let _ = write!(
            x,
            "    <Float64 name=\"{}\" valueReference=\"{}\"",
            xml_escape(&var.name),
            k + 1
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
        x.push_str("/>\n");
    }
    for k in 0..z.roots {
        let _ = writeln!(
            x,
            "    <Float64 name=\"{ev_prefix}.{}\" valueReference=\"{}\" description=\"switching function {} (a sign change marks a kink or jump)\" causality=\"local\" variability=\"continuous\" initial=\"calculated\"/>",
            k + 1,
            ev_base + k,
            k + 1
        );
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    for (tag, list) in [
        ("Output", &lay.outs),
        ("ContinuousStateDerivative", &lay.ders),
    ] {
        for (idx, d) in list {
            let _ = writeln!(
                x,
                "    <{tag} valueReference=\"{}\" dependencies=\"{}\"/>",
                idx + 1,
                lay.dep_text(d)
            );
        }
    }
    for k in &lay.init {
        let _ = writeln!(x, "    <InitialUnknown valueReference=\"{}\"/>", k + 1);
    }
    for (k, d) in lay.roots.iter().enumerate() {
        let _ = writeln!(
            x,
            "    <EventIndicator valueReference=\"{}\" dependencies=\"{}\"/>",
            ev_base + k,
            lay.dep_text(d)
        );
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");

    let build = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiBuildDescription fmiVersion=\"3.0\">\n  <BuildConfiguration modelIdentifier=\"{pf}\" description=\"C99; link with libm\">\n    <SourceFileSet language=\"C99\">\n      <SourceFile name=\"fmi3.c\"/>\n      <SourceFile name=\"{pf}.c\"/>\n    </SourceFileSet>\n    <Library name=\"m\" external=\"true\" description=\"the C maths library (libm)\"/>\n  </BuildConfiguration>\n</fmiBuildDescription>\n"
    );

    // value reference tables: time, the layout's variables, the event indicators
    let (kind, index) = lay.kinds(z.params, z.states);
    let mut vk = vec![6usize];
    let mut vi = vec![0usize];
    vk.extend(kind);
    vi.extend(index);
    for k in 0..z.roots {
        vk.push(7);
        vi.push(k);
    }
    let wrapper = FMI3_TEMPLATE
        .replace("@PF@", &pf)
        .replace("@GUID@", &token)
        .replace("@NVRS@", &vk.len().to_string())
        .replace("@KIND@", &ints_c(&vk))
        .replace("@INDEX@", &ints_c(&vi))
        .replace("@NOMINALS@", &nominals_c(&lay.nominals))
        .replace("@STEP@", &super::emit::lit(opts.step))
        .replace("@STEPPER@", stepper(opts));
    FmuFiles {
        description: x,
        code,
        wrapper,
        wrapper_name: "fmi3.c".into(),
        build_description: Some(build),
    }
}

const FMI3_TEMPLATE: &str = include_str!("fmi3.c.in");
