//! The integration tests of the `hsim` library and binary, one module a file, built as one
//! test binary: linked and optimised once, where a binary for each file took the release
//! profile's whole-program optimisation once for each.

mod common;

mod bench_reference;
mod cli;
mod cli_options;
mod controller_keys;
mod ensemble_pictures;
mod field_view;
mod fuzz;
mod live_options;
mod live_view;
mod log_contents;
mod log_reading;
mod motion_keys;
mod outcome_status;
mod perturbation_expressions;
mod run_pictures;
mod scenario_files;
mod scenario_values;
mod signal_fields;
mod space;
mod space_moving;
mod sweep_ensemble;
mod sweep_errors;
mod sweep_pictures;
mod sweep_rows;
mod sweep_runs;
mod sweep_size;
mod thesis;
mod trajectory;
mod work_bounds;
