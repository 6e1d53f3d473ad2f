//! The `twin` command line.

fn main() -> anyhow::Result<()> {
    Ok(())
}
