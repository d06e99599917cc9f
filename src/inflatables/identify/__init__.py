"""Identification: material constants and geometry from a particle's measured k(p) by
the inverse FE fit (:mod:`.inverse`), and a material's uncertainty carried into k(p)
and R(p) (:mod:`.propagation`)."""
