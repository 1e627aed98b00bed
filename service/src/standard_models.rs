//! The registry of every model this build runs: the synthetic test model and the solver's
//! models (ROM and CEL). It sits above [`crate::model`] (the registry and the `Model` trait),
//! [`crate::synthetic`] and [`crate::solver_model`], so none of those imports another's
//! registry.
use std::sync::Arc;

use crate::model::ModelRegistry;

impl ModelRegistry {
    /// Every model of this build: the synthetic test model and the solver's models.
    pub fn standard() -> ModelRegistry {
        let mut r = ModelRegistry::empty();
        r.register(Arc::new(crate::synthetic::SyntheticModel));
        crate::solver_model::register(&mut r);
        r
    }
}
