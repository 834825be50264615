//! Exact orientation predicates with symbolic perturbation.
