"""Leaf modules every part may import: value types, the relation registry, the catalogue,
the NLU's outcomes, ports, errors, the formats.md readers and where files live."""
