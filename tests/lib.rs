//! Workspace integration tests: the `integration` test target of this package (`main.rs`, each file a module).
