//! Scenario keys that have moved, and where they are now: a scenario file or a key path
//! (`--set`, a study's `set`) that uses an old place is refused with a message naming the new one.

/// The fields of the gas (`GasSpec`) that moved into the force models' `gas.forces`, with where
/// each one is now and how its value is written there.
const MOVED_GAS_FIELDS: [(&str, &str); 5] = [
    ("drag", "`gas.forces.drag`, with the same value"),
    (
        "lift",
        "`gas.forces.lift`, the fit as its `closure`: `Some((closure: Zastawny(())))`",
    ),
    (
        "lift_voidage",
        "`gas.forces.lift`, as its `voidage_factor`: `Some((closure: Zastawny(()), voidage_factor: true))`",
    ),
    (
        "torque",
        "`gas.forces.pitching_torque`, the fit as its `closure`: `Some((closure: Sanjeevi(())))`",
    ),
    (
        "rotational_torque",
        "`gas.forces.rotational_torque`, the law as its `closure`: `Some((closure: Stokes))`",
    ),
];

/// Where the gas's field `field` has gone, if it is one that moved: `gas.lift has moved to …`.
pub fn moved_gas_field(field: &str) -> Option<String> {
    MOVED_GAS_FIELDS
        .iter()
        .find(|(old, _)| *old == field)
        .map(|(old, new)| format!("`gas.{old}` has moved to {new}"))
}
