//! The registry of force models: `force_models!`, invoked once in the crate root with the one
//! list of every model. Each entry declares the model's file as a module of this crate and gives
//! the scenario's `gas.forces` its key, so a new model is its file plus one line of that list.
//!
//! The list makes [`ForceModels`](crate::ForceModels): one field per model, named by its key, the
//! drag always present and every other model an `Option` (`None`, off, by default). Its
//! [`active`](crate::ForceModels::active) gives the models that are on in the list's order, which
//! is the order their systems run in the `Hydrodynamics` phase; `check`, `validate` and the step
//! builder enumerate the models from it, [`KEYS`](crate::ForceModels::KEYS) names them all, and
//! [`closure_columns`](crate::ForceModels::closure_columns) gives what `spheroflow closures`
//! tabulates.
//! Its `from` switches a model on at a time in the run: the model's systems form its
//! [`ForceSet`](crate::schedule::ForceSet), kept off until then by a run condition.

/// Declare the force models, in the order their systems run: first the drag, which is always on
/// and starts the phase, then one line per optional model, `key in module: Type`, with the
/// field's documentation above it. `module` is the model's file in `src/`, declared here.
macro_rules! force_models {
    (
        $(#[doc = $drag_doc:literal])*
        always $drag_key:ident: $drag_ty:ty,
        $(
            $(#[doc = $doc:literal])*
            $key:ident in $module:ident: $ty:ident,
        )*
    ) => {
        $(pub mod $module;)*

        /// The force models of a run (scenario key `gas.forces`), by their keys: the drag always,
        /// each other model when it is `Some`.
        #[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct ForceModels {
            $(#[doc = $drag_doc])*
            pub $drag_key: $drag_ty,
            $(
                $(#[doc = $doc])*
                pub $key: Option<$module::$ty>,
            )*
            /// When models are switched on, by key: `{"lift": 5.0}` runs the lift's systems from
            /// the DEM step at 5 s on (s; a whole number of DEM steps, before `end_time`); a model
            /// not named is on from the start, and the drag always.
            pub from: std::collections::BTreeMap<String, f64>,
        }

        impl ForceModels {
            /// Every model's key under `gas.forces`, in the order their systems run.
            pub const KEYS: &'static [&'static str] = &[stringify!($drag_key), $(stringify!($key)),*];

            /// The models that are on, with their keys, in the order their systems run.
            pub fn active(&self) -> Vec<(&'static str, &dyn $crate::force_model::ForceModel)> {
                let mut models: Vec<(&'static str, &dyn $crate::force_model::ForceModel)> =
                    vec![(stringify!($drag_key), &self.$drag_key)];
                $(
                    if let Some(model) = &self.$key {
                        models.push((stringify!($key), model));
                    }
                )*
                models
            }

            /// Every model's [`closure_columns`](crate::force_model::ForceModel::closure_columns),
            /// in the registry's order: what `spheroflow closures` tabulates.
            pub fn closure_columns() -> Vec<$crate::force_model::ClosureColumn> {
                let mut columns = <$drag_ty as $crate::force_model::ForceModel>::closure_columns();
                $(columns.extend(<$module::$ty as $crate::force_model::ForceModel>::closure_columns());)*
                columns
            }

            /// These models with every one but the drag switched off.
            pub fn drag_only(&self) -> Self {
                Self {
                    $drag_key: self.$drag_key,
                    ..Self::default()
                }
            }
        }
    };
}
