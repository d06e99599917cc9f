"""The core every model is made of: the mesh (:mod:`.mesh`), Lagrange elements and
quadrature (:mod:`.elements`), Hessians as block lists (:mod:`.hessian`), sums of energy
terms (:mod:`.energy`) and the contracts between the parts (:mod:`.contracts`)."""
