"""Reference data shipped with bevtarget (drive cycles)."""
