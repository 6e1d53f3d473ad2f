//! The `twin` subcommands, one module each.
