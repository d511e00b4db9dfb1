# Parameters of the HESA node graph (hesa launch --params-file FILE).
# Every twin parameter not listed here keeps the default of hesa_twin_pkg's
# twin_defaults.yaml; names, units and sources: docs/twin-model.md.
/hesa/twin:
  ros__parameters:
    external_resistance_ohm: 20.0

/hesa/optimizer:
  ros__parameters:
    # jobs (services and actions together) allowed at once; more are refused with a reason
    max_concurrent_jobs: 2
    # where k-fold memory pools go (one JSON file per run); default ~/.local/share/hesa-twin
    # memory_pool_dir: /path/to/pools
