//! The key path against a small structure with every kind of part the scenario has: structs,
//! options, newtype and struct variants, unit variants, tuples, lists and a map. Each expected
//! value is written out by hand, so the walk is checked against the structure, not against
//! itself.

use super::*;
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Top {
    name: String,
    size: (f64, f64, f64),
    gas: Option<Gas>,
    creation: Creation,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Gas {
    cell_size: f64,
    reynolds: Convention,
    lift: Option<Fit>,
    torque: Option<Fit>,
    from: BTreeMap<String, f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
enum Convention {
    Particle,
    Superficial,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
enum Fit {
    Zastawny(Coefficients),
    Sanjeevi(()),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Coefficients {
    b: Vec<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
enum Creation {
    Random { count: usize },
    Explicit { particles: Vec<Placed> },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Placed {
    centre: (f64, f64, f64),
    speed: f64,
}

fn base() -> Top {
    Top {
        name: "bed".into(),
        size: (0.06, 0.06, 0.4),
        gas: Some(Gas {
            cell_size: 0.015,
            reynolds: Convention::Particle,
            lift: Some(Fit::Zastawny(Coefficients { b: vec![1.0, 2.0] })),
            torque: None,
            from: BTreeMap::from([("lift".to_string(), 0.5)]),
        }),
        creation: Creation::Explicit {
            particles: vec![
                Placed {
                    centre: (0.0, 0.0, 0.1),
                    speed: 0.0,
                },
                Placed {
                    centre: (0.0, 0.0, 0.2),
                    speed: 1.0,
                },
            ],
        },
    }
}

fn key(text: &str) -> KeyPath {
    text.parse().unwrap()
}

fn set_in(key_text: &str, value: &str) -> Result<Top, KeyPathError> {
    set(&base(), &key(key_text), value)
}

fn gas(top: &Top) -> &Gas {
    top.gas.as_ref().unwrap()
}

#[test]
fn key_paths_read_and_write_back() {
    for text in [
        "gas",
        "gas.forces.drag.reynolds",
        "particles.creation.particles[3].centre",
        "a[1][2].b_2",
    ] {
        assert_eq!(key(text).to_string(), text);
    }
    assert_eq!(
        key("a.b[3].c").0,
        vec![
            Step::Field("a".into()),
            Step::Field("b".into()),
            Step::Index(3),
            Step::Field("c".into())
        ]
    );
    assert_eq!(key("a.b[3]").last_field(), Some("b"));
    for bad in [
        "",
        "gas.",
        ".gas",
        "gas..lift",
        "gas lift",
        "gas-lift",
        "a[",
        "a[x]",
        "a[1]b",
        "[1]",
        "a.[1]",
    ] {
        assert_eq!(bad.parse::<KeyPath>(), Err(KeyPathError::BadKey(bad.into())), "{bad:?}");
    }
}

#[test]
fn a_field_is_set_and_the_rest_kept() {
    let mut expected = base();
    expected.name = "new".into();
    assert_eq!(set_in("name", r#""new""#).unwrap(), expected);
    let mut expected = base();
    expected.gas.as_mut().unwrap().cell_size = 0.03;
    assert_eq!(set_in("gas.cell_size", "0.03").unwrap(), expected);
    let changed = set_in("gas.reynolds", "Superficial").unwrap();
    assert_eq!(gas(&changed).reynolds, Convention::Superficial);
}

#[test]
fn the_walk_goes_through_some_newtype_and_struct_variants() {
    let changed = set_in("gas.lift.b", "[5.0]").unwrap();
    assert_eq!(gas(&changed).lift, Some(Fit::Zastawny(Coefficients { b: vec![5.0] })));
    let changed = set_in("creation.particles[1].speed", "2.5").unwrap();
    let Creation::Explicit { particles } = &changed.creation else {
        panic!("{changed:?}")
    };
    assert_eq!(particles[1].speed, 2.5);
    assert_eq!(particles[0], base_particles()[0]);
    let changed = set_in("creation.particles[0].centre[2]", "0.3").unwrap();
    let Creation::Explicit { particles } = &changed.creation else {
        panic!("{changed:?}")
    };
    assert_eq!(particles[0].centre, (0.0, 0.0, 0.3));
    let changed = set_in("gas.from.lift", "0.75").unwrap();
    assert_eq!(gas(&changed).from["lift"], 0.75);
}

fn base_particles() -> Vec<Placed> {
    match base().creation {
        Creation::Explicit { particles } => particles,
        Creation::Random { .. } => unreachable!(),
    }
}

#[test]
fn a_whole_part_is_replaced() {
    assert_eq!(gas(&set_in("gas.lift", "None").unwrap()).lift, None);
    assert_eq!(
        gas(&set_in("gas.torque", "Some(Sanjeevi(()))").unwrap()).torque,
        Some(Fit::Sanjeevi(()))
    );
    assert_eq!(set_in("size", "(1.0, 2.0, 3.0)").unwrap().size, (1.0, 2.0, 3.0));
    assert_eq!(
        set_in("creation", "Random(count: 7)").unwrap().creation,
        Creation::Random { count: 7 }
    );
    assert_eq!(set_in("gas", "None").unwrap().gas, None);
    assert!(gas(&set_in("gas.from", "{}").unwrap()).from.is_empty());
}

#[test]
fn a_missing_field_is_refused_with_the_fields_there() {
    let err = set_in("gas.reynols", "Superficial").unwrap_err();
    assert_eq!(
        err,
        KeyPathError::NoField {
            parent: key("gas"),
            field: "reynols".into(),
            fields: ["cell_size", "reynolds", "lift", "torque", "from"].map(String::from).to_vec(),
        }
    );
    assert_eq!(
        err.to_string(),
        "`gas` has no field `reynols` (its fields: cell_size, reynolds, lift, torque, from)"
    );
    let err = set_in("nothing", "1").unwrap_err();
    assert!(err.to_string().starts_with("the top level has no field `nothing`"), "{err}");
    let err = set_in("creation.count", "1").unwrap_err();
    assert!(
        err.to_string()
            .starts_with("`creation` has no field `count` (its fields: particles)"),
        "{err}"
    );
    let err = set_in("gas.from.drag", "1.0").unwrap_err();
    assert_eq!(err.to_string(), "`gas.from` has no field `drag` (its fields: lift)");
}

#[test]
fn a_path_through_none_a_leaf_or_past_a_list_is_refused() {
    assert_eq!(
        set_in("gas.torque.b", "[]").unwrap_err(),
        KeyPathError::ThroughNone {
            parent: key("gas.torque"),
            below: Step::Field("b".into())
        }
    );
    let nothing_inside = |k: &str| match set_in(k, "1") {
        Err(KeyPathError::NothingInside { parent, what, below }) => (parent.to_string(), what, below.to_string()),
        other => panic!("{k}: {other:?}"),
    };
    assert_eq!(nothing_inside("gas.cell_size.x"), ("gas.cell_size".into(), "a number", "x".into()));
    assert_eq!(
        nothing_inside("gas.reynolds.x"),
        ("gas.reynolds".into(), "a variant without fields", "x".into())
    );
    assert_eq!(
        nothing_inside("creation.particles.x"),
        ("creation.particles".into(), "a list", "x".into())
    );
    assert_eq!(nothing_inside("size.x"), ("size".into(), "a list", "x".into()));
    assert_eq!(nothing_inside("gas[0]"), ("gas".into(), "a struct", "[0]".into()));
    assert_eq!(
        set_in("creation.particles[2].speed", "1").unwrap_err(),
        KeyPathError::NoElement {
            parent: key("creation.particles"),
            index: 2,
            len: 2
        }
    );
    assert_eq!(set_in("size[3]", "1").unwrap_err(), KeyPathError::NotReached(key("size[3]")));
}

#[test]
fn a_value_is_read_as_the_type_of_its_field() {
    let does_not_fit = |k: &str, v: &str| match set_in(k, v) {
        Err(KeyPathError::DoesNotFit { value, reason }) => {
            assert_eq!(value, v.trim());
            reason
        }
        other => panic!("{k} = {v}: {other:?}"),
    };
    assert!(does_not_fit("gas.reynolds", "Superficail").contains("Superficail"));
    assert!(does_not_fit("gas.cell_size", "\"0.03\"").contains("float"));
    assert!(does_not_fit("gas.lift", "Some(Zastawny(b: [1.0]))").contains("1:"));
    for value in ["", "  // only a comment", "Some(1", "(1]"] {
        does_not_fit("gas.lift", value);
    }
    for value in ["0.1, name: \"x\"", "0.1)", "0.1 0.2"] {
        assert!(
            matches!(set_in("gas.cell_size", value), Err(KeyPathError::NotOneValue { .. })),
            "{value:?}"
        );
    }
}

#[test]
fn differences_are_the_outermost_differing_keys() {
    let mut other = base();
    assert!(differences(&base(), &other).is_empty());
    other.name = "other".into();
    other.gas.as_mut().unwrap().torque = Some(Fit::Zastawny(Coefficients { b: vec![3.0] }));
    other.gas.as_mut().unwrap().lift = Some(Fit::Sanjeevi(()));
    other.gas.as_mut().unwrap().from.insert("torque".into(), 1.0);
    let Creation::Explicit { particles } = &mut other.creation else {
        unreachable!()
    };
    particles[1].centre.2 = 0.25;
    let keys: Vec<String> = differences(&base(), &other).iter().map(KeyPath::to_string).collect();
    assert_eq!(
        keys,
        [
            "name",
            "gas.lift",
            "gas.torque",
            "creation.particles[1].centre[2]",
            "gas.from.torque"
        ]
    );
    let Creation::Explicit { particles } = &mut other.creation else {
        unreachable!()
    };
    particles.pop();
    let keys: Vec<String> = differences(&base(), &other).iter().map(KeyPath::to_string).collect();
    assert!(keys.contains(&"creation.particles".to_string()), "{keys:?}");
    assert!(!keys.iter().any(|k| k.starts_with("creation.particles[")), "{keys:?}");
}

#[test]
fn an_error_comes_with_the_path_of_its_part() {
    let at = |text: &str| parse_with_path::<Top>(text).map(|_| ()).unwrap_err().at.map(|k| k.to_string());
    let good = ron::to_string(&base()).unwrap();
    assert_eq!(parse_with_path::<Top>(&good).unwrap(), base());
    assert_eq!(
        at(&good.replace("cell_size:0.015", "cell_size:\"x\"")),
        Some("gas.cell_size".into())
    );
    assert_eq!(
        at(&good.replace("speed:1.0", "speed:true")),
        Some("creation.particles[1].speed".into())
    );
    assert_eq!(at(&good.replace("Particle", "Parti")), Some("gas.reynolds".into()));
    // A decimal point where the comma after a whole number should be: the field read last.
    let random = Top {
        creation: Creation::Random { count: 3 },
        ..base()
    };
    let random = ron::to_string(&random).unwrap();
    assert_eq!(at(&random.replace("count:3", "count:3.5")), Some("creation.count".into()));
    // Past the end of the value: no part.
    assert_eq!(at(&format!("{good} x")), None);
}
