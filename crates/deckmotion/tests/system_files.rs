//! systems/deck-landing (SystemStructure.ssd, OspSystemStructure.xml, master_fmpy.py) against the
//! two variable tables: every connection joins a deckmotion output to the touchdown input of the
//! same name, all twelve deck inputs are driven, every parameter the files set exists with the
//! right type, and the three files set the same values.
use std::collections::BTreeMap;

use touchdown_deckmotion::vars as dm;
use touchdown_sim::vars as td;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../systems/deck-landing");

/// The values of `attr="..."` in `text`, in order.
fn attrs(text: &str, attr: &str) -> Vec<String> {
    let key = format!("{attr}=\"");
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find(&key) {
        rest = &rest[i + key.len()..];
        let j = rest.find('"').unwrap();
        out.push(rest[..j].to_string());
        rest = &rest[j..];
    }
    out
}

fn deck_inputs() -> Vec<&'static str> {
    td::VARIABLES.iter().filter(|v| v.causality == td::Causality::Input && v.name.starts_with("deck.")).map(|v| v.name).collect()
}

fn is_dm_output(n: &str) -> bool {
    dm::find_by_name(n).is_some_and(|v| v.causality == dm::Causality::Output)
}

fn is_td_input(n: &str) -> bool {
    td::find_by_name(n).is_some_and(|v| v.causality == td::Causality::Input)
}

/// (component, parameter, type, value) of the parameter settings in an element text.
fn check_param(owner: &str, name: &str, ty: &str) {
    let (t, found) = if owner == "deck" {
        let v = dm::find_by_name(name).filter(|v| v.causality == dm::Causality::Parameter);
        (v.map(|v| format!("{:?}", v.ty)), v.is_some())
    } else {
        let v = td::find_by_name(name).filter(|v| v.causality == td::Causality::Parameter);
        (v.map(|v| format!("{:?}", v.ty)), v.is_some())
    };
    assert!(found, "{owner}: `{name}` is not a parameter");
    assert_eq!(t.unwrap(), ty, "{owner}.{name}");
}

#[test]
fn the_ssd_connects_every_deck_output_to_the_input_of_the_same_name() {
    let ssd = std::fs::read_to_string(format!("{DIR}/SystemStructure.ssd")).unwrap();
    let (se, sc, ee, ec) = (attrs(&ssd, "startElement"), attrs(&ssd, "startConnector"), attrs(&ssd, "endElement"), attrs(&ssd, "endConnector"));
    assert_eq!(sc.len(), 12);
    for k in 0..sc.len() {
        assert_eq!((se[k].as_str(), ee[k].as_str()), ("deck", "lander"));
        assert_eq!(sc[k], ec[k]);
        assert!(is_dm_output(&sc[k]) && is_td_input(&ec[k]), "{}", sc[k]);
    }
    let mut driven = ec.clone();
    driven.sort();
    let mut want: Vec<String> = deck_inputs().iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(driven, want, "every deck input of touchdown is driven");
    assert!(ssd.contains("source=\"resources/deckmotion.fmu\"") && ssd.contains("source=\"resources/touchdown.fmu\""));
}

/// The parameter settings of each component/simulator: (owner, name) -> (type, value).
fn ssd_params(ssd: &str) -> BTreeMap<(String, String), (String, String)> {
    let mut out = BTreeMap::new();
    for (owner, part) in [
        ("deck", ssd.split("<ssd:Component name=\"deck\"").nth(1).unwrap().split("</ssd:Component>").next().unwrap()),
        ("lander", ssd.split("<ssd:Component name=\"lander\"").nth(1).unwrap().split("</ssd:Component>").next().unwrap()),
    ] {
        for chunk in part.split("<ssv:Parameter name=\"").skip(1) {
            let name = chunk.split('"').next().unwrap().to_string();
            let ty = chunk.split("<ssv:").nth(1).unwrap().split(' ').next().unwrap().to_string();
            let value = attrs(chunk, "value")[0].clone();
            out.insert((owner.to_string(), name), (ty, value));
        }
    }
    out
}

fn osp_params(osp: &str) -> BTreeMap<(String, String), (String, String)> {
    let mut out = BTreeMap::new();
    for sim in osp.split("<Simulator name=\"").skip(1) {
        let owner = sim.split('"').next().unwrap().to_string();
        for chunk in sim.split("<InitialValue variable=\"").skip(1) {
            let name = chunk.split('"').next().unwrap().to_string();
            let ty = chunk.split("><").nth(1).unwrap().split(' ').next().unwrap().to_string();
            let value = attrs(chunk, "value")[0].clone();
            out.insert((owner.clone(), name), (ty, value));
        }
    }
    out
}

#[test]
fn the_osp_file_and_the_fmpy_script_are_the_same_system() {
    let ssd = std::fs::read_to_string(format!("{DIR}/SystemStructure.ssd")).unwrap();
    let osp = std::fs::read_to_string(format!("{DIR}/OspSystemStructure.xml")).unwrap();
    let py = std::fs::read_to_string(format!("{DIR}/master_fmpy.py")).unwrap();
    // connections
    let sims = attrs(&osp, "simulator");
    let names = attrs(&osp, "name");
    let vars: Vec<&String> = names.iter().skip(2).collect(); // after the two Simulator names
    assert_eq!(sims.len(), 24);
    for k in 0..12 {
        assert_eq!((sims[2 * k].as_str(), sims[2 * k + 1].as_str()), ("deck", "lander"));
        assert_eq!(vars[2 * k], vars[2 * k + 1]);
        assert!(is_dm_output(vars[2 * k]) && is_td_input(vars[2 * k + 1]));
    }
    // parameters: same in both files, existing with their types
    let (a, b) = (ssd_params(&ssd), osp_params(&osp));
    assert_eq!(a, b);
    assert!(a.len() >= 5);
    for ((owner, name), (ty, _)) in &a {
        check_param(owner, name, ty);
    }
    // the fmpy script: its DECK list is touchdown's twelve deck inputs, its parameters the files'
    for n in deck_inputs() {
        assert!(py.contains(&format!("\"{n}\"")), "master_fmpy.py lacks {n}");
    }
    for ((owner, name), (_, value)) in &a {
        let dict = if owner == "deck" { "DECK_PARAMS" } else { "LANDER_PARAMS" };
        let line = py.lines().find(|l| l.starts_with(dict)).unwrap();
        let v: f64 = value.parse().unwrap();
        let entry = line.split(&format!("\"{name}\": ")).nth(1).unwrap_or_else(|| panic!("{dict} lacks {name}"));
        let got: f64 = entry.split([',', '}']).next().unwrap().trim().parse().unwrap();
        assert_eq!(got, v, "{owner}.{name}");
    }
}
