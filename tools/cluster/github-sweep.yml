# A twin sweep as a GitHub Actions matrix: one job per shard, then a merge job.
# Copy to .github/workflows/sweep.yml and run it from the Actions tab (workflow_dispatch).
#
# `twin sweep --shard auto` reads TWIN_SHARD_INDEX and TWIN_SHARD_COUNT, set here from the
# matrix's own strategy.job-index / strategy.job-total, so the matrix list is the only place
# the count is written: add entries for more shards.
name: twin sweep
on:
  workflow_dispatch:
    inputs:
      spec:
        description: sweep specification
        default: scenarios/sweeps/encoder_noise.ron
jobs:
  shard:
    runs-on: ubuntu-latest
    strategy:
      fail-fast: false
      matrix:
        shard: [0, 1, 2, 3]
    env:
      TWIN_SHARD_INDEX: ${{ strategy.job-index }}
      TWIN_SHARD_COUNT: ${{ strategy.job-total }}
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - run: cargo build --release --bin twin
      - run: target/release/twin sweep "${{ inputs.spec }}" --shard auto --out "out/shard-$TWIN_SHARD_INDEX"
      - uses: actions/upload-artifact@v4
        with:
          name: shard-${{ strategy.job-index }}
          path: out/shard-${{ strategy.job-index }}
  merge:
    needs: shard
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - run: cargo build --release --bin twin
      - uses: actions/download-artifact@v4
        with:
          pattern: shard-*
          path: out
      - run: target/release/twin sweep merge --spec "${{ inputs.spec }}" out/shard-* --out out/merged
      - uses: actions/upload-artifact@v4
        with:
          name: sweep
          path: out/merged
