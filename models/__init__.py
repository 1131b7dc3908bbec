"""The models kingen ships (YAML model files, and the URDFs some were imported from),
installed as `kingen.models` so that `kingen.load("puma560")` finds them by name."""
