//! The generator (build time, and the packaging command at run time): the one variable table
//! `variables.toml` of an FMU turned into
//! - `modelDescription.xml` (FMI 2.0 Co-Simulation, serialized with quick-xml), with a GUID hashed
//!   from the table's text and `<ModelStructure>` from each output's `dependencies`,
//! - Rust code: value-reference constants, the descriptor array and the get/set dispatch onto the
//!   model's `Inputs` / `Outputs` fields (each `accessor`),
//! - the variable table of the FMU's documentation page (HTML),
//! - the linker version script that exports the 34 FMI functions only.
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::FMI2_FUNCTIONS;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    model: ModelInfo,
    unit: BTreeMap<String, UnitDef>,
    /// Named groups of inputs that outputs' `dependencies` may use (e.g. `deck.pose`).
    #[serde(default)]
    group: BTreeMap<String, Vec<String>>,
    /// The log categories of modelDescription.xml, in order (the bit of each in the masks).
    #[serde(rename = "logCategory")]
    log_category: Vec<LogCategory>,
    var: Vec<VarEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LogCategory {
    name: String,
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
struct ModelInfo {
    name: String,
    description: String,
    author: String,
    start_time: f64,
    stop_time: f64,
    tolerance: f64,
    step_size: f64,
    /// `<CoSimulation canInterpolateInputs>` (default false): the model implements
    /// `fmi2SetRealInputDerivatives`.
    #[serde(default)]
    can_interpolate_inputs: bool,
    /// `<CoSimulation maxOutputDerivativeOrder>` (default 0): `fmi2GetRealOutputDerivatives` up to
    /// this order.
    #[serde(default)]
    max_output_derivative_order: u32,
    /// `<CoSimulation providesDirectionalDerivative>` (default false).
    #[serde(default)]
    provides_directional_derivative: bool,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct UnitDef {
    kg: Option<i32>,
    m: Option<i32>,
    s: Option<i32>,
    #[serde(rename = "A")]
    a: Option<i32>,
    #[serde(rename = "K")]
    k: Option<i32>,
    mol: Option<i32>,
    cd: Option<i32>,
    rad: Option<i32>,
    factor: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VarEntry {
    name: String,
    #[serde(rename = "type")]
    ty: String,
    causality: String,
    variability: String,
    start: Option<String>,
    starts: Option<Vec<String>>,
    unit: Option<String>,
    accessor: Option<String>,
    description: String,
    count: Option<usize>,
    dependencies: Option<Vec<String>>,
    #[serde(rename = "initialDependencies")]
    initial_dependencies: Option<Vec<String>>,
}

/// One expanded variable.
struct Var {
    name: String,
    ty: String,
    causality: String,
    variability: String,
    start: Option<String>,
    unit: Option<String>,
    accessor: Option<String>,
    description: String,
    vr: u32,
    /// Outputs: (dependencies between steps, at initialisation), as table entries (input names
    /// or groups, expanded by `dependency_indices`).
    deps: Option<(Vec<String>, Vec<String>)>,
}

// ---------------- modelDescription.xml (serde + quick-xml) ----------------

#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
struct Md {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: String,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "@author")]
    author: String,
    #[serde(rename = "@version")]
    version: String,
    #[serde(rename = "@generationTool")]
    generation_tool: String,
    #[serde(rename = "@variableNamingConvention")]
    naming: &'static str,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSim,
    #[serde(rename = "UnitDefinitions")]
    unit_definitions: UnitDefinitions,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure,
}

#[derive(Serialize)]
struct CoSim {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    variable_step: bool,
    #[serde(rename = "@canInterpolateInputs")]
    interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    asynchronous: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    only_once: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    no_memory_management: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    get_set_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    serialize_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    directional_derivative: bool,
}

#[derive(Serialize)]
struct UnitDefinitions {
    #[serde(rename = "Unit")]
    units: Vec<UnitXml>,
}

#[derive(Serialize)]
struct UnitXml {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "BaseUnit")]
    base: BaseUnitXml,
}

#[derive(Serialize)]
struct BaseUnitXml {
    #[serde(rename = "@kg", skip_serializing_if = "Option::is_none")]
    kg: Option<i32>,
    #[serde(rename = "@m", skip_serializing_if = "Option::is_none")]
    m: Option<i32>,
    #[serde(rename = "@s", skip_serializing_if = "Option::is_none")]
    s: Option<i32>,
    #[serde(rename = "@A", skip_serializing_if = "Option::is_none")]
    a: Option<i32>,
    #[serde(rename = "@K", skip_serializing_if = "Option::is_none")]
    k: Option<i32>,
    #[serde(rename = "@mol", skip_serializing_if = "Option::is_none")]
    mol: Option<i32>,
    #[serde(rename = "@cd", skip_serializing_if = "Option::is_none")]
    cd: Option<i32>,
    #[serde(rename = "@rad", skip_serializing_if = "Option::is_none")]
    rad: Option<i32>,
    #[serde(rename = "@factor", skip_serializing_if = "Option::is_none")]
    factor: Option<String>,
}

#[derive(Serialize)]
struct LogCategories {
    #[serde(rename = "Category")]
    categories: Vec<CategoryXml>,
}

#[derive(Serialize)]
struct CategoryXml {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@description")]
    description: String,
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: String,
    #[serde(rename = "@stopTime")]
    stop_time: String,
    #[serde(rename = "@tolerance")]
    tolerance: String,
    #[serde(rename = "@stepSize")]
    step_size: String,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable")]
    vars: Vec<ScalarVariable>,
}

#[derive(Serialize)]
struct ScalarVariable {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    vr: u32,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "@causality")]
    causality: String,
    #[serde(rename = "@variability")]
    variability: String,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    initial: Option<&'static str>,
    #[serde(rename = "$value")]
    ty: TypeXml,
}

#[derive(Serialize)]
enum TypeXml {
    Real {
        #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
        unit: Option<String>,
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<String>,
    },
    Integer {
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<String>,
    },
    Boolean {
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<String>,
    },
    String {
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<String>,
    },
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Outputs")]
    outputs: Unknowns,
    #[serde(rename = "InitialUnknowns")]
    initial_unknowns: Unknowns,
}

#[derive(Serialize)]
struct Unknowns {
    #[serde(rename = "Unknown")]
    unknowns: Vec<UnknownXml>,
}

#[derive(Serialize)]
struct UnknownXml {
    #[serde(rename = "@index")]
    index: usize,
    #[serde(rename = "@dependencies")]
    dependencies: String,
    #[serde(rename = "@dependenciesKind")]
    dependencies_kind: String,
}

// ---------------- helpers ----------------

fn fnv1a64(seed: u64, bytes: &[u8]) -> u64 {
    let mut h = seed;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Deterministic GUID from the table's content (line endings normalised).
fn guid_of(content: &str) -> String {
    let norm: Vec<u8> = content.bytes().filter(|&b| b != b'\r').collect();
    let a = fnv1a64(0xcbf2_9ce4_8422_2325, &norm);
    let b = fnv1a64(0x8422_2325_cbf2_9ce4 ^ a, &norm);
    let x = ((a as u128) << 64) | b as u128;
    let h = format!("{x:032x}");
    format!("{{{}-{}-{}-{}-{}}}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32])
}

fn rust_ident(name: &str) -> String {
    let mut out = String::new();
    let mut prev_lower = false;
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            if c.is_ascii_uppercase() && prev_lower {
                out.push('_');
            }
            out.push(c.to_ascii_uppercase());
            prev_lower = c.is_ascii_lowercase() || c.is_ascii_digit();
        } else {
            if !out.ends_with('_') && !out.is_empty() {
                out.push('_');
            }
            prev_lower = false;
        }
    }
    while out.ends_with('_') {
        out.pop();
    }
    out
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn fmt_f64(v: f64) -> String {
    format!("{v:?}")
}

fn fail(msg: String) -> ! {
    panic!("variable table: {msg}");
}

fn expand(table: &Table) -> Vec<Var> {
    let mut out = Vec::new();
    let mut counters: BTreeMap<(String, u32), u32> = BTreeMap::new();
    let mut names = BTreeSet::new();
    for e in &table.var {
        let base = match e.causality.as_str() {
            "parameter" => 0,
            "input" => 1000,
            "output" => 2000,
            c => fail(format!("{}: unknown causality `{c}`", e.name)),
        };
        if !["Real", "Integer", "Boolean", "String"].contains(&e.ty.as_str()) {
            fail(format!("{}: unknown type `{}`", e.name, e.ty));
        }
        let allowed: &[&str] = match (e.causality.as_str(), e.ty.as_str()) {
            ("parameter", _) => &["fixed", "tunable"],
            (_, "Real") => &["continuous", "discrete"],
            _ => &["discrete"],
        };
        if !allowed.contains(&e.variability.as_str()) {
            fail(format!("{}: variability `{}` not allowed here", e.name, e.variability));
        }
        if let Some(u) = &e.unit {
            if !table.unit.contains_key(u) {
                fail(format!("{}: unit `{u}` is not defined", e.name));
            }
            if e.ty != "Real" {
                fail(format!("{}: only Real variables have units", e.name));
            }
        }
        if (e.causality == "output") != e.dependencies.is_some() || (e.causality != "output" && e.initial_dependencies.is_some()) {
            fail(format!("{}: outputs, and only outputs, have `dependencies` (and optionally `initialDependencies`)", e.name));
        }
        let n = e.count.unwrap_or(1);
        if (e.count.is_some()) != e.name.contains("{k}") {
            fail(format!("{}: `count` and `{{k}}` in the name go together", e.name));
        }
        if let Some(s) = &e.starts {
            if s.len() != n || e.start.is_some() {
                fail(format!("{}: `starts` needs `count` entries and no `start`", e.name));
            }
        }
        for i in 0..n {
            let k = (i + 1).to_string();
            let name = e.name.replace("{k}", &k);
            if !names.insert(name.clone()) {
                fail(format!("duplicate variable `{name}`"));
            }
            let start = e.starts.as_ref().map(|s| s[i].clone()).or_else(|| e.start.clone());
            match (e.causality.as_str(), &start, &e.accessor) {
                ("output", Some(_), _) => fail(format!("{name}: outputs are calculated, no start")),
                ("output" | "input", _, None) => fail(format!("{name}: needs an accessor")),
                ("parameter", _, Some(_)) => fail(format!("{name}: parameters use Config, no accessor")),
                ("parameter" | "input", None, _) => fail(format!("{name}: needs a start value")),
                _ => {}
            }
            if let Some(s) = &start {
                let ok = match e.ty.as_str() {
                    "Real" => s.parse::<f64>().map(|v| v.is_finite()).unwrap_or(false),
                    "Integer" => s.parse::<i32>().is_ok(),
                    "Boolean" => s == "true" || s == "false",
                    _ => true,
                };
                if !ok {
                    fail(format!("{name}: start `{s}` is not a {}", e.ty));
                }
            }
            let c = counters.entry((e.ty.clone(), base)).or_insert(0);
            let vr = base + *c;
            *c += 1;
            if *c >= 1000 {
                fail(format!("more than 999 {} {}s", e.ty, e.causality));
            }
            out.push(Var {
                name,
                ty: e.ty.clone(),
                causality: e.causality.clone(),
                variability: e.variability.clone(),
                start,
                unit: e.unit.clone(),
                accessor: e.accessor.as_ref().map(|a| a.replace("{i}", &i.to_string())),
                description: e.description.replace("{k}", &k),
                vr,
                deps: e.dependencies.as_ref().map(|d| (d.clone(), e.initial_dependencies.clone().unwrap_or_else(|| d.clone()))),
            });
        }
    }
    out
}

/// 1-based `<ModelVariables>` indices of the inputs named by `entries` (input names or groups),
/// sorted, without duplicates.
fn dependency_indices(groups: &BTreeMap<String, Vec<String>>, vars: &[Var], owner: &str, entries: &[String]) -> Vec<usize> {
    let mut out = BTreeSet::new();
    for e in entries {
        let names: Vec<&str> = match groups.get(e) {
            Some(list) => list.iter().map(String::as_str).collect(),
            None => vec![e.as_str()],
        };
        for n in names {
            match vars.iter().position(|v| v.name == n && v.causality == "input") {
                Some(i) => {
                    out.insert(i + 1);
                }
                None => fail(format!("{owner}: dependency `{n}` is not an input (nor a group of inputs)")),
            }
        }
    }
    out.into_iter().collect()
}

fn unknown(index: usize, deps: &[usize]) -> UnknownXml {
    UnknownXml {
        index,
        dependencies: deps.iter().map(usize::to_string).collect::<Vec<_>>().join(" "),
        dependencies_kind: vec!["dependent"; deps.len()].join(" "),
    }
}

fn model_description(table: &Table, vars: &[Var], guid: &str, version: &str) -> String {
    let m = &table.model;
    let md = Md {
        fmi_version: "2.0",
        model_name: m.name.clone(),
        guid: guid.to_string(),
        description: m.description.clone(),
        author: m.author.clone(),
        version: version.to_string(),
        generation_tool: format!("touchdown {version} build.rs"),
        naming: "structured",
        co_simulation: CoSim {
            model_identifier: m.name.clone(),
            needs_execution_tool: false,
            variable_step: true,
            interpolate_inputs: m.can_interpolate_inputs,
            max_output_derivative_order: m.max_output_derivative_order,
            asynchronous: false,
            only_once: false,
            no_memory_management: true,
            get_set_state: true,
            serialize_state: true,
            directional_derivative: m.provides_directional_derivative,
        },
        unit_definitions: UnitDefinitions {
            units: table
                .unit
                .iter()
                .map(|(name, u)| UnitXml {
                    name: name.clone(),
                    base: BaseUnitXml { kg: u.kg, m: u.m, s: u.s, a: u.a, k: u.k, mol: u.mol, cd: u.cd, rad: u.rad, factor: u.factor.map(fmt_f64) },
                })
                .collect(),
        },
        log_categories: LogCategories {
            categories: table.log_category.iter().map(|c| CategoryXml { name: c.name.clone(), description: c.description.clone() }).collect(),
        },
        default_experiment: DefaultExperiment {
            start_time: fmt_f64(m.start_time),
            stop_time: fmt_f64(m.stop_time),
            tolerance: fmt_f64(m.tolerance),
            step_size: fmt_f64(m.step_size),
        },
        model_variables: ModelVariables {
            vars: vars
                .iter()
                .map(|v| ScalarVariable {
                    name: v.name.clone(),
                    vr: v.vr,
                    description: v.description.clone(),
                    causality: v.causality.clone(),
                    variability: v.variability.clone(),
                    initial: match v.causality.as_str() {
                        "parameter" => Some("exact"),
                        "output" => Some("calculated"),
                        _ => None, // inputs must not have `initial`
                    },
                    ty: match v.ty.as_str() {
                        "Real" => TypeXml::Real { unit: v.unit.clone(), start: v.start.clone() },
                        "Integer" => TypeXml::Integer { start: v.start.clone() },
                        "Boolean" => TypeXml::Boolean { start: v.start.clone() },
                        _ => TypeXml::String { start: v.start.clone() },
                    },
                })
                .collect(),
        },
        model_structure: {
            // Outputs: the inputs each output depends on at the same instant, from the table
            // (true to the implementation: fmu-tests/test_cosim.py changes each input alone and
            // checks that exactly the declared outputs change). InitialUnknowns: at
            // initialisation every output may depend on every parameter, and on the inputs of
            // its `initialDependencies` (the placement on the deck pose, the initial thrust).
            let params: Vec<usize> = vars.iter().enumerate().filter(|(_, v)| v.causality == "parameter").map(|(i, _)| i + 1).collect();
            let mut outs = Vec::new();
            let mut inits = Vec::new();
            for (i, v) in vars.iter().enumerate().filter(|(_, v)| v.causality == "output") {
                let (d, di) = v.deps.as_ref().unwrap();
                outs.push(unknown(i + 1, &dependency_indices(&table.group, vars, &v.name, d)));
                let mut all: BTreeSet<usize> = params.iter().copied().collect();
                all.extend(dependency_indices(&table.group, vars, &v.name, di));
                inits.push(unknown(i + 1, &all.into_iter().collect::<Vec<_>>()));
            }
            ModelStructure { outputs: Unknowns { unknowns: outs }, initial_unknowns: Unknowns { unknowns: inits } }
        },
    };
    let mut body = String::new();
    let mut ser = quick_xml::se::Serializer::new(&mut body);
    ser.indent(' ', 2);
    md.serialize(ser).expect("serialize modelDescription.xml");
    format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n")
}

fn rust_code(table: &Table, vars: &[Var], guid: &str, source: &str) -> String {
    let mut s = String::new();
    let w = &mut s;
    writeln!(w, "// @generated by touchdown-vartable from {source}. Do not edit.").unwrap();
    writeln!(w, "/// GUID of this model description (a hash of the variable table).").unwrap();
    writeln!(w, "pub const GUID: &str = {guid:?};").unwrap();
    let m = &table.model;
    writeln!(w, "/// `<CoSimulation canInterpolateInputs>` (the table's `[model]`).").unwrap();
    writeln!(w, "pub const CAN_INTERPOLATE_INPUTS: bool = {};", m.can_interpolate_inputs).unwrap();
    writeln!(w, "/// `<CoSimulation maxOutputDerivativeOrder>` (the table's `[model]`).").unwrap();
    writeln!(w, "pub const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = {};", m.max_output_derivative_order).unwrap();
    writeln!(w, "/// `<CoSimulation providesDirectionalDerivative>` (the table's `[model]`).").unwrap();
    writeln!(w, "pub const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = {};", m.provides_directional_derivative).unwrap();
    writeln!(w, "/// Log categories of modelDescription.xml, in order (the bit of each in the masks).").unwrap();
    let cats: Vec<&str> = table.log_category.iter().map(|c| c.name.as_str()).collect();
    writeln!(w, "pub const LOG_CATEGORIES: [&str; {}] = {:?};", cats.len(), cats).unwrap();
    writeln!(w, "/// Value references, one constant per variable (`leg[1].Fn` -> `LEG_1_FN`).").unwrap();
    writeln!(w, "pub mod vr {{").unwrap();
    for v in vars {
        writeln!(w, "    /// `{}` ({} {}).", v.name, v.ty, v.causality).unwrap();
        writeln!(w, "    pub const {}: u32 = {};", rust_ident(&v.name), v.vr).unwrap();
    }
    writeln!(w, "}}").unwrap();
    writeln!(w, "/// Every variable of the FMU, in modelDescription.xml order.").unwrap();
    writeln!(w, "pub static VARIABLES: [Variable; {}] = [", vars.len()).unwrap();
    for v in vars {
        let opt = |o: &Option<String>| match o {
            Some(x) => format!("Some({x:?})"),
            None => "None".into(),
        };
        let caus = match v.causality.as_str() {
            "parameter" => "Parameter",
            "input" => "Input",
            _ => "Output",
        };
        let var = match v.variability.as_str() {
            "fixed" => "Fixed",
            "tunable" => "Tunable",
            "discrete" => "Discrete",
            _ => "Continuous",
        };
        writeln!(
            w,
            "    Variable {{ name: {:?}, vr: {}, ty: VarType::{}, causality: Causality::{}, variability: Variability::{}, start: {}, unit: {}, description: {:?} }},",
            v.name, v.vr, v.ty, caus, var, opt(&v.start), opt(&v.unit), v.description
        )
        .unwrap();
    }
    writeln!(w, "];").unwrap();
    // (type, vr) -> index
    writeln!(w, "/// Index into [`VARIABLES`] of the variable with this type and value reference.").unwrap();
    writeln!(w, "pub fn index_of(ty: VarType, vr: u32) -> Option<usize> {{").unwrap();
    writeln!(w, "    match (ty, vr) {{").unwrap();
    for (i, v) in vars.iter().enumerate() {
        writeln!(w, "        (VarType::{}, {}) => Some({i}),", v.ty, v.vr).unwrap();
    }
    writeln!(w, "        _ => None,\n    }}\n}}").unwrap();

    let dispatch = |w: &mut String, ty: &str, rty: &str, caus: &str, conv: &dyn Fn(&str) -> String| {
        let arg = if caus == "input" { "u: &Inputs" } else { "o: &Outputs" };
        writeln!(w, "/// Value of the {ty} {caus} `vr`, or `None` if `vr` is not one.").unwrap();
        writeln!(w, "#[allow(unused_variables, clippy::match_single_binding)]").unwrap();
        writeln!(w, "pub fn get_{}_{caus}({arg}, vr: u32) -> Option<{rty}> {{", ty.to_lowercase()).unwrap();
        writeln!(w, "    match vr {{").unwrap();
        for v in vars.iter().filter(|v| v.ty == ty && v.causality == caus) {
            writeln!(w, "        {} => Some({}),", v.vr, conv(v.accessor.as_ref().unwrap())).unwrap();
        }
        writeln!(w, "        _ => None,\n    }}\n}}").unwrap();
    };
    dispatch(w, "Real", "f64", "input", &|a| a.to_string());
    dispatch(w, "Real", "f64", "output", &|a| a.to_string());
    dispatch(w, "Integer", "i32", "input", &|a| format!("i32::try_from({a}).unwrap_or(i32::MAX)"));
    dispatch(w, "Integer", "i32", "output", &|a| format!("i32::try_from({a}).unwrap_or(i32::MAX)"));
    dispatch(w, "Boolean", "bool", "input", &|a| a.to_string());
    dispatch(w, "Boolean", "bool", "output", &|a| a.to_string());
    // The Real inputs each Real output depends on between steps (the `dependencies` of the
    // table, as <ModelStructure><Outputs>): the sparsity of fmi2GetDirectionalDerivative.
    writeln!(w, "/// Value references of the Real inputs the Real output `vr` depends on between steps (the table's").unwrap();
    writeln!(w, "/// `dependencies`, as `<ModelStructure><Outputs>`, Boolean inputs left out), or `None` if `vr` is not").unwrap();
    writeln!(w, "/// a Real output.").unwrap();
    writeln!(w, "#[allow(unused_variables, clippy::match_single_binding)]").unwrap();
    writeln!(w, "pub fn real_output_dependencies(vr: u32) -> Option<&'static [u32]> {{").unwrap();
    writeln!(w, "    match vr {{").unwrap();
    for v in vars.iter().filter(|v| v.ty == "Real" && v.causality == "output") {
        let (d, _) = v.deps.as_ref().unwrap();
        let ins: Vec<String> =
            dependency_indices(&table.group, vars, &v.name, d).into_iter().map(|i| &vars[i - 1]).filter(|x| x.ty == "Real").map(|x| x.vr.to_string()).collect();
        writeln!(w, "        {} => Some(&[{}]),", v.vr, ins.join(", ")).unwrap();
    }
    writeln!(w, "        _ => None,\n    }}\n}}").unwrap();
    for (ty, rty) in [("Real", "f64"), ("Boolean", "bool"), ("Integer", "i32")] {
        writeln!(w, "/// Set the {ty} input `vr` in `u`; `false` if `vr` is not one.").unwrap();
        writeln!(w, "#[allow(unused_variables, clippy::match_single_binding)]").unwrap();
        writeln!(w, "pub fn set_{}_input(u: &mut Inputs, vr: u32, v: {rty}) -> bool {{", ty.to_lowercase()).unwrap();
        writeln!(w, "    match vr {{").unwrap();
        for v in vars.iter().filter(|v| v.ty == ty && v.causality == "input") {
            writeln!(w, "        {} => {{ {} = v; true }}", v.vr, v.accessor.as_ref().unwrap()).unwrap();
        }
        writeln!(w, "        _ => false,\n    }}\n}}").unwrap();
    }
    s
}

fn html_table(table: &Table, vars: &[Var]) -> String {
    let mut s = String::new();
    for caus in ["parameter", "input", "output"] {
        let title = match caus {
            "parameter" => "Parameters (set before fmi2ExitInitializationMode)",
            "input" => "Inputs",
            _ => "Outputs",
        };
        writeln!(s, "<h3>{title}</h3>\n<table>\n<tr><th>name</th><th>type</th><th>value reference</th><th>unit</th><th>start</th><th>description</th></tr>")
            .unwrap();
        for v in vars.iter().filter(|v| v.causality == caus) {
            writeln!(
                s,
                "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                html_escape(&v.name),
                v.ty,
                v.vr,
                html_escape(v.unit.as_deref().unwrap_or("")),
                html_escape(v.start.as_deref().unwrap_or("")),
                html_escape(&v.description)
            )
            .unwrap();
        }
        writeln!(s, "</table>").unwrap();
    }
    let _ = table;
    s
}

/// A parsed and expanded variable table.
pub struct Generated {
    table: Table,
    vars: Vec<Var>,
    guid: String,
    source: String,
}

impl Generated {
    /// Parse and expand the table text `content` (`source`: its file name, for messages and the
    /// generated code's header). Panics with a message naming the problem: the table is the
    /// developers' input, checked at build time.
    pub fn from_str(content: &str, source: &str) -> Generated {
        let table: Table = toml::from_str(content).unwrap_or_else(|e| fail(format!("{source}: {e}")));
        let vars = expand(&table);
        Generated { guid: guid_of(content), table, vars, source: source.to_string() }
    }
    /// Read the table at `path` (and tell cargo to rerun the build script when it changes).
    pub fn from_file_for_build(path: &std::path::Path) -> Generated {
        println!("cargo:rerun-if-changed={}", path.display());
        let content = std::fs::read_to_string(path).unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
        Generated::from_str(&content, &path.file_name().map_or_else(String::new, |f| f.to_string_lossy().into_owned()))
    }
    /// The GUID: a hash of the table's text.
    pub fn guid(&self) -> &str {
        &self.guid
    }
    /// The `modelIdentifier` (the table's model name).
    pub fn model_identifier(&self) -> &str {
        &self.table.model.name
    }
    /// modelDescription.xml (FMI 2.0 Co-Simulation) for FMU version `version`.
    pub fn model_description(&self, version: &str) -> String {
        model_description(&self.table, &self.vars, &self.guid, version)
    }
    /// The Rust code: `GUID`, `LOG_CATEGORIES`, `vr::*`, `VARIABLES`, `index_of` and the
    /// dispatch `get_<type>_<input|output>` / `set_<type>_input` onto `Inputs` / `Outputs`
    /// (names the including module must have in scope with `Variable`, `VarType`, `Causality`,
    /// `Variability`).
    pub fn rust_code(&self) -> String {
        rust_code(&self.table, &self.vars, &self.guid, &self.source)
    }
    /// The variable table of the documentation page (HTML fragment).
    pub fn html_table(&self) -> String {
        html_table(&self.table, &self.vars)
    }
}

/// Linker version script: export the FMI functions only (and keep the Rust runtime's symbols
/// local).
pub fn exports_map() -> String {
    let mut map = String::from("{\n  global:\n");
    for f in FMI2_FUNCTIONS {
        writeln!(map, "    {f};").unwrap();
    }
    map.push_str("  local:\n    *;\n};\n");
    map
}
