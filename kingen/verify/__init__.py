"""Checks of everything kingen derives and generates: the numpy reference (`reference`,
the only one), one harness for compiled and imported code (`harness`), one checker per
function kind, and `check.check` / `check.check_float`, which `kingen --check` runs."""
