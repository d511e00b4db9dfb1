# Parameters of the HESA node graph (hesa launch --params-file FILE).
# Every twin parameter not listed here keeps the default of hesa_twin_pkg's
# twin_defaults.yaml; names, units and sources: docs/twin-model.md.
/hesa/twin:
  ros__parameters:
    external_resistance_ohm: 20.0
